//! The input kinds beyond one sine: ramp, PRBS, a sum of terms, and a signal recorded in a CSV file —
//! their values, their errors (key, line, and for a CSV file its own line), and the CSV reader under
//! generated and arbitrary text.

mod common;

use std::collections::HashSet;

use common::{assert_error, edit, errors, plant};
use dyndiag_plant::recorded::{MAX_PRBS_ORDER, MIN_PRBS_ORDER};
use dyndiag_plant::{InputSignal, Interpolation, MSequence, Plant, Recording};
use proptest::prelude::*;

/// The example's `[input]` body, to be replaced.
const SINE: &str = "kind = \"sine\"\namplitude = 0.5     # V\nfrequency = 0.1     # Hz";

fn with_input(body: &str) -> String {
    edit(SINE, body)
}

// ---------------------------------------------------------------------------------------------------------
// PRBS

/// Every register length gives an m-sequence: over one period every non-zero window of `order` bits
/// appears exactly once (cyclically), which is the definition, checked from the output bits alone; and
/// 2^(order−1) of the bits are ones.
#[test]
fn every_order_gives_a_maximal_length_sequence() {
    for order in MIN_PRBS_ORDER..=MAX_PRBS_ORDER {
        let s = MSequence::new(order, 0).unwrap();
        let period = s.period();
        assert_eq!(period, (1u64 << order) - 1);
        let ones = (0..period).filter(|&i| s.bit(i)).count() as u64;
        assert_eq!(
            ones,
            1 << (order - 1),
            "order {order}: the balance of an m-sequence"
        );
        if order <= 16 {
            let mut seen = HashSet::new();
            for i in 0..period {
                let w = (0..order as u64).fold(0u32, |w, j| w << 1 | s.bit(i + j) as u32);
                assert_ne!(w, 0, "order {order}: a zero window at {i}");
                assert!(seen.insert(w), "order {order}: window {w:b} twice (at {i})");
            }
            assert_eq!(seen.len() as u64, period);
        }
    }
    assert!(MSequence::new(MIN_PRBS_ORDER - 1, 0).is_none());
    assert!(MSequence::new(MAX_PRBS_ORDER + 1, 0).is_none());
}

/// Another seed starts the register elsewhere: the same sequence rotated.
#[test]
fn the_seed_rotates_the_sequence() {
    let order = 9;
    let a = MSequence::new(order, 0).unwrap();
    let p = a.period();
    for seed in [1u64, 7, 300, 1 << 40] {
        let b = MSequence::new(order, seed).unwrap();
        let shift = (0..p).find(|&r| (0..p).all(|i| a.bit(i + r) == b.bit(i)));
        assert!(shift.is_some(), "seed {seed} is not a rotation");
        if seed % p != 0 {
            assert_ne!(shift, Some(0), "seed {seed} gave the seed-0 sequence");
        }
    }
}

#[test]
fn prbs_holds_each_bit_for_its_time() {
    let text = with_input(
        "kind = \"prbs\"\namplitude = 0.3\nbit_time = 0.05\norder = 7\nseed = 5\nstart = 1.0\noffset = 0.1",
    );
    let p = plant(&text);
    let InputSignal::Prbs { ref sequence, .. } = p.inputs[0] else {
        panic!("{:?}", p.inputs[0])
    };
    assert_eq!(sequence, &MSequence::new(7, 5).unwrap());
    let h = p.simulation.sample_time;
    assert_eq!(p.inputs[0].value(0.5), 0.1, "before the start: the offset");
    for k in 100..6001usize {
        let t = k as f64 * h;
        let bit = (k - 100) / 5; // 0.05 s = 5 samples of 0.01 s
        let want = if sequence.bit(bit as u64) { 0.4 } else { 0.1 - 0.3 };
        assert_eq!(p.inputs[0].value(t), want, "sample {k}, bit {bit}");
    }
    // defaults: order 11, seed 1, start 0, offset 0
    let p = plant(&with_input("kind = \"prbs\"\namplitude = 1\nbit_time = 0.01"));
    assert_eq!(
        p.inputs[0],
        InputSignal::Prbs {
            amplitude: 1.0,
            bit_time: 0.01,
            start: 0.0,
            offset: 0.0,
            sequence: MSequence::new(11, 1).unwrap(),
            seed: 1,
        }
    );
}

