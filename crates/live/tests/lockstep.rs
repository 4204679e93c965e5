//! The run-time protocol on families of graphs: no false alarm fault-free (lock step and threads, with
//! and without random delays), every exchange fault detected within one full test cycle with the faulty
//! exchange named, crashes and stalls handled, on the AUV example, the smallest troublesome case (an
//! output that also feeds another module) and generated graphs whose outputs feed other modules inside
//! feedback loops.

use dyndiag_graph::InformationGraph;
use dyndiag_graph::generate::{Tangled, tangled};
use dyndiag_live::faults::FaultSpec;
use dyndiag_live::faults::parse;
use dyndiag_live::live::{LiveConfig, run_adversarial, run_adversarial_with, run_inproc, run_lockstep};
use dyndiag_live::msg::{Clock, Frame, Item};
use dyndiag_live::node::Node;
use dyndiag_live::plan::{Peer, Plan};
use dyndiag_live::report::Report;
use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::synth::{ParallelModel, SynthOptions, synthesize};

fn model_of(g: &InformationGraph, dims: WordDims) -> ParallelModel {
    let cover = dyndiag_graph::min_path_cover(g);
    synthesize(
        g,
        &cover.paths,
        &SynthOptions {
            dims,
            ..SynthOptions::default()
        },
    )
    .unwrap()
}

fn auv(dims: WordDims) -> ParallelModel {
    model_of(&dyndiag_examples::auv_software(), dims)
}

/// A → B with A both input and output: the smallest graph with an output that also feeds a module.
fn smallest() -> ParallelModel {
    let g = InformationGraph::new(&["A"], &["A", "B"], &[("A", "B")]).unwrap();
    model_of(&g, WordDims { state: 1, word: 1 })
}

/// Small generated graphs with outputs feeding other modules and feedback loops.
fn family() -> Vec<ParallelModel> {
    (0..12u64)
        .map(|seed| {
            let n = 2 + (seed as usize % 7);
            tangled(&Tangled {
                modules: n,
                inputs: 1 + seed as usize % 2,
                outputs: 1 + seed as usize % 3,
                extra_edges: n / 2 + seed as usize % 3,
                seed,
            })
        })
        .map(|g| model_of(&g, WordDims { state: 2, word: 1 }))
        .collect()
}

fn clean(r: &Report, what: &str) {
    assert_eq!(r.false_alarms, 0, "{what}: {:?}", r.failures);
    assert_eq!(r.addressing_failures, 0, "{what}: {:?}", r.failures);
    assert!(r.observations.is_empty(), "{what}: {:?}", r.observations);
    assert!(r.outages.is_empty(), "{what}: {:?}", r.outages);
    assert!(!r.detected, "{what}");
    assert!(r.verdict.starts_with("no fault"), "{what}: {}", r.verdict);
    assert!(r.responses_checked > 0, "{what}");
}

#[test]
fn the_generated_family_has_the_shapes_that_broke() {
    let fam = family();
    let feeding_outputs = fam
        .iter()
        .filter(|m| m.outputs.iter().any(|&o| m.edges.iter().any(|&(a, _)| a == o)))
        .count();
    assert_eq!(feeding_outputs, fam.len(), "every output sends to another module");
    let with_loops = fam
        .iter()
        .filter(|m| dyndiag_live::plan::Plan::new(m).back.iter().any(|&b| b))
        .count();
    assert!(
        with_loops >= fam.len() / 2,
        "{with_loops} of {} have loops",
        fam.len()
    );
}

#[test]
fn fault_free_runs_have_no_false_alarms_in_lock_step() {
    let mut models = vec![smallest()];
    for dims in [
        WordDims { state: 1, word: 1 },
        WordDims { state: 2, word: 1 },
        WordDims { state: 4, word: 2 },
    ] {
        models.push(auv(dims));
    }
    models.extend(family());
    for (i, m) in models.iter().enumerate() {
        let r = run_lockstep(
            m,
            &[],
            &LiveConfig {
                periods: 300,
                ..LiveConfig::default()
            },
        );
        clean(&r, &format!("model {i}"));
        assert!(r.exchanges >= 300 * m.edges.len() as u64);
    }
}

