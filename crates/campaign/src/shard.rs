//! Campaigns on several machines: a campaign's evaluated runs cut into N slices ([`Shard`]), each run
//! by [`evaluate_shard`](crate::evaluate_shard) into a [`Partial`] (on any machine, in any order), and
//! the partials added up by [`merge`] into the [`Results`] that [`evaluate`](crate::evaluate) gives on
//! one machine — the same values to the bit, the timing apart.
//!
//! Why the results are the same: a run draws from a random stream fixed by the seed, its fault
//! hypothesis, its cell and its number in the cell (`Rng::for_run(fault_stream(seed, i), c, r)`,
//! [`CampaignOptions::seed`]), never by which machine or worker runs it; a shard runs some of the
//! campaign's runs under their own numbers. Every count a cell is computed from is an integer sum
//! (added in any order), except the run-level interval `ci95_runs`, which sums per-run rates in f64 in
//! run order: a partial keeps each run's counts under its number, and [`merge`] puts them back in
//! order. The tuning runs (the choice of every `"tune"` setting) are run in full by every shard, so
//! each shard evaluates with the values a single campaign chooses; [`merge`] checks that they agree.

use std::collections::{BTreeMap, btree_map};
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::campaign::{CampaignOptions, Protocol, Results, Timing, results_of};

/// The format tag of [`Partial`].
pub const PARTIAL_FORMAT: &str = "dyndiag.evaluation-shard.v1";

/// Slice `index` of `count` of a campaign's evaluated runs (written `I/N`, 0 ≤ I < N).
///
/// The slicing rule: the campaign's evaluated runs are numbered as work items — run `r` of fault
/// hypothesis `i` in cell `c` is item `(c · k + i) · runs + r` (k hypotheses, cells fault-major),
/// and the fault-free runs follow, run `r` of cell `c` being item `F + c · fault_free_runs + r`
/// (F = cells · k · runs) — and shard I of N takes the items `⌊I · T / N⌋ .. ⌊(I + 1) · T / N⌋` of
/// the T items ([`Shard::items`]): consecutive runs, as many in every shard to one, none in some
/// when N > T. Consecutive runs keep a worker's blocks of runs of one cell and hypothesis whole
/// (runs simulated side by side, [`RUN_BLOCK`](crate::RUN_BLOCK)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Shard {
    /// I, from 0.
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
}

impl Shard {
    /// The whole campaign: shard 0 of 1.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, if `index < count`.
    pub fn new(index: usize, count: usize) -> Option<Shard> {
        (index < count).then_some(Shard { index, count })
    }

    /// Whether `index < count` (a shard at all).
    pub fn is_valid(&self) -> bool {
        self.index < self.count
    }

