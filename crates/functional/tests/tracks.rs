//! The multiple-hypothesis tracking decision with the tracks of one state advanced together
//! (`run_tracks`) against one filter per track (`run_tracks_one_by_one`, the reference): the same
//! decisions at every sample, over generated settings (penalties, grids, numbers of tracks, merging,
//! guards), on the gravimeter's Kalman banks (both disturbance models, with and without the fault)
//! and on hand-made banks with dense matrices and three hypotheses, including refused samples.
//! Likewise the posterior decision with several runs advanced together (`run_posterior_runs`, and
//! `run_bank_block` on the example's `mmae` bank) against `run_posterior` one run at a time.

use dyndiag_functional::bank::{design, run_bank, run_bank_block};
use dyndiag_functional::kinds::kalman::KalmanObservers;
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_functional::stochastic::{
    KalmanBank, TrackSettings, run_posterior, run_posterior_runs, run_tracks, run_tracks_one_by_one,
};
use dyndiag_observers::{KalmanFilter, PointObserver};
use dyndiag_plant::Plant;
use nalgebra::{DMatrix, DVector, RowDVector};

fn gravimeter(duration: f64) -> Plant {
    let mut p = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    p.simulation.duration = duration;
    p
}

/// Settings spanning the rule's choices: penalty from negligible to large, switching candidates
/// at every sample or sparse, one track up to more than spawned, merging never/always/late.
fn settings() -> Vec<TrackSettings> {
    let mut out = Vec::new();
    let mut i = 0usize;
    for penalty in [0.5, 4.0, 14.0] {
        for grid in [1usize, 7, 10] {
            for tracks in [1usize, 3, 16, 40] {
                let merge_after = [0usize, 5, 100][i % 3];
                let (guard, every) = [(0usize, 1usize), (50, 10), (3, 7)][(i / 3) % 3];
                out.push(TrackSettings {
                    penalty,
                    grid,
                    tracks,
                    merge_after,
                    guard,
                    every,
                });
                i += 1;
            }
        }
    }
    out
}

fn check(bank: &KalmanBank, u: &[f64], y: &[f64], what: &str) {
    for s in settings() {
        let fast = run_tracks(bank, u, y, &s);
        let reference = run_tracks_one_by_one(bank, u, y, &s);
        assert_eq!(fast.0, reference.0, "{what}, {s:?}: decisions");
        assert_eq!(fast.1, reference.1, "{what}, {s:?}: decided state per sample");
    }
}

#[test]
fn tracks_together_decide_as_one_filter_per_track_on_the_gravimeter() {
    let plant = gravimeter(6.0);
    let mut kalman_banks = 0;
    for fault in [Some(0), None] {
        let hyps = hypotheses(&plant, Some(0.5)).unwrap();
        let sim = Simulator::new(&plant, hyps.clone());
        let settings = RunSettings {
            fault,
            disturbance_scale: 1.0,
            keep_states: false,
        };
        for b in &plant.banks {
            let d = design(&plant, b, &hyps, 1.0).unwrap();
            let Some(KalmanObservers { kalman: kb, .. }) = d.observers.downcast_ref::<KalmanObservers>()
            else {
                continue;
            };
            kalman_banks += 1;
            for run in 0..2 {
                let traj = sim.run(&plant, &settings, &mut Rng::for_run(5, 1, run));
                let mut y = traj.y.clone();
                check(
                    kb,
                    &traj.u,
                    &y,
                    &format!("{}, fault {fault:?}, run {run}", b.name),
                );
                // A refused sample (not finite): no filter moves, every track scores −∞ there.
                y[123] = f64::NAN;
                check(kb, &traj.u, &y, &format!("{}, run {run} with a NaN", b.name));
            }
            // Filters not at one position of their schedules: the reference runs instead.
            let mut uneven = kb.clone();
            let _ = uneven.filters[0].step(0.0, 0.0);
            let traj = sim.run(&plant, &settings, &mut Rng::for_run(5, 2, 0));
            check(&uneven, &traj.u, &traj.y, &format!("{}, uneven", b.name));
        }
    }
    assert!(kalman_banks >= 4, "the example's Kalman banks are exercised");
}