#[test]
fn prbs_errors() {
    assert_error(
        &with_input("kind = \"prbs\"\namplitude = 1\nbit_time = 0.001"),
        "input.bit_time",
        "bit_time = 0.001",
        "shorter than the sample time",
    );
    assert_error(
        &with_input("kind = \"prbs\"\namplitude = 1\nbit_time = 0.1\norder = 21"),
        "input.order",
        "order = 21",
        "whole number from 2 to 20",
    );
    assert_error(
        &with_input("kind = \"prbs\"\namplitude = 1\nbit_time = 0.1\nseed = 1.5"),
        "input.seed",
        "seed = 1.5",
        "whole number",
    );
    assert_error(
        &with_input("kind = \"prbs\"\namplitude = -1\nbit_time = 0.1"),
        "input.amplitude",
        "amplitude = -1",
        "must not be negative",
    );
    assert_error(
        &with_input("kind = \"prbs\"\namplitude = 1\nbit_time = 0.1\nfrequency = 2"),
        "input.frequency",
        "frequency = 2",
        "for kind = \"prbs\"",
    );
}

// ---------------------------------------------------------------------------------------------------------
// Ramp and sum

#[test]
fn ramp_and_sum() {
    let p = plant(&with_input(
        "kind = \"ramp\"\nslope = -0.02\nstart = 2\noffset = 0.5",
    ));
    assert_eq!(p.inputs[0].value(1.0), 0.5);
    assert_eq!(p.inputs[0].value(2.0), 0.5);
    assert_eq!(p.inputs[0].value(12.0), 0.5 - 0.02 * 10.0);
    assert_error(
        &with_input("kind = \"ramp\"\nslope = 1\nstart = -1"),
        "input.start",
        "start = -1",
        "cannot start before 0",
    );

    let text = with_input(
        "kind = \"sum\"\n\n[[input.terms]]\nkind = \"sine\"\namplitude = 0.5\nfrequency = 0.1\n\n\
         [[input.terms]]\nkind = \"sine\"\namplitude = 0.2\nfrequency = 0.37\nphase = 1.0\n\n\
         [[input.terms]]\nkind = \"step\"\namplitude = 0.1\nstart = 20",
    );
    let p = plant(&text);
    let InputSignal::Sum(ref terms) = p.inputs[0] else {
        panic!("{:?}", p.inputs[0])
    };
    assert_eq!(terms.len(), 3);
    for t in [0.0, 3.3, 19.99, 20.0, 45.5] {
        let want = 0.5 * (std::f64::consts::TAU * 0.1 * t).sin()
            + 0.2 * (std::f64::consts::TAU * 0.37 * t + 1.0).sin()
            + if t >= 20.0 { 0.1 } else { 0.0 };
        assert!((p.inputs[0].value(t) - want).abs() < 1e-15, "t = {t}");
    }
}

#[test]
fn sum_errors_name_the_term() {
    let text = with_input(
        "kind = \"sum\"\n\n[[input.terms]]\nkind = \"sine\"\namplitude = 0.5\nfrequency = 0.1\n\n\
         [[input.terms]]\nkind = \"sine\"\namplitude = 0.2\nfrequency = 80",
    );
    assert_error(&text, "input.terms[1].frequency", "frequency = 80", "Nyquist");
    let text = with_input("kind = \"sum\"\n\n[[input.terms]]\nkind = \"sum\"\nterms = []");
    let d = errors(&text);
    assert!(
        d.iter()
            .any(|e| e.key == "input.terms[0].kind" && e.message.contains("unknown input kind \"sum\"")),
        "{d}"
    );
    assert_error(
        &with_input("kind = \"sum\"\nterms = []"),
        "input.terms",
        "[input]",
        "at least one term",
    );
    assert_error(
        &with_input("kind = \"sum\""),
        "input.terms",
        "[input]",
        "missing key `terms`",
    );
}

// ---------------------------------------------------------------------------------------------------------
// Recorded (CSV)

