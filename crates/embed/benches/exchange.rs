//! Nanoseconds per exchange of the module-side core: one receive (update of every slot's link) plus one
//! send (words of every slot's link), for links of several dimensions.
//!
//! Run: `cargo bench -p dyndiag-embed --bench exchange`.

use std::time::Instant;

use dyndiag_embed::{Core, Image, MAGIC, VERSION};
use dyndiag_rng::SplitMix64;

/// An image with `links` links of dimension d × q, one in-edge and one out-edge over all of them.
fn image(links: usize, d: usize, q: usize, seed: u64) -> Vec<u64> {
    let mut rng = SplitMix64(seed);
    let mut next = move || rng.next_u64();
    let dmask = if d == 64 { !0 } else { (1u64 << d) - 1 };
    let qmask = if q == 64 { !0 } else { (1u64 << q) - 1 };
    let mut w = vec![MAGIC, VERSION, d as u64, q as u64, links as u64, 1, 1, 0, 0];
    for _ in 0..links {
        w.extend((0..d).map(|_| next() & dmask));
        w.extend((0..d).map(|_| next() & qmask));
        w.extend((0..q).map(|_| next() & dmask));
    }
    w[7] = w.len() as u64;
    w.push(links as u64);
    w.extend(0..links as u64);
    w[8] = w.len() as u64;
    w.push(links as u64);
    w.extend(0..links as u64);
    w
}

fn main() {
    println!("| links per exchange | d | q | ns per exchange (receive + send) | ns per link |");
    println!("|---:|---:|---:|---:|---:|");
    for (links, d, q) in [
        (1, 1, 1),
        (1, 2, 1),
        (1, 8, 1),
        (1, 16, 4),
        (4, 2, 1),
        (4, 8, 2),
        (16, 8, 2),
    ] {
        let img = image(links, d, q, 7);
        let image = Image::parse(&img).expect("valid");
        let mut state = vec![0; image.state_words()];
        let mut core = Core::new(image, &mut state).expect("core");
        let mut words = vec![1u64; links];
        let resets = vec![false; links];
        let mut marks = vec![false; links];
        let rounds = 2_000_000 / links.max(1);
        let t = Instant::now();
        for _ in 0..rounds {
            core.receive(0, &words, &resets).expect("receive");
            core.send(0, &mut words, &mut marks).expect("send");
        }
        let ns = t.elapsed().as_nanos() as f64 / rounds as f64;
        std::hint::black_box(&words);
        println!("| {links} | {d} | {q} | {ns:.1} | {:.1} |", ns / links as f64);
    }
}
