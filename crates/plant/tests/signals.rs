//! The signals of a run: input, disturbances (bounds hold for any phases), fault switching, initial
//! states, noise settings; deviations and their round trip.

mod common;

use std::f64::consts::{PI, TAU};

use dyndiag_plant::{
    Deviation, Disturbance, FaultHypothesis, Harmonic, InitialBox, InputSignal, Noise, Phase, Plant,
    Switching, Timing,
};
use proptest::prelude::*;

/// A small reproducible uniform generator on [0, 1) (64-bit LCG, top 53 bits).
fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

// ---------------------------------------------------------------------------------------------------------
// Input

#[test]
fn input_signals() {
    let sine = InputSignal::Sine {
        amplitude: 0.5,
        frequency: 0.1,
        phase: 0.0,
        offset: 0.1,
    };
    assert!(close(sine.value(0.0), 0.1));
    assert!(close(sine.value(2.5), 0.6)); // a quarter period
    assert!(close(sine.value(7.5), -0.4));
    let shifted = InputSignal::Sine {
        amplitude: 1.0,
        frequency: 1.0,
        phase: PI / 2.0,
        offset: 0.0,
    };
    assert!(close(shifted.value(0.0), 1.0));

    let square = InputSignal::Square {
        amplitude: 2.0,
        frequency: 0.5,
        phase: 0.0,
        offset: 1.0,
    };
    for (t, want) in [
        (0.0, 3.0),
        (0.5, 3.0),
        (0.999, 3.0),
        (1.0, -1.0),
        (1.5, -1.0),
        (2.0, 3.0),
        (-0.5, -1.0),
    ] {
        assert_eq!(square.value(t), want, "t = {t}");
    }

    let step = InputSignal::Step {
        amplitude: -0.5,
        start: 3.0,
        offset: 0.2,
    };
    assert_eq!(step.value(2.999), 0.2);
    assert_eq!(step.value(3.0), -0.3);
    assert_eq!(step.value(100.0), -0.3);

    let c = InputSignal::Constant { value: 0.7 };
    assert_eq!((c.value(0.0), c.value(1e6), c.kind()), (0.7, 0.7, "constant"));
    assert_eq!(sine.kind(), "sine");
}

// ---------------------------------------------------------------------------------------------------------
// Disturbances

fn channel() -> Disturbance {
    Disturbance {
        name: "d".into(),
        description: String::new(),
        harmonics: vec![
            Harmonic {
                amplitude: 0.02,
                amplitude_min: 0.02,
                frequency: 1.0 / 8.0,
                phase: Phase::Random,
            },
            Harmonic {
                amplitude: 0.01,
                amplitude_min: 0.01,
                frequency: 0.2,
                phase: Phase::Fixed(0.3),
            },
            Harmonic {
                amplitude: 0.005,
                amplitude_min: 0.005,
                frequency: 1.0 / 14.0,
                phase: Phase::Random,
            },
        ],
    }
}

#[test]
fn disturbance_bound_holds_for_random_phases() {
    let d = channel();
    assert!(close(d.bound(), 0.035));
    let mut r = rng(7);
    for scale in [0.1, 0.5, 1.0] {
        let mut peak: f64 = 0.0;
        for _ in 0..200 {
            let run = d.realise(scale, &mut r);
            for k in 0..2000 {
                let v = run.value(k as f64 * 0.05);
                assert!(v.abs() <= d.bound() * scale * (1.0 + 1e-12), "|{v}| > bound");
                peak = peak.max(v.abs());
            }
        }
        // and the bound is nearly reached: it is tight
        assert!(peak > 0.8 * d.bound() * scale, "peak {peak}");
    }
}

