//! Time-varying disturbance bounds from harmonic components with known periods, amplitude intervals
//! and known, partly known or unknown phases.
//!
//! A disturbance channel `d_j(t) = Σ a sin(ω t + φ)` whose periods are known enters the sampled
//! plant `x_{k+1} = A x_k + B u_k + w_k` through the one-step effect
//!
//! ```text
//! w_k = ∫₀ʰ e^{F(h−s)} E_j a sin(ω (t_k + s) + φ) ds = a (S sin θ_k + C cos θ_k),   θ_k = ω t_k + φ,
//! ```
//!
//! with `S = ∫₀ʰ e^{F(h−s)} E_j cos(ω s) ds` and `C = ∫₀ʰ e^{F(h−s)} E_j sin(ω s) ds` computed exactly
//! (one matrix exponential of the plant augmented with the harmonic's generator, as the simulator
//! does). The integral over a sample is therefore not bounded by a box of `d` but known exactly as a
//! function of `(a sin θ_k, a cos θ_k)`. With `a ∈ [a_lo, a_hi]` and `φ ∈ [φ_c − δ, φ_c + δ]`
//! (`δ = 0`: the phase is known; `δ ≥ π`: unknown), the exact range of any linear image
//! `p · w_k = a ρ sin(θ_k + ψ)` (`ρ`, `ψ` from `p · S`, `p · C`) over the set is
//!
//! ```text
//! s_hi = 1                             if sin α ≥ cos δ, else sin α cos δ + |cos α| sin δ,
//! s_lo = −1                            if −sin α ≥ cos δ, else sin α cos δ − |cos α| sin δ,
//! max = ρ (s_hi ≥ 0 ? a_hi : a_lo) s_hi,   min = ρ (s_lo ≤ 0 ? a_hi : a_lo) s_lo,
//! ```
//!
//! where `α = θ_c,k + ψ` (the extreme values of `sin` over `[α − δ, α + δ]`: an interior maximum
//! `1` when the interval contains `π/2` mod `2π`, otherwise the larger end). Summing the ranges of
//! the harmonics gives the exact range of `p · w_k` when the harmonics' amplitudes and phases are
//! independent. The *known part* of `w_k` is `f_k = Σ r_c (S sin θ_c,k + C cos θ_c,k)` over the
//! harmonics whose phase is known to within `δ < π/2` (`r_c = (a_lo + a_hi)/2`); the remainder
//! `w_k − f_k` has, componentwise, `|·| ≤ Σ ρ_i R` with `R = max |r e^{iδ'} − r_c|` over the set
//! (attained at `r ∈ {a_lo, a_hi}`, `|δ'| = δ`), a constant bound.
//!
//! Rounding: `S`, `C` carry the error of a matrix exponential (covered by the observers' assumed
//! model accuracy, applied to `Σ a_hi max(|S|, |C|)`), and `sin_cos(θ)` an error below
//! `8 ε (1 + |θ|)` (added to every `s_lo`, `s_hi`).
//!
//! Reference: the paper's bounds "defined in the form of constraints on the amplitudes of the
//! harmonic components"; D. Efimov, T. Raïssi, "Design of interval observers for uncertain
//! dynamical systems", Autom. Remote Control 77 (2016) 191–225 (known inputs in interval
//! observers).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{DMatrix, DVector};

use crate::error::DesignError;
use crate::util::all_finite;

/// One harmonic component `a sin(ω t + φ)` of a disturbance channel, as an observer may know it.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicBound {
    /// The disturbance channel (column of `E`) it enters.
    pub channel: usize,
    /// Angular frequency `ω` (rad/s, > 0).
    pub omega: f64,
    /// The amplitude interval `[a_lo, a_hi]`, `0 ≤ a_lo ≤ a_hi`.
    pub amplitude: (f64, f64),
    /// The phase interval `[φ_lo, φ_hi]` (radians), `None` when the phase is unknown. A fixed
    /// phase is `(φ, φ)`.
    pub phase: Option<(f64, f64)>,
}

