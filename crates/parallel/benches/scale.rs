//! Scale benchmarks of the parallel model: synthesis and verification of long chains and of large
//! graphs by perturbation propagation, against the whole-chain fault simulation of the previous release
//! (`synthesize_tests_direct`, `verify_chain_direct`) measured in the same run, and an independent check
//! of every row by code paths other than the one measured.
//!
//! Run: `cargo bench -p dyndiag-parallel --bench scale`. Arguments after `--`:
//! - `chains` or `graphs`: only that table;
//! - `quick`: only the small rows (for development on a shared machine);
//! - `draw-chain` / `per-link` (or `DYNDIAG_BENCH_LINKS=draw-chain` / `per-link`): how chains are built,
//!   see [`Links`]; the default is [`DEFAULT_LINKS`];
//! - any other word: only the rows whose name contains it (e.g. `L=200`, `d=64`, `layered`; `L=1000` also selects `L=10000`).

use std::collections::BTreeMap;
use std::io::Write;
use std::time::{Duration, Instant};

use dyndiag_graph::generate::{Layered, layered};
use dyndiag_graph::{InformationGraph, min_path_cover};
use dyndiag_parallel::bitsim::BitChain;
use dyndiag_parallel::chain::{Chain, Program, WordDims, simulate};
use dyndiag_parallel::export::{ModelDoc, to_doc};
use dyndiag_parallel::fault::{self, Fault, FaultKind};
use dyndiag_parallel::pipeline;
use dyndiag_parallel::synth::{
    ParallelModel, SynthError, SynthOptions, check_size, draw_chain, synthesize_tests,
    synthesize_tests_direct, undetectable,
};
use dyndiag_parallel::verify::{Counts, VerifyReport, verify, verify_chain_direct};
use dyndiag_rng::SplitMix64;

#[global_allocator]
static ALLOC: dyndiag_benchutil::CountingAlloc = dyndiag_benchutil::CountingAlloc;

/// How the links of a chain are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Links {
    /// `draw_chain` on the whole computational path: the library's construction and its exact
    /// controllability/observability check of the whole chain (`crates/parallel/src/minimal.rs`).
    DrawChain,
    /// [`per_link_chain`]: the same links from the same random stream, each checked on its own.
    PerLink,
}

/// The chain builder unless an argument or `DYNDIAG_BENCH_LINKS` says otherwise.
const DEFAULT_LINKS: Links = Links::DrawChain;

/// Chains of at most this state dimension get the checks whose cost grows as D³: the lifted Markov
/// proof of each undetectable fault and the comparison of a per-link chain with `draw_chain`'s.
const MARKOV_MAX_DIM: usize = 256;

/// Sampled chains whose whole-chain fault simulation against their tests (`verify_chain_direct`) is
/// estimated at most this many word operations are re-verified that way in the check.
const DIRECT_MAX_WORK: usize = 3_000_000_000;

/// Models with a chain of larger state dimension are not exported under [`Links::PerLink`] (kept for
/// comparison; every model is exported under the default [`Links::DrawChain`]).
const EXPORT_MAX_DIM: usize = 1 << 20;

/// Chains sampled per model by the check, and faults sampled per chain (one bit-parallel batch).
const SAMPLE_CHAINS: usize = 50;
const SAMPLE_FAULTS: usize = 64;

/// A chain over `path` whose links come from one-link `draw_chain` calls, concatenated.
///
/// `draw_chain` draws every link of the path from `rng` in order and then checks the whole chain; by
/// the argument in its documentation ("Why the construction works") the check passes at the first
/// attempt, and each one-link check here does too, so this is the same chain from the same random
/// stream, `draw_chain`'s result (the check compares the two wherever `draw_chain` is affordable).
/// Only the check differs: per link, O(n · d³), instead of the whole chain under every shift.
fn per_link_chain(
    id: usize,
    path: &[usize],
    dims: WordDims,
    rng: &mut SplitMix64,
    attempts: usize,
) -> Result<Chain, SynthError> {
    let mut links = Vec::with_capacity(path.len());
    for &module in path {
        links.extend(draw_chain(id, &[module], dims, rng, attempts)?.links);
    }
    Ok(Chain {
        id,
        path: path.to_vec(),
        links,
    })
}