    /// The items of a campaign of `total` items that this shard runs: `⌊I · T / N⌋ .. ⌊(I + 1) · T /
    /// N⌋` (see [`Shard`]; exact for every `total` and `count`, in 128-bit arithmetic). The shards
    /// `0..N` cut `0..T` into consecutive ranges, none overlapping, whose lengths differ by at most
    /// 1. O(1).
    pub fn items(&self, total: usize) -> Range<usize> {
        let at = |i: usize| (i as u128 * total as u128 / self.count.max(1) as u128) as usize;
        at(self.index.min(self.count))..at((self.index + 1).min(self.count))
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N` with 0 ≤ I < N (`3/10`).
    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("{s:?}: give the shard as I/N, e.g. 0/10"))?;
        let number = |x: &str, what: &str| {
            x.trim()
                .parse::<usize>()
                .map_err(|_| format!("{s:?}: {what} {x:?} is not a whole number ≥ 0"))
        };
        let (index, count) = (number(i, "the index")?, number(n, "the count")?);
        if count == 0 {
            return Err(format!("{s:?}: the count of shards must be at least 1"));
        }
        Shard::new(index, count).ok_or_else(|| {
            format!(
                "{s:?}: the index must be below the count (shards 0/{count} to {}/{count})",
                count - 1
            )
        })
    }
}

/// The plant file a partial was computed from: its path (as given; shown in messages, not compared)
/// and the SHA-256 of its bytes (compared by [`merge`]).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlantFile {
    /// The path, as given to the command that read it.
    pub path: String,
    /// `sha256:` and the SHA-256 of the file's bytes in lowercase hexadecimal (what `sha256sum`
    /// prints).
    pub sha256: String,
}

impl PlantFile {
    /// The identity of the plant file at `path` whose bytes are `text`. O(text).
    pub fn of(path: impl Into<String>, text: &[u8]) -> PlantFile {
        use sha2::Digest;
        let digest = sha2::Sha256::digest(text);
        let mut hex = String::with_capacity(7 + 64);
        hex.push_str("sha256:");
        for byte in digest.iter() {
            hex.push_str(&format!("{byte:02x}"));
        }
        PlantFile {
            path: path.into(),
            sha256: hex,
        }
    }
}

/// The options a campaign's results depend on: [`CampaignOptions`] without the seed (kept apart,
/// as in [`Results`]) and the threads (which the results do not depend on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartialOptions {
    /// [`CampaignOptions::runs`].
    pub runs: usize,
    /// [`CampaignOptions::fault_free_runs`].
    pub fault_free_runs: usize,
    /// [`CampaignOptions::tuning_runs`].
    pub tuning_runs: usize,
    /// [`CampaignOptions::faults`].
    pub faults: Vec<f64>,
    /// [`CampaignOptions::disturbances`].
    pub disturbances: Vec<f64>,
}

impl From<&CampaignOptions> for PartialOptions {
    fn from(o: &CampaignOptions) -> Self {
        PartialOptions {
            runs: o.runs,
            fault_free_runs: o.fault_free_runs,
            tuning_runs: o.tuning_runs,
            faults: o.faults.clone(),
            disturbances: o.disturbances.clone(),
        }
    }
}

/// The work items of a shard: `first..end` of `total` ([`Shard::items`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Items {
    /// The first item.
    pub first: usize,
    /// One past the last item.
    pub end: usize,
    /// The campaign's items: evaluated and fault-free runs of every cell.
    pub total: usize,
}

impl Items {
    /// How many.
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.first)
    }

    /// Whether the shard has no run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Integer counts of one bank over some runs of one cell, summed (in any order: the sums are the
/// same).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tally {
    /// Decisions counted (for fault-free runs: every decision instant).
    pub decisions: u64,
    /// Wrong decisions (for fault-free runs: decisions of a fault, the false alarms).
    pub errors: u64,
    /// Undetermined decisions.
    pub undetermined: u64,
    /// Switches of the truth after the guard (0 in fault-free runs).
    pub switches: u64,
    /// Switches detected before the next one.
    pub detected: u64,
}

impl Tally {
    /// Add `t`'s counts.
    pub fn add(&mut self, t: &Tally) {
        self.decisions += t.decisions;
        self.errors += t.errors;
        self.undetermined += t.undetermined;
        self.switches += t.switches;
        self.detected += t.detected;
    }
}

/// One evaluated run's counts for one bank: its number in the cell (`i · runs + r` for run `r` of
/// fault hypothesis `i`, the order in which the run-level interval sums the runs), its wrong and its
/// counted decisions. Written as `[run, errors, decisions]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "[u32; 3]", into = "[u32; 3]")]
pub struct RunCount {
    /// The run's number in its cell, over every fault hypothesis.
    pub run: u32,
    /// Wrong decisions.
    pub errors: u32,
    /// Decisions counted.
    pub decisions: u32,
}

impl From<[u32; 3]> for RunCount {
    fn from([run, errors, decisions]: [u32; 3]) -> Self {
        RunCount {
            run,
            errors,
            decisions,
        }
    }
}

impl From<RunCount> for [u32; 3] {
    fn from(r: RunCount) -> Self {
        [r.run, r.errors, r.decisions]
    }
}

/// What one bank counted in one cell over a shard's runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BankSums {
    /// The bank's name.
    pub bank: String,
    /// The bank's kind (`luenberger`, `interval`, …).
    pub kind: String,
    /// The value chosen for the bank's `"tune"` setting in this cell (on every tuning run: the same
    /// in every shard), if it has one.
    pub tuned: Option<f64>,
    /// The evaluated runs, every fault hypothesis.
    pub fault: Tally,
    /// The evaluated runs of each fault hypothesis, in the plant file's order.
    pub per_fault: Vec<Tally>,
    /// The fault-free runs.
    pub fault_free: Tally,
    /// The latencies of the detected switches, in samples → how many.
    pub latencies: BTreeMap<usize, u64>,
    /// Every evaluated run of the shard in this cell, in run order.
    pub runs: Vec<RunCount>,
}