/// The most a computed `(sin θ_k, cos θ_k)` of a phasor (a rotation advanced every sample) may differ from the exact values, in
/// each coordinate, besides the rounding of `θ_k` itself: up to 255 rotations by `ω h` between two
/// exact evaluations, each with a relative error below `4 ε`.
pub const PHASE_ROUNDING: f64 = 4096.0 * f64::EPSILON;

/// How many consecutive samples a [`Phasor`] advances by rotation before it evaluates `sin_cos` again.
const REANCHOR: u64 = 256;

/// `(sin θ_k, cos θ_k)` for `θ_k = ω h k + φ`, advanced from sample to sample by one rotation (two
/// multiplications and additions) instead of one `sin_cos`, and evaluated exactly every
/// [`REANCHOR`] samples or whenever `k` does not follow the previous one.
#[derive(Debug, Clone)]
struct Phasor {
    next: u64,
    sn: f64,
    cs: f64,
    rot_c: f64,
    rot_s: f64,
}

impl Phasor {
    fn new(omega: f64, h: f64) -> Self {
        let (rot_s, rot_c) = (omega * h).sin_cos();
        Phasor {
            next: u64::MAX,
            sn: 0.0,
            cs: 1.0,
            rot_c,
            rot_s,
        }
    }

    /// `(sin θ_k, cos θ_k)`, within [`PHASE_ROUNDING`] plus the rounding of `θ_k`.
    fn at(&mut self, k: u64, omega: f64, h: f64, phi: f64) -> (f64, f64) {
        if k != self.next || k.is_multiple_of(REANCHOR) {
            let (sn, cs) = (omega * (k as f64 * h) + phi).sin_cos();
            self.sn = sn;
            self.cs = cs;
        } else {
            let (sn, cs) = (self.sn, self.cs);
            self.sn = sn * self.rot_c + cs * self.rot_s;
            self.cs = cs * self.rot_c - sn * self.rot_s;
        }
        self.next = k.wrapping_add(1);
        (self.sn, self.cs)
    }
}

/// One component prepared for a sampled model.
#[derive(Debug, Clone)]
struct Component {
    omega: f64,
    a_lo: f64,
    a_hi: f64,
    /// Centre of the phase interval (0 when unknown).
    phi_c: f64,
    cos_d: f64,
    sin_d: f64,
    /// Whether the known part includes this component (phase known to within δ < π/2).
    feed: bool,
    /// Amplitude of the known part (`(a_lo + a_hi)/2` when `feed`, else 0).
    r_c: f64,
    /// Largest `|r e^{iδ'} − r_c|` over the set.
    radius: f64,
    s: DVector<f64>,
    c: DVector<f64>,
}

/// The harmonic disturbance of a sampled plant: the exact one-step responses of every component,
/// its known part and the range of its linear images at every sample.
///
/// Built once per plant model ([`HarmonicForcing::new`], `O(H (n + 2)³)` for `H` components); the
/// per-sample queries cost `O(H)` trigonometric evaluations and `O(H n)` (known part) or
/// `O(H m)` (ranges of `m` projected rows) operations, without allocation.
#[derive(Debug, Clone)]
pub struct HarmonicForcing {
    n: usize,
    h: f64,
    comps: Vec<Component>,
    /// The phases of the known part, advanced sample by sample.
    phasors: Vec<Phasor>,
    /// Σ a_hi max(|S|, |C|) per state (the magnitude of w_k), for the accuracy allowances.
    magnitude: DVector<f64>,
}

/// The harmonic disturbance projected through a matrix `P` (rows `p_i`): the exact range of
/// `P w_k` at every sample. Made by [`HarmonicForcing::project`].
#[derive(Debug, Clone)]
pub struct ProjectedForcing {
    rows: usize,
    /// Per component and row: (cos ψ_i, sin ψ_i) with ρ_i cos ψ_i = p_i · S, ρ_i sin ψ_i = p_i · C,
    /// and ρ_i.
    cpsi: Vec<DVector<f64>>,
    spsi: Vec<DVector<f64>>,
    rho: Vec<DVector<f64>>,
    comps: Vec<(f64, f64, f64, f64, f64, f64)>,
    phasors: Vec<Phasor>,
    h: f64,
    /// Σ a_hi ρ_i per row: the largest |P w_k|.
    magnitude: DVector<f64>,
    /// Upper bound of the width of the range of P w_k over all samples, per row.
    max_width: DVector<f64>,
}

