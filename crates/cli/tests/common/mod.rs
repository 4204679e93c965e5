//! Helpers shared by the command-line tests: the output of a run of the binary, the columns of a
//! CSV file, the agreement of decision columns, the tallies `simulate` prints.

#![allow(dead_code)]

use std::path::Path;
use std::process::Output;

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

pub fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", text(&o.stderr));
    text(&o.stdout)
}

pub fn columns(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// `BANK.decision` columns of `sim` and `rep` agree row by row, and so do the times.
pub fn same_decisions(sim: &Path, rep: &Path, what: &str) {
    let (hs, rs) = columns(sim);
    let (hr, rr) = columns(rep);
    assert_eq!(rs.len(), rr.len(), "{what}: rows");
    assert_eq!(hr[0], "t");
    assert!(hr.len() > 1);
    for (j, name) in hr.iter().enumerate() {
        let i = hs
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name}"));
        for (k, (a, b)) in rs.iter().zip(&rr).enumerate() {
            assert_eq!(a[i], b[j], "{what}: column {name}, row {k}");
        }
    }
}

/// The wrong-decision tallies `simulate` prints, bank by bank.
pub fn tallies(stdout: &str) -> Vec<(String, String)> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("bank "))
        .map(|l| {
            let name = l.split_whitespace().next().unwrap().to_string();
            let wrong = l
                .split("wrong ")
                .nth(1)
                .unwrap()
                .split_whitespace()
                .next()
                .unwrap();
            (name, wrong.to_string())
        })
        .collect()
}