#[test]
fn fault_free_threads_have_no_false_alarms_whatever_the_delays() {
    let mut models = vec![smallest(), auv(WordDims { state: 1, word: 1 })];
    models.extend(family());
    for (i, m) in models.iter().enumerate() {
        for jitter_us in [0, 150] {
            let r = run_inproc(
                m,
                &[],
                &LiveConfig {
                    periods: if jitter_us == 0 { 400 } else { 60 },
                    jitter_us,
                    seed: i as u64,
                    ..LiveConfig::default()
                },
            );
            clean(&r, &format!("model {i}, jitter {jitter_us}"));
        }
    }
}

/// The suspects name the exchange, or an observation does.
fn named(r: &Report, a: &str, b: &str) -> bool {
    r.suspects.iter().any(|s| s[0] == a && s[1] == b)
        || r.observations
            .iter()
            .any(|o| o.exchange[0] == a && o.exchange[1] == b)
}

fn specs_for(m: &ParallelModel, e: (usize, usize), start: u64) -> Vec<String> {
    let (na, nb) = (&m.modules[e.0], &m.modules[e.1]);
    let mut out = vec![
        format!("lost:{na}->{nb}@{start}"),
        format!("duplicate:{na}->{nb}@{start}"),
    ];
    // A third module: other than the exchange's own, and for a wrong source one that sends.
    if let Some(c) = (0..m.modules.len()).find(|&c| c != e.0 && c != e.1) {
        out.push(format!("misroute:{na}->{nb}:{}@{start}", m.modules[c]));
    }
    if let Some(c) = (0..m.modules.len()).find(|&c| c != e.0 && c != e.1 && m.edges.iter().any(|x| x.0 == c))
    {
        out.push(format!("wrong-source:{na}->{nb}:{}@{start}", m.modules[c]));
    }
    out
}

/// Detected within one full test cycle of the start, no false alarm, the exchange named (`by_tests`:
/// among the suspects of the failed chains' syndrome, not only in an observation).
fn check_detected(m: &ParallelModel, spec: &str, r: &Report, start: u64, by_tests: bool) {
    let s = parse(spec, &m.modules, &m.edges).unwrap();
    let (a, b) = s.edge.unwrap();
    assert_eq!(r.false_alarms, 0, "{spec}: {:?}", r.failures);
    assert!(r.detected, "{spec}: {}", r.verdict);
    assert!(r.verdict.starts_with("FAULT"), "{spec}: {}", r.verdict);
    let latency = r.detection_latency.unwrap();
    assert!(
        latency <= r.full_test_cycle,
        "{spec}: {latency} > {}",
        r.full_test_cycle
    );
    assert!(
        named(r, &m.modules[a], &m.modules[b]),
        "{spec}: {:?} {:?}",
        r.suspects,
        r.observations
    );
    assert!(r.first_detection_period.unwrap() >= start);
    if by_tests {
        assert!(
            r.suspects
                .iter()
                .any(|s| s[0] == m.modules[a] && s[1] == m.modules[b]),
            "{spec}: {:?}",
            r.suspects
        );
    }
}

#[test]
fn every_exchange_fault_is_detected_within_one_cycle_and_named_in_lock_step() {
    let mut models = vec![auv(WordDims { state: 1, word: 1 }), smallest()];
    models.extend(family());
    let start = 17;
    for (i, m) in models.iter().enumerate() {
        let probe = run_lockstep(
            m,
            &[],
            &LiveConfig {
                periods: 1,
                ..LiveConfig::default()
            },
        );
        let periods = start + 2 * probe.full_test_cycle + 2;
        for &e in &m.edges {
            for spec in specs_for(m, e, start) {
                let s = parse(&spec, &m.modules, &m.edges).unwrap();
                let r = run_lockstep(
                    m,
                    &[s],
                    &LiveConfig {
                        periods,
                        ..LiveConfig::default()
                    },
                );
                check_detected(m, &spec, &r, start, i == 0);
            }
        }
    }
}

