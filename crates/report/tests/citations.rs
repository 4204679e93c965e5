//! Every file the documentation and the example files cite exists in the repository: a path under
//! `docs/`, `examples/`, `crates/`, `bench/` or `tools/` (relative to the repository root), or a bare
//! Markdown file name (beside the citing file or at the root).

use std::path::{Path, PathBuf};

/// The repository root (two levels above this crate).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The prefixes of cited paths.
const PREFIXES: [&str; 5] = ["docs/", "examples/", "crates/", "bench/", "tools/"];

/// Names that are outputs dyndiag writes, not files of the repository.
const OUTPUTS: [&str; 1] = ["report.md"];

fn path_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '-')
}

/// The paths `text` cites: (path, is_bare). Patterns (`crates/*/src`, `crates/z/...`) are skipped.
pub fn cited(text: &str) -> Vec<(String, bool)> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let (at, c) = chars[i];
        let starts = i == 0 || !path_char(chars[i - 1].1);
        if !starts || !path_char(c) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && path_char(chars[j].1) {
            j += 1;
        }
        let end = chars.get(j).map_or(text.len(), |x| x.0);
        let next = chars.get(j).map(|x| x.1);
        let raw = &text[at..end];
        let token = raw.trim_end_matches(['.', ',', ':', ';', '-']);
        i = j;
        if raw.contains("..") || matches!(next, Some('*' | '<' | '{' | '…' | '[')) {
            continue;
        }
        if PREFIXES.iter().any(|p| token.starts_with(p)) {
            out.push((token.to_string(), false));
        } else if !token.contains('/') && token.ends_with(".md") && token.len() > 3 {
            out.push((token.to_string(), true));
        }
    }
    out
}

/// The files to scan: README.md, BENCHMARKS.md, docs/*.md, examples/**/*.toml and the library
/// sources crates/*/src/**/*.rs (their doc comments).
fn scanned() -> Vec<PathBuf> {
    let root = root();
    let mut files = vec![root.join("README.md"), root.join("BENCHMARKS.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let mut stack = vec![root.join("examples")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "toml") {
                files.push(p);
            }
        }
    }
    let mut stack: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                files.push(p);
            }
        }
    }
    files.retain(|p| p.exists());
    files
}

/// The citations of `files` that name no file of the repository: "file: path".
pub fn dangling(files: &[PathBuf]) -> Vec<String> {
    let root = root();
    let mut bad = Vec::new();
    for f in files {
        let mut text = std::fs::read_to_string(f).unwrap();
        if f.extension().is_some_and(|e| e == "rs") {
            // Only the documentation: `//!` and `///` lines.
            text = text
                .lines()
                .map(str::trim_start)
                .filter(|l| l.starts_with("//!") || l.starts_with("///"))
                .collect::<Vec<_>>()
                .join("\n");
        }
        for (path, bare) in cited(&text) {
            let ok = if bare {
                OUTPUTS.contains(&path.as_str())
                    || f.parent().is_some_and(|d| d.join(&path).exists())
                    || root.join(&path).exists()
            } else {
                root.join(&path).exists()
            };
            if !ok {
                bad.push(format!(
                    "{}: {path}",
                    f.strip_prefix(&root).unwrap_or(f).display()
                ));
            }
        }
    }
    bad
}

#[test]
fn every_cited_file_exists() {
    let files = scanned();
    assert!(files.len() > 10, "{files:?}");
    // The scan finds citations at all (or it would pass on anything).
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let found = cited(&readme);
    assert!(found.iter().any(|(p, _)| p == "docs/system.md"), "{found:?}");
    let bad = dangling(&files);
    assert!(
        bad.is_empty(),
        "cited but not in the repository:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_scan_sees_dangling_citations_and_skips_patterns() {
    let text = "See `docs/nowhere.md`, docs/system.md, and (examples/auv/none.toml). \
                Patterns: crates/*/src, crates/z/..., target/release/docs/x.md; spec.md.";
    let found = cited(text);
    let paths: Vec<&str> = found.iter().map(|(p, _)| p.as_str()).collect();
    assert_eq!(
        paths,
        [
            "docs/nowhere.md",
            "docs/system.md",
            "examples/auv/none.toml",
            "spec.md"
        ]
    );
    let dir = std::env::temp_dir().join(format!("dyndiag-citations-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("x.md");
    std::fs::write(&f, text).unwrap();
    let bad = dangling(std::slice::from_ref(&f));
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(bad.len(), 3, "{bad:?}");
    assert!(bad.iter().all(|b| !b.ends_with("docs/system.md")), "{bad:?}");
}
