//! Fault injection specifications: `lost:A->B`, `misroute:A->B:C`, `duplicate:A->B`,
//! `wrong-source:A->B:C`, `crash:A`, `stall:A`, each with an optional `@P` (active from period P;
//! default 0).

use std::fmt;

use crate::node::NodeFaults;

/// One injected fault.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct FaultSpec {
    /// As written.
    pub text: String,
    /// The kind: `lost`, `misroute`, `duplicate`, `wrong-source`, `crash`, `stall`.
    pub kind: String,
    /// The exchange `(A, B)` (none for `crash`).
    pub edge: Option<(usize, usize)>,
    /// The third module (`C`) of `misroute` / `wrong-source`, or the crashing or stalling module.
    pub other: Option<usize>,
    /// First period of the fault.
    pub from: u64,
}

/// A spec that cannot be used, with the reason.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecError(pub String);

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SpecError {}

/// Parse a spec against the graph's modules and edges. Never panics.
pub fn parse(text: &str, modules: &[String], edges: &[(usize, usize)]) -> Result<FaultSpec, SpecError> {
    let err = |why: String| SpecError(format!("--inject {text:?}: {why}"));
    let (body, from) = match text.rsplit_once('@') {
        Some((b, p)) => (
            b,
            p.trim()
                .parse::<u64>()
                .map_err(|_| err(format!("{p:?} is not a period number")))?,
        ),
        None => (text, 0),
    };
    let module = |name: &str| {
        modules
            .iter()
            .position(|m| m == name.trim())
            .ok_or_else(|| err(format!("unknown module {:?}", name.trim())))
    };
    let (kind, rest) = body
        .split_once(':')
        .ok_or_else(|| err("expected KIND:...".into()))?;
    let edge = |s: &str| -> Result<(usize, usize), SpecError> {
        let (a, b) = s
            .split_once("->")
            .ok_or_else(|| err(format!("expected A->B, found {s:?}")))?;
        let e = (module(a)?, module(b)?);
        if !edges.contains(&e) {
            return Err(err(format!(
                "{} -> {} is not an exchange of the graph",
                a.trim(),
                b.trim()
            )));
        }
        Ok(e)
    };
    let kind = kind.trim();
    let (e, other) = match kind {
        "lost" | "duplicate" => (Some(edge(rest)?), None),
        "misroute" | "wrong-source" => {
            let (ab, c) = rest
                .rsplit_once(':')
                .ok_or_else(|| err("expected A->B:C".into()))?;
            let e = edge(ab)?;
            let c = module(c)?;
            if (kind == "misroute" && c == e.1) || (kind == "wrong-source" && (c == e.0 || c == e.1)) {
                return Err(err("the third module must differ from the exchange's own".into()));
            }
            (Some(e), Some(c))
        }
        "crash" | "stall" => (None, Some(module(rest)?)),
        _ => {
            return Err(err(format!(
                "unknown kind {kind:?} (lost, misroute, duplicate, wrong-source, crash, stall)"
            )));
        }
    };
    Ok(FaultSpec {
        text: text.to_string(),
        kind: kind.to_string(),
        edge: e,
        other,
        from,
    })
}

/// Distribute specs to the modules that enact them. A wrong source's impostor that fires after the
/// victim in the firing order is read one period late (as over a back edge), so that the fault never
/// makes the victim wait for its own output.
pub fn node_faults(specs: &[FaultSpec], plan: &crate::plan::Plan) -> Vec<NodeFaults> {
    let edges = &plan.edges;
    let mut out = vec![NodeFaults::default(); plan.modules.len()];
    let id = |e: (usize, usize)| edges.iter().position(|&x| x == e).expect("validated edge");
    for s in specs {
        match (s.kind.as_str(), s.edge, s.other) {
            ("lost", Some(e), _) => out[e.0].lost.push((id(e), s.from)),
            ("duplicate", Some(e), _) => out[e.0].duplicate.push((id(e), s.from)),
            ("misroute", Some(e), Some(c)) => out[e.0].misroute.push((id(e), c, s.from)),
            ("wrong-source", Some(e), Some(c)) => {
                let lag = plan.rank[c] >= plan.rank[e.1];
                out[e.1].take_from.push((id(e), c, s.from, lag));
                out[c].impersonate.push((id(e), e.1, s.from));
            }
            ("crash", None, Some(m)) => out[m].crash = Some(s.from),
            ("stall", None, Some(m)) => out[m].stall = Some(s.from),
            _ => {}
        }
    }
    out
}
