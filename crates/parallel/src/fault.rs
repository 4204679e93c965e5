//! The fault class: every single addressing fault of a chain's exchanges, and single-entry distortions of
//! its link matrices (`docs/parallel-model.md`, "The fault class").

use std::borrow::Cow;
use std::fmt;

use crate::chain::{Chain, Link, LinkMatrix, Op, Program, Source};

/// The kinds of fault, for per-kind reporting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// The session does nothing (at σ = n the DT receives the all-zero word).
    Lost,
    /// The word goes to the wrong link.
    WrongReceiver,
    /// The receiving link takes the word of the wrong link.
    WrongSource,
    /// The session is executed twice in a row.
    Duplicated,
    /// One entry of one `f`, `g` or `h` is inverted.
    BitFlip,
}

impl FaultKind {
    /// All kinds, in report order.
    pub const ALL: [FaultKind; 5] = [
        FaultKind::Lost,
        FaultKind::WrongReceiver,
        FaultKind::WrongSource,
        FaultKind::Duplicated,
        FaultKind::BitFlip,
    ];
    /// The kind's name as in reports and JSON.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Lost => "lost",
            FaultKind::WrongReceiver => "wrong-receiver",
            FaultKind::WrongSource => "wrong-source",
            FaultKind::Duplicated => "duplicated",
            FaultKind::BitFlip => "bit-flip",
        }
    }
}

/// One single fault of one chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fault {
    /// Session `session` does nothing.
    Lost {
        /// The session σ.
        session: usize,
    },
    /// In session `session < n`, the word goes to link `to` instead of the proper receiver.
    WrongReceiver {
        /// The session σ.
        session: usize,
        /// The link that wrongly receives.
        to: usize,
    },
    /// In session `session ≥ 1`, the receiver (or, at σ = n, the DT) takes `h_from x_from`.
    WrongSource {
        /// The session σ.
        session: usize,
        /// The link whose word is wrongly taken.
        from: usize,
    },
    /// Session `session` is executed twice in a row.
    Duplicated {
        /// The session σ.
        session: usize,
    },
    /// Entry `(row, col)` of matrix `matrix` of link `link` is inverted.
    BitFlip {
        /// The link.
        link: usize,
        /// Which matrix.
        matrix: LinkMatrix,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
}

impl Fault {
    /// The kind of the fault.
    pub fn kind(&self) -> FaultKind {
        match self {
            Fault::Lost { .. } => FaultKind::Lost,
            Fault::WrongReceiver { .. } => FaultKind::WrongReceiver,
            Fault::WrongSource { .. } => FaultKind::WrongSource,
            Fault::Duplicated { .. } => FaultKind::Duplicated,
            Fault::BitFlip { .. } => FaultKind::BitFlip,
        }
    }

    /// The session the fault is tied to (bit flips act in every session that uses the matrix).
    pub fn session(&self) -> Option<usize> {
        match *self {
            Fault::Lost { session }
            | Fault::WrongReceiver { session, .. }
            | Fault::WrongSource { session, .. }
            | Fault::Duplicated { session } => Some(session),
            Fault::BitFlip { .. } => None,
        }
    }

    /// The faulty behaviour: links (changed only for bit flips) and program.
    pub fn apply<'a>(&self, chain: &'a Chain) -> (Cow<'a, [Link]>, Program) {
        let n = chain.len();
        let mut program = Program::nominal(n);
        let mut links = Cow::Borrowed(chain.links.as_slice());
        match *self {
            Fault::Lost { session } => program.sessions[session].clear(),
            Fault::WrongReceiver { session, to } => {
                let src = if session == 0 {
                    Source::Input
                } else {
                    Source::Link(session - 1)
                };
                program.sessions[session] = vec![Op::Update { target: to, src }];
            }
            Fault::WrongSource { session, from } => {
                program.sessions[session] = if session == n {
                    vec![Op::Output { src: from }]
                } else {
                    vec![Op::Update {
                        target: session,
                        src: Source::Link(from),
                    }]
                };
            }
            Fault::Duplicated { session } => {
                let op = program.sessions[session][0];
                program.sessions[session].push(op);
            }
            Fault::BitFlip {
                link,
                matrix,
                row,
                col,
            } => {
                links.to_mut()[link].matrix_mut(matrix).flip(row, col);
            }
        }
        (links, program)
    }
}