#[test]
fn every_fault_kind_is_detected_and_named_on_threads() {
    let m = auv(WordDims { state: 1, word: 1 });
    let start = 20;
    let probe = run_lockstep(
        &m,
        &[],
        &LiveConfig {
            periods: 1,
            ..LiveConfig::default()
        },
    );
    let periods = start + 2 * probe.full_test_cycle + 2;
    // A sample of exchanges: an output that feeds others, an exchange inside the loop, an input's.
    for (a, b) in [
        ("KF", "NAV_SOL"),
        ("KF", "SINS_CORR"),
        ("SONAR_NAV", "KF"),
        ("IMU", "DSP_REC"),
    ] {
        let e = (
            m.modules.iter().position(|x| x == a).unwrap(),
            m.modules.iter().position(|x| x == b).unwrap(),
        );
        for spec in specs_for(&m, e, start) {
            let s = parse(&spec, &m.modules, &m.edges).unwrap();
            let r = run_inproc(
                &m,
                &[s],
                &LiveConfig {
                    periods,
                    jitter_us: 50,
                    ..LiveConfig::default()
                },
            );
            check_detected(&m, &spec, &r, start, true);
        }
    }
}

#[test]
fn a_crashed_module_is_reported_and_the_rest_runs_on() {
    let m = auv(WordDims { state: 1, word: 1 });
    for module in ["KF", "DSP_DELIV", "SONAR_RX"] {
        let spec = format!("crash:{module}@20");
        let s = parse(&spec, &m.modules, &m.edges).unwrap();
        let cfg = LiveConfig {
            periods: 80,
            ..LiveConfig::default()
        };
        for r in [
            run_lockstep(&m, std::slice::from_ref(&s), &cfg),
            run_inproc(&m, std::slice::from_ref(&s), &cfg),
        ] {
            assert!(r.detected, "{spec}: {}", r.verdict);
            assert!(
                r.not_responding
                    .iter()
                    .any(|(n, p)| n == module && *p <= 20 + cfg.window),
                "{spec}: {:?}",
                r.not_responding
            );
            assert!(r.suspect_modules.contains(&module.to_string()), "{spec}");
            assert!(
                r.verdict.contains(&format!("module {module} exited")),
                "{spec}: {}",
                r.verdict
            );
            // No addressing alarm: the chains through the dead module are not compared any more.
            assert_eq!(r.addressing_failures, 0, "{spec}: {:?}", r.failures);
            if !m
                .outputs
                .contains(&m.modules.iter().position(|x| x == module).unwrap())
            {
                assert!(r.responses_voided > 0, "{spec}");
            }
            // Chains that avoid the module keep being checked to the end.
            assert!(r.responses_checked > 60 * (m.chains.len() as u64 / 3), "{spec}");
        }
    }
    // An input whose only successor it feeds forward: the successor is starved and stops.
    let s = parse("crash:GNSS_RX@10", &m.modules, &m.edges).unwrap();
    for r in [
        run_lockstep(&m, std::slice::from_ref(&s), &LiveConfig::default()),
        run_inproc(&m, std::slice::from_ref(&s), &LiveConfig::default()),
    ] {
        assert!(
            r.outages
                .iter()
                .any(|o| o.module == "GNSS_QC" && o.cause == "starved"),
            "{:?}",
            r.outages
        );
        assert_eq!(r.addressing_failures, 0, "{:?}", r.failures);
    }
}

#[test]
fn a_stalled_module_is_readmitted_and_reported_as_a_timing_fault_not_as_mismatches() {
    let mut models = vec![auv(WordDims { state: 1, word: 1 })];
    models.extend(family().into_iter().take(6));
    for m in &models {
        for module in [m.outputs[0], m.inputs[0], m.modules.len() / 2] {
            let spec = format!("stall:{}@15", m.modules[module]);
            let s = parse(&spec, &m.modules, &m.edges).unwrap();
            for r in [
                run_lockstep(
                    m,
                    std::slice::from_ref(&s),
                    &LiveConfig {
                        periods: 120,
                        ..LiveConfig::default()
                    },
                ),
                run_inproc(
                    m,
                    std::slice::from_ref(&s),
                    &LiveConfig {
                        periods: 120,
                        stall_timeout_ms: 100,
                        jitter_us: 20,
                        ..LiveConfig::default()
                    },
                ),
            ] {
                assert_eq!(
                    r.addressing_failures, 0,
                    "{} {spec}: {:?}",
                    r.transport, r.failures
                );
                let o = r
                    .outages
                    .iter()
                    .find(|o| o.module == m.modules[module])
                    .unwrap_or_else(|| panic!("{spec}: {:?}", r.outages));
                assert_eq!(o.cause, "silent");
                let back = o.until.expect("re-admitted");
                assert!(r.verdict.contains("timing fault"), "{}", r.verdict);
                // After the re-admission the chains are checked again.
                assert!(back < 120 - r.full_test_cycle, "{spec}: back at {back}");
                assert!(r.responses_checked > 0);
            }
        }
    }
}