/// The extreme values of `sin` over `[α − δ, α + δ]` given `sin α`, `cos α`, `cos δ`, `sin δ`.
fn sin_range(sa: f64, ca: f64, cos_d: f64, sin_d: f64) -> (f64, f64) {
    let mid = sa * cos_d;
    let spread = ca.abs() * sin_d;
    let hi = if sa >= cos_d { 1.0 } else { (mid + spread).min(1.0) };
    let lo = if -sa >= cos_d {
        -1.0
    } else {
        (mid - spread).max(-1.0)
    };
    (lo, hi)
}

/// The range of `r s` for `r ∈ [a_lo, a_hi]` (`a_lo ≥ 0`) and `s ∈ [s_lo, s_hi]`.
fn scaled_range(a_lo: f64, a_hi: f64, s_lo: f64, s_hi: f64) -> (f64, f64) {
    let hi = if s_hi >= 0.0 { a_hi * s_hi } else { a_lo * s_hi };
    let lo = if s_lo <= 0.0 { a_hi * s_lo } else { a_lo * s_lo };
    (lo, hi)
}

impl HarmonicForcing {
    /// Prepare the harmonic components for the plant `ẋ = F x + … + E d` sampled every `h`.
    ///
    /// # Errors
    /// [`DesignError::BadBound`] for a channel outside `E`'s columns, a non-positive or non-finite
    /// frequency, a bad amplitude interval (`a_lo < 0`, `a_lo > a_hi`, not finite) or phase
    /// interval (`φ_lo > φ_hi`, not finite), [`DesignError::NonFinite`] if the exponential is not
    /// finite, [`DesignError::Shape`]-like shape errors as `BadBound`.
    ///
    /// # Complexity
    /// `O(H (n + 2)³)`.
    pub fn new(
        f: &DMatrix<f64>,
        e: &DMatrix<f64>,
        h: f64,
        harmonics: &[HarmonicBound],
    ) -> Result<Self, DesignError> {
        let n = f.nrows();
        if f.ncols() != n || e.nrows() != n {
            return Err(DesignError::BadBound {
                what: "harmonic disturbance",
                detail: format!(
                    "F is {}×{} and E is {}×{}: expected n×n and n×p",
                    f.nrows(),
                    f.ncols(),
                    e.nrows(),
                    e.ncols()
                ),
            });
        }
        Self::build(e, h, harmonics, |hb| {
            // Exact one-step responses: the plant augmented with the generator ξ = (sin, cos).
            let dim = n + 2;
            let mut m = DMatrix::zeros(dim, dim);
            m.view_mut((0, 0), (n, n)).copy_from(f);
            for r in 0..n {
                m[(r, n)] = e[(r, hb.channel)];
            }
            m[(n, n + 1)] = hb.omega;
            m[(n + 1, n)] = -hb.omega;
            let phi = (m * h).exp();
            (
                phi.view((0, n), (n, 1)).column(0).into_owned(),
                phi.view((0, n + 1), (n, 1)).column(0).into_owned(),
            )
        })
    }

    /// The same for a discrete-time plant `x_{k+1} = A x_k + … + E d(t_k)` (the disturbance
    /// sampled at each instant): the one-step response of a component `a sin(ω t + φ)` is
    /// `E_j a sin(ω t_k + φ)`, so `S = E_j` (the channel's column) and `C = 0`. Errors as
    /// [`HarmonicForcing::new`]. `O(H n)`.
    pub fn new_discrete(e: &DMatrix<f64>, h: f64, harmonics: &[HarmonicBound]) -> Result<Self, DesignError> {
        let n = e.nrows();
        Self::build(e, h, harmonics, |hb| {
            (e.column(hb.channel).into_owned(), DVector::zeros(n))
        })
    }

