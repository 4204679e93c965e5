//! Campaigns over every fault hypothesis of a plant: a one-fault file keeps its numbers, a two-fault
//! file runs both faults, warnings for deviations that zero or reverse a parameter.

use dyndiag_campaign::{CampaignError, CampaignOptions, MAX_RUNS, Results, evaluate, fault_stream, plan};
use dyndiag_plant::Plant;

fn gravimeter_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap()
}

/// The gravimeter with a short run and the banks that are cheap in a debug build (one of them tuned).
fn small(text: &str, duration: f64) -> Plant {
    let mut p = Plant::from_toml("gravimeter.toml", text).unwrap();
    p.simulation.duration = duration;
    p.banks
        .retain(|b| ["luenberger", "interval", "mmae", "tang"].contains(&b.name.as_str()));
    p
}

fn small_options(threads: usize) -> CampaignOptions {
    CampaignOptions {
        runs: 3,
        seed: 7,
        threads,
        faults: vec![0.5, 1.0],
        disturbances: vec![0.5],
        fault_free_runs: 2,
        tuning_runs: 2,
    }
}

/// Every integer tally of every cell, and the bits of the derived reals, one line per cell.
fn tallies(r: &Results) -> String {
    r.cells
        .iter()
        .map(|c| {
            format!(
                "{} {} {} dec={} err={} und={} sw={} det={} lat={:x} ff={}/{}/{} tuned={:?} runs=[{:x},{:x}]\n",
                c.bank,
                c.fault,
                c.disturbance,
                c.decisions,
                c.errors,
                c.undetermined,
                c.latency.switches,
                c.latency.detected,
                c.latency.mean.to_bits(),
                c.fault_free.decisions,
                c.fault_free.false_alarms,
                c.fault_free.undetermined,
                c.tuned,
                c.ci95_runs[0].to_bits(),
                c.ci95_runs[1].to_bits(),
            )
        })
        .collect()
}

/// The tallies of [`small`] gravimeter under [`small_options`] before campaigns evaluated every fault
/// hypothesis (recorded from the code of that time): a one-fault plant must keep them bit for bit.
const GOLDEN: &str = "\
luenberger 0.5 0.5 dec=663 err=75 und=0 sw=6 det=6 lat=3fea8f5c28f5c290 ff=442/0/0 tuned=None runs=[3fa9b40b1efd4c70,3fc6889055364001]
luenberger 1 0.5 dec=663 err=35 und=0 sw=6 det=6 lat=3fe428f5c28f5c29 ff=442/0/0 tuned=None runs=[3fa06ef4dd3bc1aa,3fb2cfdbac697546]
interval 0.5 0.5 dec=663 err=431 und=416 sw=6 det=5 lat=3ff2f1a9fbe76c8b ff=442/0/231 tuned=None runs=[3fe340f513e99199,3fe659e0d5b1444f]
interval 1 0.5 dec=663 err=144 und=134 sw=6 det=6 lat=3ff3258bf258bf25 ff=442/0/72 tuned=None runs=[3fbf533869a95ea6,3fd3f83a0162b072]
mmae 0.5 0.5 dec=663 err=303 und=0 sw=6 det=6 lat=3fcf92c5f92c5f93 ff=442/0/0 tuned=Some(0.001) runs=[3fd85aeda53ac7b9,3fe1123f0aa25200]
mmae 1 0.5 dec=663 err=244 und=0 sw=6 det=6 lat=3fbd0369d0369d04 ff=442/0/0 tuned=Some(0.0001) runs=[3fd43d0d29fe0bba,3fdade5d051d5e76]
tang 0.5 0.5 dec=663 err=310 und=265 sw=6 det=6 lat=3ff6e147ae147ae1 ff=442/0/126 tuned=None runs=[3fdc4671b620dc77,3fdf92f185b886c3]
tang 1 0.5 dec=663 err=108 und=99 sw=6 det=6 lat=3ff947ae147ae148 ff=442/0/16 tuned=None runs=[3fb85c5fbb2c31e5,3fcd855c4c1d7338]
";

/// The gravimeter with a second fault hypothesis on another parameter, switching with another period.
fn two_faults() -> String {
    let first = "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"random\" }\n";
    let text = gravimeter_text();
    assert!(text.contains(first), "the example's first fault changed");
    text.replacen(
        first,
        &format!(
            "{first}\n[[faults]]\nname = \"Kmp\"\ndescription = \"friction of the stabilisation axis\"\n\
             deviations = {{ Kmp = \"+50%\" }}\n\
             switching = {{ kind = \"periodic\", period = 12.0, duty = 0.5, offset = \"random\" }}\n"
        ),
        1,
    )
}

