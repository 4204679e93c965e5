//! A campaign cut into shards, each carried through JSON as `shard.json` carries it, and merged, gives
//! the results of the campaign run at once, bit for bit but the timing; parts that do not make one
//! campaign are refused, naming the part.

use dyndiag_campaign::campaign::Timing;
use dyndiag_campaign::{
    CampaignError, CampaignOptions, MergeError, Partial, PlantFile, Results, Shard, evaluate, evaluate_shard,
    merge,
};
use dyndiag_functional::batch::LANES;
use dyndiag_plant::Plant;

/// An example's plant and its file's identity.
fn example(name: &str) -> (Plant, PlantFile) {
    let file = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read(&file).unwrap();
    let plant = Plant::from_toml(&file, std::str::from_utf8(&text).unwrap()).unwrap();
    (plant, PlantFile::of(&file, &text))
}

/// The gravimeter's seven banks (three of them tuned) over 6 s runs.
fn gravimeter() -> (Plant, PlantFile) {
    let (mut p, f) = example("auv/gravimeter.toml");
    p.simulation.duration = 6.0;
    (p, f)
}

fn options(runs: usize, fault_free_runs: usize, tuning_runs: usize) -> CampaignOptions {
    CampaignOptions {
        runs,
        seed: 9,
        threads: 2,
        faults: vec![0.1, 1.0],
        disturbances: vec![0.5],
        fault_free_runs,
        tuning_runs,
    }
}

/// The results as `results.json` holds them, the timing (which depends on the machine) set aside.
fn json(mut r: Results) -> String {
    r.timing = Timing {
        threads: 0,
        seconds: 0.0,
        runs_per_second: 0.0,
        tuning_runs: 0,
    };
    serde_json::to_string_pretty(&r).unwrap()
}

/// Shards `0..n`, each written as JSON and read back (it must read back equal).
fn shards(plant: &Plant, file: &PlantFile, opts: &CampaignOptions, n: usize) -> Vec<Partial> {
    (0..n)
        .map(|i| {
            let p = evaluate_shard(plant, file, opts, Shard::new(i, n).unwrap(), &|_, _| {}).unwrap();
            let back: Partial = serde_json::from_str(&serde_json::to_string_pretty(&p).unwrap()).unwrap();
            assert_eq!(back, p, "shard {i}/{n} through JSON");
            back
        })
        .collect()
}

/// Merged shards of 1, 2, 3 and 5 give the single campaign's results, in shard order and shuffled.
fn merged_equal_single(plant: &Plant, file: &PlantFile, opts: &CampaignOptions, what: &str) {
    let single = json(evaluate(plant, opts, &|_, _| {}).unwrap());
    for n in [1, 2, 3, 5] {
        let mut parts = shards(plant, file, opts, n);
        assert_eq!(json(merge(&parts).unwrap()), single, "{what}: {n} shards");
        // Any order: reversed, and every other one first.
        parts.reverse();
        assert_eq!(
            json(merge(&parts).unwrap()),
            single,
            "{what}: {n} shards reversed"
        );
        let (even, odd): (Vec<_>, Vec<_>) = parts.into_iter().enumerate().partition(|(i, _)| i % 2 == 0);
        let shuffled: Vec<Partial> = odd.into_iter().chain(even).map(|(_, p)| p).collect();
        assert_eq!(
            json(merge(&shuffled).unwrap()),
            single,
            "{what}: {n} shards shuffled"
        );
    }
}

#[test]
fn gravimeter_shards_merge_to_the_single_campaign() {
    let (p, f) = gravimeter();
    // Runs not a multiple of the lanes nor of the block, so that shards cut blocks; tuned banks.
    let opts = options(2 * LANES + 3, LANES + 1, 3);
    merged_equal_single(&p, &f, &opts, "gravimeter");
}

#[test]
fn dc_motor_shards_merge_to_the_single_campaign() {
    for name in ["dc-motor/motor.toml", "dc-motor/motor2.toml"] {
        let (p, f) = example(name);
        let opts = CampaignOptions {
            faults: vec![0.1, 0.5, 1.0],
            disturbances: vec![0.1, 1.0],
            ..options(5, 2, 2)
        };
        merged_equal_single(&p, &f, &opts, name);
    }
}