/// Dense `A` (the product column by column), three hypotheses, and tracks of each state from none
/// to many as they spawn and are pruned.
#[test]
fn tracks_together_decide_as_one_filter_per_track_with_dense_models() {
    let mut seed = 99u64;
    let mut unit = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    };
    let n = 5;
    let filters: Vec<KalmanFilter> = (0..3)
        .map(|h| {
            let a = DMatrix::from_fn(n, n, |i, j| {
                0.15 * unit() + if i == j { 0.6 + 0.1 * h as f64 } else { 0.0 }
            });
            let b = DVector::from_fn(n, |_, _| unit());
            let c = RowDVector::from_fn(n, |i, _| if i == 0 { 1.0 } else { 0.3 * unit() });
            let q = DMatrix::<f64>::identity(n, n) * 1e-3;
            let p0 = DMatrix::<f64>::identity(n, n) * 0.1;
            let mut f = KalmanFilter::with_prior(&a, &b, &c, &q, 1e-2, &p0, 500).unwrap();
            f.reset(&DVector::zeros(n)).unwrap();
            f
        })
        .collect();
    let bank = KalmanBank {
        models: Vec::new(),
        filters,
        predictors: Vec::new(),
        offsets: Vec::new(),
    };
    let samples = 400;
    let u: Vec<f64> = (0..samples).map(|k| (0.05 * k as f64).sin()).collect();
    // The data switch between regimes so that tracks of every state win at times.
    let y: Vec<f64> = (0..samples)
        .map(|k| 0.3 * unit() + if (k / 80) % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    check(&bank, &u, &y, "dense, 3 hypotheses");
}

/// The posterior decision, runs together against one at a time: every switch probability and
/// decision instants of the generated settings, blocks of 1 to 9 runs, with and without the fault;
/// a block with a non-finite measurement is refused (`None`) and `run_bank_block` then gives the
/// one-at-a-time result.
#[test]
fn runs_together_decide_as_one_run_at_a_time_for_the_posterior() {
    let plant = gravimeter(4.0);
    let hyps = hypotheses(&plant, Some(0.5)).unwrap();
    let sim = Simulator::new(&plant, hyps.clone());
    let mut banks = 0;
    for b in &plant.banks {
        let d = design(&plant, b, &hyps, 1.0).unwrap();
        let Some(KalmanObservers { kalman: kb, .. }) = d.observers.downcast_ref::<KalmanObservers>() else {
            continue;
        };
        banks += 1;
        let trajs: Vec<_> = (0..9)
            .map(|r| {
                let settings = RunSettings {
                    fault: (r % 3 != 0).then_some(0),
                    disturbance_scale: 1.0,
                    keep_states: false,
                };
                sim.run(&plant, &settings, &mut Rng::for_run(11, 4, r))
            })
            .collect();
        for (switch, guard, every) in [(1e-3, 50usize, 10usize), (0.0, 0, 1), (0.2, 7, 3)] {
            for m in [1usize, 4, 5, 9] {
                let runs: Vec<(&[f64], &[f64])> = trajs[..m].iter().map(|t| (&t.u[..], &t.y[..])).collect();
                let together = run_posterior_runs(kb, &runs, switch, guard, every).unwrap();
                for (t, got) in together.iter().enumerate() {
                    let one = run_posterior(kb, &trajs[t].u, &trajs[t].y, switch, guard, every);
                    assert_eq!(got, &one.0, "{}: {m} runs, run {t}, switch {switch}", b.name);
                }
            }
        }
        // Through the bank: the block path against `run_bank` (for posterior banks the block path
        // runs the runs together), and a block with a NaN falls back.
        let mut with_nan = trajs.clone();
        with_nan[2].y[77] = f64::NAN;
        let runs: Vec<(&[f64], &[f64])> = with_nan.iter().map(|t| (&t.u[..], &t.y[..])).collect();
        assert!(run_posterior_runs(kb, &runs, 1e-3, 0, 1).is_none());
        for block in [&trajs, &with_nan] {
            let got = run_bank_block(&plant, &d, block);
            for (t, traj) in block.iter().enumerate() {
                let one = run_bank(&plant, &d, traj, false);
                assert_eq!(got[t].decisions, one.decisions, "{}: run {t}", b.name);
                assert_eq!(got[t].tally(), one.tally(), "{}: run {t}", b.name);
            }
        }
    }
    assert!(banks >= 3, "the example's Kalman banks are exercised");
}
