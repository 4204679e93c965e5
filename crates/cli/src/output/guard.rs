//! The same-file guard: before any work, refuse a command whose output is one of its inputs, or
//! whose two outputs are one file.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::dir::OutDir;
use super::file::{is_stdout, parent_of, resolve_links, stdout_meta};

/// One output of a command.
#[derive(Clone, Copy)]
pub enum Out<'a> {
    /// A file (`-`: standard output).
    File(&'a Path),
    /// The files a command writes into a folder.
    Dir(&'a OutDir),
}

/// The file outputs a command was given (those not given are left out).
pub fn files<'a>(paths: &[Option<&'a Path>]) -> Vec<Out<'a>> {
    paths.iter().flatten().map(|&p| Out::File(p)).collect()
}

/// What a file is, for telling whether two paths are one file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum Ident {
    /// Standard output when the system cannot say what file it is.
    Stdout,
    /// An existing file: (device, inode) on unix, its canonical path elsewhere.
    Node(u64, u64),
    /// An existing file elsewhere than unix, or a file that does not exist yet: the canonical path
    /// it will have.
    Path(PathBuf),
}

/// The identity of the existing file `path` whose metadata is `meta`.
pub(super) fn node(path: &Path, meta: &fs::Metadata) -> Ident {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let _ = path;
        Ident::Node(meta.dev(), meta.ino())
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        Ident::Path(fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
    }
}

/// One file a command is about to write.
pub(super) struct Planned {
    /// The path as the user wrote it (or DIR/NAME).
    pub shown: PathBuf,
    pub ident: Ident,
    /// Whether it goes to standard output (`-`, or a path that is the same file).
    pub stdout: bool,
    /// Whether it is an existing regular file named by the user, or an entry of an output folder:
    /// only those are compared with the inputs. Devices, FIFOs and `-` are written to, never
    /// replaced.
    pub replaces: bool,
}

/// The identity of a file that does not exist yet: its folder's canonical path and its name. The
/// folder must exist.
pub(super) fn future(shown: &Path, target: &Path) -> Result<Ident> {
    let name = target
        .file_name()
        .with_context(|| format!("cannot write {}: not a file name", shown.display()))?;
    let folder = parent_of(target);
    let folder = fs::canonicalize(folder).with_context(|| {
        format!(
            "cannot write {}: its folder {}",
            shown.display(),
            folder.display()
        )
    })?;
    Ok(Ident::Path(folder.join(name)))
}

fn file_output(path: &Path) -> Result<Planned> {
    let shown = path.to_path_buf();
    if path == Path::new("-") {
        // Identified as the file standard output is, so that `-` and `/dev/stdout` are one output;
        // never compared with the inputs (the shell, not dyndiag, opened that file).
        return Ok(Planned {
            shown,
            ident: stdout_meta().map_or(Ident::Stdout, |m| node(Path::new("/dev/stdout"), &m)),
            stdout: true,
            replaces: false,
        });
    }
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => bail!("cannot write {}: it is a folder", path.display()),
        // A path named by the user that is the same regular file as an input is refused even when
        // it is also standard output (`--json g.toml >> g.toml`).
        Ok(m) => Ok(Planned {
            ident: node(path, &m),
            stdout: is_stdout(&m),
            replaces: m.is_file(),
            shown,
        }),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            let target = resolve_links(path).with_context(|| format!("cannot write {}", path.display()))?;
            Ok(Planned {
                ident: future(path, &target)?,
                stdout: false,
                replaces: false,
                shown,
            })
        }
        Err(e) => Err(e).with_context(|| format!("cannot write {}", path.display())),
    }
}

/// Refuse, before any work, a command that would write over one of its `inputs` or write two of
/// its `outputs` into one file. Files are compared as the system sees them, by (device, inode) on
/// unix (a hard link or a symlink to an input is the input), not by name; elsewhere by canonical
/// path. An output that does not exist yet cannot be an input (but two such outputs with the same
/// path are one file). `-` and outputs that are written to rather than replaced (devices, FIFOs)
/// are not compared with inputs: writing them destroys no file. Inputs that cannot be read
/// are left to the command to report. Also refuses outputs that cannot be written at all: a folder
/// given as a file, a file in a folder that does not exist.
pub fn refuse_same_files(inputs: &[&Path], outputs: &[Out<'_>]) -> Result<()> {
    let mut planned = Vec::new();
    for o in outputs {
        match o {
            Out::File(p) => planned.push(file_output(p)?),
            Out::Dir(d) => planned.extend(d.planned()?),
        }
    }
    for input in inputs {
        let Ok(m) = fs::metadata(input) else {
            continue;
        };
        let id = node(input, &m);
        if let Some(o) = planned.iter().find(|o| o.replaces && o.ident == id) {
            bail!(
                "refusing to write {}: it is the same file as the input {} (nothing was written)",
                o.shown.display(),
                input.display()
            );
        }
    }
    for (i, a) in planned.iter().enumerate() {
        if let Some(b) = planned[i + 1..].iter().find(|b| b.ident == a.ident) {
            bail!(
                "refusing to write {} and {}: {} (nothing was written)",
                a.shown.display(),
                b.shown.display(),
                if a.stdout && b.stdout {
                    "both go to standard output"
                } else {
                    "they are the same file"
                }
            );
        }
    }
    Ok(())
}
