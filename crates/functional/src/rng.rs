//! The named random source of every simulated run: the workspace's SplitMix64
//! ([`dyndiag_rng::SplitMix64`], uniform doubles from the top 53 bits), the streams of a campaign's
//! runs ([`Rng::for_run`]) and normal deviates by the Box–Muller transform. Fixed here, so that a seed
//! gives the same run on every platform and version.
//!
//! The logarithm, sine and cosine of the Box–Muller transform are computed here with the basic IEEE
//! operations only (no platform maths library, whose last bits differ between platforms and which
//! cannot be evaluated for several runs at once): the logarithm as FreeBSD's/musl's `log` (its
//! reduction to `[√½, √2)` and polynomial), within 1 ulp of a correctly rounded one; the sine and
//! cosine of `2π u₂` from `u₂` in turns — the quadrant and the reduced angle `π/2 · g`, `g ≤ ½`,
//! are exact — by their Taylor polynomials, within 10⁻¹⁵. The same operations in the same order
//! serve one run ([`Rng::normal`]) and several runs side by side (`normal_lanes`), so both give
//! the same bits. (Until this change the transform used the platform's `ln` and `sin_cos`: every
//! noise sample, and so every simulated run, changed in its last bits once; the distribution is the
//! same.)

use std::ops::{Add, Div, Mul, Sub};

use dyndiag_rng::SplitMix64;

/// SplitMix64 with uniform and normal deviates.
#[derive(Clone, Debug)]
pub struct Rng {
    bits: SplitMix64,
    spare: Option<f64>,
}

impl Rng {
    /// A source seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Rng {
            bits: SplitMix64(seed),
            spare: None,
        }
    }

    /// A source for run `run` of cell `cell` under master seed `seed` (independent streams by hashing the
    /// triple through SplitMix64's finaliser).
    pub fn for_run(seed: u64, cell: u64, run: u64) -> Self {
        let mut r = Rng::new(seed ^ 0x5DEE_CE66_D1CE_4E5B);
        let a = r.next_u64() ^ cell.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut r = Rng::new(a);
        let b = r.next_u64() ^ run.wrapping_mul(0xD1B5_4A32_D192_ED03);
        Rng::new(b)
    }

    /// The next 64 random bits ([`SplitMix64::next_u64`]).
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.bits.next_u64()
    }

    /// Uniform on [0, 1) ([`SplitMix64::uniform`]).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        self.bits.uniform()
    }

    /// Standard normal (Box–Muller, both deviates used): from `u₁ = 1 − uniform()` and
    /// `u₂ = uniform()`, `√(−2 ln u₁) (cos 2πu₂, sin 2πu₂)`; the cosine's deviate is returned, the
    /// sine's kept for the next call.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = self.pair_uniforms();
        let (ln, turn) = (LogArg::new(u1), TurnArg::new(u2));
        let r = (-2.0 * log_core(ln.f, ln.k)).sqrt();
        let (s, c) = turn.finish(sin_cos_core(turn.g));
        self.spare = Some(r * s);
        r * c
    }

    /// The two uniforms of a Box–Muller pair: `u₁ ∈ (0, 1]`, `u₂ ∈ [0, 1)`.
    fn pair_uniforms(&mut self) -> (f64, f64) {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (u1, u2)
    }
}

/// [`normal_lanes`] for `count` samples in a row, appended to `out`: the deviates that `count` calls
/// would give, one call per sample. Drawn together, the samples' transforms overlap in the
/// processor (one sample's logarithm, division and square root are a long chain of dependent
/// operations; several samples' chains are independent), which one call per sample cannot.
pub(crate) fn normals_ahead(
    rngs: &mut [Rng; LANES],
    draw: &[bool; LANES],
    count: usize,
    out: &mut Vec<[f64; LANES]>,
) {
    out.extend((0..count).map(|_| normal_lanes(rngs, draw)));
}