    /// The components, their checks and their one-step responses `(S, C)` from `responses`.
    fn build(
        e: &DMatrix<f64>,
        h: f64,
        harmonics: &[HarmonicBound],
        responses: impl Fn(&HarmonicBound) -> (DVector<f64>, DVector<f64>),
    ) -> Result<Self, DesignError> {
        let n = e.nrows();
        let bad = |detail: String| DesignError::BadBound {
            what: "harmonic disturbance",
            detail,
        };
        if !(h.is_finite() && h > 0.0) {
            return Err(bad(format!("sample time {h} must be positive")));
        }
        let mut comps = Vec::with_capacity(harmonics.len());
        let mut magnitude = DVector::zeros(n);
        for (i, hb) in harmonics.iter().enumerate() {
            if hb.channel >= e.ncols() {
                return Err(bad(format!(
                    "component {i}: channel {} but E has {} columns",
                    hb.channel,
                    e.ncols()
                )));
            }
            if !(hb.omega.is_finite() && hb.omega > 0.0) {
                return Err(bad(format!(
                    "component {i}: angular frequency {} must be positive",
                    hb.omega
                )));
            }
            let (a_lo, a_hi) = hb.amplitude;
            if !(a_lo.is_finite() && a_hi.is_finite() && 0.0 <= a_lo && a_lo <= a_hi) {
                return Err(bad(format!(
                    "component {i}: amplitude interval [{a_lo}, {a_hi}] must satisfy 0 ≤ lo ≤ hi"
                )));
            }
            let (phi_c, delta) = match hb.phase {
                Some((lo, hi)) => {
                    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                        return Err(bad(format!(
                            "component {i}: phase interval [{lo}, {hi}] must satisfy lo ≤ hi"
                        )));
                    }
                    (0.5 * lo + 0.5 * hi, (0.5 * (hi - lo)).min(PI))
                }
                None => (0.0, PI),
            };
            let feed = delta < FRAC_PI_2;
            let r_c = if feed { 0.5 * (a_lo + a_hi) } else { 0.0 };
            let (sd, cd) = delta.sin_cos();
            // |r e^{iδ'} − r_c|² = r² − 2 r r_c cos δ' + r_c² is largest at |δ'| = δ and r at an end.
            let radius = [a_lo, a_hi]
                .iter()
                .map(|&r| (r * r - 2.0 * r * r_c * cd + r_c * r_c).max(0.0).sqrt())
                .fold(0.0_f64, f64::max)
                * (1.0 + 8.0 * f64::EPSILON);
            let (s, c) = responses(hb);
            if !(all_finite(s.iter()) && all_finite(c.iter())) {
                return Err(DesignError::NonFinite {
                    what: "harmonic one-step responses",
                });
            }
            for r in 0..n {
                magnitude[r] += a_hi * s[r].abs().max(c[r].abs());
            }
            comps.push(Component {
                omega: hb.omega,
                a_lo,
                a_hi,
                phi_c,
                cos_d: cd,
                sin_d: sd,
                feed,
                r_c,
                radius,
                s,
                c,
            });
        }
        let phasors = comps.iter().map(|c| Phasor::new(c.omega, h)).collect();
        Ok(HarmonicForcing {
            n,
            h,
            comps,
            phasors,
            magnitude,
        })
    }

    /// State dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The one-step responses `(S, C)` of component `i`, if it exists.
    pub fn responses(&self, i: usize) -> Option<(&DVector<f64>, &DVector<f64>)> {
        self.comps.get(i).map(|c| (&c.s, &c.c))
    }

    /// Number of harmonic components.
    pub fn len(&self) -> usize {
        self.comps.len()
    }

    /// Whether there is no component.
    pub fn is_empty(&self) -> bool {
        self.comps.is_empty()
    }

    /// The sampling period.
    pub fn step(&self) -> f64 {
        self.h
    }

    /// Whether any component contributes to the known part (a phase known to within `δ < π/2`).
    pub fn has_known_part(&self) -> bool {
        self.comps.iter().any(|c| c.feed && c.r_c > 0.0)
    }

    /// `Σ a_hi max(|S|, |C|)` per state: an upper bound of `|w_k|` (for accuracy allowances).
    pub fn magnitude(&self) -> &DVector<f64> {
        &self.magnitude
    }

    /// Adds the known part `f_k` of the one-step disturbance at sample `k` to `out` (length n), its
    /// phases within [`PHASE_ROUNDING`] (consecutive samples advance them by a rotation).
    /// `O(H n)`, no allocation.
    pub fn add_known(&mut self, k: u64, out: &mut DVector<f64>) {
        self.known_terms(k, |a, v| out.axpy(a, v, 1.0));
    }

    /// The terms of the known part `f_k = Σ a_j v_j` at sample `k`, in the order in which
    /// [`add_known`](Self::add_known) adds them (it adds `a_j v_j` to its output for every call
    /// `term(a_j, v_j)`, one after the other): a caller that adds them the same way, in the same
    /// order, gets bit for bit what `add_known` gives. The responses `v_j` and their order are the
    /// same at every sample; the coefficients advance the phases as `add_known` does (so the two
    /// must not be mixed on one forcing for different runs). `O(H)`, no allocation.
    pub fn known_terms(&mut self, k: u64, mut term: impl FnMut(f64, &DVector<f64>)) {
        for (c, ph) in self.comps.iter().zip(self.phasors.iter_mut()) {
            if !c.feed || c.r_c == 0.0 {
                continue;
            }
            let (sn, cs) = ph.at(k, c.omega, self.h, c.phi_c);
            term(c.r_c * sn, &c.s);
            term(c.r_c * cs, &c.c);
        }
    }

    /// A constant componentwise bound of the remainder `|w_k − f_k|` over all samples:
    /// `Σ R √(S_i² + C_i²)` (see the module documentation).
    pub fn remainder_radius(&self) -> DVector<f64> {
        let mut r = DVector::zeros(self.n);
        for c in &self.comps {
            for i in 0..self.n {
                r[i] += c.radius * c.s[i].hypot(c.c[i]);
            }
        }
        r * (1.0 + 4.0 * (self.comps.len() + 2) as f64 * f64::EPSILON)
    }

    /// The forcing projected through `p` (m × n): for [`ProjectedForcing::range`] of `p w_k`.
    /// `O(H m n)`.
    pub fn project(&self, p: &DMatrix<f64>) -> ProjectedForcing {
        let rows = p.nrows();
        let mut cpsi = Vec::with_capacity(self.comps.len());
        let mut spsi = Vec::with_capacity(self.comps.len());
        let mut rho = Vec::with_capacity(self.comps.len());
        let mut magnitude = DVector::zeros(rows);
        let mut max_width = DVector::zeros(rows);
        let mut comps = Vec::with_capacity(self.comps.len());
        for c in &self.comps {
            let a: DVector<f64> = p * &c.s;
            let b: DVector<f64> = p * &c.c;
            let r: DVector<f64> = a.zip_map(&b, f64::hypot);
            // Width of the range of sin over an interval of length 2δ, at most 2 sin δ (δ < π/2) or 2.
            let sin_width = if c.cos_d > 0.0 { 2.0 * c.sin_d } else { 2.0 };
            for i in 0..rows {
                magnitude[i] += c.a_hi * r[i];
                max_width[i] += r[i] * (c.a_hi * sin_width + (c.a_hi - c.a_lo));
            }
            comps.push((c.omega, c.phi_c, c.a_lo, c.a_hi, c.cos_d, c.sin_d));
            let unit =
                |v: &DVector<f64>| DVector::from_fn(rows, |i, _| if r[i] > 0.0 { v[i] / r[i] } else { 0.0 });
            cpsi.push(unit(&a));
            spsi.push(unit(&b));
            rho.push(r);
        }
        ProjectedForcing {
            rows,
            cpsi,
            spsi,
            rho,
            phasors: self.comps.iter().map(|c| Phasor::new(c.omega, self.h)).collect(),
            comps,
            h: self.h,
            magnitude,
            max_width,
        }
    }
}

