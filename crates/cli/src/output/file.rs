//! One output file: standard output, a file that is not a regular file (written in place), or a
//! regular file (replaced atomically through a temporary file in its own folder).

use std::ffi::{OsStr, OsString};
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};

/// Where the bytes of one output go.
pub(super) enum Dest {
    /// `-`, or a path that is the same file as standard output: written through standard output.
    Stdout,
    /// An existing file that is neither a regular file nor a folder (a character or block device, a
    /// FIFO, a socket): opened for writing and written in place, never replaced. Opening a FIFO
    /// waits for its reader; a socket cannot be opened and gives an error naming it.
    Direct(PathBuf),
    /// A regular file, or nothing yet: `target` (where any chain of symbolic links ends) is replaced
    /// by a temporary file of its folder renamed over it; `existing` is its metadata if it exists.
    Replace {
        target: PathBuf,
        existing: Option<fs::Metadata>,
    },
}

/// Symbolic links followed before giving up (the kernel's own limit, `ELOOP`).
const MAX_LINKS: usize = 40;

/// The folder of `path` (`.` for a bare name).
pub(super) fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Follow `path` through symbolic links to the path where they end, which may not exist (a dangling
/// link). A relative link target is taken from the link's own folder; the result is not normalised
/// (`a/../b` stays as it is, so that the kernel resolves `..` after a symlinked `a`, as it does for
/// the link itself).
pub(super) fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let t = fs::read_link(&p)?;
                p = if t.is_absolute() { t } else { parent_of(&p).join(t) };
            }
            Ok(_) => return Ok(p),
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(p),
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::other(format!(
        "more than {MAX_LINKS} levels of symbolic links"
    )))
}

/// The metadata of the file standard output is, if any.
#[cfg(unix)]
pub(super) fn stdout_meta() -> Option<fs::Metadata> {
    use std::os::fd::AsFd;
    let fd = io::stdout().as_fd().try_clone_to_owned().ok()?;
    File::from(fd).metadata().ok()
}

/// Whether `meta` is the file standard output is (`/dev/stdout`, or `out.json` under `> out.json`).
#[cfg(unix)]
pub(super) fn is_stdout(meta: &fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    stdout_meta().is_some_and(|s| s.dev() == meta.dev() && s.ino() == meta.ino())
}

#[cfg(not(unix))]
pub(super) fn stdout_meta() -> Option<fs::Metadata> {
    None
}

#[cfg(not(unix))]
pub(super) fn is_stdout(_meta: &fs::Metadata) -> bool {
    false
}

/// Decide where the output `path` goes (see the module's rules).
pub(super) fn destination(path: &Path) -> Result<Dest> {
    if path == Path::new("-") {
        return Ok(Dest::Stdout);
    }
    let cannot = || format!("cannot write {}", path.display());
    match fs::metadata(path) {
        Ok(m) if is_stdout(&m) => Ok(Dest::Stdout),
        Ok(m) if m.is_dir() => bail!("cannot write {}: it is a folder", path.display()),
        Ok(m) if m.is_file() => Ok(Dest::Replace {
            target: resolve_links(path).with_context(cannot)?,
            existing: Some(m),
        }),
        Ok(_) => Ok(Dest::Direct(path.to_path_buf())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Dest::Replace {
            target: resolve_links(path).with_context(cannot)?,
            existing: None,
        }),
        Err(e) => Err(e).with_context(cannot),
    }
}

/// Write one output: `write` produces the bytes into a buffered writer, as they are computed (a long
/// CSV is never held in memory). `-` (or a path that is standard output) goes to standard output; a
/// device, FIFO or socket is written in place; a regular file, or a path where nothing is yet, is
/// written into a temporary file in the folder of the file itself (the symlink's target's folder for
/// a symlink), flushed to disk and renamed over it, keeping the mode (and, when allowed, the owner)
/// of the file it replaces. On any error the temporary file is removed and the old file is intact;
/// the error names the path.
pub fn write_with(path: &Path, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<()> {
    match destination(path)? {
        Dest::Stdout => {
            let mut w = BufWriter::new(io::stdout().lock());
            write(&mut w)?;
            Ok(w.flush()?)
        }
        Dest::Direct(p) => {
            let file = OpenOptions::new()
                .write(true)
                .open(&p)
                .with_context(|| format!("cannot write {}", p.display()))?;
            let mut w = BufWriter::new(file);
            write(&mut w)
                .and_then(|()| w.flush())
                .with_context(|| format!("cannot write {}", p.display()))
        }
        Dest::Replace { target, existing } => replace(path, &target, existing.as_ref(), write),
    }
}

/// Write `bytes` to `path` (see [`write_with`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, |w| w.write_all(bytes))
}

/// `value` as pretty JSON with a final newline (serialised before anything is written).
pub(super) fn json_bytes<T: serde::Serialize>(value: &T) -> Result<Vec<u8>> {
    let mut bytes = serde_json::to_vec_pretty(value)?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Serialise `value` as pretty JSON (with a final newline) and write it to `path` (see
/// [`write_with`]).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    write_atomic(path, &json_bytes(value)?)
}

fn replace(
    shown: &Path,
    target: &Path,
    existing: Option<&fs::Metadata>,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<()> {
    let cannot = || {
        if target == shown {
            format!("cannot write {}", shown.display())
        } else {
            format!(
                "cannot write {} (a symbolic link to {})",
                shown.display(),
                target.display()
            )
        }
    };
    let dir = parent_of(target);
    let name = target
        .file_name()
        .ok_or_else(|| anyhow!("cannot write {}: not a file name", shown.display()))?;
    let (tmp, file) = create_temp(dir, name).with_context(cannot)?;
    let result = (|| -> io::Result<()> {
        if let Some(m) = existing {
            keep_owner_and_mode(&file, m)?;
        }
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, target)?;
        sync_dir(dir);
        Ok(())
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(cannot);
    }
    Ok(())
}

/// A new file `.NAME.tmp-PID` (or `.NAME.tmp-PID-N` if taken) in `dir`, created exclusively (never
/// an existing file or a symlink planted there).
fn create_temp(dir: &Path, name: &OsStr) -> io::Result<(PathBuf, File)> {
    for n in 0..1000u32 {
        let mut tmp = OsString::from(".");
        tmp.push(name);
        tmp.push(format!(".tmp-{}", std::process::id()));
        if n > 0 {
            tmp.push(format!("-{n}"));
        }
        let tmp = dir.join(tmp);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        "no free name for a temporary file",
    ))
}

/// Give the new file the mode of the one it replaces and, where the system allows it (root, or a
/// group the user is in), its owner and group.
#[cfg(unix)]
fn keep_owner_and_mode(file: &File, old: &fs::Metadata) -> io::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let new = file.metadata()?;
    if (new.uid(), new.gid()) != (old.uid(), old.gid()) {
        let _ = std::os::unix::fs::fchown(file, Some(old.uid()), Some(old.gid()));
        let _ = std::os::unix::fs::fchown(file, None, Some(old.gid()));
    }
    file.set_permissions(old.permissions())
}

#[cfg(not(unix))]
fn keep_owner_and_mode(file: &File, old: &fs::Metadata) -> io::Result<()> {
    file.set_permissions(old.permissions())
}

/// Flush a folder's entries to disk (best effort: a rename is durable once its folder is).
pub(super) fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}
