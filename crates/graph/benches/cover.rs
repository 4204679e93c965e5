//! Path-cover benchmark on generated layered graphs: time (median of repeated runs) and peak heap memory.
//! Then many inputs into one output, read from TOML text (one long line per list, as a generated file
//! has them) and covered: the reader and the cover together, which is what `dyndiag paths` does.
//!
//! Run: `cargo bench -p dyndiag-graph --bench cover` (optionally followed by `-- SIZE...`).

use std::time::Instant;

use dyndiag_graph::generate::{Layered, layered};
use dyndiag_graph::min_path_cover;

#[global_allocator]
static ALLOC: dyndiag_benchutil::CountingAlloc = dyndiag_benchutil::CountingAlloc;

fn main() {
    let sizes: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() {
        vec![1_000, 10_000, 100_000]
    } else {
        sizes
    };
    println!(
        "| modules | layers | feedback | edges | paths | total path length | time (median) | peak heap of the cover |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    let cases = sizes
        .iter()
        .map(|&n| Layered::square(n, 1))
        .chain(sizes.iter().map(|&n| Layered {
            feedback: 0.05,
            ..Layered::square(n, 1)
        }));
    for params in cases {
        let n = params.modules;
        let g = layered(&params);
        let reps = if n <= 10_000 { 21 } else { 7 };
        let mut times = Vec::with_capacity(reps);
        let mut peak = 0;
        let mut result = None;
        for _ in 0..reps {
            let t = Instant::now();
            let (cover, bytes) = dyndiag_benchutil::peak_heap(|| min_path_cover(&g));
            times.push(t.elapsed());
            peak = bytes;
            result = Some(cover);
        }
        let cover = result.expect("at least one run");
        cover.check(&g).expect("a valid cover");
        assert_eq!(cover.paths.len(), cover.lower_bound());
        times.sort();
        let total: usize = cover.paths.iter().map(Vec::len).sum();
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.2} ms | {:.1} MiB |",
            g.module_count(),
            params.layers,
            params.feedback,
            g.edges().len(),
            cover.paths.len(),
            total,
            times[reps / 2].as_secs_f64() * 1e3,
            dyndiag_benchutil::mib(peak)
        );
    }
    fan_in(&sizes);
}

/// `n` inputs, each with one edge into the single output, as TOML text with each list on one line.
fn fan_in_toml(n: usize) -> String {
    let names: Vec<String> = (0..n).map(|i| format!("\"I{i}\"")).collect();
    let list = names.join(",");
    let edges: Vec<String> = names.iter().map(|x| format!("[{x}, \"OUT\"]")).collect();
    format!(
        "inputs = [{list}]\noutputs = [\"OUT\"]\nmodules = [{list}, \"OUT\"]\nedges = [{}]\n",
        edges.join(",")
    )
}

fn fan_in(sizes: &[usize]) {
    println!();
    println!("| inputs into one output | TOML bytes | paths | read + cover (median of 5) |");
    println!("|---:|---:|---:|---:|");
    for &n in sizes {
        let text = fan_in_toml(n);
        let mut times = Vec::with_capacity(5);
        let mut paths = 0;
        for _ in 0..5 {
            let t = Instant::now();
            let g = dyndiag_graph::parse_toml("fan.toml", &text).expect("a valid graph");
            let cover = min_path_cover(&g);
            times.push(t.elapsed());
            cover.check(&g).expect("a valid cover");
            paths = cover.paths.len();
        }
        times.sort();
        println!(
            "| {n} | {} | {paths} | {:.1} ms |",
            text.len(),
            times[2].as_secs_f64() * 1e3
        );
    }
}
