//! Random plants of several inputs and outputs written as plant files, for the tests of the outlook,
//! `simulate`, `design` and `replay` on families of plants rather than one example.
//!
//! A plant of the family has n = 2–4 states, p inputs and q outputs; a stable A (eigenvalues near
//! −0.5 … −1.5) whose entry (0, 0) is the parameter `a`, random B and C (C with an identity part, so
//! that (A, C) is observable), one disturbance channel whose column of E holds the parameter `e` (and
//! nothing else does), a sine on every input, and four fault hypotheses: `a` +50 % (seen through
//! the input), `e` +50 % (only in how the disturbance enters: not distinguishable through the
//! input), a sensor bias on the last output and an actuator bias on the last input. With `dead`
//! (and two inputs), the last input's column of B is zero: it reaches no output, and its bias cannot
//! be seen. Two banks: a Luenberger one and an
//! interval one, poles −4, −5, …

#![allow(dead_code)]

use std::fmt::Write as _;

use dyndiag_rng::SplitMix64;

/// The workspace's SplitMix64 (`dyndiag_rng`, not the crates under test) with the draws the
/// family needs.
pub struct Gen(SplitMix64);

impl Gen {
    pub fn new(seed: u64) -> Self {
        Gen(SplitMix64(seed))
    }

    pub fn next(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform in lo..=hi.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() % (hi - lo + 1) as u64) as usize
    }
}

/// How a member of the family is drawn.
#[derive(Clone, Copy, Debug)]
pub struct Shape {
    pub n: usize,
    pub p: usize,
    pub q: usize,
    /// The last input's column of B is zero (p must be 2 then).
    pub dead: bool,
    /// No noise, no disturbance amplitude and an initial box of one point (x(0) = 0, known): the
    /// runs are then the outlook's signatures themselves.
    pub clean: bool,
}

impl Shape {
    /// A random shape with q in 2..=3 and p in 1..=2.
    pub fn draw(g: &mut Gen) -> Shape {
        Shape {
            n: g.int(2, 4),
            p: g.int(1, 2),
            q: g.int(2, 3),
            dead: false,
            clean: false,
        }
    }
}

fn list(v: impl IntoIterator<Item = String>) -> String {
    format!("[{}]", v.into_iter().collect::<Vec<_>>().join(", "))
}

fn names(prefix: &str, k: usize) -> Vec<String> {
    (0..k).map(|i| format!("{prefix}{i}")).collect()
}

/// The input names of a plant of the family.
pub fn input_names(s: &Shape) -> Vec<String> {
    names("drive", s.p)
}

/// The output names of a plant of the family.
pub fn output_names(s: &Shape) -> Vec<String> {
    names("sensor", s.q)
}