fn recording(text: &str, interpolation: Interpolation) -> Result<Recording, (u64, String)> {
    Recording::from_csv("u.csv", text, "t", "u", interpolation).map_err(|e| (e.line, e.message))
}

#[test]
fn csv_hold_and_linear() {
    let text = "t,u,other\n0,1.0,x\n1,3.0,y\n\n3,-1.0,z\n";
    let hold = recording(text, Interpolation::Hold).unwrap();
    let lin = recording(text, Interpolation::Linear).unwrap();
    assert_eq!(hold.times(), &[0.0, 1.0, 3.0]);
    let cases = [
        (-1.0, 1.0, 1.0),
        (0.0, 1.0, 1.0),
        (0.5, 1.0, 2.0),
        (1.0, 3.0, 3.0),
        (2.0, 3.0, 1.0),
        (3.0, -1.0, -1.0),
        (9.0, -1.0, -1.0),
    ];
    for (t, h, l) in cases {
        assert_eq!(hold.value(t), h, "hold at {t}");
        assert_eq!(lin.value(t), l, "linear at {t}");
    }
    // quoted fields (a quote opens the field), spaces around unquoted ones, columns in another order
    let r = Recording::from_csv(
        "u.csv",
        "\"u\",time \n\"2.5\", 0\n 4 ,1\n",
        "time",
        "u",
        Interpolation::Hold,
    )
    .unwrap();
    assert_eq!(r.values(), &[2.5, 4.0]);
}