fn build_chain(
    how: Links,
    id: usize,
    path: &[usize],
    dims: WordDims,
    rng: &mut SplitMix64,
    attempts: usize,
) -> Result<Chain, SynthError> {
    match how {
        Links::DrawChain => draw_chain(id, path, dims, rng, attempts),
        Links::PerLink => per_link_chain(id, path, dims, rng, attempts),
    }
}

/// The stages of `pipeline::build` after the cover, timed one by one, keeping what the check needs.
struct Built {
    model: ParallelModel,
    report: VerifyReport,
    doc: Option<ModelDoc>,
    /// Per chain, the faults `synthesize_tests` proved undetectable.
    proved: Vec<Vec<Fault>>,
    /// Per chain, the random generator's state before its links were drawn.
    rng_before: Vec<u64>,
    /// The random generator's state before the first chain's tests were synthesised.
    rng_tests: u64,
    draw: Duration,
    synth: Duration,
    verify: Duration,
    export: Option<Duration>,
}

/// Re-time `built` over repeated runs of `again` (at least 0.5 s in all) when one run's synthesis and
/// verification took under 0.1 s; the stage times become the means per run.
fn retime(built: &mut Built, again: impl Fn() -> Built) {
    if built.synth + built.verify >= Duration::from_millis(100) {
        return;
    }
    let t = Instant::now();
    let mut runs = 1u32;
    let (mut draw, mut synth, mut verify, mut export) = (built.draw, built.synth, built.verify, built.export);
    while t.elapsed() < Duration::from_millis(500) {
        let b = again();
        draw += b.draw;
        synth += b.synth;
        verify += b.verify;
        export = export.zip(b.export).map(|(x, y)| x + y);
        runs += 1;
    }
    built.draw = draw / runs;
    built.synth = synth / runs;
    built.verify = verify / runs;
    built.export = export.map(|e| e / runs);
}

/// `synth::synthesize` (size check, links of every chain, then the tests of every chain, one random
/// stream), `verify` and `to_doc`, as `pipeline::build_over_cover` runs them.
fn build_stages(g: &InformationGraph, paths: &[Vec<usize>], opts: &SynthOptions, how: Links) -> Built {
    let t = Instant::now();
    check_size(paths, opts).expect("within the synthesis limits");
    let mut rng = SplitMix64(opts.seed);
    let mut rng_before = Vec::with_capacity(paths.len());
    let chains: Vec<Chain> = paths
        .iter()
        .enumerate()
        .map(|(id, path)| {
            rng_before.push(rng.0);
            build_chain(how, id, path, opts.dims, &mut rng, opts.attempts).expect("links")
        })
        .collect();
    let draw = t.elapsed();
    let rng_tests = rng.0;
    let t = Instant::now();
    let (tests, proved): (Vec<_>, Vec<_>) = chains
        .iter()
        .map(|c| synthesize_tests(c, opts.candidates, &mut rng))
        .unzip();
    let synth = t.elapsed();
    let model = ParallelModel {
        dims: opts.dims,
        modules: g.modules().to_vec(),
        inputs: g.inputs().to_vec(),
        outputs: g.outputs().to_vec(),
        edges: g.edges().to_vec(),
        chains,
        tests,
    };
    let t = Instant::now();
    let report = verify(&model);
    let verify = t.elapsed();
    let exportable = how == Links::DrawChain || model.chains.iter().all(|c| c.state_dim() <= EXPORT_MAX_DIM);
    let (doc, export) = if exportable {
        let t = Instant::now();
        let doc = to_doc(&model, &report, Some(opts.seed));
        (Some(doc), Some(t.elapsed()))
    } else {
        (None, None)
    };
    Built {
        model,
        report,
        doc,
        proved,
        rng_before,
        rng_tests,
        draw,
        synth,
        verify,
        export,
    }
}

