//! Campaigns: Wilson intervals, identical results on any number of threads, planted cases.

use dyndiag_campaign::{CampaignOptions, evaluate, wilson};
use dyndiag_plant::{Decision, LuenbergerRule, Plant, Undetermined};

fn gravimeter(duration: f64) -> Plant {
    let mut p = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    p.simulation.duration = duration;
    p
}

#[test]
fn wilson_matches_known_values() {
    // Reference values computed by an independent implementation of Wilson's formula (Python, in
    // double precision): 5/10, 0/10, 81/263.
    let [lo, hi] = wilson(5, 10);
    assert!(
        (lo - 0.236_593).abs() < 1e-5 && (hi - 0.763_407).abs() < 1e-5,
        "{lo} {hi}"
    );
    let [lo, hi] = wilson(0, 10);
    assert!(lo == 0.0 && (hi - 0.277_532).abs() < 1e-5, "{hi}");
    let [lo, hi] = wilson(81, 263);
    assert!(
        (lo - 0.255_288_5).abs() < 1e-6 && (hi - 0.366_209_6).abs() < 1e-6,
        "{lo} {hi}"
    );
    assert_eq!(wilson(0, 0), [0.0, 1.0]);
    // Always contains the estimate, always within [0, 1].
    for n in 1..60u64 {
        for k in 0..=n {
            let [lo, hi] = wilson(k, n);
            let p = k as f64 / n as f64;
            assert!(0.0 <= lo && lo <= p + 1e-12 && p <= hi + 1e-12 && hi <= 1.0);
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let p = gravimeter(8.0);
    let opts = |threads| CampaignOptions {
        runs: 6,
        seed: 42,
        threads,
        faults: vec![0.1, 1.0],
        disturbances: vec![0.1, 1.0],
        fault_free_runs: 2,
        tuning_runs: 2,
    };
    let a = evaluate(&p, &opts(1), &|_, _| {}).unwrap();
    let b = evaluate(&p, &opts(3), &|_, _| {}).unwrap();
    // Compared as text: NaN fields (no latency measured) compare unequal as numbers.
    assert_eq!(format!("{:?}", a.cells), format!("{:?}", b.cells));
    assert_eq!(a.cells.len(), 2 * 2 * p.banks.len());
    let c = evaluate(&p, &CampaignOptions { seed: 43, ..opts(2) }, &|_, _| {}).unwrap();
    assert_ne!(
        format!("{:?}", a.cells),
        format!("{:?}", c.cells),
        "the seed matters"
    );
}

#[test]
fn planted_cases_give_the_known_answer() {
    // A threshold no residual can meet: every decision is undetermined.
    let mut p = gravimeter(5.0);
    p.banks.retain(|b| b.name == "luenberger");
    if let Decision::Luenberger(d) = &mut p.banks[0].decision {
        d.rule = LuenbergerRule::Threshold {
            threshold: 1e-12,
            undetermined: Undetermined::Error,
        };
    }
    let opts = CampaignOptions {
        runs: 4,
        seed: 1,
        threads: 2,
        faults: vec![0.5],
        disturbances: vec![1.0],
        fault_free_runs: 1,
        tuning_runs: 1,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let c = &r.cells[0];
    assert_eq!(
        c.errors, c.decisions,
        "undetermined counted as errors: p = 1 exactly"
    );
    assert_eq!(c.undetermined, c.decisions);
    assert_eq!(c.p_error, 1.0);
    // The same, skipped: nothing is counted.
    if let Decision::Luenberger(d) = &mut p.banks[0].decision {
        d.rule = LuenbergerRule::Threshold {
            threshold: 1e-12,
            undetermined: Undetermined::Skip,
        };
    }
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    assert_eq!(r.cells[0].decisions, 0);
    assert!(r.cells[0].p_error.is_nan());
    // A huge fault with almost no disturbance is told apart almost always by the Luenberger bank.
    let p = gravimeter(20.0);
    let opts = CampaignOptions {
        runs: 6,
        seed: 1,
        threads: 2,
        faults: vec![1.0],
        disturbances: vec![0.1],
        fault_free_runs: 3,
        tuning_runs: 2,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let lue = r.cells.iter().find(|c| c.kind == "luenberger").unwrap();
    assert!(lue.p_error < 0.15, "{lue:?}");
    assert!(lue.ci95[0] <= lue.p_error && lue.p_error <= lue.ci95[1]);
    // Latency and false alarms are measured: switches after the guard are seen and mostly detected,
    // within the run; in fault-free runs every decision instant is counted.
    for c in &r.cells {
        let l = &c.latency;
        assert!(l.switches > 0 && l.detected <= l.switches, "{c:?}");
        if l.detected > 0 {
            assert!(l.mean > 0.0 && l.mean < 20.0 && l.median <= l.p90, "{c:?}");
        }
        assert_eq!(c.fault_free.runs, 3);
        assert!(c.fault_free.decisions > 0);
        assert!(c.fault_free.false_alarms + c.fault_free.undetermined <= c.fault_free.decisions);
    }
    // The Kalman bank with the harmonics model and tracks is near-perfect on a huge fault; its
    // tuned switch penalty comes from the grid.
    let kt = r.cells.iter().find(|c| c.bank == "kalman-tracks").unwrap();
    assert!(kt.p_error < 0.1, "{kt:?}");
    assert!(kt.latency.detected * 10 >= kt.latency.switches * 9, "{kt:?}");
    assert!([2.0, 4.0, 7.0, 10.0, 14.0].contains(&kt.tuned.unwrap()), "{kt:?}");
    assert!(lue.tuned.is_none());
}

#[test]
fn fault_free_runs_have_no_switch_and_the_nominal_bank_is_quiet() {
    let mut p = gravimeter(10.0);
    p.banks.retain(|b| b.name == "luenberger");
    let opts = CampaignOptions {
        runs: 2,
        seed: 5,
        threads: 2,
        faults: vec![1.0],
        disturbances: vec![0.1],
        fault_free_runs: 4,
        tuning_runs: 1,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let c = &r.cells[0];
    // 100 % fault, 10 % disturbance: the nominal observer's residual is clearly the smallest.
    assert_eq!(c.fault_free.false_alarms, 0, "{c:?}");
    assert_eq!(r.timing.tuning_runs, 0, "nothing to tune");
}

#[test]
fn bad_grids_are_errors() {
    let p = gravimeter(5.0);
    for (faults, dist) in [
        (vec![0.0], vec![1.0]),
        (vec![f64::NAN], vec![1.0]),
        (vec![0.1], vec![-1.0]),
    ] {
        let opts = CampaignOptions {
            runs: 1,
            seed: 1,
            threads: 1,
            faults,
            disturbances: dist,
            ..CampaignOptions::default()
        };
        assert!(evaluate(&p, &opts, &|_, _| {}).is_err());
    }
}

#[test]
fn csv_quotes_a_bank_name_with_a_comma_a_quote_and_a_line_break() {
    let mut p = gravimeter(3.0);
    p.banks.retain(|b| b.name == "interval" || b.name == "luenberger");
    let odd = "odd, \"quoted\"\nbank";
    p.banks[1].name = odd.to_string();
    let opts = CampaignOptions {
        runs: 1,
        seed: 5,
        threads: 1,
        faults: vec![1.0],
        disturbances: vec![0.1],
        fault_free_runs: 1,
        tuning_runs: 0,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let text = dyndiag_campaign::to_csv(&r);
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header = rd.headers().unwrap().clone();
    assert_eq!(header.get(0), Some("bank"));
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), r.cells.len());
    for (row, c) in rows.iter().zip(&r.cells) {
        assert_eq!(row.len(), header.len(), "{row:?}");
        assert_eq!(row.get(0), Some(c.bank.as_str()));
    }
    assert!(rows.iter().any(|row| row.get(0) == Some(odd)), "{text}");
}

#[test]
fn csv_rows_match_the_cells_and_the_pivot_helpers_find_them() {
    let p = gravimeter(6.0);
    let opts = CampaignOptions {
        runs: 3,
        seed: 5,
        threads: 2,
        faults: vec![0.5, 1.0],
        disturbances: vec![0.1, 1.0],
        fault_free_runs: 2,
        tuning_runs: 0,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let text = dyndiag_campaign::to_csv(&r);
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), r.cells.len());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (row, c) in rows.iter().zip(&r.cells) {
        assert_eq!(row.len(), header.len(), "{row:?}");
        assert_eq!(row[col("bank")], c.bank);
        let num = |name: &str| row[col(name)].parse::<f64>().ok();
        assert!((num("p_error").unwrap() - c.p_error).abs() < 1e-6);
        assert_eq!(num("switches"), Some(c.latency.switches as f64));
        assert_eq!(num("false_alarms"), Some(c.fault_free.false_alarms as f64));
        // Latency is empty exactly when no switch was detected.
        assert_eq!(num("latency_mean").is_some(), c.latency.detected > 0, "{row:?}");
        if let Some(m) = num("latency_mean") {
            assert!((m - c.latency.mean).abs() < 1e-6);
        }
    }
    // The pivot helpers: every bank, every grid point, every cell found.
    let banks = r.banks();
    assert_eq!(banks.len(), p.banks.len());
    for (b, want) in banks.iter().zip(&p.banks) {
        assert_eq!(*b, want.name);
    }
    assert_eq!(r.grid(), vec![(0.5, 0.1), (0.5, 1.0), (1.0, 0.1), (1.0, 1.0)]);
    for b in &banks {
        for &(f, d) in &r.grid() {
            let c = r.cell(b, f, d).unwrap();
            assert!(c.bank == *b && c.fault == f && c.disturbance == d);
        }
    }
    assert!(r.cell("no such bank", 0.5, 0.1).is_none());
}