#[test]
fn realisation_draws_one_number_per_random_phase() {
    let d = channel();
    let mut draws = 0;
    let mut counting = || {
        draws += 1;
        0.25
    };
    let run = d.realise(2.0, &mut counting);
    assert_eq!(draws, 2, "the fixed phase draws nothing");
    let terms = run.terms();
    assert_eq!(terms.len(), 3);
    assert!(close(terms[0].0, 0.04) && close(terms[0].1, TAU / 8.0) && close(terms[0].2, TAU * 0.25));
    assert!(close(terms[1].2, 0.3));
    // value(t) is the sum of the terms
    let t = 1.7;
    let want: f64 = terms.iter().map(|(a, w, p)| a * (w * t + p).sin()).sum();
    assert!(close(run.value(t), want));
    // the same random numbers give the same run
    assert_eq!(d.realise(1.0, &mut rng(3)), d.realise(1.0, &mut rng(3)));
    assert!(close(d.harmonics[0].period(), 8.0));
}

#[test]
fn an_empty_channel_is_zero() {
    let d = Disturbance {
        name: "z".into(),
        description: String::new(),
        harmonics: vec![],
    };
    assert_eq!(d.bound(), 0.0);
    assert_eq!(d.realise(1.0, &mut rng(1)).value(3.0), 0.0);
}

// ---------------------------------------------------------------------------------------------------------
// Switching

#[test]
fn periodic_switching_with_a_fixed_offset() {
    let s = Switching::Periodic {
        period: 20.0,
        duty: 0.5,
        offset: Timing::Fixed(0.0),
    };
    let r = s.realise(60.0, &mut || panic!("a fixed offset draws nothing"));
    assert!(r.initially_active());
    assert_eq!(r.instants(), &[10.0, 20.0, 30.0, 40.0, 50.0]);
    for (t, want) in [
        (0.0, true),
        (9.99, true),
        (10.0, false),
        (19.99, false),
        (20.0, true),
        (55.0, false),
    ] {
        assert_eq!(r.active(t), want, "t = {t}");
    }
    // the pattern extends before 0: with offset 15 the fault is on at 0 (from -5 to 5)
    let s = Switching::Periodic {
        period: 20.0,
        duty: 0.5,
        offset: Timing::Fixed(15.0),
    };
    let r = s.realise(60.0, &mut || 0.0);
    assert!(r.initially_active());
    assert_eq!(r.instants(), &[5.0, 15.0, 25.0, 35.0, 45.0, 55.0]);
    assert!(r.active(4.9) && !r.active(5.0) && r.active(15.0));
    // with offset 3 and duty 0.25 it is off at 0
    let s = Switching::Periodic {
        period: 20.0,
        duty: 0.25,
        offset: Timing::Fixed(3.0),
    };
    let r = s.realise(40.0, &mut || 0.0);
    assert!(!r.initially_active());
    assert_eq!(r.instants(), &[3.0, 8.0, 23.0, 28.0]);
}

#[test]
fn periodic_switching_active_fraction_is_the_duty() {
    for duty in [0.2, 0.5, 0.7] {
        let s = Switching::Periodic {
            period: 20.0,
            duty,
            offset: Timing::Random,
        };
        let mut r = rng(11);
        // over one long run
        let run = s.realise(2000.0, &mut r);
        let n = 200_000;
        let active = (0..n).filter(|k| run.active(*k as f64 * 0.01)).count();
        assert!(
            (active as f64 / n as f64 - duty).abs() < 0.002,
            "duty {duty}: {active}/{n}"
        );
        // at a fixed instant over many runs (the random offset makes every instant faulty w.p. duty)
        let runs = 4000;
        let hits = (0..runs).filter(|_| s.realise(60.0, &mut r).active(12.3)).count();
        let p = hits as f64 / runs as f64;
        assert!((p - duty).abs() < 0.03, "duty {duty}: P(active at 12.3) = {p}");
    }
}