impl BankSums {
    pub(crate) fn new(bank: String, kind: String, tuned: Option<f64>, faults: usize) -> Self {
        BankSums {
            bank,
            kind,
            tuned,
            fault: Tally::default(),
            per_fault: vec![Tally::default(); faults],
            fault_free: Tally::default(),
            latencies: BTreeMap::new(),
            runs: Vec::new(),
        }
    }

    /// Add the sums of `o` (tallies and latencies; not the runs).
    fn add(&mut self, o: &BankSums) {
        self.fault.add(&o.fault);
        for (a, b) in self.per_fault.iter_mut().zip(&o.per_fault) {
            a.add(b);
        }
        self.fault_free.add(&o.fault_free);
        for (&k, &n) in &o.latencies {
            *self.latencies.entry(k).or_default() += n;
        }
    }
}

/// One cell of the grid in a partial: every bank's sums.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartialCell {
    /// Fault size.
    pub fault: f64,
    /// Disturbance level.
    pub disturbance: f64,
    /// Every bank, in the plant file's order.
    pub banks: Vec<BankSums>,
}

/// A shard's part of a campaign: everything [`merge`] needs to finish the campaign exactly, and to
/// check that the parts it is given belong together. Written by `dyndiag evaluate --shard I/N` as
/// `shard.json` (format [`PARTIAL_FORMAT`]).
///
/// A partial has every cell of the grid (zero counts in a cell where the shard ran nothing) and every
/// bank in each; it keeps 12 bytes per evaluated run of its slice and bank ([`RunCount`]) on top of
/// what a campaign keeps ([`MAX_RUNS`](crate::MAX_RUNS)), and about 40 bytes of pretty JSON each.
/// Serialised, its numbers must read back to the same bits (serde_json: the `float_roundtrip`
/// feature, which dyndiag enables): the grid, the tuned values and the protocol's times pass into the
/// results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// Always [`PARTIAL_FORMAT`].
    pub format: String,
    /// The version of dyndiag-campaign that computed it (parts of different versions are not merged:
    /// a release may change what a run draws or how a bank decides).
    pub version: String,
    /// Which shard.
    pub shard: Shard,
    /// The plant file.
    pub plant_file: PlantFile,
    /// Master seed.
    pub seed: u64,
    /// The options.
    pub options: PartialOptions,
    /// The shard's work items ([`Shard::items`]).
    pub items: Items,
    /// The plan's warnings ([`Results::warnings`]).
    pub warnings: Vec<String>,
    /// The protocol ([`Results::protocol`]).
    pub protocol: Protocol,
    /// Every cell, fault-major as in the campaign.
    pub cells: Vec<PartialCell>,
    /// The shard's own time and runs (tuning runs included).
    pub timing: Timing,
}

/// Why partials could not be merged. The parts are named by their position in the slice given to
/// [`merge`]; [`MergeError::describe`] names them otherwise (by file).
#[derive(Clone, Debug, PartialEq)]
pub enum MergeError {
    /// No part was given.
    Empty,
    /// A part is not a partial of this format.
    Format {
        /// The part.
        part: usize,
        /// Its `format`.
        found: String,
    },
    /// A part's shard is not `I/N` with `I < N`.
    BadShard {
        /// The part.
        part: usize,
        /// Its shard.
        shard: Shard,
    },
    /// A part is of another campaign than the first part: another plant file, seed, option, shard
    /// count, version, protocol, bank or tuned value.
    Mismatch {
        /// The part.
        part: usize,
        /// What differs (`seed`, `the plant file`, …).
        what: String,
        /// The first part's value.
        expected: String,
        /// This part's value.
        found: String,
    },
    /// Two parts are the same shard.
    Duplicate {
        /// The part that came first.
        first: usize,
        /// The part that repeats it.
        part: usize,
        /// The shard.
        shard: Shard,
    },
    /// Shards are missing.
    Missing {
        /// The first missing indices (at most 10).
        missing: Vec<usize>,
        /// How many are missing.
        count: usize,
        /// The shard count.
        of: usize,
    },
    /// A part's contents do not fit its own header (a slice other than the slicing rule's, a cell or
    /// a run missing or out of place): an edited or damaged file.
    Inconsistent {
        /// The part.
        part: usize,
        /// What is wrong.
        message: String,
    },
}