/// A standard normal deviate from each of `LANES` sources: for every lane, the value
/// `rngs[l].normal()` returns (bit for bit, the sources left in the same states), for the lanes
/// with `draw[l]` (the others get 0 and their sources are not touched). The transforms of the lanes
/// that need a new pair are evaluated together.
#[inline(always)]
pub(crate) fn normal_lanes(rngs: &mut [Rng; LANES], draw: &[bool; LANES]) -> [f64; LANES] {
    let mut out = [0.0; LANES];
    let mut need = [false; LANES];
    let (mut u1, mut u2) = ([1.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        if !draw[l] {
            continue;
        }
        match rngs[l].spare.take() {
            Some(z) => out[l] = z,
            None => {
                (u1[l], u2[l]) = rngs[l].pair_uniforms();
                need[l] = true;
            }
        }
    }
    if need.iter().any(|&n| n) {
        // The reductions of `LogArg` and `TurnArg`, lane by lane the same exact operations.
        let (f, k) = log_arg_lanes(LaneV::new(u1));
        let r = (LaneV::splat(-2.0) * log_core(f, k)).sqrt();
        let turn = TurnLanes::new(LaneV::new(u2));
        let (s, c) = turn.finish(sin_cos_core(turn.g));
        let (zs, zc) = ((r * s).to_array(), (r * c).to_array());
        for l in 0..LANES {
            if need[l] {
                rngs[l].spare = Some(zs[l]);
                out[l] = zc[l];
            }
        }
    }
    out
}

/// [`LogArg::new`] on every lane: the same integer operations on the bits, the exponent converted
/// exactly (`2⁵² + k` read as a double, less `2⁵² + 1023`).
#[inline(always)]
fn log_arg_lanes(x: LaneV) -> (LaneV, LaneV) {
    let bits: U64V = bytemuck::cast(x);
    let c = U64V::splat;
    let high = bits >> 32;
    let hx = high & c(0x000f_ffff);
    let i = (hx + c(0x95f64)) & c(0x0010_0000);
    let m = ((hx | (i ^ c(0x3ff0_0000))) << 32) | (bits & c(0xffff_ffff));
    let f = bytemuck::cast::<U64V, LaneV>(m) - LaneV::splat(1.0);
    let biased = (high >> 20) + (i >> 20);
    let k = bytemuck::cast::<U64V, LaneV>(biased + c(0x4330_0000_0000_0000))
        - LaneV::splat(4_503_599_627_371_519.0);
    (f, k)
}

/// [`TurnArg`] on every lane, its integers as masks: the quadrant `q` counted by comparisons
/// (`4u ≥ 1, 2, 3`), the same `g`, swaps and sign changes.
struct TurnLanes {
    g: LaneV,
    swap: LaneV,
    sin_sign: LaneV,
    cos_sign: LaneV,
}

impl TurnLanes {
    #[inline(always)]
    fn new(u: LaneV) -> Self {
        let c = LaneV::splat;
        let t = c(4.0) * u;
        let (ge1, ge2, ge3) = (t.cmp_ge(c(1.0)), t.cmp_ge(c(2.0)), t.cmp_ge(c(3.0)));
        let one = c(1.0);
        let q = (ge1 & one) + (ge2 & one) + (ge3 & one);
        let f = t - q;
        let sign = c(-0.0);
        TurnLanes {
            g: f.min(one - f),
            swap: (ge1 ^ ge2 ^ ge3) ^ f.cmp_gt(c(0.5)),
            sin_sign: ge2 & sign,
            cos_sign: (ge1 ^ ge3) & sign,
        }
    }

    #[inline(always)]
    fn finish(&self, (s, c): (LaneV, LaneV)) -> (LaneV, LaneV) {
        (
            self.swap.blend(c, s) ^ self.sin_sign,
            self.swap.blend(s, c) ^ self.cos_sign,
        )
    }
}

use crate::batch::LANES;
type LaneV = wide::f64x4;
type U64V = wide::u64x4;
use wide::{CmpGe, CmpGt};

/// What the arithmetic of the transform needs: `+ − × ÷` (IEEE, correctly rounded), on one value or
/// on every lane.
trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> {
    fn splat(x: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
}

impl Real for LaneV {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        LaneV::splat(x)
    }
}

/// `x ∈ (0, 1]` (a normal number) as `x = 2^k (1 + f)` with `1 + f ∈ [√½, √2)`: musl's reduction,
/// exact.
#[derive(Clone, Copy)]
struct LogArg {
    f: f64,
    k: f64,
}

impl LogArg {
    #[inline(always)]
    fn new(x: f64) -> Self {
        let bits = x.to_bits();
        let high = (bits >> 32) as u32;
        let hx = high & 0x000f_ffff;
        // Mantissas above √2 are halved (their exponent raised by one).
        let i = (hx + 0x95f64) & 0x0010_0000;
        let k = ((high >> 20) as i32 - 1023) + (i >> 20) as i32;
        let m = f64::from_bits((u64::from(hx | (i ^ 0x3ff0_0000)) << 32) | (bits & 0xffff_ffff));
        LogArg {
            f: m - 1.0,
            k: f64::from(k),
        }
    }
}

/// `ln 2` in two parts: the high one with 21 trailing zero bits (so that `k · LN2_HI` is exact).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// The coefficients of musl's `log`: the minimax polynomial of `(ln((1+s)/(1−s)) − 2s)/s` in `s²`.
const LG: [f64; 7] = [
    f64::from_bits(0x3FE5_5555_5555_5593),
    f64::from_bits(0x3FD9_9999_9997_FA04),
    f64::from_bits(0x3FD2_4924_9422_9359),
    f64::from_bits(0x3FCC_71C5_1D8E_78AF),
    f64::from_bits(0x3FC7_4664_96CB_03DE),
    f64::from_bits(0x3FC3_9A09_D078_C69F),
    f64::from_bits(0x3FC2_F112_DF3E_5244),
];

/// `ln(2^k (1 + f))`: musl's `log` (from FreeBSD's `e_log.c`): `s = f/(2 + f)`, its polynomial
/// `R(s²)`, and `ln 2` in two parts.
#[inline(always)]
fn log_core<T: Real>(f: T, k: T) -> T {
    let c = T::splat;
    let s = f / (c(2.0) + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (c(LG[1]) + w * (c(LG[3]) + w * c(LG[5])));
    let t2 = z * (c(LG[0]) + w * (c(LG[2]) + w * (c(LG[4]) + w * c(LG[6]))));
    let r = t2 + t1;
    let hfsq = c(0.5) * f * f;
    s * (hfsq + r) + k * c(LN2_LO) - hfsq + f + k * c(LN2_HI)
}

/// `u ∈ [0, 1)` in turns: the angle `2πu = q·π/2 + φ`, with `φ = π/2 · g` or `π/2 · (1 − g)`,
/// `g ∈ [0, ½]` (exact: `4u` and its fractional part are exact for `u` a multiple of 2⁻⁵³), and what
/// turns `(sin, cos)(π/2 · g)` into `(sin, cos)(2πu)`. Without branches: the quadrants of the
/// deviates are random, and mispredicted branches would cost more than the arithmetic.
#[derive(Clone, Copy)]
struct TurnArg {
    g: f64,
    /// All ones to swap the sine and the cosine (an odd quadrant, or the complement of `g`, but not
    /// both), else 0.
    swap: u64,
    /// The sign bit to flip in the sine (quadrants 2 and 3), in the cosine (quadrants 1 and 2).
    sin_sign: u64,
    cos_sign: u64,
}

impl TurnArg {
    #[inline(always)]
    fn new(u: f64) -> Self {
        let t = 4.0 * u;
        // `t ∈ [0, 4)`: the conversion truncates, which is the floor here (signed: one instruction).
        let q = t as i64 as u64;
        let f = t - (q as i64) as f64;
        let complement = u64::from(f > 0.5);
        let swap = (q & 1) ^ complement;
        TurnArg {
            g: f.min(1.0 - f),
            swap: swap.wrapping_neg(),
            sin_sign: (q >> 1 & 1) << 63,
            cos_sign: ((q ^ q >> 1) & 1) << 63,
        }
    }

    /// `(sin, cos)(2πu)` from `(sin, cos)(π/2 · g)` (selections and sign changes: exact).
    #[inline(always)]
    fn finish(&self, (s, c): (f64, f64)) -> (f64, f64) {
        let (s, c) = (s.to_bits(), c.to_bits());
        let (s, c) = (
            (s & !self.swap) | (c & self.swap),
            (c & !self.swap) | (s & self.swap),
        );
        (
            f64::from_bits(s ^ self.sin_sign),
            f64::from_bits(c ^ self.cos_sign),
        )
    }
}

/// `(sin, cos)(π/2 · g)` for `g ∈ [0, ½]` (an angle of at most π/4) by the Taylor polynomials of
/// degrees 17 and 18 in Horner form (truncation below 10⁻¹⁶), within 10⁻¹⁵.
#[inline(always)]
fn sin_cos_core<T: Real>(g: T) -> (T, T) {
    // (−1)^k (π/2)^(2k+1) / (2k+1)! and (−1)^k (π/2)^(2k) / (2k)!, correctly rounded.
    const S: [f64; 9] = [
        std::f64::consts::FRAC_PI_2,
        -0.645_964_097_506_246_3,
        0.079_692_626_246_167_05,
        -0.004_681_754_135_318_688,
        0.000_160_441_184_787_359_83,
        -3.598_843_235_212_085e-6,
        5.692_172_921_967_927e-8,
        -6.688_035_109_811_468e-10,
        6.066_935_731_106_195_5e-12,
    ];
    const C: [f64; 10] = [
        1.0,
        -1.233_700_550_136_169_7,
        0.253_669_507_901_048_03,
        -0.020_863_480_763_352_96,
        0.000_919_260_274_839_426_6,
        -2.520_204_237_306_060_7e-5,
        4.710_874_778_818_172e-7,
        -6.386_603_083_791_852e-9,
        6.565_963_114_979_473e-11,
        -5.294_400_200_734_623e-13,
    ];
    let z = g * g;
    let mut s = T::splat(S[8]);
    for &k in S[..8].iter().rev() {
        s = T::splat(k) + z * s;
    }
    let mut c = T::splat(C[9]);
    for &k in C[..9].iter().rev() {
        c = T::splat(k) + z * c;
    }
    (g * s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln2_is_split_exactly() {
        assert_eq!(LN2_HI + LN2_LO, std::f64::consts::LN_2);
        assert_eq!(LN2_HI.to_bits() & ((1 << 21) - 1), 0);
        assert!((LN2_HI - std::f64::consts::LN_2).abs() < 1e-9);
    }

    /// The distance of `a` from `b` in units in the last place of `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / ulp
    }

    #[test]
    fn logarithm_sine_and_cosine_agree_with_the_platform() {
        let mut r = Rng::new(11);
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..200_000 {
            // Uniforms near 1 and, every third draw, tiny ones (down to 2⁻⁵³).
            let u = if i % 3 == 0 {
                (r.next_u64() >> (11 + r.next_u64() % 53)).max(1) as f64 * (1.0 / (1u64 << 53) as f64)
            } else {
                1.0 - r.uniform()
            };
            let a = LogArg::new(u);
            worst.0 = worst.0.max(ulps(log_core(a.f, a.k), u.ln()));
            let u2 = r.uniform();
            let t = TurnArg::new(u2);
            let (s, c) = t.finish(sin_cos_core(t.g));
            // In absolute terms: near their zeros the platform's values are off by the rounding
            // of 2πu itself (up to 4.4·10⁻¹⁶ near 2π), ours are not.
            let (s0, c0) = (std::f64::consts::TAU * u2).sin_cos();
            worst.1 = worst.1.max((s - s0).abs());
            worst.2 = worst.2.max((c - c0).abs());
        }
        assert!(
            worst.0 <= 1.0 && worst.1 <= 8e-16 && worst.2 <= 8e-16,
            "{worst:?}"
        );
        assert_eq!(log_core(LogArg::new(1.0).f, LogArg::new(1.0).k), 0.0);
        // Exact quadrants.
        for (u, s, c) in [
            (0.0, 0.0, 1.0),
            (0.25, 1.0, 0.0),
            (0.5, 0.0, -1.0),
            (0.75, -1.0, 0.0),
        ] {
            let t = TurnArg::new(u);
            let (ts, tc) = t.finish(sin_cos_core(t.g));
            assert!(ts == s && tc == c, "{u}: {ts} {tc}");
        }
    }

    #[test]
    fn normal_deviates_have_the_moments_of_the_standard_normal() {
        let mut r = Rng::new(3);
        let n = 400_000;
        let z: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
        let kurt = z.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / (var * var);
        let tail = z.iter().filter(|x| x.abs() > 3.0).count() as f64 / n as f64;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01, "{mean} {var}");
        assert!((kurt - 3.0).abs() < 0.05, "{kurt}");
        assert!((tail - 0.0027).abs() < 0.0005, "{tail}");
    }

    #[test]
    fn lanes_give_every_source_its_own_deviates() {
        // Sources whose spare deviates are out of step, and lanes that do not draw.
        let mut lanes: [Rng; LANES] = std::array::from_fn(|l| Rng::for_run(5, 1, l as u64));
        let mut single = lanes.clone();
        lanes[1].normal();
        single[1].normal();
        for step in 0..1000 {
            let draw: [bool; LANES] = std::array::from_fn(|l| (step + l) % 7 != 0);
            let z = normal_lanes(&mut lanes, &draw);
            for l in 0..LANES {
                let expected = if draw[l] { single[l].normal() } else { 0.0 };
                assert_eq!(z[l].to_bits(), expected.to_bits(), "step {step}, lane {l}");
            }
        }
        for l in 0..LANES {
            assert_eq!(lanes[l].next_u64(), single[l].next_u64());
        }
        // Ahead, many samples at once: the same.
        let mut ahead = Vec::new();
        normals_ahead(&mut lanes, &[true, false, true, true], 77, &mut ahead);
        for z in &ahead {
            for l in [0, 2, 3] {
                assert_eq!(z[l].to_bits(), single[l].normal().to_bits());
            }
            assert_eq!(z[1], 0.0);
        }
        assert_eq!(lanes[1].next_u64(), single[1].next_u64());
    }
}