#[test]
fn random_offsets_are_uniform_over_the_period() {
    let s = Switching::Periodic {
        period: 20.0,
        duty: 0.5,
        offset: Timing::Random,
    };
    let mut draws = 0;
    let mut fixed = || {
        draws += 1;
        0.6
    };
    let r = s.realise(60.0, &mut fixed);
    assert_eq!(draws, 1);
    // offset = 0.6 * 20 = 12: on [12, 22), [32, 42), [52, 62); on at 0 from [-8, 2)
    assert!(r.initially_active());
    assert_eq!(r.instants(), &[2.0, 12.0, 22.0, 32.0, 42.0, 52.0]);
}

#[test]
fn abrupt_switching() {
    let s = Switching::Abrupt {
        at: Timing::Fixed(10.0),
    };
    let r = s.realise(60.0, &mut || panic!("nothing to draw"));
    assert!(!r.initially_active());
    assert_eq!(r.instants(), &[10.0]);
    assert!(!r.active(9.999) && r.active(10.0) && r.active(60.0) && r.active(1e9));
    let r = Switching::Abrupt {
        at: Timing::Fixed(0.0),
    }
    .realise(60.0, &mut || 0.0);
    assert!(r.initially_active() && r.instants().is_empty() && r.active(0.0) && r.active(30.0));
    // random: uniform over the run
    let s = Switching::Abrupt { at: Timing::Random };
    let mut g = rng(5);
    let mut sum = 0.0;
    let runs = 2000;
    for _ in 0..runs {
        let r = s.realise(60.0, &mut g);
        let at = r.instants().first().copied().unwrap_or(0.0);
        assert!((0.0..60.0).contains(&at));
        sum += at;
    }
    assert!(
        (sum / runs as f64 - 30.0).abs() < 1.5,
        "mean switch-on instant {}",
        sum / runs as f64
    );
    assert_eq!(s.kind(), "abrupt");
}

#[test]
fn switching_never_panics_on_odd_arguments() {
    let s = Switching::Periodic {
        period: 20.0,
        duty: 0.5,
        offset: Timing::Random,
    };
    for duration in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = s.realise(duration, &mut || 0.5);
        assert!(r.instants().is_empty());
        let _ = r.active(f64::NAN);
    }
    let bad = Switching::Periodic {
        period: 0.0,
        duty: 0.5,
        offset: Timing::Fixed(0.0),
    };
    assert!(bad.realise(10.0, &mut || 0.5).instants().is_empty());
}

// ---------------------------------------------------------------------------------------------------------
// Initial states, noise

#[test]
fn initial_states_lie_in_the_box() {
    let b = InitialBox {
        lo: vec![-1.0, 0.0, 2.0],
        hi: vec![1.0, 0.0, 3.0],
    };
    let mut g = rng(9);
    for _ in 0..1000 {
        let x = b.realise(&mut g);
        assert_eq!(x.len(), 3);
        for i in 0..3 {
            assert!(x[i] >= b.lo[i] && x[i] <= b.hi[i]);
        }
    }
    let mut draws = vec![0.0, 0.5, 0.999];
    let x = b.realise(&mut || draws.remove(0));
    assert_eq!(x.as_slice(), &[-1.0, 0.0, 2.0 + 0.999]);
    assert_eq!(b.centre().as_slice(), &[0.0, 0.0, 2.5]);
}

#[test]
fn noise_settings() {
    let n = Noise {
        sigma: 5e-5,
        bandwidth: 10.0,
        k: 3.0,
        clip: false,
    };
    assert!(close(n.bound(), 1.5e-4));
    assert!(close(n.correlation(0.01), (-TAU * 0.1).exp()));
    assert_eq!(n.correlation(0.0), 1.0);
}

// ---------------------------------------------------------------------------------------------------------
// Deviations