#[test]
fn a_one_fault_plant_keeps_its_tallies_bit_for_bit() {
    let p = small(&gravimeter_text(), 24.0);
    let r = evaluate(&p, &small_options(2), &|_, _| {}).unwrap();
    assert_eq!(tallies(&r), GOLDEN);
    for c in &r.cells {
        assert_eq!(c.runs, 3);
        assert_eq!(c.per_fault.len(), 1);
        let f = &c.per_fault[0];
        assert_eq!(f.name, "Ke");
        assert_eq!(
            (f.decisions, f.errors, f.undetermined, f.switches, f.detected),
            (
                c.decisions,
                c.errors,
                c.undetermined,
                c.latency.switches,
                c.latency.detected
            )
        );
    }
    assert_eq!(r.protocol.faults, vec!["Ke".to_string()]);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn every_fault_hypothesis_switches_in_runs_of_its_own() {
    let p = small(&two_faults(), 24.0);
    assert_eq!(p.faults.len(), 2);
    let opts = small_options(1);
    let a = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let b = evaluate(&p, &small_options(2), &|_, _| {}).unwrap();
    // Compared as text: NaN fields compare unequal as numbers.
    assert_eq!(format!("{:?}", a.cells), format!("{:?}", b.cells));
    assert_eq!(a.runs, opts.runs, "runs per cell and fault hypothesis");
    assert_eq!(a.protocol.faults, vec!["Ke".to_string(), "Kmp".to_string()]);
    for c in &a.cells {
        assert_eq!(c.runs, 2 * opts.runs, "{c:?}");
        let names: Vec<&str> = c.per_fault.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["Ke", "Kmp"]);
        for f in &c.per_fault {
            // Both faults switch in the truth (periods 20 s and 12 s over 24 s runs, guard 2 s).
            assert!(f.decisions > 0 && f.switches > 0, "{c:?}");
            assert!(f.errors <= f.decisions && f.undetermined <= f.decisions);
            if f.decisions > 0 {
                assert_eq!(f.p_error, f.errors as f64 / f.decisions as f64);
            }
        }
        // The cell's counts are the sums over the hypotheses.
        let sum = |g: fn(&dyndiag_campaign::PerFault) -> u64| c.per_fault.iter().map(g).sum::<u64>();
        assert_eq!(sum(|f| f.decisions), c.decisions);
        assert_eq!(sum(|f| f.errors), c.errors);
        assert_eq!(sum(|f| f.undetermined), c.undetermined);
        assert_eq!(sum(|f| f.switches), c.latency.switches);
        assert_eq!(sum(|f| f.detected), c.latency.detected);
        // Fault-free runs are per cell, not per hypothesis.
        assert_eq!(c.fault_free.runs, opts.fault_free_runs);
    }
    // The second fault is told by the Luenberger bank at size 1: it decides Kmp after Kmp switches
    // on (a detected switch to Kmp is a decision of Kmp while Kmp is true).
    let lue = a.cell("luenberger", 1.0, 0.5).unwrap();
    assert!(lue.per_fault[1].detected > 0, "{lue:?}");
    // The second hypothesis' runs are not the first one's: different switching, different counts.
    let first = &small(&two_faults(), 24.0);
    let mut only_first = first.clone();
    only_first.faults[1].switching = only_first.faults[0].switching.clone();
    let c = evaluate(&only_first, &opts, &|_, _| {}).unwrap();
    assert_ne!(format!("{:?}", a.cells), format!("{:?}", c.cells));
}

#[test]
fn fault_streams_keep_the_first_and_separate_the_others() {
    use dyndiag_campaign::campaign::{FAULT_FREE_SALT, TUNING_SALT};
    for seed in [0u64, 1, 7, u64::MAX] {
        assert_eq!(fault_stream(seed, 0), seed);
        // The master seeds of every kind of run for 1000 hypotheses: all different.
        let mut seen = std::collections::HashSet::new();
        assert!(seen.insert(seed ^ FAULT_FREE_SALT));
        for i in 0..1000 {
            assert!(seen.insert(fault_stream(seed, i)), "evaluated stream {i} repeats");
            assert!(
                seen.insert(fault_stream(seed ^ TUNING_SALT, i)),
                "tuning stream {i} repeats"
            );
        }
    }
}