#[test]
fn shards_beyond_the_runs_have_none_and_still_merge() {
    // One cell and one run per fault hypothesis (three in each file). motor.toml without fault-free
    // runs: three items for five shards; motor2.toml with one: four items for seven shards.
    for (name, fault_free, n, empty) in [
        ("dc-motor/motor.toml", 0, 5, 2),
        ("dc-motor/motor2.toml", 1, 7, 3),
    ] {
        let (p, f) = example(name);
        let opts = CampaignOptions {
            faults: vec![0.5],
            disturbances: vec![0.5],
            ..options(1, fault_free, 2)
        };
        let parts = shards(&p, &f, &opts, n);
        let none: Vec<&Partial> = parts.iter().filter(|s| s.items.is_empty()).collect();
        assert_eq!(none.len(), empty, "{name}");
        for s in &none {
            // Nothing counted, but every cell and bank is there, with the tuned values.
            for cell in &s.cells {
                for b in &cell.banks {
                    assert_eq!(b.fault.decisions + b.fault_free.decisions, 0);
                    assert!(b.runs.is_empty());
                }
            }
            assert_eq!(s.cells[0].banks.len(), p.banks.len());
        }
        let single = json(evaluate(&p, &opts, &|_, _| {}).unwrap());
        assert_eq!(json(merge(&parts).unwrap()), single, "{name}");
    }
}

#[test]
fn the_slices_cut_the_items_into_consecutive_ranges_of_nearly_equal_length() {
    for total in [0, 1, 2, 7, 10, 31, 1000] {
        for count in [1, 2, 3, 5, 10, 64] {
            let ranges: Vec<_> = (0..count)
                .map(|i| Shard::new(i, count).unwrap().items(total))
                .collect();
            assert_eq!(ranges[0].start, 0);
            assert_eq!(ranges[count - 1].end, total);
            for w in ranges.windows(2) {
                assert_eq!(w[0].end, w[1].start, "{total} items, {count} shards");
            }
            let lens: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
            let (lo, hi) = (lens.iter().min().unwrap(), lens.iter().max().unwrap());
            assert!(hi - lo <= 1, "{total} items, {count} shards: {lens:?}");
        }
    }
    // No overflow at the extremes.
    let s = Shard::new(usize::MAX - 2, usize::MAX).unwrap();
    assert_eq!(s.items(usize::MAX), usize::MAX - 2..usize::MAX - 1);
}

#[test]
fn shards_are_written_i_slash_n() {
    assert_eq!("3/10".parse::<Shard>(), Ok(Shard { index: 3, count: 10 }));
    assert_eq!(Shard { index: 3, count: 10 }.to_string(), "3/10");
    for bad in ["10/10", "0/0", "3", "-1/4", "a/4", "1/b", ""] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
    let (p, f) = example("dc-motor/motor.toml");
    let e = evaluate_shard(
        &p,
        &f,
        &options(1, 0, 0),
        Shard { index: 2, count: 2 },
        &|_, _| {},
    )
    .unwrap_err();
    assert!(
        matches!(&e, CampaignError::BadOption { option: "shard", value, .. } if value == "2/2"),
        "{e}"
    );
}