impl ProjectedForcing {
    /// Number of projected rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// `Σ a_hi ρ_i` per row: the largest `|(P w_k)_i|` over all samples.
    pub fn magnitude(&self) -> &DVector<f64> {
        &self.magnitude
    }

    /// An upper bound, per row, of the width of the range of `(P w_k)_i` over all samples.
    pub fn max_width(&self) -> &DVector<f64> {
        &self.max_width
    }

    /// Sets `lo`, `hi` (length = rows) to the exact range of `P w_k` at sample `k` over the
    /// amplitude and phase sets (up to the rounding allowance of the module documentation; the
    /// phases of consecutive samples are advanced by a rotation, within [`PHASE_ROUNDING`]).
    /// `O(H · rows)`, no allocation.
    pub fn range(&mut self, k: u64, lo: &mut DVector<f64>, hi: &mut DVector<f64>) {
        lo.fill(0.0);
        hi.fill(0.0);
        for (j, &(omega, phi_c, a_lo, a_hi, cos_d, sin_d)) in self.comps.iter().enumerate() {
            let theta = omega * (k as f64 * self.h) + phi_c;
            // The rounding of θ_k (relative), of sin_cos and of the rotations, and of the products.
            let err = 8.0 * f64::EPSILON * (1.0 + theta.abs().min(TAU * 1e15)) + 2.0 * PHASE_ROUNDING;
            let (sn, cs) = self.phasors[j].at(k, omega, self.h, phi_c);
            let (cp, sp, rho) = (&self.cpsi[j], &self.spsi[j], &self.rho[j]);
            for i in 0..self.rows {
                let r = rho[i];
                if r == 0.0 {
                    continue;
                }
                // p·(S sin θ + C cos θ) = ρ sin(θ + ψ).
                let sa = sn * cp[i] + cs * sp[i];
                let ca = cs * cp[i] - sn * sp[i];
                let (s_lo, s_hi) = sin_range(sa, ca, cos_d, sin_d);
                let (l, u) = scaled_range(a_lo, a_hi, s_lo - err, s_hi + err);
                lo[i] += r * l;
                hi[i] += r * u;
            }
        }
        let g = 4.0 * (self.comps.len() + 2) as f64 * f64::EPSILON;
        for i in 0..self.rows {
            let slack = g * self.magnitude[i];
            lo[i] -= slack;
            hi[i] += slack;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// The exact one-step effect of a(sin(ω(t_k + s) + φ)) by fine quadrature of the variation of
    /// constants formula (an independent computation of S and C).
    fn quad_effect(
        f: &DMatrix<f64>,
        e: &DVector<f64>,
        h: f64,
        a: f64,
        omega: f64,
        theta: f64,
    ) -> DVector<f64> {
        let steps = 20_000;
        let ds = h / steps as f64;
        let mut acc = DVector::zeros(f.nrows());
        for i in 0..steps {
            let s = (i as f64 + 0.5) * ds;
            let phi = (f * (h - s)).exp();
            acc += phi * e * (a * (theta + omega * s).sin() * ds);
        }
        acc
    }

    #[test]
    fn responses_match_quadrature() {
        let f = dmatrix![0.0, 1.0; -2.0, -0.7];
        let e = dmatrix![0.3; 1.0];
        let h = 0.05;
        let hb = HarmonicBound {
            channel: 0,
            omega: 1.3,
            amplitude: (0.5, 0.5),
            phase: Some((0.4, 0.4)),
        };
        let mut hf = HarmonicForcing::new(&f, &e, h, &[hb]).unwrap();
        let (s, c) = hf.responses(0).map(|(s, c)| (s.clone(), c.clone())).unwrap();
        for k in [0u64, 7, 123] {
            let theta = 1.3 * k as f64 * h + 0.4;
            let want = quad_effect(&f, &e.column(0).into_owned(), h, 0.5, 1.3, theta);
            let got = (&s * theta.sin() + &c * theta.cos()) * 0.5;
            assert!((got - &want).amax() < 1e-9 * want.amax().max(1e-12), "k = {k}");
            // The known part equals the exact effect when everything is known.
            let mut known = DVector::zeros(2);
            hf.add_known(k, &mut known);
            assert!((known - want).amax() < 1e-9);
        }
    }

    /// Random members of the amplitude and phase sets stay inside the exact range, and the range's
    /// ends are approached by some member (tightness).
    #[test]
    fn range_contains_and_is_tight() {
        let f = dmatrix![0.0, 1.0, 0.0; -3.0, -1.0, 0.5; 0.0, 0.0, -4.0];
        let e = dmatrix![0.0, 1.0; 1.0, 0.0; 0.0, 1.0];
        let h = 0.02;
        let mut rng = dyndiag_rng::SplitMix64(0x1234_5678_9abc_def0);
        // Uniform on [0, 1], both ends included.
        let mut uni = move || rng.next_u64() as f64 / u64::MAX as f64;
        for phase in [None, Some((0.3, 0.3)), Some((-0.2, 0.6)), Some((1.0, 4.0))] {
            let hbs = vec![
                HarmonicBound {
                    channel: 0,
                    omega: 0.8,
                    amplitude: (0.9, 1.1),
                    phase,
                },
                HarmonicBound {
                    channel: 1,
                    omega: 2.1,
                    amplitude: (0.0, 0.4),
                    phase: phase.map(|(a, b)| (a + 1.0, b + 1.0)),
                },
            ];
            let hf = HarmonicForcing::new(&f, &e, h, &hbs).unwrap();
            let p = dmatrix![1.0, -0.5, 2.0; 0.0, 1.0, 0.0];
            let mut proj = hf.project(&p);
            let (mut lo, mut hi) = (DVector::zeros(2), DVector::zeros(2));
            for k in [0u64, 31, 500, 4321] {
                proj.range(k, &mut lo, &mut hi);
                let t = k as f64 * h;
                for trial in 0..4000 {
                    let mut w = DVector::zeros(3);
                    for (j, hb) in hbs.iter().enumerate() {
                        // Corners half of the time, to probe the ends.
                        let (ua, up) = if trial % 2 == 0 {
                            (uni(), uni())
                        } else {
                            ((uni() * 2.0).floor(), (uni() * 2.0).floor())
                        };
                        let a = hb.amplitude.0 + (hb.amplitude.1 - hb.amplitude.0) * ua;
                        let phi = match hb.phase {
                            Some((l, u)) => l + (u - l) * up,
                            None => TAU * uni(),
                        };
                        let (s, c) = hf.responses(j).map(|(s, c)| (s.clone(), c.clone())).unwrap();
                        let th = hb.omega * t + phi;
                        w += (s * th.sin() + c * th.cos()) * a;
                    }
                    let pw = &p * &w;
                    for i in 0..2 {
                        assert!(
                            lo[i] <= pw[i] && pw[i] <= hi[i],
                            "k {k} row {i}: {} ∉ [{}, {}]",
                            pw[i],
                            lo[i],
                            hi[i]
                        );
                    }
                }
                // Tightness: the harmonics are independent, so the ends are the sums of each
                // harmonic's extremes, found on a fine grid of its amplitude and phase sets.
                let (mut g_lo, mut g_hi) = (DVector::zeros(2), DVector::zeros(2));
                for (j, hb) in hbs.iter().enumerate() {
                    let (s, c) = hf.responses(j).map(|(s, c)| (s.clone(), c.clone())).unwrap();
                    let (mut m_lo, mut m_hi) = (
                        DVector::from_element(2, f64::INFINITY),
                        DVector::from_element(2, f64::NEG_INFINITY),
                    );
                    for ia in 0..=4 {
                        let a = hb.amplitude.0 + (hb.amplitude.1 - hb.amplitude.0) * ia as f64 / 4.0;
                        for ip in 0..=2000 {
                            let phi = match hb.phase {
                                Some((l, u)) => l + (u - l) * ip as f64 / 2000.0,
                                None => TAU * ip as f64 / 2000.0,
                            };
                            let th = hb.omega * t + phi;
                            let pw = &p * ((&s * th.sin() + &c * th.cos()) * a);
                            for i in 0..2 {
                                m_lo[i] = f64::min(m_lo[i], pw[i]);
                                m_hi[i] = f64::max(m_hi[i], pw[i]);
                            }
                        }
                    }
                    g_lo += m_lo;
                    g_hi += m_hi;
                }
                for i in 0..2 {
                    let width = hi[i] - lo[i];
                    assert!(
                        g_hi[i] <= hi[i] && g_hi[i] > hi[i] - 1e-4 * width,
                        "upper end {} vs {}",
                        g_hi[i],
                        hi[i]
                    );
                    assert!(
                        g_lo[i] >= lo[i] && g_lo[i] < lo[i] + 1e-4 * width,
                        "lower end {} vs {}",
                        g_lo[i],
                        lo[i]
                    );
                }
            }
        }
    }

    /// Consecutive samples (phases advanced by rotation, re-anchored every 256) give the same ranges
    /// and known parts as exact evaluations, to within the rounding allowance.
    #[test]
    fn rotation_matches_exact_evaluation() {
        let f = dmatrix![0.0, 1.0; -2.0, -0.7];
        let e = dmatrix![0.3; 1.0];
        let hb = [HarmonicBound {
            channel: 0,
            omega: 0.9,
            amplitude: (0.4, 0.6),
            phase: Some((0.2, 0.3)),
        }];
        let mut seq = HarmonicForcing::new(&f, &e, 0.01, &hb).unwrap();
        let p = dmatrix![1.0, 0.5; -0.3, 2.0];
        let mut ps = seq.project(&p);
        let (mut l1, mut h1, mut l2, mut h2) = (
            DVector::zeros(2),
            DVector::zeros(2),
            DVector::zeros(2),
            DVector::zeros(2),
        );
        for k in 0..3000u64 {
            ps.range(k, &mut l1, &mut h1);
            // A fresh projection evaluates sin_cos exactly.
            seq.project(&p).range(k, &mut l2, &mut h2);
            let scale = ps.magnitude().amax();
            assert!(
                (&l1 - &l2).amax() <= 1e-11 * scale && (&h1 - &h2).amax() <= 1e-11 * scale,
                "k {k}"
            );
            let (mut a, mut b) = (DVector::zeros(2), DVector::zeros(2));
            seq.add_known(k, &mut a);
            HarmonicForcing::new(&f, &e, 0.01, &hb)
                .unwrap()
                .add_known(k, &mut b);
            assert!((&a - &b).amax() <= 1e-11 * seq.magnitude().amax(), "k {k}");
        }
    }

    #[test]
    fn remainder_bound_holds() {
        let f = dmatrix![-1.0, 0.2; 0.0, -5.0];
        let e = dmatrix![1.0; 0.5];
        let h = 0.1;
        let hb = HarmonicBound {
            channel: 0,
            omega: 0.5,
            amplitude: (0.9, 1.1),
            phase: Some((0.1, 0.3)),
        };
        let mut hf = HarmonicForcing::new(&f, &e, h, std::slice::from_ref(&hb)).unwrap();
        let r = hf.remainder_radius();
        let (s, c) = hf.responses(0).map(|(s, c)| (s.clone(), c.clone())).unwrap();
        for k in 0..200u64 {
            let mut known = DVector::zeros(2);
            hf.add_known(k, &mut known);
            for (a, phi) in [(0.9, 0.1), (1.1, 0.3), (1.0, 0.2), (0.9, 0.3), (1.1, 0.1)] {
                let th = 0.5 * k as f64 * h + phi;
                let w = (&s * th.sin() + &c * th.cos()) * a;
                let rem = w - &known;
                for i in 0..2 {
                    assert!(rem[i].abs() <= r[i], "k {k}");
                }
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let f = dmatrix![-1.0];
        let e = dmatrix![1.0];
        let ok = HarmonicBound {
            channel: 0,
            omega: 1.0,
            amplitude: (0.0, 1.0),
            phase: None,
        };
        assert!(HarmonicForcing::new(&f, &e, 0.1, std::slice::from_ref(&ok)).is_ok());
        for bad in [
            HarmonicBound {
                channel: 1,
                ..ok.clone()
            },
            HarmonicBound {
                omega: 0.0,
                ..ok.clone()
            },
            HarmonicBound {
                amplitude: (2.0, 1.0),
                ..ok.clone()
            },
            HarmonicBound {
                amplitude: (-1.0, 1.0),
                ..ok.clone()
            },
            HarmonicBound {
                phase: Some((1.0, 0.0)),
                ..ok.clone()
            },
            HarmonicBound {
                phase: Some((f64::NAN, 0.0)),
                ..ok.clone()
            },
        ] {
            assert!(HarmonicForcing::new(&f, &e, 0.1, &[bad]).is_err());
        }
    }
}
