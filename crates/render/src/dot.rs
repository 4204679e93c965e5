//! Graphviz DOT output.

use std::fmt::Write;

use dyndiag_draw::path_colors;
use dyndiag_graph::{InformationGraph, ModuleId};

/// `g` with `paths` as Graphviz DOT text, each path in its own colour.
///
/// Every exchange is one DOT edge; the paths over it are a colour list `color="c1:c2:…"`, which
/// Graphviz draws as parallel lines, one per path, in the colours of [`crate::path_colors`] (path `i`,
/// counted from 0, has colour `i`); exchanges on no path are grey and dashed. Inputs are drawn as `cds`
/// tags, outputs as double-bordered boxes, other modules as rounded boxes; the flow runs left to right.
/// Comments at the top list the paths with their colours.
///
/// The text is in the DOT subset that `dyndiag_graph::parse_dot_graph` reads, and reads back as the
/// same graph: the same modules in the same order, the same edges in the same order, roles as
/// `role=input` / `role=output` / `role="input,output"`, long names as `label` and the title as the
/// graph's `label` (so Graphviz shows a module's long name when it has one). Deterministic.
///
/// Complexity: O(V + E + P · max out-degree), P the total length of the paths.
pub fn graph_dot(g: &InformationGraph, paths: &[Vec<ModuleId>]) -> String {
    let n = g.module_count();
    let colours = path_colors(paths.len());
    let mut on: Vec<Vec<usize>> = vec![Vec::new(); g.edges().len()];
    for (i, p) in paths.iter().enumerate() {
        for w in p.windows(2) {
            if w[0] < n && w[1] < n {
                if let Some(e) = g.edge_id(w[0], w[1]) {
                    if on[e].last() != Some(&i) {
                        on[e].push(i);
                    }
                }
            }
        }
    }
    let mut s = String::new();
    s.push_str("// Information graph with its computational paths, one colour per path.\n");
    for (i, p) in paths.iter().enumerate() {
        let names: Vec<&str> = p.iter().map(|&m| if m < n { g.name(m) } else { "?" }).collect();
        let _ = writeln!(
            s,
            "// path {} ({}, {} modules): {}",
            i,
            colours[i],
            p.len(),
            comment(&names.join(" -> "))
        );
    }
    s.push_str("digraph information_graph {\n");
    s.push_str("    graph [rankdir=LR, nodesep=0.3, ranksep=0.6, fontname=\"Helvetica\"");
    if let Some(t) = g.title() {
        let _ = write!(s, ", label={}, labelloc=t", dot_id(t));
    }
    s.push_str("]\n");
    s.push_str(
        "    node [shape=box, style=\"rounded,filled\", fillcolor=\"#ffffff\", color=\"#5f5f5f\", \
         fontname=\"Courier\", fontsize=11]\n",
    );
    s.push_str("    edge [arrowsize=0.7, penwidth=1.6]\n");
    for m in 0..n {
        let mut attrs: Vec<String> = Vec::new();
        match (g.is_input(m), g.is_output(m)) {
            (true, true) => attrs.extend([
                "role=\"input,output\"".into(),
                "shape=cds".into(),
                "peripheries=2".into(),
                "style=filled".into(),
                "fillcolor=\"#e8f4e0\"".into(),
                "color=\"#3f7a22\"".into(),
            ]),
            (true, false) => attrs.extend([
                "role=input".into(),
                "shape=cds".into(),
                "style=filled".into(),
                "fillcolor=\"#e3eefb\"".into(),
                "color=\"#2a64a8\"".into(),
            ]),
            (false, true) => attrs.extend([
                "role=output".into(),
                "shape=box".into(),
                "peripheries=2".into(),
                "style=filled".into(),
                "fillcolor=\"#fdecd9\"".into(),
                "color=\"#b35a10\"".into(),
            ]),
            (false, false) => {}
        }
        if let Some(l) = g.label(m) {
            attrs.push(format!("label={}", dot_id(l)));
            attrs.push(format!("tooltip={}", dot_id(&format!("{}: {l}", g.name(m)))));
        }
        let _ = write!(s, "    {}", dot_id(g.name(m)));
        if !attrs.is_empty() {
            let _ = write!(s, " [{}]", attrs.join(", "));
        }
        s.push('\n');
    }
    for (e, &(a, b)) in g.edges().iter().enumerate() {
        let attrs = if on[e].is_empty() {
            "color=\"#9a9a9a\", style=dashed, tooltip=\"on no path\"".to_string()
        } else {
            let list: Vec<&str> = on[e].iter().map(|&i| colours[i].as_str()).collect();
            let nums: Vec<String> = on[e].iter().map(|&i| i.to_string()).collect();
            format!(
                "color=\"{}\", tooltip=\"{} {}\"",
                list.join(":"),
                if nums.len() == 1 { "path" } else { "paths" },
                nums.join(", ")
            )
        };
        let _ = writeln!(s, "    {} -> {} [{attrs}]", dot_id(g.name(a)), dot_id(g.name(b)));
    }
    s.push_str("}\n");
    s
}

/// Text safe inside a `//` comment: no line breaks or other control characters.
fn comment(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { ' ' } else { c }).collect()
}

/// A DOT identifier for arbitrary text, read back as the same text by `dyndiag_graph::dot`.
///
/// Plain identifiers that are not keywords stay bare; everything else is double-quoted with `"` as `\"`
/// (backslashes are kept verbatim, as the reader keeps them). The one thing a quoted string cannot carry
/// is an odd run of backslashes right before a `"`, a line break or the end; such text is written as an
/// HTML string `<...>` when its angle brackets balance (otherwise it is quoted, and reads back altered).
pub(crate) fn dot_id(s: &str) -> String {
    let bare = !s.is_empty()
        && s.chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !["strict", "digraph", "graph", "subgraph", "node", "edge"]
            .iter()
            .any(|k| k.eq_ignore_ascii_case(s));
    if bare {
        return s.to_string();
    }
    if !quotable(s) && angles_balance(s) {
        return format!("<{s}>");
    }
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        if c == '"' {
            out.push_str("\\\"");
        } else {
            out.push(c);
        }
    }
    out.push('"');
    out
}

/// Whether a quoted DOT string can carry `s` exactly: no odd run of backslashes before `"`, a line
/// break or the end of the text.
fn quotable(s: &str) -> bool {
    let chars: Vec<char> = s.chars().collect();
    let mut run = 0usize;
    for (i, &c) in chars.iter().enumerate() {
        if c == '\\' {
            run += 1;
            continue;
        }
        let breaks = c == '"' || c == '\n' || (c == '\r' && chars.get(i + 1) == Some(&'\n'));
        if run % 2 == 1 && breaks {
            return false;
        }
        run = 0;
    }
    run.is_multiple_of(2)
}

fn angles_balance(s: &str) -> bool {
    let mut depth = 0i64;
    for c in s.chars() {
        match c {
            '<' => depth += 1,
            '>' => {
                depth -= 1;
                if depth < 0 {
                    return false;
                }
            }
            _ => {}
        }
    }
    depth == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers() {
        assert_eq!(dot_id("KF"), "KF");
        assert_eq!(dot_id("node"), "\"node\"");
        assert_eq!(dot_id("a\"b"), "\"a\\\"b\"");
        assert_eq!(dot_id("a\\"), "<a\\>");
    }
}