#[test]
fn adversarial_orders_raise_no_false_alarm_and_still_detect_every_fault_kind() {
    let mut models = vec![smallest(), auv(WordDims { state: 1, word: 1 })];
    models.extend(family());
    for (i, m) in models.iter().enumerate() {
        for seed in 0..24u64 {
            let r = run_adversarial(
                m,
                &[],
                &LiveConfig {
                    periods: 80,
                    seed: seed * 7919 + i as u64,
                    window: 1 + seed % 8,
                    ..LiveConfig::default()
                },
            );
            clean(&r, &format!("model {i}, adversarial seed {seed}"));
        }
        let start = 9;
        let probe = run_lockstep(
            m,
            &[],
            &LiveConfig {
                periods: 1,
                ..LiveConfig::default()
            },
        );
        let periods = start + 2 * probe.full_test_cycle + 2;
        // Two exchanges per graph, every kind, two schedules each.
        for &e in m.edges.iter().step_by(m.edges.len().div_ceil(2).max(1)) {
            for spec in specs_for(m, e, start) {
                for seed in 0..2u64 {
                    let s = parse(&spec, &m.modules, &m.edges).unwrap();
                    let r = run_adversarial(
                        m,
                        &[s],
                        &LiveConfig {
                            periods,
                            seed,
                            ..LiveConfig::default()
                        },
                    );
                    check_detected(m, &spec, &r, start, i == 1);
                }
            }
        }
        // A crash and a stall of some module: reported, no addressing alarm.
        let victim = &m.modules[m.modules.len() / 2];
        for (kind, cause) in [("crash", "exited"), ("stall", "silent")] {
            let s = parse(&format!("{kind}:{victim}@{start}"), &m.modules, &m.edges).unwrap();
            let r = run_adversarial(
                m,
                &[s],
                &LiveConfig {
                    periods: 60,
                    seed: 3,
                    ..LiveConfig::default()
                },
            );
            assert_eq!(r.addressing_failures, 0, "{kind} {victim}: {:?}", r.failures);
            assert!(
                r.outages.iter().any(|o| &o.module == victim && o.cause == cause),
                "{kind} {victim}: {:?}",
                r.outages
            );
        }
    }
}

fn graph(inputs: &[&str], outputs: &[&str], edges: &[(&str, &str)]) -> ParallelModel {
    model_of(
        &InformationGraph::new(inputs, outputs, edges).unwrap(),
        WordDims { state: 1, word: 1 },
    )
}

fn spec(m: &ParallelModel, s: &str) -> FaultSpec {
    parse(s, &m.modules, &m.edges).unwrap()
}

#[test]
fn premature_timeouts_void_tests_and_never_raise_an_addressing_alarm() {
    let mut models = vec![smallest(), auv(WordDims { state: 1, word: 1 })];
    models.extend(family());
    let mut outages = 0;
    for (i, m) in models.iter().enumerate() {
        for seed in 0..40u64 {
            let r = run_adversarial_with(
                m,
                &[],
                &LiveConfig {
                    periods: 80,
                    seed: seed * 31 + i as u64,
                    window: 1 + seed % 6,
                    ..LiveConfig::default()
                },
                [2, 5, 20][seed as usize % 3],
            );
            assert_eq!(
                r.addressing_failures, 0,
                "model {i} seed {seed}: {:?}",
                r.failures
            );
            assert!(
                r.observations.iter().all(|o| o.kind == "late"),
                "model {i} seed {seed}: only late frames of modules declared down: {:?}",
                r.observations
            );
            assert_eq!(r.periods_completed, 80);
            outages += r.outages.len();
        }
    }
    assert!(outages > 100, "the sweep declared modules down ({outages})");
}