impl MergeError {
    /// The message, each part named by `name(part)` (a file's path) where [`Display`](fmt::Display)
    /// says `part I`.
    pub fn describe(&self, name: &dyn Fn(usize) -> String) -> String {
        match self {
            MergeError::Empty => "no shard to merge".into(),
            MergeError::Format { part, found } => format!(
                "{}: not a campaign shard (format {found:?}, expected {PARTIAL_FORMAT:?})",
                name(*part)
            ),
            MergeError::BadShard { part, shard } => format!(
                "{}: shard {shard} is not a shard (I/N needs 0 <= I < N)",
                name(*part)
            ),
            MergeError::Mismatch {
                part,
                what,
                expected,
                found,
            } => format!(
                "{}: not a shard of the same campaign as {}: {what} {found}, against {expected}",
                name(*part),
                name(0)
            ),
            MergeError::Duplicate { first, part, shard } => format!(
                "{}: shard {shard} again, already given as {}",
                name(*part),
                name(*first)
            ),
            MergeError::Missing { missing, count, of } => {
                let listed: Vec<String> = missing.iter().map(|i| format!("{i}/{of}")).collect();
                let more = if *count > missing.len() {
                    format!(" and {} more", count - missing.len())
                } else {
                    String::new()
                };
                format!(
                    "shard{} {}{more} missing: {of} shards make the campaign, {} given",
                    if *count > 1 { "s" } else { "" },
                    listed.join(", "),
                    of - count
                )
            }
            MergeError::Inconsistent { part, message } => {
                format!("{}: damaged shard: {message}", name(*part))
            }
        }
    }
}

impl fmt::Display for MergeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe(&|i| format!("part {i}")))
    }
}

impl std::error::Error for MergeError {}

/// The bits of a list of numbers, for comparisons that hold only for the same values (0.1 is not
/// 0.1000000000000001).
fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Check that `part` is of the same campaign as `first`: the fields that make a campaign.
fn same_campaign(part: usize, first: &Partial, p: &Partial) -> Result<(), MergeError> {
    let differs = |what: &str, expected: String, found: String| {
        Err(MergeError::Mismatch {
            part,
            what: what.to_string(),
            expected,
            found,
        })
    };
    let file = |f: &PlantFile| format!("{} ({})", f.sha256, f.path);
    if p.plant_file.sha256 != first.plant_file.sha256 {
        return differs("the plant file", file(&first.plant_file), file(&p.plant_file));
    }
    if p.version != first.version {
        return differs(
            "dyndiag-campaign version",
            first.version.clone(),
            p.version.clone(),
        );
    }
    if p.seed != first.seed {
        return differs("seed", first.seed.to_string(), p.seed.to_string());
    }
    if p.shard.count != first.shard.count {
        return differs(
            "shard count",
            first.shard.count.to_string(),
            p.shard.count.to_string(),
        );
    }
    let (a, b) = (&first.options, &p.options);
    for (what, x, y) in [
        ("runs", a.runs, b.runs),
        ("fault-free runs", a.fault_free_runs, b.fault_free_runs),
        ("tuning runs", a.tuning_runs, b.tuning_runs),
    ] {
        if x != y {
            return differs(what, x.to_string(), y.to_string());
        }
    }
    let list = |v: &[f64]| format!("{v:?}");
    if bits(&a.faults) != bits(&b.faults) {
        return differs("fault sizes", list(&a.faults), list(&b.faults));
    }
    if bits(&a.disturbances) != bits(&b.disturbances) {
        return differs("disturbance levels", list(&a.disturbances), list(&b.disturbances));
    }
    if p.protocol != first.protocol {
        return differs(
            "protocol",
            format!("{:?}", first.protocol),
            format!("{:?}", p.protocol),
        );
    }
    Ok(())
}

