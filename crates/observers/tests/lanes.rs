//! Four runs of one bounding observer in lanes against four scalar observers fed the same data:
//! the same verdicts, consistency intervals and boxes, bit for bit, at every sample, with lanes
//! restarted at different samples from different boxes, with and without harmonic bounds.

use dyndiag_observers::{
    BoundingLanes, BoundingObserver, HarmonicBound, HarmonicForcing, IntervalLanes, IntervalObserver, LANES,
    TangLanes, TangObserver, TangOptions, discretise,
};
use nalgebra::{DVector, RowDVector, dmatrix, dvector};
use wide::f64x4;

/// A small deterministic source of uniform numbers in [0, 1).
struct Uniform(u64);

impl Uniform {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Drive `lanes` and `scalar` (one observer per lane, in the same state) with the same data for
/// `samples` samples, restarting lanes now and then; compare everything at every sample.
fn compare<O: BoundingObserver, L: BoundingLanes>(
    mut scalar: Vec<O>,
    mut lanes: L,
    samples: usize,
    seed: u64,
) {
    let n = lanes.n();
    let mut rnd = Uniform(seed);
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    let mut inconsistent = 0;
    for k in 0..samples {
        let u: [f64; LANES] = std::array::from_fn(|_| (rnd.next() - 0.5) * 2.0);
        // Near the centre of every lane's interval, now and then far outside.
        let y: [f64; LANES] = std::array::from_fn(|l| {
            let (a, b) = scalar[l].output_bounds();
            let mid = 0.5 * a + 0.5 * b;
            let far = if rnd.next() < 0.05 { 1.0 } else { 0.0 };
            mid + (rnd.next() - 0.5) * (b - a) * (0.8 + 4.0 * far)
        });
        let got = lanes.step(f64x4::new(u), f64x4::new(y));
        for l in 0..LANES {
            let c = scalar[l].step(u[l], y[l]).unwrap();
            let what = format!("sample {k}, lane {l}");
            assert_eq!(c.consistent, got.consistent & (1 << l) != 0, "{what}: verdict");
            inconsistent += usize::from(!c.consistent);
            assert_eq!(
                c.y_lo.to_bits(),
                got.y_lo.as_array_ref()[l].to_bits(),
                "{what}: y_lo"
            );
            assert_eq!(
                c.y_hi.to_bits(),
                got.y_hi.as_array_ref()[l].to_bits(),
                "{what}: y_hi"
            );
            lanes.lane_bounds(l, &mut lo, &mut hi);
            let (slo, shi) = scalar[l].bounds();
            assert_eq!(bits(&lo), bits(slo.as_slice()), "{what}: x_lo");
            assert_eq!(bits(&hi), bits(shi.as_slice()), "{what}: x_hi");
            // Restarts: a lane at a time, from a box around its current one.
            if rnd.next() < 0.02 {
                let (slo, shi) = (slo.clone(), shi.clone());
                let w = rnd.next();
                let bl = slo.map(|v| v - w);
                let bh = shi.map(|v| v + w);
                scalar[l].reset(&bl, &bh).unwrap();
                lanes.reset_lane(l, &bl, &bh).unwrap();
            }
        }
    }
    assert!(inconsistent > 0, "some inconsistent measurements");
    // A bad box is refused by both, the lane unchanged.
    let bad = DVector::from_element(n, f64::NAN);
    assert!(lanes.reset_lane(0, &bad, &bad).is_err());
    assert!(scalar[0].reset(&bad, &bad).is_err());
}

fn plant() -> (dyndiag_observers::Discrete, RowDVector<f64>, HarmonicForcing) {
    let f = dmatrix![0.0, 1.0, 0.0; -2.0, -0.6, 0.8; 0.0, 0.0, -5.0];
    let g = dvector![0.0, 0.0, 2.0];
    let e = dmatrix![1.0, 0.0; 0.0, 0.0; 0.0, 1.0];
    let h = 0.05;
    let model = discretise(&f, &g, &e, h).unwrap();
    let harmonics = [
        HarmonicBound {
            channel: 0,
            omega: 1.1,
            amplitude: (0.01, 0.02),
            phase: Some((0.3, 0.4)),
        },
        HarmonicBound {
            channel: 1,
            omega: 0.7,
            amplitude: (0.0, 0.01),
            phase: None,
        },
    ];
    let forcing = HarmonicForcing::new(&f, &e, h, &harmonics).unwrap();
    (model, RowDVector::from_row_slice(&[1.0, 0.0, 0.0]), forcing)
}

#[test]
fn interval_lanes_are_bit_identical_to_single_observers() {
    let (model, h, forcing) = plant();
    let poles = [-3.0, -4.5, -7.0];
    let (lo, hi) = (dvector![-0.01, -0.02], dvector![0.01, 0.02]);
    let x0 = (dvector![-0.1, -0.2, -0.1], dvector![0.1, 0.1, 0.3]);
    for with_harmonics in [false, true] {
        let mut o = IntervalObserver::new(&model, &h, &poles, &lo, &hi, 1e-3).unwrap();
        if with_harmonics {
            o = o.with_harmonics(&forcing).unwrap();
            o.set_clock(17);
        }
        o.reset(&x0.0, &x0.1).unwrap();
        let lanes = IntervalLanes::new(&o).expect("one input, one output");
        assert_eq!(lanes.clock(), o.clock());
        compare(vec![o; LANES], lanes, 1500, 11 + u64::from(with_harmonics));
    }
}

#[test]
fn tang_lanes_are_bit_identical_to_single_observers() {
    let (model, h, forcing) = plant();
    let poles = [-6.0, -8.0, -10.0];
    let (lo, hi) = (dvector![-0.01, -0.02], dvector![0.01, 0.02]);
    let x0 = (dvector![-0.1, -0.2, -0.1], dvector![0.1, 0.1, 0.3]);
    for with_harmonics in [false, true] {
        let mut o = if with_harmonics {
            let (z, z2) = (dvector![0.0, 0.0], dvector![0.0, 0.0]);
            let mut o = TangObserver::with_harmonics(
                &model,
                &h,
                &poles,
                &z,
                &z2,
                &forcing,
                1e-3,
                &TangOptions::default(),
            )
            .unwrap();
            o.set_clock(5);
            o
        } else {
            TangObserver::new(&model, &h, &poles, &lo, &hi, 1e-3).unwrap()
        };
        o.reset(&x0.0, &x0.1).unwrap();
        // The runs restart at different samples: their indices into the stored sums differ, and
        // the initial radius is carried over at different samples (several horizons per run).
        let samples = 6 * o.horizon();
        assert!(samples < 20_000, "horizon {}", o.horizon());
        let lanes = TangLanes::new(&o);
        assert_eq!(lanes.clock(), o.clock());
        compare(vec![o; LANES], lanes, samples, 21 + u64::from(with_harmonics));
    }
}