#[test]
fn a_stall_names_no_innocent_exchange() {
    let m = graph(&["A"], &["A", "B"], &[("A", "B")]);
    let r = run_lockstep(
        &m,
        &[spec(&m, "stall:B@7")],
        &LiveConfig {
            periods: 40,
            ..LiveConfig::default()
        },
    );
    assert!(r.observations.is_empty(), "{:?}", r.observations);
    assert!(r.verdict.contains("timing fault: module B"), "{}", r.verdict);
    // A lost exchange and a stall of its receiver: the late frame (if any) names the exchange.
    let specs = [spec(&m, "lost:A->B@0"), spec(&m, "stall:B@5")];
    for seed in 0..20 {
        let r = run_adversarial(
            &m,
            &specs,
            &LiveConfig {
                periods: 30,
                seed,
                ..LiveConfig::default()
            },
        );
        for o in r.observations.iter().filter(|o| o.kind == "late") {
            assert_eq!(o.exchange, ["A".to_string(), "B".to_string()], "{o:?}");
        }
        assert!(
            r.observations.iter().all(|o| o.kind != "misaddressed"),
            "{:?}",
            r.observations
        );
    }
}

#[test]
fn a_wrong_source_whose_impostor_sends_nothing_makes_nobody_wait() {
    let m = graph(&["A", "C"], &["B", "D"], &[("A", "B"), ("C", "D")]);
    let specs = [spec(&m, "wrong-source:A->B:C@5"), spec(&m, "lost:C->D@5")];
    let r = run_lockstep(
        &m,
        &specs,
        &LiveConfig {
            periods: 30,
            ..LiveConfig::default()
        },
    );
    assert!(r.outages.is_empty(), "{}", r.verdict);
    assert!(named(&r, "A", "B") && named(&r, "C", "D"), "{}", r.verdict);
    // The impostor stalls: only it is declared down, not its victim.
    let specs = [spec(&m, "wrong-source:A->B:C@3"), spec(&m, "stall:C@10")];
    let r = run_lockstep(
        &m,
        &specs,
        &LiveConfig {
            periods: 30,
            ..LiveConfig::default()
        },
    );
    assert!(r.outages.iter().all(|o| o.module != "B"), "{:?}", r.outages);
}

#[test]
fn a_stall_that_begins_while_starved_still_happens() {
    let m = graph(&["A"], &["B"], &[("A", "B")]);
    let specs = [spec(&m, "stall:A@5"), spec(&m, "stall:B@5")];
    let r = run_lockstep(
        &m,
        &specs,
        &LiveConfig {
            periods: 40,
            ..LiveConfig::default()
        },
    );
    assert!(
        r.outages.iter().any(|o| o.module == "B" && o.cause == "silent"),
        "{:?}",
        r.outages
    );
    assert_eq!(r.addressing_failures, 0);
}

#[test]
fn hostile_frames_neither_panic_nor_crowd_out_other_senders() {
    let m = graph(&["A", "C"], &["B"], &[("A", "B"), ("C", "B")]);
    let plan = Plan::new(&m);
    let id = |n: &str| m.modules.iter().position(|x| x == n).unwrap();
    let (a, b, c) = (id("A"), id("B"), id("C"));
    let mut node = Node::new(b, plan.nodes[b].clone(), true, Default::default());
    node.clock(&Clock {
        open: 1,
        events: vec![],
    });
    let edge = |x: usize| m.edges.iter().position(|&e| e == (x, b)).unwrap() as u32;
    let slots = |x: usize| {
        plan.nodes[b]
            .ins
            .iter()
            .find(|p| p.peer == Peer::Module(x))
            .unwrap()
            .slots
    };
    let frame = |x: usize, p: u64| Frame {
        period: p,
        items: vec![Item {
            edge: edge(x),
            payload: 0.0,
            words: vec![0; slots(x)],
            resets: vec![false; slots(x)],
        }],
        obs: vec![],
    };
    node.receive(Peer::Module(c), frame(c, u64::MAX));
    node.receive(Peer::Module(c), frame(c, u64::MAX - 1));
    for p in 1000..4000 {
        node.receive(Peer::Module(c), frame(c, p));
    }
    node.receive(Peer::Module(c), frame(c, 0));
    node.receive(Peer::Module(a), frame(a, 0));
    assert!(node.ready(), "both frames of period 0 are held");
    assert!(
        node.stats.malformed >= 2,
        "frames far beyond the open periods are malformed"
    );
}

#[test]
fn a_zero_window_still_runs() {
    let m = graph(&["A"], &["B"], &[("A", "B")]);
    let cfg = LiveConfig {
        periods: 50,
        window: 0,
        ..LiveConfig::default()
    };
    for r in [run_adversarial(&m, &[], &cfg), run_inproc(&m, &[], &cfg)] {
        assert_eq!(r.periods_completed, 50);
        clean(&r, &r.transport.clone());
    }
}