impl fmt::Display for Fault {
    /// Human-readable, 1-based link numbers as in the paper (`link 1` is the first link of the chain).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Fault::Lost { session } => write!(f, "lost exchange in session {session}"),
            Fault::WrongReceiver { session, to } => {
                write!(
                    f,
                    "session {session} sends to link {} instead of link {}",
                    to + 1,
                    session + 1
                )
            }
            Fault::WrongSource { session, from } => {
                write!(
                    f,
                    "session {session} takes the word of link {} instead of link {}",
                    from + 1,
                    session
                )
            }
            Fault::Duplicated { session } => write!(f, "session {session} executed twice"),
            Fault::BitFlip {
                link,
                matrix,
                row,
                col,
            } => {
                let m = match matrix {
                    LinkMatrix::F => "f",
                    LinkMatrix::G => "g",
                    LinkMatrix::H => "h",
                };
                write!(f, "entry ({row}, {col}) of {m} of link {} inverted", link + 1)
            }
        }
    }
}

/// The number of faults of the class of a chain of `n` links with state dimension `d` and words of `q`
/// bits: `2N + 2(n−1)·n + n(d² + 2dq)` with `N = n + 1`. O(1).
pub fn count(n: usize, d: usize, q: usize) -> usize {
    let sessions = n + 1;
    2 * sessions + 2 * n * n.saturating_sub(1) + n * (d * d + 2 * d * q)
}

/// The fault of index `i` in the order of [`enumerate`], computed from the index (so that a chain's
/// whole class can be visited without holding it: it has O(n²) faults). O(1).
///
/// # Panics
/// If `i >= count(n, d, q)`.
pub fn fault_at(n: usize, d: usize, q: usize, i: usize) -> Fault {
    let sessions = n + 1;
    let mut i = i;
    if i < sessions {
        return Fault::Lost { session: i };
    }
    i -= sessions;
    let others = n.saturating_sub(1);
    if i < n * others {
        let (session, k) = (i / others, i % others);
        let to = if k < session { k } else { k + 1 };
        return Fault::WrongReceiver { session, to };
    }
    i -= n * others;
    if i < n * others {
        let (session, k) = (1 + i / others, i % others);
        let from = if k + 1 < session { k } else { k + 1 };
        return Fault::WrongSource { session, from };
    }
    i -= n * others;
    if i < sessions {
        return Fault::Duplicated { session: i };
    }
    i -= sessions;
    let per_link = d * d + 2 * d * q;
    let link = i / per_link;
    assert!(link < n, "fault index out of range");
    let mut k = i % per_link;
    let (matrix, cols) = if k < d * d {
        (LinkMatrix::F, d)
    } else if k < d * d + d * q {
        k -= d * d;
        (LinkMatrix::G, q)
    } else {
        k -= d * d + d * q;
        (LinkMatrix::H, d)
    };
    Fault::BitFlip {
        link,
        matrix,
        row: k / cols,
        col: k % cols,
    }
}

/// Every fault of the class for a chain of `n` links with word dimensions `dims`, in a fixed order:
/// lost (each session), wrong receiver (σ < n, each other link), wrong source (σ ≥ 1, each other link),
/// duplicated (each session), bit flips (each entry of each matrix of each link).
///
/// Count: `N + 2(n−1)·n + N + n(d² + 2dq)` with `N = n + 1` — O(n² + n d²).
pub fn enumerate(chain: &Chain) -> Vec<Fault> {
    let n = chain.len();
    let mut faults = Vec::new();
    for session in 0..=n {
        faults.push(Fault::Lost { session });
    }
    for session in 0..n {
        for to in (0..n).filter(|&r| r != session) {
            faults.push(Fault::WrongReceiver { session, to });
        }
    }
    for session in 1..=n {
        for from in (0..n).filter(|&r| r != session - 1) {
            faults.push(Fault::WrongSource { session, from });
        }
    }
    for session in 0..=n {
        faults.push(Fault::Duplicated { session });
    }
    for (link, l) in chain.links.iter().enumerate() {
        for matrix in [LinkMatrix::F, LinkMatrix::G, LinkMatrix::H] {
            let m = l.matrix(matrix);
            for row in 0..m.rows() {
                for col in 0..m.cols() {
                    faults.push(Fault::BitFlip {
                        link,
                        matrix,
                        row,
                        col,
                    });
                }
            }
        }
    }
    faults
}