/// A plant file of the family.
pub fn plant_toml(g: &mut Gen, s: &Shape) -> String {
    let (n, p, q) = (s.n, s.p, s.q);
    let quoted = |v: &[String]| list(v.iter().map(|x| format!("{x:?}")));
    let mut t = String::new();
    let _ = writeln!(t, "name = \"family {n}x{p}x{q}\"");
    let _ = writeln!(t, "states = {}", quoted(&names("x", n)));
    let _ = writeln!(t, "inputs = {}", quoted(&input_names(s)));
    let _ = writeln!(t, "outputs = {}", quoted(&output_names(s)));
    let a00 = g.range(0.5, 1.5);
    let e0 = g.range(0.5, 1.5);
    let _ = writeln!(t, "[parameters]\na = {a00}\ne = {e0}");
    let _ = writeln!(t, "[model]");
    let rows: Vec<String> = (0..n)
        .map(|i| {
            list((0..n).map(|j| {
                if i == 0 && j == 0 {
                    "\"-a\"".to_string()
                } else if i == j {
                    format!("{}", -g.range(0.5, 1.5))
                } else {
                    format!("{}", g.range(-0.15, 0.15))
                }
            }))
        })
        .collect();
    let _ = writeln!(t, "A = {}", list(rows));
    let rows: Vec<String> = (0..n)
        .map(|_| {
            list((0..p).map(|j| {
                if s.dead && j == p - 1 {
                    "0".to_string()
                } else {
                    format!(
                        "{}",
                        g.range(0.5, 1.5) * if g.uniform() < 0.5 { -1.0 } else { 1.0 }
                    )
                }
            }))
        })
        .collect();
    let _ = writeln!(t, "B = {}", list(rows));
    let rows: Vec<String> = (0..q)
        .map(|c| {
            list((0..n).map(|j| {
                let base = if j == c % n { 1.0 } else { 0.0 };
                format!("{}", base + g.range(-0.3, 0.3))
            }))
        })
        .collect();
    let _ = writeln!(t, "C = {}", list(rows));
    let rows: Vec<String> = (0..n)
        .map(|i| {
            if i == 0 {
                "[\"e\"]".to_string()
            } else {
                format!("[{}]", g.range(0.0, 0.5))
            }
        })
        .collect();
    let _ = writeln!(t, "E = {}", list(rows));
    for name in input_names(s) {
        let _ = writeln!(
            t,
            "[input.{name}]\nkind = \"sine\"\namplitude = {}\nfrequency = {}\noffset = {}",
            g.range(0.5, 2.0),
            g.range(0.1, 0.5),
            g.range(-0.5, 0.5)
        );
    }
    let amplitude = if s.clean { 0.0 } else { 0.05 };
    let _ = writeln!(
        t,
        "[[disturbances]]\nname = \"w\"\nharmonics = [{{ amplitude = {amplitude}, period = 2.0 }}]"
    );
    for name in output_names(s) {
        let sigma = if s.clean { 0.0 } else { g.range(0.005, 0.02) };
        let _ = writeln!(
            t,
            "[noise.{name}]\nsigma = {sigma}\nbandwidth = 10.0\nk = 3.0\nclip = true"
        );
    }
    let half = if s.clean { 0.0 } else { 0.1 };
    let _ = writeln!(
        t,
        "[initial]\nlo = {}\nhi = {}",
        list((0..n).map(|_| format!("{}", -half))),
        list((0..n).map(|_| format!("{half}")))
    );
    let switching = |period: f64| {
        if s.clean {
            "{ kind = \"abrupt\", at = 0.0 }".to_string()
        } else {
            format!("{{ kind = \"periodic\", period = {period}, duty = 0.5, offset = \"random\" }}")
        }
    };
    let last = output_names(s).pop().unwrap_or_default();
    let driven = input_names(s).pop().unwrap_or_default();
    let _ = writeln!(
        t,
        "[[faults]]\nname = \"a-up\"\ndeviations = {{ a = \"+50%\" }}\nswitching = {}",
        switching(3.0)
    );
    let _ = writeln!(
        t,
        "[[faults]]\nname = \"e-up\"\ndeviations = {{ e = \"+50%\" }}\nswitching = {}",
        switching(2.0)
    );
    let _ = writeln!(
        t,
        "[[faults]]\nname = \"bias\"\nadditive = {{ kind = \"sensor-bias\", channel = \"{last}\", size = 0.2 }}\nswitching = {}",
        switching(2.5)
    );
    let _ = writeln!(
        t,
        "[[faults]]\nname = \"offset\"\nadditive = {{ kind = \"actuator-bias\", channel = \"{driven}\", size = 0.3 }}\nswitching = {}",
        switching(3.5)
    );
    let _ = writeln!(t, "[simulation]\nsample_time = 0.01\nduration = 6.0");
    let _ = writeln!(
        t,
        "[observers]\npoles = {}",
        list((0..n).map(|i| format!("{}", -4.0 - i as f64)))
    );
    let _ = writeln!(
        t,
        "[[banks]]\nname = \"residual\"\nkind = \"luenberger\"\n[banks.decision]\nrule = \"smallest-residual\"\nwindow = 0.2\nguard = 1.0\ndecide_every = 0.1"
    );
    let reinit = if s.clean { "never" } else { "on-inconsistency" };
    let _ = writeln!(
        t,
        "[[banks]]\nname = \"envelope\"\nkind = \"interval\"\n[banks.decision]\nrule = \"unique-consistent\"\nundetermined = \"error\"\nreinit = \"{reinit}\"\nguard = 1.0\ndecide_every = 0.1"
    );
    t
}