/// Check that a part's contents fit its header: the slicing rule's items, every cell of the grid in
/// order with `banks` banks of `k` hypotheses each, and in each exactly the runs of its slice.
fn check_part(part: usize, p: &Partial, total: usize) -> Result<(), MergeError> {
    let bad = |message: String| Err(MergeError::Inconsistent { part, message });
    let o = &p.options;
    let k = p.protocol.faults.len();
    let want = p.shard.items(total);
    if p.items.total != total || p.items.first != want.start || p.items.end != want.end {
        return bad(format!(
            "shard {} of a campaign of {total} runs runs items {}..{}, not {}..{} of {}",
            p.shard, want.start, want.end, p.items.first, p.items.end, p.items.total
        ));
    }
    let grid: Vec<(f64, f64)> = o
        .faults
        .iter()
        .flat_map(|&f| o.disturbances.iter().map(move |&d| (f, d)))
        .collect();
    if p.cells.len() != grid.len() {
        return bad(format!("{} cells, the grid has {}", p.cells.len(), grid.len()));
    }
    let per_cell = k * o.runs;
    let fault_items = grid.len() * per_cell;
    for (c, (cell, &(f, d))) in p.cells.iter().zip(&grid).enumerate() {
        if cell.fault.to_bits() != f.to_bits() || cell.disturbance.to_bits() != d.to_bits() {
            return bad(format!(
                "cell {c} is at fault size {} and disturbance level {}, the grid's at {f} and {d}",
                cell.fault, cell.disturbance
            ));
        }
        // The runs of this cell in the slice: items c · per_cell + run.
        let lo = (c * per_cell).max(p.items.first).min(fault_items);
        let hi = ((c + 1) * per_cell).min(p.items.end).max(lo);
        for s in &cell.banks {
            if s.per_fault.len() != k {
                return bad(format!(
                    "bank {:?} in cell {c} has counts for {} fault hypotheses, the protocol {k}",
                    s.bank,
                    s.per_fault.len()
                ));
            }
            let expected = (lo..hi).map(|item| (item - c * per_cell) as u32);
            if s.runs.len() != hi - lo || !s.runs.iter().map(|r| r.run).eq(expected) {
                return bad(format!(
                    "bank {:?} in cell {c}: the runs listed are not the shard's runs {}..{} of the cell",
                    s.bank,
                    lo - c * per_cell,
                    hi - c * per_cell
                ));
            }
        }
    }
    Ok(())
}