#[test]
fn csv_errors_name_the_line_and_column() {
    let e = recording("t,u\n0,1\n1,abc\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 3);
    assert!(
        e.1.contains("column `u`: `abc` is not a finite number"),
        "{}",
        e.1
    );
    let e = recording("t,u\n0,1\n2,1\n1,1\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 4);
    assert!(e.1.contains("the time 1 is not after 2 (line 3)"), "{}", e.1);
    let e = recording("t,u\n0,1\n0,2\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 3);
    let e = recording("t,v\n0,1\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 1);
    assert!(
        e.1.contains("no column `u`") && e.1.contains("`t`, `v`"),
        "{}",
        e.1
    );
    let e = recording("t,u\n", Interpolation::Hold).unwrap_err();
    assert!(e.1.contains("no rows"), "{}", e.1);
    let e = recording("t,u\n0,1\n1,2,3\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 3, "{}", e.1);
    let e = recording("t,u\n0,inf\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 2);
    let e = recording("", Interpolation::Hold).unwrap_err();
    assert!(e.1.contains("header") || e.1.contains("no column"), "{}", e.1);
}

/// Lines are counted as an editor counts them, whatever the line endings, blank lines and lines of
/// spaces included (which are skipped).
#[test]
fn csv_lines_are_the_editor_s() {
    let cases: [(&str, u64); 6] = [
        ("t,u\r\n0,1\r\n1,2\r\n2,x\r\n", 4),
        ("t,u\n0,1\n\n2,x\n", 4),
        ("t,u\n0,1\n   \n\n3,x\n", 5),
        ("t,u\r0,1\r1,x\r", 3),
        ("\n\nt,u\n0,x\n", 4),
        ("t,u\r\n0,1\r\n\r\n2,3,4\r\n", 4),
    ];
    for (text, line) in cases {
        let e = recording(text, Interpolation::Hold).unwrap_err();
        assert_eq!(e.0, line, "{text:?}: {}", e.1);
    }
    let r = recording("t,u\r\n0,1\r\n  \r\n1,2\r\n", Interpolation::Hold).unwrap();
    assert_eq!(r.values(), &[1.0, 2.0]);
    let e = recording("\nt,v\n0,1\n", Interpolation::Hold).unwrap_err();
    assert_eq!(e.0, 2, "the header's own line: {}", e.1);
}

/// Rows at decimal times are found at the sample instants k·h that round just below them.
#[test]
fn held_rows_are_found_at_sample_instants() {
    for h in [0.03, 0.06, 0.09, 0.15, 0.3, 0.01, 0.1] {
        let rows: String = (0..200)
            .map(|k| format!("{},{k}\n", round(k as f64 * h)))
            .collect();
        let r = recording(&format!("t,u\n{rows}"), Interpolation::Hold).unwrap();
        let lin = recording(&format!("t,u\n{rows}"), Interpolation::Linear).unwrap();
        for k in 0..200usize {
            let t = k as f64 * h;
            assert_eq!(r.value(t), k as f64, "h = {h}, sample {k} (t = {t:?})");
            assert!((lin.value(t) - k as f64).abs() < 1e-9, "h = {h}, sample {k}");
        }
    }
}

/// The decimal a person writes for t: twelve significant digits.
fn round(t: f64) -> String {
    let s = format!("{t:.12}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A temporary folder holding a plant file and its CSV file.
struct Dir(std::path::PathBuf);

impl Dir {
    fn new(name: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("dyndiag-inputs-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
    fn write(&self, name: &str, text: &str) -> std::path::PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const CSV_INPUT: &str = "kind = \"csv\"\nfile = \"u.csv\"\ncolumn = \"u\"";

/// The CSV file is read relative to the plant file, whatever the working directory; its errors carry
/// the CSV file's path and line, at the plant file's `file` key.
#[test]
fn csv_input_read_beside_the_plant_file() {
    let dir = Dir::new("beside");
    let rows: String = (0..=600)
        .map(|k| format!("{},{}\n", k as f64 * 0.1, k % 7))
        .collect();
    dir.write("u.csv", &format!("t,u\n{rows}"));
    let path = dir.write("p.toml", &with_input(CSV_INPUT));
    let p = Plant::load(&path).unwrap_or_else(|d| panic!("{d}"));
    let InputSignal::Recorded(ref r) = p.inputs[0] else {
        panic!("{:?}", p.inputs[0])
    };
    assert_eq!(r.times().len(), 601);
    assert_eq!(r.interpolation, Interpolation::Hold);
    assert_eq!(p.inputs[0].value(0.25), 2.0);
    assert_eq!(p.inputs[0].value(60.0), (600 % 7) as f64);

    // too short for the run
    dir.write("u.csv", "t,u\n0,1\n30,2\n");
    let d = Plant::load(&path).unwrap_err();
    let e = d
        .iter()
        .find(|e| e.key == "input.file")
        .unwrap_or_else(|| panic!("{d}"));
    assert!(
        e.message.contains("covers 0 s to 30 s") && e.message.contains("0 s to 60 s"),
        "{e}"
    );
    // a bad row: the CSV's own path and line
    dir.write("u.csv", "t,u\n0,1\n30,x\n60,2\n");
    let d = Plant::load(&path).unwrap_err();
    let e = d
        .iter()
        .find(|e| e.key == "input.file")
        .unwrap_or_else(|| panic!("{d}"));
    assert!(
        e.message
            .contains(&format!("{}:3: column `u`", dir.0.join("u.csv").display())),
        "{e}"
    );
    assert_eq!(
        e.location.as_ref().unwrap().line,
        common::line_of(&with_input(CSV_INPUT), "file = \"u.csv\"")
    );
    // missing file
    std::fs::remove_file(dir.0.join("u.csv")).unwrap();
    let d = Plant::load(&path).unwrap_err();
    assert!(
        d.iter()
            .any(|e| e.key == "input.file" && e.message.contains("cannot read")),
        "{d}"
    );
    // the column is required, the interpolation one of two
    assert_error(
        &with_input("kind = \"csv\"\nfile = \"u.csv\""),
        "input.column",
        "[input]",
        "missing key `column`",
    );
    assert_error(
        &with_input("kind = \"csv\"\nfile = \"u.csv\"\ncolumn = \"u\"\ninterpolation = \"cubic\""),
        "input.interpolation",
        "interpolation = \"cubic\"",
        "\"hold\", \"linear\"",
    );
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6f64..1e6,
        (-300i32..300).prop_map(|e| 10f64.powi(e)),
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(f64::MAX),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Rows written with Rust's shortest round-trip formatting read back to the same bits, and the
    /// held value at each row's instant is that row's value.
    #[test]
    fn csv_round_trip(steps in proptest::collection::vec(1e-6f64..10.0, 1..60),
                      values in proptest::collection::vec(finite(), 60),
                      quote in any::<bool>()) {
        let mut t = -1.0;
        let mut text = String::from("t,u\n");
        let mut times = Vec::new();
        for (dt, v) in steps.iter().zip(&values) {
            t += dt;
            times.push(t);
            if quote {
                text.push_str(&format!("\"{t:?}\",\"{v:?}\"\n"));
            } else {
                text.push_str(&format!("{t:?},{v:?}\n"));
            }
        }
        let r = Recording::from_csv("u.csv", &text, "t", "u", Interpolation::Hold).unwrap();
        prop_assert_eq!(r.times(), &times[..]);
        prop_assert_eq!(r.values(), &values[..times.len()]);
        for (t, v) in times.iter().zip(&values) {
            prop_assert_eq!(r.value(*t).to_bits(), v.to_bits());
        }
    }

    /// Arbitrary text is read or refused with a line within the text; never a panic.
    #[test]
    fn arbitrary_csv_never_panics(text in any::<String>()) {
        for interpolation in [Interpolation::Hold, Interpolation::Linear] {
            match Recording::from_csv("u.csv", &text, "t", "u", interpolation) {
                Ok(r) => {
                    prop_assert!(!r.times().is_empty());
                    prop_assert!(r.times().windows(2).all(|w| w[0] < w[1]));
                    let _ = r.value(0.5);
                }
                Err(e) => {
                    // lines end at `\n`, `\r\n` or a lone `\r`
                    let breaks = text.matches('\n').count() + text.replace("\r\n", "").matches('\r').count();
                    prop_assert!(e.line as usize <= breaks + 1, "{:?}", e)
                }
            }
        }
    }

    /// Text over the CSV's alphabet (digits, separators, quotes, newlines) — closer to real files.
    #[test]
    fn csv_alphabet_never_panics(body in "[0-9tu.,e\"\n -]{0,80}") {
        let text = format!("t,u\n{body}");
        if let Ok(r) = Recording::from_csv("u.csv", &text, "t", "u", Interpolation::Linear) {
            for x in [-1.0, 0.0, 0.3, 1e9] {
                prop_assert!(r.value(x).is_finite());
            }
        }
    }

    /// Any combination of the new kinds' keys is read or refused, never a panic.
    #[test]
    fn input_tables_never_panic(kind in prop_oneof![Just("ramp"), Just("prbs"), Just("sum"), Just("csv")],
                                keys in proptest::collection::vec((0usize..12, -3.0f64..30.0), 0..6)) {
        const NAMES: [&str; 12] = ["slope", "start", "offset", "amplitude", "bit_time", "order", "seed",
                                   "file", "column", "interpolation", "terms", "frequency"];
        let mut body = format!("kind = \"{kind}\"\n");
        let mut used = HashSet::new();
        for (k, x) in keys {
            if used.insert(k) {
                body.push_str(&format!("{} = {x}\n", NAMES[k]));
            }
        }
        let _ = Plant::from_toml("test.toml", &with_input(body.trim_end()));
    }
}

/// The `[input]` example of docs/plant-format.md reads, in place of the example's sine.
#[test]
fn the_documented_sum_reads() {
    let doc = include_str!("../../../docs/plant-format.md");
    let at = doc
        .find("For example, the example's sine with")
        .expect("the example paragraph");
    let block = &doc[at..];
    let start = block.find("```toml\n").unwrap() + "```toml\n".len();
    let snippet = &block[start..start + block[start..].find("```").unwrap()];
    let text = common::EXAMPLE.replacen(
        &format!("[input]\n# Control voltage: a fraction of a volt at a heave frequency (period 10 s). The platform's response is\n# about 0.025 rad (1.4 deg), so a 10 % change of Ke changes y by about 0.0025 rad.\n{SINE}\n"),
        snippet,
        1,
    );
    assert_ne!(text, common::EXAMPLE);
    let p = plant(&text);
    let InputSignal::Sum(terms) = &p.inputs[0] else {
        panic!("{:?}", p.inputs[0])
    };
    assert_eq!(terms.len(), 2);
    assert_eq!(terms[1].kind(), "prbs");
}