#[test]
fn parts_of_other_campaigns_or_missing_or_repeated_shards_are_refused() {
    let (p, f) = example("dc-motor/motor.toml");
    let opts = options(3, 1, 0);
    let parts = shards(&p, &f, &opts, 3);
    assert_eq!(merge(&[]), Err(MergeError::Empty));
    // A shard missing.
    let e = merge(&[parts[0].clone(), parts[2].clone()]).unwrap_err();
    assert_eq!(
        e,
        MergeError::Missing {
            missing: vec![1],
            count: 1,
            of: 3
        }
    );
    assert_eq!(
        e.to_string(),
        "shard 1/3 missing: 3 shards make the campaign, 2 given"
    );
    // A shard twice (the count of parts is right, one shard missing).
    let e = merge(&[parts[0].clone(), parts[1].clone(), parts[1].clone()]).unwrap_err();
    assert_eq!(
        e,
        MergeError::Duplicate {
            first: 1,
            part: 2,
            shard: Shard { index: 1, count: 3 }
        }
    );
    let named = e.describe(&|i| format!("dir{i}/shard.json"));
    assert!(
        named.contains("dir2/shard.json") && named.contains("dir1/shard.json"),
        "{named}"
    );
    // A shard of another seed.
    let other = evaluate_shard(
        &p,
        &f,
        &CampaignOptions {
            seed: 10,
            ..opts.clone()
        },
        Shard::new(1, 3).unwrap(),
        &|_, _| {},
    )
    .unwrap();
    let e = merge(&[parts[0].clone(), other, parts[2].clone()]).unwrap_err();
    assert!(
        matches!(&e, MergeError::Mismatch { part: 1, what, expected, found } if what == "seed" && expected == "9" && found == "10"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("part 1: not a shard of the same campaign as part 0: seed 10")
    );
    // Of another plant file (its text differs: its hash), of another shard count, of other runs.
    let mut moved = parts[1].clone();
    moved.plant_file = PlantFile::of("motor.toml", b"another text");
    let e = merge(&[parts[0].clone(), moved, parts[2].clone()]).unwrap_err();
    assert!(
        matches!(&e, MergeError::Mismatch { part: 1, what, .. } if what == "the plant file"),
        "{e:?}"
    );
    let halves = shards(&p, &f, &opts, 2);
    let e = merge(&[parts[0].clone(), halves[1].clone(), parts[2].clone()]).unwrap_err();
    assert!(
        matches!(&e, MergeError::Mismatch { part: 1, what, .. } if what == "shard count"),
        "{e:?}"
    );
    let more = evaluate_shard(
        &p,
        &f,
        &CampaignOptions {
            runs: 4,
            ..opts.clone()
        },
        Shard::new(2, 3).unwrap(),
        &|_, _| {},
    )
    .unwrap();
    let e = merge(&[parts[0].clone(), parts[1].clone(), more]).unwrap_err();
    assert!(
        matches!(&e, MergeError::Mismatch { part: 2, what, .. } if what == "runs"),
        "{e:?}"
    );
    // The same file at another path merges: the path is not the plant's identity.
    let mut elsewhere = parts[1].clone();
    elsewhere.plant_file.path = "/elsewhere/motor.toml".into();
    assert!(merge(&[parts[0].clone(), elsewhere, parts[2].clone()]).is_ok());
}

#[test]
fn damaged_parts_are_refused() {
    let (p, f) = gravimeter();
    let opts = options(3, 1, 2);
    let parts = shards(&p, &f, &opts, 2);
    let with = |part: Partial| merge(&[parts[0].clone(), part]).unwrap_err();
    // Not a partial.
    let mut x = parts[1].clone();
    x.format = "dyndiag.evaluation.v2".into();
    assert!(matches!(with(x), MergeError::Format { part: 1, .. }));
    // A slice other than the rule's.
    let mut x = parts[1].clone();
    x.items.first -= 1;
    assert!(matches!(with(x), MergeError::Inconsistent { part: 1, .. }));
    // A run missing from a cell.
    let mut x = parts[1].clone();
    let cell = x.cells.iter_mut().find(|c| !c.banks[0].runs.is_empty()).unwrap();
    cell.banks[0].runs.pop();
    assert!(matches!(with(x), MergeError::Inconsistent { part: 1, .. }));
    // Another tuned value.
    let mut x = parts[1].clone();
    let tuned = x.cells[0].banks.iter_mut().find(|b| b.tuned.is_some()).unwrap();
    tuned.tuned = tuned.tuned.map(|v| v * 2.0);
    let e = with(x);
    assert!(
        matches!(&e, MergeError::Mismatch { part: 1, what, .. } if what.starts_with("the tuned value of bank")),
        "{e:?}"
    );
    // Not a shard at all.
    let mut x = parts[1].clone();
    x.shard.index = 2;
    assert!(matches!(with(x), MergeError::BadShard { part: 1, .. }));
}

#[test]
fn the_merged_timing_adds_the_shards_times() {
    let (p, f) = example("dc-motor/motor.toml");
    let opts = options(4, 1, 2);
    let parts = shards(&p, &f, &opts, 3);
    let r = merge(&parts).unwrap();
    let sum: f64 = parts.iter().map(|s| s.timing.seconds).sum();
    assert_eq!(r.timing.seconds, sum);
    assert_eq!(
        r.timing.tuning_runs,
        parts.iter().map(|s| s.timing.tuning_runs).sum::<usize>()
    );
    assert_eq!(
        r.timing.threads,
        parts.iter().map(|s| s.timing.threads).max().unwrap()
    );
    // The plant file's path is shard 0's, whatever the order.
    let mut rev = parts.clone();
    rev.reverse();
    assert_eq!(json(merge(&rev).unwrap()), json(r));
}