/// Add up the partials of every shard of a campaign into its [`Results`]: the ones
/// [`evaluate`](crate::evaluate) gives on one machine with the same plant file and options, value
/// for value and bit for bit, except [`Results::timing`]. The parts may come in any order.
///
/// Checked first, each failure a [`MergeError`] naming the part: every part is a [`Partial`] of
/// [`PARTIAL_FORMAT`]; all are of the first part's campaign (the plant file's SHA-256, the version,
/// the seed, the options, the shard count and the protocol); every shard `0..N` is there exactly
/// once; each part's contents fit its header (its items are the slicing rule's, [`Shard::items`]; it
/// has every cell, and in each cell exactly its own runs); every part chose the same tuned values.
/// The warnings and the plant file's path are taken from shard 0 (the warnings name the plant file as
/// that shard read it), so the result does not depend on the order of the parts.
///
/// The merged timing: `seconds` is the sum of the shards' seconds (the machine time the campaign
/// took, comparable with one machine's, not the time it took when the shards ran at once: that is
/// the longest shard's); `runs_per_second` is the runs every shard simulated (its evaluated runs and
/// its tuning runs) over that sum; `tuning_runs` the sum of the shards' tuning runs (each shard ran
/// all of them); `threads` the most threads a shard had.
///
/// Complexity: O(P · C · B · (k + L) + R · B) for P parts of C cells and B banks, k fault hypotheses,
/// L latency bins and R evaluated runs in all; memory: the merged runs, 12 bytes per run and bank.
pub fn merge(parts: &[Partial]) -> Result<Results, MergeError> {
    let first = parts.first().ok_or(MergeError::Empty)?;
    for (part, p) in parts.iter().enumerate() {
        if p.format != PARTIAL_FORMAT {
            return Err(MergeError::Format {
                part,
                found: p.format.clone(),
            });
        }
    }
    for (part, p) in parts.iter().enumerate() {
        same_campaign(part, first, p)?;
    }
    // Every shard once.
    let count = first.shard.count;
    let mut by_index: BTreeMap<usize, usize> = BTreeMap::new();
    for (part, p) in parts.iter().enumerate() {
        if !p.shard.is_valid() {
            return Err(MergeError::BadShard { part, shard: p.shard });
        }
        match by_index.entry(p.shard.index) {
            btree_map::Entry::Occupied(e) => {
                return Err(MergeError::Duplicate {
                    first: *e.get(),
                    part,
                    shard: p.shard,
                });
            }
            btree_map::Entry::Vacant(e) => {
                e.insert(part);
            }
        }
    }
    if by_index.len() < count {
        let missing: Vec<usize> = (0..count)
            .filter(|i| !by_index.contains_key(i))
            .take(10)
            .collect();
        return Err(MergeError::Missing {
            missing,
            count: count - by_index.len(),
            of: count,
        });
    }
    // The campaign's size, from the options (as the campaign counts it).
    let o = &first.options;
    let k = first.protocol.faults.len();
    let cells = o.faults.len() * o.disturbances.len();
    let total = k
        .checked_mul(o.runs)
        .and_then(|x| x.checked_add(o.fault_free_runs))
        .and_then(|x| x.checked_mul(cells))
        .ok_or_else(|| MergeError::Inconsistent {
            part: 0,
            message: "the options give more runs than can be counted".into(),
        })?;
    for (part, p) in parts.iter().enumerate() {
        check_part(part, p, total)?;
    }
    // The parts in shard order; the first (shard 0) gives the header.
    let ordered: Vec<&Partial> = by_index.values().map(|&part| &parts[part]).collect();
    let base = ordered[0];
    for (c, cell) in first.cells.iter().enumerate() {
        for (b, s) in cell.banks.iter().enumerate() {
            for &part in by_index.values() {
                let other = parts[part].cells[c].banks.get(b);
                let (kind_ok, tuned_ok) = other.map_or((false, false), |o| {
                    (
                        o.bank == s.bank && o.kind == s.kind,
                        o.tuned.map(f64::to_bits) == s.tuned.map(f64::to_bits),
                    )
                });
                if !kind_ok || parts[part].cells[c].banks.len() != cell.banks.len() {
                    let names = |p: &PartialCell| {
                        p.banks
                            .iter()
                            .map(|s| format!("{} ({})", s.bank, s.kind))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    return Err(MergeError::Mismatch {
                        part,
                        what: "banks".into(),
                        expected: names(cell),
                        found: names(&parts[part].cells[c]),
                    });
                }
                if !tuned_ok {
                    let show = |t: Option<f64>| t.map_or("none".to_string(), |v| v.to_string());
                    return Err(MergeError::Mismatch {
                        part,
                        what: format!(
                            "the tuned value of bank {:?} at fault size {} and disturbance level {}",
                            s.bank, cell.fault, cell.disturbance
                        ),
                        expected: show(s.tuned),
                        found: show(other.and_then(|o| o.tuned)),
                    });
                }
            }
        }
    }
    // The sums, and the runs in shard order: each shard's runs of a cell are consecutive and follow
    // the previous shard's (checked above), so this is run order.
    let mut merged = base.clone();
    for (c, cell) in merged.cells.iter_mut().enumerate() {
        for (b, s) in cell.banks.iter_mut().enumerate() {
            for p in &ordered[1..] {
                let o = &p.cells[c].banks[b];
                s.add(o);
                s.runs.extend_from_slice(&o.runs);
            }
        }
    }
    let seconds: f64 = ordered.iter().map(|p| p.timing.seconds).sum();
    let simulated: usize = ordered.iter().map(|p| p.items.len() + p.timing.tuning_runs).sum();
    merged.timing = Timing {
        threads: ordered.iter().map(|p| p.timing.threads).max().unwrap_or(0),
        seconds,
        runs_per_second: simulated as f64 / seconds.max(1e-9),
        tuning_runs: ordered.iter().map(|p| p.timing.tuning_runs).sum(),
    };
    merged.shard = Shard::WHOLE;
    merged.items = Items {
        first: 0,
        end: total,
        total,
    };
    let results = results_of(&merged, &|c, b| merged.cells[c].banks[b].runs.clone());
    Ok(results)
}