#[test]
fn the_run_limit_counts_every_fault_hypothesis() {
    let p = Plant::from_toml("two.toml", &two_faults()).unwrap();
    let opts = |runs, tuning_runs| CampaignOptions {
        runs,
        tuning_runs,
        threads: 2,
        fault_free_runs: 0,
        faults: vec![0.5],
        disturbances: vec![1.0],
        ..CampaignOptions::default()
    };
    assert!(plan(&p, &opts(MAX_RUNS / 2, 0)).is_ok());
    for (o, field) in [
        (opts(MAX_RUNS / 2 + 1, 0), "runs"),
        (opts(1, MAX_RUNS / 2 + 1), "tuning_runs"),
    ] {
        match plan(&p, &o) {
            Err(CampaignError::BadOption { option, message, .. }) => {
                assert_eq!(option, field);
                assert!(
                    message.contains("2 fault hypotheses") && message.contains("1000000"),
                    "{message}"
                );
            }
            other => panic!("expected a bad option, got {other:?}"),
        }
    }
}

/// The gravimeter with a second fault whose absolute deviation takes Kmp (0.6) below 0, and a third
/// that sets S to 0.
fn sign_changing() -> String {
    let first = "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"random\" }\n";
    gravimeter_text().replacen(
        first,
        &format!(
            "{first}\n[[faults]]\nname = \"slip\"\ndeviations = {{ Kmp = \"-0.8\" }}\n\
             switching = {{ kind = \"periodic\", period = 12.0, duty = 0.5, offset = \"random\" }}\n\
             \n[[faults]]\nname = \"free\"\ndeviations = {{ S = \"=0\", Ke = \"+10%\" }}\n\
             switching = {{ kind = \"abrupt\", at = 5.0 }}\n"
        ),
        1,
    )
}

#[test]
fn deviations_that_zero_or_reverse_a_parameter_are_warned_about() {
    let text = sign_changing();
    let p = Plant::from_toml("signs.toml", &text).unwrap();
    let line = |needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let opts = CampaignOptions {
        runs: 1,
        seed: 1,
        threads: 1,
        faults: vec![0.1, 0.5],
        disturbances: vec![0.5],
        fault_free_runs: 0,
        tuning_runs: 0,
    };
    let w = plan(&p, &opts).unwrap().warnings;
    assert_eq!(w.len(), 2, "{w:#?}");
    assert!(
        w[0].starts_with(&format!("signs.toml:{}:", line("Kmp = \"-0.8\"")))
            && w[0].contains("faults[1].deviations.Kmp")
            && w[0].contains("\"slip\"")
            && w[0].contains("sizes 0.1, 0.5")
            && w[0].contains("Kmp = -0.2")
            && w[0].contains("nominal value 0.6"),
        "{}",
        w[0]
    );
    assert!(
        w[1].starts_with(&format!("signs.toml:{}:", line("S = \"=0\"")))
            && w[1].contains("faults[2].deviations.S")
            && w[1].contains("\"free\"")
            && w[1].contains("S = 0 (nominal 0.3)"),
        "{}",
        w[1]
    );
    // Recorded with the results (a short campaign of the cheapest bank).
    let mut p = p;
    p.simulation.duration = 3.0;
    p.banks.retain(|b| b.name == "luenberger");
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    assert_eq!(r.warnings, w);
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["warnings"].as_array().map(Vec::len), Some(2));
    assert_eq!(json["cells"][0]["per_fault"][1]["name"], "slip");
    // A relative deviation of a negative parameter keeps its sign: nothing to say.
    let neg = gravimeter_text()
        .replace("Kmp = 0.6", "Kmp = -0.6")
        .replace("Ke = \"+10%\"", "Kmp = \"+10%\"");
    let p = Plant::from_toml("neg.toml", &neg).unwrap();
    assert!(plan(&p, &opts).unwrap().warnings.is_empty());
}

#[test]
fn results_written_before_per_fault_counts_still_read() {
    // Long enough for a measured latency and false-alarm rate (NaN is written as null, which does not
    // read back as a number).
    let mut p = small(&gravimeter_text(), 24.0);
    p.banks.retain(|b| b.name == "luenberger");
    let opts = CampaignOptions {
        runs: 1,
        fault_free_runs: 1,
        tuning_runs: 0,
        faults: vec![0.5],
        disturbances: vec![0.5],
        threads: 1,
        seed: 1,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let mut json = serde_json::to_value(&r).unwrap();
    json.as_object_mut().unwrap().remove("warnings");
    json["protocol"].as_object_mut().unwrap().remove("faults");
    for c in json["cells"].as_array_mut().unwrap() {
        c.as_object_mut().unwrap().remove("per_fault");
    }
    let back: Results = serde_json::from_value(json).unwrap();
    assert_eq!(back.format, "dyndiag.evaluation.v2");
    assert!(back.cells[0].per_fault.is_empty() && back.warnings.is_empty());
}
