//! Timing of the core operations with a plain `Instant` harness.
//!
//! Run with `cargo bench -p dyndiag-gf2 --bench ops`. Prints ns/op (the
//! median and the minimum over several batches) for each operation and size.
//! Without `--bench` (e.g. under `cargo test --benches`) every operation runs
//! once as a smoke test.

use std::hint::black_box;
use std::time::Duration;

use dyndiag_gf2::{BitMatrix, BitVec};
use dyndiag_rng::SplitMix64;

/// A named operation to time.
type Case<'a> = Box<dyn FnMut() + 'a>;

const BATCHES: usize = 7;
const BATCH_TIME: Duration = Duration::from_millis(60);

/// (median, min) nanoseconds per call of `f`.
fn measure(f: impl FnMut()) -> (f64, f64) {
    dyndiag_benchutil::ns_per_call(f, BATCHES, BATCH_TIME)
}

fn main() {
    let bench_mode = std::env::args().any(|a| a == "--bench");
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with("--"));
    let mut g = SplitMix64(0x5eed);

    println!(
        "{:<22} {:>6} {:>14} {:>14}",
        "operation", "n", "median ns/op", "min ns/op"
    );
    for n in [64usize, 256] {
        let a = BitMatrix::random(n, n, || g.next_u64());
        let b = BitMatrix::random(n, n, || g.next_u64());
        let x = BitVec::random(n, || g.next_u64());

        let mut cases: Vec<(&str, Case<'_>)> = vec![
            (
                "mul (A*B)",
                Box::new(|| {
                    black_box(black_box(&a).mul(black_box(&b)));
                }),
            ),
            (
                "mul_vec (A*x)",
                Box::new(|| {
                    black_box(black_box(&a).mul_vec(black_box(&x)));
                }),
            ),
            (
                "rank",
                Box::new(|| {
                    black_box(black_box(&a).rank());
                }),
            ),
            (
                "transpose",
                Box::new(|| {
                    black_box(black_box(&a).transpose());
                }),
            ),
            (
                "inverse",
                Box::new(|| {
                    black_box(black_box(&a).inverse());
                }),
            ),
            (
                "rref",
                Box::new(|| {
                    black_box(black_box(&a).rref());
                }),
            ),
            (
                "charpoly",
                Box::new(|| {
                    black_box(black_box(&a).charpoly());
                }),
            ),
        ];
        for (name, f) in cases.iter_mut() {
            if filter.as_deref().is_some_and(|flt| !name.contains(flt)) {
                continue;
            }
            if bench_mode {
                let (median, min) = measure(f);
                println!("{name:<22} {n:>6} {median:>14.1} {min:>14.1}");
            } else {
                f();
                println!("{name:<22} {n:>6} {:>14} {:>14}", "(smoke)", "-");
            }
        }
    }
}
