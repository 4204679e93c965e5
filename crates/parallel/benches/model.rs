//! Parallel-model benchmarks: synthesis + verification time and memory; fault-simulation throughput of
//! the bit-parallel simulator against the plain one, measured in the same run.
//!
//! Run: `cargo bench -p dyndiag-parallel --bench model`.

use std::time::{Duration, Instant};

use dyndiag_gf2::BitVec;
use dyndiag_graph::generate::{Layered, layered};
use dyndiag_graph::{InformationGraph, min_path_cover};
use dyndiag_parallel::bitsim::{BitChain, detect_plain};
use dyndiag_parallel::chain::{Program, WordDims, simulate};
use dyndiag_parallel::fault::enumerate;
use dyndiag_parallel::synth::{SynthOptions, draw_chain, synthesize};
use dyndiag_parallel::verify::verify;
use dyndiag_rng::SplitMix64;

#[global_allocator]
static ALLOC: dyndiag_benchutil::CountingAlloc = dyndiag_benchutil::CountingAlloc;

fn synth_row(name: &str, g: &InformationGraph, dims: WordDims) {
    let ((model, report, t0, t1, t2), peak) = dyndiag_benchutil::peak_heap(|| {
        let t0 = Instant::now();
        let cover = min_path_cover(g);
        let opts = SynthOptions {
            dims,
            ..SynthOptions::default()
        };
        let model = synthesize(g, &cover.paths, &opts).expect("synthesis");
        let t1 = Instant::now();
        let report = verify(&model);
        (model, report, t0, t1, Instant::now())
    });
    let total = report.total();
    assert_eq!(total.missed, 0);
    println!(
        "| {name} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {:.2} s | {:.2} s | {:.1} MiB |",
        g.module_count(),
        g.edges().len(),
        dims.state,
        dims.word,
        model.chains.len(),
        model.state_dim(),
        total.faults,
        total.undetectable,
        model.test_count(),
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        dyndiag_benchutil::mib(peak)
    );
}

/// Runs `f` repeatedly for at least `min` and returns the time per run.
fn time_per_run(min: Duration, mut f: impl FnMut()) -> Duration {
    let t = Instant::now();
    let mut runs = 0u32;
    while t.elapsed() < min || runs == 0 {
        f();
        runs += 1;
    }
    t.elapsed() / runs
}

fn throughput() {
    println!("| chain (links, d, q) | faults | test periods | plain | bit-parallel | ratio |");
    println!("|---|---:|---:|---:|---:|---:|");
    let mut rng = SplitMix64(3);
    for (n, d, q) in [(6, 1, 1), (8, 2, 1), (8, 4, 2), (12, 2, 2)] {
        let path: Vec<usize> = (0..n).collect();
        let chain = draw_chain(0, &path, WordDims { state: d, word: q }, &mut rng, 1).unwrap();
        let faults = enumerate(&chain);
        let periods = 200;
        // A test the faults stay undetected under as long as possible is the worst case for early exit:
        // compare against a reference that every machine keeps matching, the all-zero input.
        let inputs: Vec<BitVec> = vec![BitVec::zeros(q); periods];
        let reference = simulate(&chain.links, &Program::nominal(n), 0, &inputs);
        let evals = (faults.len() * periods) as f64;
        let sim = BitChain::new(&chain);
        let fast = time_per_run(Duration::from_millis(500), || {
            std::hint::black_box(sim.detect(&faults, 0, &inputs, &reference));
        });
        let slow = time_per_run(Duration::from_millis(500), || {
            std::hint::black_box(detect_plain(&chain, &faults, 0, &inputs, &reference));
        });
        println!(
            "| {n}, {d}, {q} | {} | {periods} | {:.2e} /s | {:.2e} /s | ×{:.0} |",
            faults.len(),
            evals / slow.as_secs_f64(),
            evals / fast.as_secs_f64(),
            slow.as_secs_f64() / fast.as_secs_f64()
        );
    }
}

fn main() {
    if std::env::args().any(|a| a == "count") {
        // One bit-parallel run of the (8 links, d = 2, q = 1) chain, for instruction counting:
        // valgrind --tool=callgrind --toggle-collect='*BitChain::detect*' BENCH count
        let mut rng = SplitMix64(3);
        let chain = draw_chain(
            0,
            &(0..8).collect::<Vec<_>>(),
            WordDims { state: 2, word: 1 },
            &mut rng,
            1,
        )
        .unwrap();
        let faults = enumerate(&chain);
        let inputs: Vec<BitVec> = vec![BitVec::zeros(1); 200];
        let reference = simulate(&chain.links, &Program::nominal(8), 0, &inputs);
        let hits = BitChain::new(&chain).detect(&faults, 0, &inputs, &reference);
        assert_eq!(hits.len(), faults.len());
        println!("evaluations {}", faults.len() * inputs.len());
        return;
    }
    if std::env::args().any(|a| a == "throughput") {
        throughput();
        return;
    }
    println!(
        "| graph | modules | edges | d/q | chains | state dim | faults | undetectable | tests | synthesis | verification | peak heap |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let auv = dyndiag_examples::auv_software();
    for dims in [
        WordDims { state: 1, word: 1 },
        WordDims { state: 2, word: 1 },
        WordDims { state: 4, word: 2 },
    ] {
        synth_row("AUV", &auv, dims);
    }
    for n in [1_000, 10_000] {
        let g = layered(&Layered {
            modules: n,
            layers: 8,
            out_degree: 2,
            feedback: 0.0,
            seed: 1,
        });
        synth_row(
            &format!("layered {n} / 8 layers"),
            &g,
            WordDims { state: 1, word: 1 },
        );
        synth_row(
            &format!("layered {n} / 8 layers"),
            &g,
            WordDims { state: 2, word: 1 },
        );
    }
    println!();
    throughput();
}