/// What [`check_independently`] found.
#[derive(Default)]
struct Checked {
    time: Duration,
    /// References re-simulated by `chain::simulate`, and their periods.
    refs: usize,
    ref_periods: usize,
    /// Undetectable faults proved by lifted Markov parameters, and by being the duplicated final
    /// exchange (chains beyond [`MARKOV_MAX_DIM`]).
    proved_markov: usize,
    proved_final: usize,
    /// Chains re-verified by whole-chain fault simulation (`verify_chain_direct`) with equal counts.
    direct_chains: usize,
    /// Sampled faults, and those whose whole-chain simulation agreed (detected / undetectable).
    sampled: usize,
    confirmed_detected: usize,
    confirmed_undetectable: usize,
    /// Per-link chains compared with `draw_chain`'s and found equal (`None` under `DrawChain`); only
    /// sampled chains of state dimension at most [`MARKOV_MAX_DIM`] are compared.
    same_as_draw_chain: Option<usize>,
}

/// Up to [`SAMPLE_FAULTS`] fault indices of a chain's class, deterministic, spread over every kind:
/// the duplicated final exchange, then evenly spaced picks (random offset) within each kind's index
/// range, the quota shared round-robin among the kinds that have faults left.
fn sample_faults(n: usize, d: usize, q: usize, seed: u64) -> Vec<usize> {
    let total = fault::count(n, d, q);
    if total <= SAMPLE_FAULTS {
        return (0..total).collect();
    }
    let (sessions, pairs) = (n + 1, n * n.saturating_sub(1));
    let lens = [sessions, pairs, pairs, sessions, n * (d * d + 2 * d * q)];
    let mut starts = [0usize; 5];
    for k in 1..5 {
        starts[k] = starts[k - 1] + lens[k - 1];
    }
    let final_duplicate = starts[3] + n;
    let mut quota = [0usize; 5];
    let mut left = SAMPLE_FAULTS - 1;
    while left > 0 {
        for k in 0..5 {
            if left > 0 && quota[k] < lens[k] {
                quota[k] += 1;
                left -= 1;
            }
        }
    }
    let mut rng = SplitMix64(seed);
    let mut picks = vec![final_duplicate];
    for k in 0..5 {
        if quota[k] == 0 {
            continue;
        }
        let step = lens[k] / quota[k];
        let offset = rng.below(step.max(1));
        picks.extend((0..quota[k]).map(|t| starts[k] + t * lens[k] / quota[k] + offset));
    }
    picks.sort_unstable();
    picks.dedup();
    picks.truncate(SAMPLE_FAULTS);
    picks
}

/// The chains the check samples: all, or [`SAMPLE_CHAINS`] evenly spaced.
fn sample_chains(count: usize) -> Vec<usize> {
    if count <= SAMPLE_CHAINS {
        (0..count).collect()
    } else {
        (0..SAMPLE_CHAINS).map(|k| k * count / SAMPLE_CHAINS).collect()
    }
}

