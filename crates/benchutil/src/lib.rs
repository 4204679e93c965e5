//! Helpers shared by the benchmarks: a counting global allocator that measures the peak heap memory of
//! a piece of work, and a plain timing loop ([`ns_per_call`]).
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: dyndiag_benchutil::CountingAlloc = dyndiag_benchutil::CountingAlloc;
//! let (result, peak_bytes) = dyndiag_benchutil::peak_heap(|| work());
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting live bytes and their peak. Install it with `#[global_allocator]`.
pub struct CountingAlloc;

// SAFETY: forwards every call to the system allocator unchanged; only counts sizes.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

/// Run `f` and return its result with the largest number of heap bytes live during the run beyond
/// those live before it (meaningful only with [`CountingAlloc`] installed; otherwise 0).
pub fn peak_heap<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

/// Bytes as MiB.
pub fn mib(bytes: usize) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

/// Nanoseconds per call of `f`: (median, minimum) over `batches` batches of about `batch_time`
/// each. The batch size is calibrated first (doubling until a quarter of `batch_time` is reached,
/// then ×4), so fast and slow operations are timed over comparable spans. Cost: about
/// `(batches + 1) · batch_time` of running `f`.
pub fn ns_per_call(mut f: impl FnMut(), batches: usize, batch_time: Duration) -> (f64, f64) {
    let batches = batches.max(1);
    let mut iters: u64 = 1;
    loop {
        let t = Instant::now();
        for _ in 0..iters {
            f();
        }
        if t.elapsed() >= batch_time / 4 || iters >= 1 << 30 {
            break;
        }
        iters *= 2;
    }
    iters *= 4;
    let mut per_call: Vec<f64> = (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_nanos() as f64 / iters as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    (per_call[batches / 2], per_call[0])
}