#[test]
fn deviation_syntax() {
    for (text, want) in [
        ("+10%", Deviation::Relative { percent: 10.0 }),
        ("-50%", Deviation::Relative { percent: -50.0 }),
        (" + 2.5 % ", Deviation::Relative { percent: 2.5 }),
        ("+0.08", Deviation::Absolute { delta: 0.08 }),
        ("-1e-3", Deviation::Absolute { delta: -1e-3 }),
        ("=1.2", Deviation::Set { value: 1.2 }),
        ("= -3", Deviation::Set { value: -3.0 }),
        ("=0", Deviation::Set { value: 0.0 }),
    ] {
        assert_eq!(text.parse::<Deviation>(), Ok(want), "{text}");
    }
    for bad in [
        "", "10%", "0.08", "1.2", "+", "+%", "=", "+-5%", "++5", "+inf", "=nan", "+5%%", "+ten%", "*2",
    ] {
        assert!(bad.parse::<Deviation>().is_err(), "{bad:?} was accepted");
    }
    let e = "10%".parse::<Deviation>().unwrap_err().to_string();
    assert!(e.contains("\"+10%\""), "{e}");
}

#[test]
fn deviation_display() {
    assert_eq!(Deviation::Relative { percent: 10.0 }.to_string(), "+10%");
    assert_eq!(Deviation::Relative { percent: -50.0 }.to_string(), "-50%");
    assert_eq!(Deviation::Absolute { delta: 0.08 }.to_string(), "+0.08");
    assert_eq!(Deviation::Absolute { delta: -0.08 }.to_string(), "-0.08");
    assert_eq!(Deviation::Set { value: 1.2 }.to_string(), "=1.2");
    assert_eq!(Deviation::Set { value: -1.2 }.to_string(), "=-1.2");
}

#[test]
fn deviation_sizes() {
    let up = Deviation::Relative { percent: 10.0 };
    let down = Deviation::Relative { percent: -10.0 };
    assert!(close(up.apply(0.8, None), 0.88));
    assert!(close(up.apply(0.8, Some(0.5)), 1.2));
    assert!(close(up.apply(0.8, Some(1.0)), 1.6));
    assert!(close(down.apply(0.8, Some(0.5)), 0.4));
    assert!(close(down.apply(0.8, Some(1.0)), 0.0));
    // absolute and set deviations ignore the size
    assert!(close(
        Deviation::Absolute { delta: 0.08 }.apply(0.8, Some(1.0)),
        0.88
    ));
    assert_eq!(Deviation::Set { value: 1.2 }.apply(0.8, Some(0.1)), 1.2);
}

#[test]
fn parameters_with_a_hand_built_fault() {
    let p = Plant::from_toml("g.toml", common::EXAMPLE).unwrap();
    let f = FaultHypothesis {
        name: "two".into(),
        description: String::new(),
        additive: None,
        deviations: vec![
            ("Ke".into(), Deviation::Relative { percent: -20.0 }),
            ("J".into(), Deviation::Absolute { delta: 0.05 }),
            ("Nope".into(), Deviation::Set { value: 1.0 }),
        ],
        switching: Switching::Abrupt {
            at: Timing::Fixed(0.0),
        },
    };
    let params = p.parameters_with(Some(&f), Some(0.5));
    let get = |n: &str| params.iter().find(|(k, _)| k == n).unwrap().1;
    assert!(close(get("Ke"), 0.4));
    assert!(close(get("J"), 0.25));
    assert_eq!(params.len(), p.parameters().len());
}

