//! `dyndiag`: the command-line tool. A thin layer over the library crates: parse flags, call the
//! library, print tables or write JSON.

use std::io::{self, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod commands;
mod evaluate;
mod functional;
mod live;
mod model;
mod output;
mod replay;
mod system;

/// Diagnostic tools for real-time information-processing and control systems, built from models of
/// dynamic systems.
#[derive(Parser, Debug)]
#[command(name = "dyndiag", version, about, long_about = None, propagate_version = true)]
struct Cli {
    /// No progress on standard error (bars, progress lines, stage lines); warnings and errors are
    /// still written.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Seconds between progress lines when standard error is not a terminal (0: a line at every
    /// report; for tests).
    #[arg(
        long,
        value_name = "SECONDS",
        global = true,
        hide = true,
        default_value_t = 10.0
    )]
    progress_every: f64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate an information graph (TOML, or DOT if the name ends in .dot/.gv).
    ///
    /// Exits 0 if the graph is valid; otherwise prints every problem with its file, line and item, and
    /// exits 1.
    Check {
        /// The information graph file.
        graph: PathBuf,
    },
    /// Find a minimum set of computational paths covering every exchange of an information graph.
    ///
    /// Prints a table (path number, length in modules, modules) and the certificate of minimality.
    /// With --max-length N, no path has more than N modules: more, shorter paths (shorter chains and
    /// tests), with a proven lower bound on their number and whether it is met (docs/path-cover.md).
    Paths {
        /// The information graph file.
        graph: PathBuf,
        /// Most modules a path may have (at least 2). An exchange on no input→output walk that short is
        /// an error naming it and the smallest length that fits.
        #[arg(long, value_name = "N")]
        max_length: Option<usize>,
        /// Also write the paths as `dyndiag.paths.v1` JSON to FILE (`-` for standard output).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Build the parallel model of a graph: one chain of GF(2) links per computational path, with a
    /// complete test set and reference responses, verified by fault simulation.
    ///
    /// Prints the chains, the fault-simulation results per fault kind and the localisation resolution.
    Synth {
        /// The information graph file.
        graph: PathBuf,
        /// State dimension d of every link (the default 1 gives the smallest model; see docs/parallel-model.md).
        #[arg(long, value_name = "d", default_value_t = 1)]
        link_dim: usize,
        /// Bits per test word, q = p (must divide d).
        #[arg(long, value_name = "q", default_value_t = 1)]
        word_bits: usize,
        /// Seed of the links and candidate tests (SplitMix64).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Chains over paths of at most N modules (as `dyndiag paths --max-length N`): more, shorter
        /// chains, shorter tests (default: the minimum number of paths, whatever their length).
        #[arg(long, value_name = "N")]
        max_length: Option<usize>,
        /// Write the model, tests and references as dyndiag.parallel-model.v1 JSON to FILE (`-`: stdout).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Fault-simulate a parallel model (dyndiag.parallel-model.v1 JSON) against its tests.
    ///
    /// Prints faults / detected / undetectable / missed per fault kind. Exits 1 if a detectable fault is
    /// missed or a reference is not the fault-free response.
    Verify {
        /// The model file written by `dyndiag synth --json`.
        model: PathBuf,
        /// Write the summary as JSON to FILE (`-`: stdout).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Localise a fault from the chains that failed their tests (the syndrome).
    ///
    /// Without --failed, prints the diagnostic resolution of the model.
    Localise {
        /// The model file written by `dyndiag synth --json`.
        model: PathBuf,
        /// Failed chains, by id, e.g. `3,7,12`.
        #[arg(long, value_name = "IDS", value_parser = model::parse_failed)]
        failed: Option<model::ChainIds>,
        /// Write the answer as JSON to FILE (`-`: stdout).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Draw an information graph with every computational path in its own colour (the paper's Figure 2).
    ///
    /// From a graph file (TOML/DOT) the paths are its minimum cover; from a model file (.json) its
    /// chains. SVG is drawn by dyndiag itself (no Graphviz needed); DOT is for Graphviz users.
    Render {
        /// A graph file (.toml, .dot, .gv) or a model file (.json).
        input: PathBuf,
        /// Write an SVG drawing to FILE.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Write Graphviz DOT (paths as coloured edges) to FILE.
        #[arg(long, value_name = "FILE")]
        dot: Option<PathBuf>,
    },
    /// Simulate a plant with its banks of observers: one CSV row per sample and/or an SVG plot of the
    /// run.
    ///
    /// CSV columns: t, u, y, x0…, truth; per bank B and hypothesis H of a Luenberger bank
    /// B.H.xhat0…, B.H.residual; of an interval bank B.H.lo0…, B.H.hi0…, B.H.ylo, B.H.yhi,
    /// B.H.consistent; and B.decision. Row k is the sample at t_k: the estimates and bounds are those
    /// of the state x_k of the same row (before the observer takes in y_k), the residual, envelope
    /// [ylo, yhi] and consistency those of y_k. A plant of several inputs and outputs has a column
    /// per input and per output, named as the plant names them, in place of u and y, and
    /// B.H.residual.OUT, B.H.ylo.OUT, B.H.yhi.OUT per output OUT.
    ///
    /// SVG: panels over time — y with each interval bank's output envelopes, each Luenberger bank's
    /// residuals (a panel per output with several), and the true hypothesis with every bank's
    /// decisions.
    #[command(group(clap::ArgGroup::new("outputs").required(true).multiple(true).args(["csv", "svg"])))]
    Simulate {
        /// The plant file (TOML).
        plant: PathBuf,
        /// The fault hypothesis that switches in the true system (as the file says), or `none`
        /// (default: the first fault hypothesis).
        #[arg(long, value_name = "NAME|none")]
        fault: Option<String>,
        /// Relative size of the fault's relative deviations (e.g. 0.5 for 50 %; default: as written).
        #[arg(long, value_name = "SIZE")]
        fault_size: Option<f64>,
        /// Scale of every disturbance amplitude (and of the interval observers' bounds).
        #[arg(long, value_name = "SCALE", default_value_t = 1.0)]
        disturbance_scale: f64,
        /// Seed of the run (SplitMix64).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Duration in seconds (default: the file's).
        #[arg(long)]
        duration: Option<f64>,
        /// Only this bank.
        #[arg(long)]
        bank: Option<String>,
        /// The CSV file to write (`-`: standard output).
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// The SVG plot of the run to write (`-`: standard output).
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
    /// Run the banks of a plant offline on a logged run: a CSV with a header and one row per sample
    /// (columns t, u, y and, when known, truth; other columns ignored), as `simulate --csv` writes it
    /// or a vehicle's log converted to it. A plant of several inputs and outputs reads a column per
    /// input and one per output, named as the plant names them (or as the column options say).
    ///
    /// Row k must be the sample at t = k·h, h the plant's sample time (within 10⁻⁶·h). Prints each
    /// bank's decisions (how many chose each hypothesis, how many were undetermined) and, when the
    /// log has a truth column (hypothesis names), the wrong decisions as `simulate` counts them. A
    /// log written by `simulate` gives the same decisions as the simulated run.
    ///
    /// --csv writes t and BANK.decision per sample (the decision in force, as in `simulate`'s CSV);
    /// --json writes dyndiag.replay.v1 (every decision instant, the counts).
    Replay {
        /// The plant file (TOML).
        plant: PathBuf,
        /// The log (CSV).
        log: PathBuf,
        /// Relative size of the fault hypotheses the banks are designed for (default: as written).
        #[arg(long, value_name = "SIZE")]
        fault_size: Option<f64>,
        /// Scale of the disturbance bounds the interval banks assume.
        #[arg(long, value_name = "SCALE", default_value_t = 1.0)]
        disturbance_scale: f64,
        /// Only this bank.
        #[arg(long)]
        bank: Option<String>,
        /// The log's column of sample instants, s.
        #[arg(long, default_value = "t", value_name = "NAME")]
        time_column: String,
        /// The log's column of the input u; for a plant of several inputs, one column per input,
        /// comma-separated, in the plant's order (default: u, or the plant's input names).
        #[arg(long, value_name = "NAME[,NAME…]")]
        input_column: Option<String>,
        /// The log's column of the measured output y; for a plant of several outputs, one column
        /// per output, comma-separated, in the plant's order (default: y, or the plant's output
        /// names).
        #[arg(long, value_name = "NAME[,NAME…]")]
        output_column: Option<String>,
        /// The log's column of the true hypothesis (names); given, it must be present (default: a
        /// column `truth` is used when there is one).
        #[arg(long, value_name = "NAME")]
        truth_column: Option<String>,
        /// Write t and each bank's decision in force per sample to FILE (`-`: standard output).
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Write the decisions as JSON (dyndiag.replay.v1) to FILE (`-`: standard output, alone).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Monte Carlo evaluation of every bank of a plant over a grid of fault sizes and disturbance
    /// levels: the probability of a wrong decision with its 95 % interval (the paper's Figure 3).
    ///
    /// Every fault hypothesis of the file is evaluated, each in runs of its own (counts per cell and
    /// per hypothesis). Also per bank and cell: the decision latency after each fault switch and the
    /// false-alarm rate in fault-free runs; settings written "tune" are chosen on tuning runs of their
    /// own. Deviations that make a parameter 0 or reverse its sign are warned about on stderr.
    ///
    /// Writes DIR/results.json (dyndiag.evaluation.v2), DIR/results.csv, DIR/figure3.svg and
    /// DIR/banks.svg at the end, into a staging folder swapped in whole for DIR (an interrupted
    /// campaign or a failed write leaves DIR as it was; other files in DIR are kept).
    /// Identical results for any --threads.
    ///
    /// With --shard I/N, runs slice I of N of the campaign's runs (and every tuning run) and writes
    /// DIR/shard.json only; `dyndiag merge` puts the N shards together into the same files, with the
    /// same results (docs/evaluation.md, "Campaigns on several machines").
    Evaluate {
        /// The plant file (TOML).
        plant: PathBuf,
        /// Runs per cell and fault hypothesis (a system file's `runs` for `dyndiag run` defaults to
        /// 100 instead: a whole-system run does every other level too).
        #[arg(long, value_name = "N", default_value_t = 200)]
        runs: usize,
        /// Fault-free runs per cell (false-alarm rate).
        #[arg(long, value_name = "N", default_value_t = 50)]
        fault_free_runs: usize,
        /// Runs per cell and fault hypothesis on which settings written "tune" are chosen (never
        /// evaluated); 0: no tuning, the grid's default is used.
        #[arg(long, value_name = "N", default_value_t = 20)]
        tuning_runs: usize,
        /// Master seed (run r of fault hypothesis i in cell c draws from SplitMix64 seeded from
        /// (seed, i, c, r); docs/evaluation.md).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// The grid's fault sizes (relative sizes of the faults' relative deviations, as
        /// `simulate --fault-size`), comma-separated.
        #[arg(long, value_name = "LIST", default_value = "0.1,0.5,1.0", value_parser = evaluate::parse_list, alias = "faults")]
        fault_sizes: evaluate::List,
        /// The grid's disturbance scales (of every disturbance amplitude and of the interval
        /// observers' bounds, as `simulate --disturbance-scale`), comma-separated.
        #[arg(long, value_name = "LIST", default_value = "0.1,0.5,1.0", value_parser = evaluate::parse_list, alias = "disturbances")]
        disturbance_scales: evaluate::List,
        /// Output folder, replaced as a whole once every file is written; files of yours in it are
        /// kept (docs/outputs.md).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Run only shard I of N (0 <= I < N): consecutive runs, about 1/N of the evaluated and
        /// fault-free runs, each drawing what it draws in the whole campaign, and every tuning run;
        /// write DIR/shard.json for `dyndiag merge`.
        #[arg(long, value_name = "I/N")]
        shard: Option<dyndiag_campaign::Shard>,
    },
    /// Put the shards of a campaign (`dyndiag evaluate --shard I/N`) together: the files
    /// `dyndiag evaluate` writes, with the same results (bit for bit but the timing).
    ///
    /// Reads DIR/shard.json from every DIR given (or a shard file given itself), in any order, and
    /// checks that they make one campaign: the same plant file (its SHA-256), seed, options and
    /// shard count, every shard 0..N once; an error names the file otherwise. Writes OUT/results.json
    /// (its timing: the shards' seconds added up), OUT/results.csv, OUT/figure3.svg and
    /// OUT/banks.svg, into a staging folder swapped in whole for OUT.
    Merge {
        /// The shards' output folders (or their shard.json files).
        #[arg(required = true, value_name = "DIR")]
        shards: Vec<PathBuf>,
        /// Output folder, replaced as a whole once every file is written; files of yours in it are
        /// kept (docs/outputs.md).
        #[arg(long, value_name = "OUT")]
        out: PathBuf,
    },
    /// Print the observer design of every bank: gains, poles, transform and its condition number,
    /// predicted steady-state envelope widths; then the outlook: per bank, fault size and disturbance
    /// level, whether each hypothesis can be told from each other one (through the input at all, and
    /// how its signature stands against the interval envelope or the residual noise).
    ///
    /// With --optimise, also search for the poles of every interval bank (interval, tang-interval)
    /// that minimise its widest predicted output envelope (--objective width) or its wrong
    /// decisions on simulated runs of their own at one cell (--objective decisions), and print them
    /// as a `poles = [...]` line to paste into the bank's table.
    Design {
        /// The plant file (TOML).
        plant: PathBuf,
        /// The outlook's fault sizes (what each bank can tell at each size and scale; default
        /// 0.1,0.5,1.0 — those the file's deviations allow), as `evaluate --fault-sizes`.
        #[arg(long, value_name = "LIST", value_parser = evaluate::parse_list, alias = "faults")]
        fault_sizes: Option<evaluate::List>,
        /// The outlook's disturbance scales, as `evaluate --disturbance-scales`.
        #[arg(long, value_name = "LIST", default_value = "0.1,0.5,1.0", value_parser = evaluate::parse_list, alias = "disturbances")]
        disturbance_scales: evaluate::List,
        /// Optimise the poles of the interval banks (Nelder–Mead over real, distinct poles).
        #[arg(long)]
        optimise: bool,
        /// Range of the poles searched, LO,HI with LO < HI < 0 (extended to contain the bank's own).
        #[arg(long, value_name = "LO,HI", default_value = "-400,-0.1", value_parser = evaluate::parse_list, allow_hyphen_values = true, requires = "optimise")]
        pole_range: evaluate::List,
        /// What to minimise: `width` (the widest predicted envelope) or `decisions` (wrong decisions
        /// on simulated runs of their own at one cell: --fault-size, --disturbance-scale, --runs,
        /// --seed).
        #[arg(long, value_enum, default_value = "width", requires = "optimise")]
        objective: functional::Objective,
        /// Fault size of the cell for `--objective decisions` (as `simulate --fault-size`).
        #[arg(long, value_name = "SIZE", default_value_t = 0.5, requires = "optimise")]
        fault_size: f64,
        /// Disturbance scale of the cell for `--objective decisions` (as `simulate
        /// --disturbance-scale`).
        #[arg(
            long,
            value_name = "SCALE",
            default_value_t = 1.0,
            requires = "optimise",
            alias = "disturbance"
        )]
        disturbance_scale: f64,
        /// Simulated runs for `--objective decisions` (fewer than `evaluate --runs`: the search
        /// simulates every design it tries on all of them).
        #[arg(long, value_name = "N", default_value_t = 8, requires = "optimise")]
        runs: usize,
        /// Seed of those runs (a stream of their own, never a campaign's evaluated runs).
        #[arg(long, default_value_t = 1, requires = "optimise")]
        seed: u64,
        /// Also write the optimised poles as JSON (`-` for standard output).
        #[arg(long, value_name = "FILE", requires = "optimise")]
        json: Option<PathBuf>,
    },
    /// Run a live system with the parallel model built in: every module a process (udp) or thread
    /// (inproc) exchanging real messages with test words, the diagnostic tool checking responses online.
    ///
    /// Fault specs: lost:A->B, misroute:A->B:C, duplicate:A->B, wrong-source:A->B:C, crash:A, stall:A,
    /// each with an optional @P (from period P). The first line printed is the verdict. Exits 0 whether
    /// or not a fault was found.
    Live {
        /// An information graph (its model is synthesised) or a model file (.json).
        graph: PathBuf,
        /// udp (one OS process per module, on 127.0.0.1), inproc (threads) or lockstep
        /// (deterministic). udp by default: this command runs the system as deployed, real
        /// processes and datagrams; a system file's live run (`dyndiag run`) defaults to inproc,
        /// which needs no processes or ports.
        #[arg(long, value_name = "TRANSPORT", default_value = "udp")]
        transport: String,
        /// Periods to run (a system file's live run has the same default).
        #[arg(long, value_name = "N", default_value_t = 200)]
        periods: u64,
        /// Seed of the links and of the random delays.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A fault to inject (repeatable).
        #[arg(long, value_name = "SPEC")]
        inject: Vec<String>,
        /// Write the report as JSON to FILE (`-`: stdout).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
        /// State dimension d of every link (when synthesising from a graph).
        #[arg(long, value_name = "d", default_value_t = 1)]
        link_dim: usize,
        /// Bits per test word (when synthesising from a graph).
        #[arg(long, value_name = "q", default_value_t = 1)]
        word_bits: usize,
        /// Chains over paths of at most N modules (when synthesising from a graph; as `dyndiag paths
        /// --max-length N`).
        #[arg(long, value_name = "N")]
        max_length: Option<usize>,
        /// Largest random delay before each send, in microseconds (a system file's live run has
        /// the same default).
        #[arg(long, value_name = "US", default_value_t = 200)]
        jitter_us: u64,
        /// A module that holds a period up although all its inputs were sent to it is declared down
        /// after this many milliseconds (the protocol's only timeout: it voids tests, never alarms).
        #[arg(
            long,
            value_name = "MS",
            default_value_t = 1000,
            alias = "response-timeout-ms"
        )]
        stall_timeout_ms: u64,
        /// Read the run's authentication key (64 hex digits) from FILE, which only its owner may
        /// read; default: a fresh random key per run, handed to the processes on their standard input.
        #[arg(long, value_name = "FILE")]
        key_file: Option<PathBuf>,
        /// Write the address book of the UDP run (ports, session) to FILE once known.
        #[arg(long, value_name = "FILE", hide = true)]
        ports_file: Option<PathBuf>,
        /// Run the regular traffic only, without the parallel model (for overhead measurements).
        #[arg(long)]
        no_model: bool,
    },
    #[command(name = "__live-node", hide = true)]
    LiveNode { session: PathBuf, module: usize },
    #[command(name = "__live-dt", hide = true)]
    LiveDt { session: PathBuf },
    /// Run every level of a system described in a system file (see examples/auv/system.toml): the
    /// parallel model (paths, tests, fault simulation, localisation), a live run with a fault injected,
    /// and the observer-bank campaign of every dynamic unit; then write the report.
    ///
    /// Writes DIR/report.html (self-contained), DIR/report.md and the JSON and SVG files of every step,
    /// at the end, into a staging folder swapped in whole for DIR (a failure leaves DIR as it was;
    /// other files in DIR are kept).
    ///
    /// Keys the system file leaves out get the defaults of the commands that run each level alone
    /// (`link_dim`, `word_bits`, `seed` 1; live `periods` 200 and `jitter_us` 200, as `live`), but
    /// two: `units[i].runs` is 100 (`evaluate --runs` is 200: the campaigns are most of a system
    /// run's time, and its report should come in seconds) and `computing.live.transport` is
    /// "inproc" (`live --transport` is udp: threads need no processes or ports, so a system run
    /// works in a sandbox). docs/system.md lists them.
    Run {
        /// The system file (TOML).
        system: PathBuf,
        /// Output folder, replaced as a whole once every file is written; files of yours in it are
        /// kept (docs/outputs.md).
        #[arg(long, value_name = "DIR", default_value = "dyndiag-report")]
        out: PathBuf,
    },
    /// Run dyndiag on the built-in AUV navigation example (no arguments needed).
    Demo {
        /// Folder for the files the demo writes, replaced as a whole once every file is written;
        /// files of yours in it are kept (docs/outputs.md).
        #[arg(long, value_name = "DIR", default_value = "dyndiag-demo")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !(cli.progress_every.is_finite() && cli.progress_every >= 0.0) {
        let _ = writeln!(
            io::stderr(),
            "--progress-every {}: give seconds >= 0",
            cli.progress_every
        );
        return ExitCode::FAILURE;
    }
    output::configure_progress(output::Settings {
        quiet: cli.quiet,
        every: std::time::Duration::from_secs_f64(cli.progress_every),
    });
    let result = match cli.command {
        Command::Check { graph } => commands::check(&graph),
        Command::Paths {
            graph,
            max_length,
            json,
        } => commands::paths(&graph, max_length, json.as_deref()),
        Command::Synth {
            graph,
            link_dim,
            word_bits,
            seed,
            max_length,
            json,
        } => model::synth(
            &graph,
            dyndiag_parallel::chain::WordDims {
                state: link_dim,
                word: word_bits,
            },
            seed,
            max_length,
            json.as_deref(),
        ),
        Command::Verify { model, json } => model::verify_cmd(&model, json.as_deref()),
        Command::Localise { model, failed, json } => {
            model::localise_cmd(&model, failed.as_ref().map(|f| f.0.as_slice()), json.as_deref())
        }
        Command::Render { input, svg, dot } => model::render_cmd(&input, svg.as_deref(), dot.as_deref()),
        Command::Live {
            graph,
            transport,
            periods,
            seed,
            inject,
            json,
            link_dim,
            word_bits,
            max_length,
            jitter_us,
            stall_timeout_ms,
            key_file,
            ports_file,
            no_model,
        } => live::live(&live::LiveArgs {
            input: graph,
            transport,
            periods,
            seed,
            inject,
            json,
            dims: dyndiag_parallel::chain::WordDims {
                state: link_dim,
                word: word_bits,
            },
            jitter_us,
            stall_timeout_ms,
            key_file,
            ports_file,
            no_model,
            max_len: max_length,
        }),
        Command::Simulate {
            plant,
            fault,
            fault_size,
            disturbance_scale,
            seed,
            duration,
            bank,
            csv,
            svg,
        } => functional::simulate(&functional::SimulateArgs {
            plant,
            fault,
            fault_size,
            disturbance_scale,
            seed,
            duration,
            bank,
            csv,
            svg,
        }),
        Command::Replay {
            plant,
            log,
            fault_size,
            disturbance_scale,
            bank,
            time_column,
            input_column,
            output_column,
            truth_column,
            csv,
            json,
        } => replay::replay(&replay::ReplayArgs {
            plant,
            log,
            fault_size,
            disturbance_scale,
            bank,
            time_column,
            input_column,
            output_column,
            truth_column,
            csv,
            json,
        }),
        Command::Design {
            plant,
            fault_sizes,
            disturbance_scales,
            optimise,
            pole_range,
            objective,
            fault_size,
            disturbance_scale,
            runs,
            seed,
            json,
        } => {
            // With `--json -` standard output carries the JSON only.
            let quiet = optimise && json.as_deref() == Some(std::path::Path::new("-"));
            let guarded = output::refuse_same_files(&[&plant], &output::files(&[json.as_deref()]));
            let printed = if quiet {
                guarded
            } else {
                guarded.and_then(|()| {
                    functional::design_cmd(
                        &plant,
                        fault_sizes.as_ref().map(|f| &f.0[..]),
                        &disturbance_scales.0,
                    )
                })
            };
            printed.and_then(|()| {
                if optimise {
                    functional::optimise_cmd(&functional::OptimiseArgs {
                        plant,
                        range: pole_range.0,
                        objective,
                        fault_size,
                        disturbance_scale,
                        runs,
                        seed,
                        json,
                    })
                } else {
                    Ok(())
                }
            })
        }
        Command::Evaluate {
            plant,
            runs,
            fault_free_runs,
            tuning_runs,
            seed,
            threads,
            fault_sizes,
            disturbance_scales,
            out,
            shard,
        } => {
            let defaults = dyndiag_campaign::CampaignOptions::default();
            let opts = dyndiag_campaign::CampaignOptions {
                runs,
                seed,
                threads: threads.unwrap_or(defaults.threads),
                faults: fault_sizes.0,
                disturbances: disturbance_scales.0,
                fault_free_runs,
                tuning_runs,
            };
            evaluate::run(&plant, &opts, &out, shard)
        }
        Command::Merge { shards, out } => evaluate::merge_cmd(&shards, &out),
        Command::LiveNode { session, module } => {
            dyndiag_live::process::node_process(&session, module).map_err(|e| anyhow::anyhow!(e))
        }
        Command::LiveDt { session } => {
            dyndiag_live::process::dt_process(&session).map_err(|e| anyhow::anyhow!(e))
        }
        Command::Run { system, out } => system::run(&system, &out),
        Command::Demo { out } => system::demo(&out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed pipe (`dyndiag paths g.toml | head`) is not an error worth a message.
            if let Some(io) = e.downcast_ref::<io::Error>() {
                if io.kind() == io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            let _ = writeln!(io::stderr(), "{}", with_causes(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, `error: cause: …`, each cause left out when the text before already
/// says it (many errors include their cause in their own message: printed as a chain it would appear
/// twice).
fn with_causes(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parsed(args: &[&str]) -> String {
        let cli = Cli::try_parse_from(std::iter::once("dyndiag").chain(args.iter().copied()))
            .unwrap_or_else(|e| panic!("{args:?}: {e}"));
        format!("{:?}", cli.command)
    }

    /// Every spelling a release accepted still parses, to the values of today's.
    #[test]
    fn old_spellings_parse_to_the_same_values_as_the_new_ones() {
        let p = "examples/auv/gravimeter.toml";
        let pairs: &[(&[&str], &[&str])] = &[
            (
                &[
                    "evaluate",
                    p,
                    "--faults",
                    "0.2,0.7",
                    "--disturbances",
                    "0.3",
                    "--out",
                    "o",
                ],
                &[
                    "evaluate",
                    p,
                    "--fault-sizes",
                    "0.2,0.7",
                    "--disturbance-scales",
                    "0.3",
                    "--out",
                    "o",
                ],
            ),
            (
                &["evaluate", p, "--faults=0.4", "--disturbances=0,2", "--out", "o"],
                &[
                    "evaluate",
                    p,
                    "--fault-sizes=0.4",
                    "--disturbance-scales=0,2",
                    "--out",
                    "o",
                ],
            ),
            (
                &["design", p, "--faults", "0.25", "--disturbances", "0.75,2"],
                &[
                    "design",
                    p,
                    "--fault-sizes",
                    "0.25",
                    "--disturbance-scales",
                    "0.75,2",
                ],
            ),
            (
                &[
                    "design",
                    p,
                    "--optimise",
                    "--objective",
                    "decisions",
                    "--disturbance",
                    "0.3",
                ],
                &[
                    "design",
                    p,
                    "--optimise",
                    "--objective",
                    "decisions",
                    "--disturbance-scale",
                    "0.3",
                ],
            ),
            (
                &["live", "g.toml", "--response-timeout-ms", "5"],
                &["live", "g.toml", "--stall-timeout-ms", "5"],
            ),
        ];
        for (old, new) in pairs {
            let (o, n) = (parsed(old), parsed(new));
            assert_eq!(o, n, "{old:?} and {new:?}");
            // And not the defaults: the values given are the ones parsed.
            let mut defaults: Vec<&str> = new[..2].to_vec();
            if new[0] == "evaluate" {
                defaults.extend(["--out", "o"]);
            }
            if new.contains(&"--optimise") {
                defaults.extend(["--optimise", "--objective", "decisions"]);
            }
            assert_ne!(n, parsed(&defaults), "{new:?}");
        }
        // `--disturbance` still needs `--optimise`, as `--disturbance-scale` does.
        for flag in ["--disturbance", "--disturbance-scale"] {
            assert!(
                Cli::try_parse_from(["dyndiag", "design", p, flag, "1"]).is_err(),
                "{flag}"
            );
        }
    }

    /// The old spellings are hidden: help shows one vocabulary.
    #[test]
    fn help_shows_only_the_new_spellings() {
        let mut cmd = Cli::command();
        for (sub, new, old) in [
            ("evaluate", "--fault-sizes", "--faults"),
            ("evaluate", "--disturbance-scales", "--disturbances"),
            ("design", "--fault-sizes", "--faults"),
            ("design", "--disturbance-scales", "--disturbances"),
            ("design", "--disturbance-scale ", "--disturbance "),
        ] {
            let help = cmd
                .find_subcommand_mut(sub)
                .unwrap()
                .render_long_help()
                .to_string();
            assert!(help.contains(new), "{sub}: {new}");
            let mentions_old = help
                .split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')')
                .any(|w| w == old.trim());
            assert!(!mentions_old, "{sub} --help shows {old}:\n{help}");
        }
        let top = cmd.render_long_help().to_string();
        assert!(
            top.contains("--quiet") && !top.contains("--progress-every"),
            "{top}"
        );
    }

    #[test]
    fn the_progress_interval_is_seconds_and_hidden() {
        let cli = Cli::try_parse_from(["dyndiag", "check", "g.toml", "--progress-every", "0"]).unwrap();
        assert_eq!(cli.progress_every, 0.0);
        let cli = Cli::try_parse_from(["dyndiag", "-q", "check", "g.toml"]).unwrap();
        assert!(cli.quiet);
        assert_eq!(cli.progress_every, 10.0);
    }
}