/// Check a built model by other code paths than the ones measured, and panic on any disagreement:
/// (a) every reference (also as exported) equals the plain reference simulator's response, `chain::simulate`;
/// (b) the faults `synthesize_tests` proved undetectable are as many as `verify` counts, per chain and
///     per kind, and each is proved again: by lifted Markov parameters (`synth::undetectable`) when the
///     chain's state dimension is at most [`MARKOV_MAX_DIM`], otherwise it must be the duplicated final
///     exchange (the output read twice, which changes nothing); sampled chains whose whole-chain fault
///     simulation is affordable are re-verified by `verify_chain_direct` with the same counts;
/// (c) on up to [`SAMPLE_CHAINS`] chains, up to [`SAMPLE_FAULTS`] faults each ([`sample_faults`]) are
///     simulated with the whole-chain bit-parallel simulator `BitChain::detect` on the chain's tests:
///     each is detected by some test unless proved undetectable, and then by none;
/// (d) under [`Links::PerLink`], sampled chains of state dimension at most [`MARKOV_MAX_DIM`] equal the
///     chain `draw_chain` draws from the same random state.
fn check_independently(built: &Built, opts: &SynthOptions, how: Links) -> Checked {
    let t = Instant::now();
    let (model, report) = (&built.model, &built.report);
    let mut c = Checked {
        same_as_draw_chain: (how == Links::PerLink).then_some(0),
        ..Checked::default()
    };
    assert_eq!(report.total().missed, 0, "missed faults");
    assert_eq!(report.misroute_other_chain.missed, 0, "missed misroutes");
    assert!(report.reference_mismatches.is_empty(), "reference mismatches");
    // (a)
    for (j, (chain, tests)) in model.chains.iter().zip(&model.tests).enumerate() {
        let program = Program::nominal(chain.len());
        for (k, test) in tests.iter().enumerate() {
            let response = simulate(&chain.links, &program, test.shift, &test.input);
            assert_eq!(response, test.reference, "chain {j} test {k}: reference");
            if let Some(doc) = &built.doc {
                let exported = &doc.chains[j].tests[k];
                assert_eq!(exported.shift, test.shift);
                assert!(
                    exported.reference.len() == response.len()
                        && exported
                            .reference
                            .iter()
                            .zip(&response)
                            .all(|(s, w)| *s == w.to_string()),
                    "chain {j} test {k}: exported reference"
                );
            }
            c.refs += 1;
            c.ref_periods += test.len();
        }
    }
    // (b)
    let mut proved_by_kind: BTreeMap<FaultKind, usize> = BTreeMap::new();
    for (j, chain) in model.chains.iter().enumerate() {
        let proved = &built.proved[j];
        assert_eq!(
            proved.len(),
            report.by_chain[j].undetectable,
            "chain {j}: undetectable"
        );
        for f in proved {
            *proved_by_kind.entry(f.kind()).or_default() += 1;
            if chain.state_dim() <= MARKOV_MAX_DIM {
                assert!(undetectable(chain, f), "chain {j}: {f} is detectable");
                c.proved_markov += 1;
            } else {
                assert_eq!(
                    *f,
                    Fault::Duplicated { session: chain.len() },
                    "chain {j}: an undetectable fault other than the duplicated final exchange"
                );
                c.proved_final += 1;
            }
        }
    }
    for (kind, counts) in &report.by_kind {
        assert_eq!(
            proved_by_kind.get(kind).copied().unwrap_or(0),
            counts.undetectable,
            "undetectable {}",
            kind.name()
        );
    }
    // (b, direct), (c), (d)
    let (d, q) = (model.dims.state, model.dims.word);
    for j in sample_chains(model.chains.len()) {
        let chain = &model.chains[j];
        let tests = &model.tests[j];
        let n = chain.len();
        let faults_total = fault::count(n, d, q);
        let periods: usize = tests.iter().map(|t| t.len()).sum();
        let work = faults_total.div_ceil(64) * periods * (n + 1) * d * (d + q);
        if work <= DIRECT_MAX_WORK {
            let mut scratch = VerifyReport::default();
            let (counts, _) = verify_chain_direct(chain, j, tests, &mut scratch);
            assert_eq!(counts, report.by_chain[j], "chain {j}: direct re-verification");
            c.direct_chains += 1;
        }
        let proved = &built.proved[j];
        let sample: Vec<Fault> = sample_faults(n, d, q, j as u64)
            .into_iter()
            .map(|i| fault::fault_at(n, d, q, i))
            .collect();
        let sim = BitChain::new(chain);
        let mut hit = vec![false; sample.len()];
        for test in tests {
            for (h, r) in hit
                .iter_mut()
                .zip(sim.detect(&sample, test.shift, &test.input, &test.reference))
            {
                *h |= r.is_some();
            }
        }
        for (f, &h) in sample.iter().zip(&hit) {
            let proven = proved.contains(f);
            assert_eq!(
                h, !proven,
                "chain {j}: {f}: detected {h}, proved undetectable {proven}"
            );
            if h {
                c.confirmed_detected += 1;
            } else {
                c.confirmed_undetectable += 1;
            }
        }
        c.sampled += sample.len();
        if how == Links::PerLink && chain.state_dim() <= MARKOV_MAX_DIM {
            let mut rng = SplitMix64(built.rng_before[j]);
            let drawn = draw_chain(j, &chain.path, opts.dims, &mut rng, opts.attempts).expect("draw_chain");
            assert_eq!(
                &drawn, chain,
                "chain {j}: per-link links differ from draw_chain's"
            );
            let next = built.rng_before.get(j + 1).copied().unwrap_or(built.rng_tests);
            assert_eq!(rng.0, next, "chain {j}: random stream");
            *c.same_as_draw_chain.as_mut().expect("per-link") += 1;
        }
    }
    c.time = t.elapsed();
    c
}