proptest! {
    #[test]
    fn deviation_round_trip(x in -1e6f64..1e6, kind in 0..3usize) {
        let d = match kind {
            0 => Deviation::Relative { percent: x },
            1 => Deviation::Absolute { delta: x },
            _ => Deviation::Set { value: x },
        };
        prop_assert_eq!(d.to_string().parse::<Deviation>(), Ok(d));
    }

    #[test]
    fn deviation_round_trip_any_magnitude(bits in any::<u64>(), kind in 0..3usize) {
        let x = f64::from_bits(bits);
        prop_assume!(x.is_finite());
        let d = match kind {
            0 => Deviation::Relative { percent: x },
            1 => Deviation::Absolute { delta: x },
            _ => Deviation::Set { value: x },
        };
        prop_assert_eq!(d.to_string().parse::<Deviation>(), Ok(d));
    }

    #[test]
    fn deviation_parse_never_panics(s in any::<String>()) {
        let _ = s.parse::<Deviation>();
    }

    #[test]
    fn bound_holds_for_any_amplitudes_and_phases(
        amps in proptest::collection::vec(0.0f64..10.0, 0..6),
        seed in any::<u64>(),
        scale in 0.0f64..2.0,
        t in -1e4f64..1e4,
    ) {
        let d = Disturbance {
            name: "d".into(),
            description: String::new(),
            harmonics: amps.iter().enumerate().map(|(i, a)| Harmonic {
                amplitude: *a,
                amplitude_min: 0.5 * *a,
                frequency: 0.05 * (i + 1) as f64,
                phase: if i % 2 == 0 { Phase::Random } else { Phase::Within(0.1, 0.9) },
            }).collect(),
        };
        let run = d.realise(scale, &mut rng(seed));
        prop_assert!(run.value(t).abs() <= d.bound() * scale * (1.0 + 1e-12) + 1e-300);
    }
}

/// Amplitude and phase intervals: parsed from `amplitude = [lo, hi]` and `phase = [lo, hi]`, and every
/// run's realisation lies inside them (the amplitude drawn before the phase, per harmonic).
#[test]
fn amplitude_and_phase_intervals() {
    let text = GRAVIMETER_WITH.replace(
        "{ amplitude = 0.006, period = 8.0 }",
        "{ amplitude = [0.0054, 0.0066], period = 8.0, phase = [0.5, 0.9] }",
    );
    let plant = dyndiag_plant::Plant::from_toml("g.toml", &text).unwrap();
    let h = &plant.disturbances[0].harmonics[0];
    assert_eq!((h.amplitude_min, h.amplitude), (0.0054, 0.0066));
    assert_eq!(h.phase, Phase::Within(0.5, 0.9));
    assert_eq!(plant.disturbances[0].harmonics[1].phase, Phase::Random);
    let mut r = rng(3);
    for _ in 0..200 {
        let run = plant.disturbances[0].realise(1.0, &mut r);
        let (a, _, p) = run.terms()[0];
        assert!((0.0054..=0.0066).contains(&a) && (0.5..=0.9).contains(&p));
    }
    // Fixed phases stay numbers.
    let fixed = GRAVIMETER_WITH.replace(
        "{ amplitude = 0.006, period = 8.0 }",
        "{ amplitude = 0.006, period = 8.0, phase = 0.25 }",
    );
    let plant = dyndiag_plant::Plant::from_toml("g.toml", &fixed).unwrap();
    assert_eq!(plant.disturbances[0].harmonics[0].phase, Phase::Fixed(0.25));
    // Bad intervals are errors naming the key.
    for (bad, key) in [
        ("{ amplitude = [0.007, 0.006], period = 8.0 }", "amplitude"),
        ("{ amplitude = [-0.001, 0.006], period = 8.0 }", "amplitude"),
        ("{ amplitude = [0.006], period = 8.0 }", "amplitude"),
        ("{ amplitude = 0.006, period = 8.0, phase = [1.0, 0.5] }", "phase"),
        ("{ amplitude = 0.006, period = 8.0, phase = [0.0, 7.0] }", "phase"),
    ] {
        let text = GRAVIMETER_WITH.replace("{ amplitude = 0.006, period = 8.0 }", bad);
        let err = dyndiag_plant::Plant::from_toml("g.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("disturbances[0].harmonics[0].{key}")),
            "{bad}: {err}"
        );
    }
}

const GRAVIMETER_WITH: &str = include_str!("../../../examples/auv/gravimeter.toml");