fn secs(t: Duration) -> String {
    let s = t.as_secs_f64();
    if s < 0.001 {
        format!("{s:.5}")
    } else if s < 0.01 {
        format!("{s:.4}")
    } else if s < 0.1 {
        format!("{s:.3}")
    } else {
        format!("{s:.2}")
    }
}

fn ratio_text(r: f64) -> String {
    if r >= 10.0 {
        format!("{r:.0}")
    } else {
        format!("{r:.1}")
    }
}

fn check_row(name: &str, c: &Checked) -> String {
    format!(
        "| {name} | {} | {} ({} periods) | {} + {} | {} | {}/{} ({} detected, {} undetectable) | {} |",
        secs(c.time),
        c.refs,
        c.ref_periods,
        c.proved_markov,
        c.proved_final,
        c.direct_chains,
        c.confirmed_detected + c.confirmed_undetectable,
        c.sampled,
        c.confirmed_detected,
        c.confirmed_undetectable,
        c.same_as_draw_chain
            .map_or_else(|| "(draw_chain used)".to_string(), |k| k.to_string()),
    )
}

fn print_checks(rows: &[String]) {
    if rows.is_empty() {
        return;
    }
    println!();
    println!(
        "| row | check s | refs re-simulated | undetectable proven (Markov + final duplicate) | chains re-verified directly | sampled faults confirmed | chains = draw_chain's |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|");
    rows.iter().for_each(|r| println!("{r}"));
}

fn dims(d: usize, q: usize) -> WordDims {
    WordDims { state: d, word: q }
}

fn opts(d: WordDims) -> SynthOptions {
    SynthOptions {
        dims: d,
        ..SynthOptions::default()
    }
}

/// The graph of one computational path `M0 → M1 → … → M{L−1}`.
fn path_graph(len: usize) -> InformationGraph {
    let names = (0..len).map(|i| format!("M{i}")).collect();
    let edges = (1..len).map(|i| (i - 1, i)).collect();
    InformationGraph::from_indices(names, vec![0], vec![len - 1], edges).expect("a path graph")
}

/// The complete digraph on `n` modules `M0 … M{n−1}`: every ordered pair of distinct modules an edge,
/// `M0` the only input, `M{n−1}` the only output; one strongly connected component, so its minimum cover
/// is one walk through every edge. (The same graph as a `dyndiag_graph::generate::complete(n)`, to be
/// used instead once the generator has one.)
fn complete_digraph(n: usize) -> InformationGraph {
    let edges = (0..n)
        .flat_map(|a| (0..n).filter(move |&b| b != a).map(move |b| (a, b)))
        .collect();
    let names = (0..n).map(|i| format!("M{i}")).collect();
    InformationGraph::from_indices(names, vec![0], vec![n - 1], edges).expect("a complete digraph")
}

struct Args {
    quick: bool,
    chains: bool,
    graphs: bool,
    how: Links,
    filters: Vec<String>,
}

impl Args {
    fn parse() -> Self {
        let mut a = Args {
            quick: false,
            chains: true,
            graphs: true,
            how: DEFAULT_LINKS,
            filters: Vec::new(),
        };
        match std::env::var("DYNDIAG_BENCH_LINKS").as_deref() {
            Ok("draw-chain") => a.how = Links::DrawChain,
            Ok("per-link") => a.how = Links::PerLink,
            Ok(other) => panic!("DYNDIAG_BENCH_LINKS={other}: draw-chain or per-link"),
            Err(_) => {}
        }
        let (mut only_chains, mut only_graphs) = (false, false);
        for arg in std::env::args().skip(1) {
            match arg.as_str() {
                "--bench" => {}
                "quick" => a.quick = true,
                "chains" => only_chains = true,
                "graphs" => only_graphs = true,
                "draw-chain" => a.how = Links::DrawChain,
                "per-link" => a.how = Links::PerLink,
                _ => a.filters.push(arg),
            }
        }
        if only_chains || only_graphs {
            (a.chains, a.graphs) = (only_chains, only_graphs);
        }
        a
    }
    fn wants(&self, name: &str, quick: bool) -> bool {
        (!self.quick || quick) && (self.filters.is_empty() || self.filters.iter().any(|f| name.contains(f)))
    }
}

fn links_note(how: Links) {
    println!(
        "Links: {}.",
        match how {
            Links::DrawChain => "`draw_chain` on each whole path (construction + whole-chain check)",
            Links::PerLink =>
                "one-link `draw_chain` calls concatenated (same links and random stream as `draw_chain` on the whole path; each link checked on its own)",
        }
    );
    println!();
}

fn long_chains(args: &Args) {
    // (links, d, q, in the quick set)
    let rows = [
        (25, 2, 1, true),
        (50, 2, 1, true),
        (100, 2, 1, true),
        (200, 2, 1, true),
        (1_000, 2, 1, false),
        (10_000, 2, 1, false),
        (1_000, 1, 1, false),
        (10_000, 1, 1, false),
        (200, 4, 2, true),
    ];
    println!("### Long chains: one computational path of L modules");
    println!();
    links_note(args.how);
    println!(
        "| links | d/q | faults | undetectable | tests | test periods | links drawn + checked, s | synthesis, s | verification, s | synthesis + verification, s | peak heap | old synthesis, s | old verification, s | old / new |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut checks = Vec::new();
    for (len, d, q, quick) in rows {
        let name = format!("chain L={len} d={d} q={q}");
        if !args.wants(&name, quick) {
            continue;
        }
        eprintln!("{name} ...");
        let g = path_graph(len);
        let paths = vec![(0..len).collect::<Vec<usize>>()];
        let o = opts(dims(d, q));
        let (mut built, peak) = dyndiag_benchutil::peak_heap(|| build_stages(&g, &paths, &o, args.how));
        retime(&mut built, || build_stages(&g, &paths, &o, args.how));
        let total = built.report.total();
        assert_eq!(total.missed, 0);
        let new = built.synth + built.verify;
        let baseline = if len <= 100 && d == 2 {
            let chain = &built.model.chains[0];
            let mut rng = SplitMix64(built.rng_tests);
            let t = Instant::now();
            let (tests, proved) = synthesize_tests_direct(chain, o.candidates, &mut rng);
            let old_synth = t.elapsed();
            let mut scratch = VerifyReport::default();
            let t = Instant::now();
            let (counts, _) = verify_chain_direct(chain, 0, &tests, &mut scratch);
            let old_verify = t.elapsed();
            assert_eq!(counts.missed, 0);
            assert_eq!(counts.undetectable, proved.len());
            assert_eq!(
                (counts.faults, counts.detected, counts.undetectable),
                (total.faults, total.detected, total.undetectable),
                "old and new methods disagree"
            );
            let ratio = (old_synth + old_verify).as_secs_f64() / new.as_secs_f64();
            format!(
                "{} | {} | ×{}",
                secs(old_synth),
                secs(old_verify),
                ratio_text(ratio)
            )
        } else {
            "— | — | —".to_string()
        };
        println!(
            "| {len} | {d}/{q} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} MiB | {baseline} |",
            total.faults,
            total.undetectable,
            built.model.test_count(),
            built.model.test_periods(),
            secs(built.draw),
            secs(built.synth),
            secs(built.verify),
            secs(new),
            dyndiag_benchutil::mib(peak),
        );
        std::io::stdout().flush().ok();
        let c = check_independently(&built, &o, args.how);
        checks.push(check_row(&name, &c));
    }
    print_checks(&checks);
}

/// Build the AUV example through `pipeline::build` and through [`build_stages`] and require the same
/// export, so that the staged timings measure what `pipeline::build` does.
fn staged_equals_pipeline(how: Links) {
    let g = dyndiag_examples::auv_software();
    let o = SynthOptions::default();
    let built = pipeline::build(&g, &o).expect("pipeline");
    let cover = min_path_cover(&g);
    let staged = build_stages(&g, &cover.paths, &o, how);
    assert_eq!(
        Some(built.doc),
        staged.doc,
        "staged stages differ from pipeline::build"
    );
    println!(
        "(`pipeline::build` on the AUV example at d = 2, q = 1 gives the same export as the stages timed here.)"
    );
    println!();
}

fn graphs(args: &Args) {
    let layered_graph = |modules| {
        layered(&Layered {
            modules,
            layers: 8,
            out_degree: 2,
            feedback: 0.0,
            seed: 1,
        })
    };
    // (name, graph builder, d, q, in the quick set)
    type Make = Box<dyn Fn() -> InformationGraph>;
    let rows: Vec<(&str, Make, usize, usize, bool)> = vec![
        (
            "complete digraph, 30 modules",
            Box::new(|| complete_digraph(30)),
            2,
            1,
            true,
        ),
        ("AUV", Box::new(dyndiag_examples::auv_software), 2, 1, true),
        ("AUV", Box::new(dyndiag_examples::auv_software), 64, 64, false),
        (
            "layered 10^4 / 8 layers",
            Box::new(move || layered_graph(10_000)),
            2,
            1,
            true,
        ),
        (
            "layered 10^5 / 8 layers",
            Box::new(move || layered_graph(100_000)),
            2,
            1,
            false,
        ),
    ];
    println!("### Graphs");
    println!();
    links_note(args.how);
    staged_equals_pipeline(args.how);
    println!(
        "| graph | modules | edges | d/q | chains | longest chain | faults | undetectable | missed | tests | test periods | cover, s | links drawn + checked, s | synthesis, s | verification, s | export, s | total, s | peak heap |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut checks = Vec::new();
    for (label, make, d, q, quick) in rows {
        let name = format!("{label} d={d} q={q}");
        if !args.wants(&name, quick) {
            continue;
        }
        eprintln!("{name} ...");
        let g = make();
        let o = opts(dims(d, q));
        let ((cover, cover_time, mut built), peak) = dyndiag_benchutil::peak_heap(|| {
            let t = Instant::now();
            let cover = min_path_cover(&g);
            let cover_time = t.elapsed();
            let built = build_stages(&g, &cover.paths, &o, args.how);
            (cover, cover_time, built)
        });
        assert!(cover.check(&g).is_ok());
        retime(&mut built, || build_stages(&g, &cover.paths, &o, args.how));
        let total: Counts = built.report.total();
        assert_eq!(total.missed, 0);
        println!(
            "| {label} | {} | {} | {d}/{q} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} MiB |",
            g.module_count(),
            g.edges().len(),
            built.model.chains.len(),
            built.model.chains.iter().map(Chain::len).max().unwrap_or(0),
            total.faults,
            total.undetectable,
            total.missed,
            built.model.test_count(),
            built.model.test_periods(),
            secs(cover_time),
            secs(built.draw),
            secs(built.synth),
            secs(built.verify),
            built.export.map_or_else(|| "—".to_string(), secs),
            match built.export {
                Some(e) => secs(cover_time + built.draw + built.synth + built.verify + e),
                None => format!(
                    "{} (no export)",
                    secs(cover_time + built.draw + built.synth + built.verify)
                ),
            },
            dyndiag_benchutil::mib(peak),
        );
        std::io::stdout().flush().ok();
        let c = check_independently(&built, &o, args.how);
        checks.push(check_row(&name, &c));
    }
    print_checks(&checks);
}

fn main() {
    let args = Args::parse();
    if args.chains {
        long_chains(&args);
        println!();
    }
    if args.graphs {
        graphs(&args);
    }
}
