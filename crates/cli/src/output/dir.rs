//! An output folder (`--out DIR`) written as a whole: every file into a fresh staging folder next to
//! DIR, swapped in only once all are written.

use std::ffi::{OsStr, OsString};
use std::fs::{self, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};

use super::file::{json_bytes, parent_of, resolve_links, sync_dir};
use super::guard::{Ident, Planned, future, node};

/// Test-only fault injection: with this variable set to N, writing the (N+1)-th file into a staging
/// folder fails as a full disk would, so that tests can check that DIR is left as it was. Not a
/// user option and not documented in `--help`.
const FAIL_AFTER_ENV: &str = "DYNDIAG_TEST_FAIL_STAGED_WRITE_AFTER";

/// An output folder, checked before any work ([`OutDir::plan`]) and written after it
/// ([`OutDir::stage`], [`Staged::commit`]).
pub struct OutDir {
    /// DIR as given.
    shown: PathBuf,
    /// DIR after following symbolic links (canonical if it exists): the folder that is replaced.
    real: PathBuf,
    /// The names of the files the command writes into DIR.
    names: Vec<String>,
}

impl OutDir {
    /// Check, before any work, that `dir` can receive the files `names`: it is a folder or does not
    /// exist (a symlink to a folder is followed: the folder is replaced, the link kept), it is not
    /// the current folder or one containing it, and none of `names` is a folder or a special file
    /// in it.
    pub fn plan(dir: &Path, names: &[String]) -> Result<OutDir> {
        let cannot = || format!("cannot write into {}", dir.display());
        let resolved = resolve_links(dir).with_context(cannot)?;
        let real = match fs::metadata(&resolved) {
            Ok(m) if m.is_dir() => fs::canonicalize(&resolved).with_context(cannot)?,
            Ok(_) => bail!(
                "cannot write into {}: it exists and is not a folder",
                dir.display()
            ),
            Err(e) if e.kind() == io::ErrorKind::NotFound => resolved,
            Err(e) => return Err(e).with_context(cannot),
        };
        if real.file_name().is_none() {
            bail!(
                "cannot write into {}: it is replaced as a whole, give a folder of its own (not / or ..)",
                dir.display()
            );
        }
        if real.is_dir() {
            if let Ok(cwd) = std::env::current_dir().and_then(fs::canonicalize) {
                if cwd.starts_with(&real) {
                    bail!(
                        "cannot write into {}: it is replaced as a whole and it is (or contains) the current folder; give a folder of its own",
                        dir.display()
                    );
                }
            }
            for name in names {
                let p = real.join(name);
                match fs::symlink_metadata(&p) {
                    Ok(m) if m.is_dir() => bail!(
                        "cannot write into {}: {} is a folder and would be replaced",
                        dir.display(),
                        dir.join(name).display()
                    ),
                    Ok(m) if !m.is_file() && !m.file_type().is_symlink() => bail!(
                        "cannot write into {}: {} is not a regular file and would be replaced",
                        dir.display(),
                        dir.join(name).display()
                    ),
                    _ => {}
                }
            }
        }
        Ok(OutDir {
            shown: dir.to_path_buf(),
            real,
            names: names.to_vec(),
        })
    }

    /// DIR as given.
    pub fn path(&self) -> &Path {
        &self.shown
    }

    /// The files about to be written, for the same-file guard. An entry of DIR is replaced itself
    /// (a symlink in DIR is replaced by the new file; its target is left alone), so it is identified
    /// without following links.
    pub(super) fn planned(&self) -> Result<Vec<Planned>> {
        self.names
            .iter()
            .map(|name| {
                let p = self.real.join(name);
                let shown = self.shown.join(name);
                let ident = match fs::symlink_metadata(&p) {
                    Ok(m) => node(&p, &m),
                    Err(_) if self.real.is_dir() => future(&shown, &p)?,
                    // DIR does not exist yet: nothing in it can be an input.
                    Err(_) => Ident::Path(p.clone()),
                };
                Ok(Planned {
                    shown,
                    ident,
                    stdout: false,
                    replaces: true,
                })
            })
            .collect()
    }

    /// Create the staging folder `.DIR.staging-PID` next to DIR (and DIR's parent folders if
    /// needed). Call it after the work, just before writing: an interrupted computation leaves
    /// nothing behind.
    pub fn stage(&self) -> Result<Staged<'_>> {
        let parent = parent_of(&self.real);
        fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
        let staging = free_sibling(&self.real, "staging", |p| fs::create_dir(p))
            .with_context(|| format!("cannot write into {}", self.shown.display()))?;
        let fail_after = std::env::var(FAIL_AFTER_ENV).ok().and_then(|v| v.parse().ok());
        Ok(Staged {
            dir: self,
            staging,
            written: Vec::new(),
            done: false,
            fail_after,
        })
    }
}

/// The first free path `.NAME.KIND-PID`, `.NAME.KIND-PID-1`, … next to `path` for which `take`
/// succeeds (`take` fails with `AlreadyExists` on a taken name).
fn free_sibling(path: &Path, kind: &str, take: impl Fn(&Path) -> io::Result<()>) -> io::Result<PathBuf> {
    let name = path.file_name().unwrap_or(OsStr::new("out"));
    for n in 0..1000u32 {
        let mut s = OsString::from(".");
        s.push(name);
        s.push(format!(".{kind}-{}", std::process::id()));
        if n > 0 {
            s.push(format!("-{n}"));
        }
        let p = parent_of(path).join(s);
        match take(&p) {
            Ok(()) => return Ok(p),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!("no free name for a {kind} folder"),
    ))
}

/// The files of an output folder being written into its staging folder. Dropped without
/// [`Staged::commit`] (an error), the staging folder is removed and DIR is left as it was.
pub struct Staged<'a> {
    dir: &'a OutDir,
    staging: PathBuf,
    written: Vec<String>,
    done: bool,
    fail_after: Option<usize>,
}

impl Staged<'_> {
    /// Write the file `name` of the folder (one of the names given to [`OutDir::plan`]) as
    /// `write` produces it.
    pub fn write_with(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<()> {
        let shown = self.dir.shown.join(name);
        if !self.dir.names.iter().any(|n| n == name) || self.written.iter().any(|n| n == name) {
            bail!(
                "internal error: {} is not one of the files announced for {}",
                shown.display(),
                self.dir.shown.display()
            );
        }
        let cannot = || {
            format!(
                "cannot write {} ({} is left as it was)",
                shown.display(),
                self.dir.shown.display()
            )
        };
        if self.fail_after == Some(self.written.len()) {
            return Err(io::Error::other("fault injected by the test")).with_context(cannot);
        }
        let p = self.staging.join(name);
        (|| -> io::Result<()> {
            let file = OpenOptions::new().write(true).create_new(true).open(&p)?;
            let mut w = BufWriter::new(file);
            write(&mut w)?;
            w.into_inner().map_err(io::IntoInnerError::into_error)?.sync_all()
        })()
        .with_context(cannot)?;
        self.written.push(name.to_string());
        Ok(())
    }

    /// Write `bytes` as the file `name`.
    pub fn write_bytes(&mut self, name: &str, bytes: &[u8]) -> Result<()> {
        self.write_with(name, |w| w.write_all(bytes))
    }

    /// Write `value` as pretty JSON (with a final newline) as the file `name`.
    pub fn write_json<T: serde::Serialize>(&mut self, name: &str, value: &T) -> Result<()> {
        let bytes = json_bytes(value)?;
        self.write_bytes(name, &bytes)
    }

    /// Swap the staging folder in as DIR. If DIR does not exist, the staging folder is renamed to
    /// it. If it does, every entry of DIR this command did not write is first hard-linked into the
    /// staging folder (copied where hard links are refused; symlinks recreated, folders recursively)
    /// and the staging folder gets DIR's permissions; then DIR is renamed to `.DIR.old-PID`, the
    /// staging folder to DIR, and the old folder is removed. Until the first rename nothing in DIR
    /// has changed; between the two renames (two system calls) DIR does not exist; if the second
    /// fails, the old folder is renamed back.
    pub fn commit(mut self) -> Result<()> {
        let real = &self.dir.real;
        let shown = &self.dir.shown;
        let left = || format!("cannot replace {}: it is left as it was", shown.display());
        match fs::symlink_metadata(real) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                sync_dir(&self.staging);
                fs::rename(&self.staging, real)
                    .with_context(|| format!("cannot create {}", shown.display()))?;
                self.done = true;
            }
            Err(e) => return Err(e).with_context(left),
            Ok(m) if !m.is_dir() => bail!(
                "cannot replace {}: it is no longer a folder; it is left as it was",
                shown.display()
            ),
            Ok(m) => {
                for entry in fs::read_dir(real).with_context(left)? {
                    let entry = entry.with_context(left)?;
                    let name = entry.file_name();
                    if self.written.iter().any(|w| OsStr::new(w) == name) {
                        continue;
                    }
                    keep(&entry.path(), &self.staging.join(&name)).with_context(|| {
                        format!(
                            "cannot keep {} in the new {}; {} is left as it was",
                            shown.join(&name).display(),
                            shown.display(),
                            shown.display()
                        )
                    })?;
                }
                fs::set_permissions(&self.staging, m.permissions()).with_context(left)?;
                sync_dir(&self.staging);
                let old = free_sibling(real, "old", |p| match fs::symlink_metadata(p) {
                    Ok(_) => Err(io::ErrorKind::AlreadyExists.into()),
                    Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
                    Err(e) => Err(e),
                })
                .with_context(left)?;
                fs::rename(real, &old).with_context(left)?;
                if let Err(e) = fs::rename(&self.staging, real) {
                    return match fs::rename(&old, real) {
                        Ok(()) => Err(e).with_context(left),
                        Err(back) => Err(anyhow!(
                            "cannot replace {}: {e}; its previous files are in {} (moving them back failed: {back}); the new ones in {}",
                            shown.display(),
                            old.display(),
                            self.staging.display()
                        )),
                    };
                }
                self.done = true;
                if let Err(e) = remove_tree(&old) {
                    eprintln!(
                        "dyndiag: warning: {} is written, but its previous files could not all be removed from {}: {e}",
                        shown.display(),
                        old.display()
                    );
                }
            }
        }
        sync_dir(parent_of(real));
        Ok(())
    }
}

impl Drop for Staged<'_> {
    fn drop(&mut self) {
        if !self.done {
            let _ = remove_tree(&self.staging);
        }
    }
}

/// Put the entry `src` of the old DIR at `dst` in the staging folder without copying data where the
/// system allows it: a hard link (a regular file is copied where links are refused), a new symlink
/// with the same target, a folder with its entries kept the same way and its permissions.
fn keep(src: &Path, dst: &Path) -> io::Result<()> {
    let m = fs::symlink_metadata(src)?;
    let t = m.file_type();
    if t.is_symlink() {
        let target = fs::read_link(src)?;
        #[cfg(unix)]
        return std::os::unix::fs::symlink(target, dst);
        #[cfg(not(unix))]
        return Err(io::Error::other(format!(
            "cannot recreate the symbolic link to {}",
            target.display()
        )));
    }
    if t.is_dir() {
        fs::create_dir(dst)?;
        for entry in fs::read_dir(src)? {
            let entry = entry?;
            keep(&entry.path(), &dst.join(entry.file_name()))?;
        }
        return fs::set_permissions(dst, m.permissions());
    }
    match fs::hard_link(src, dst) {
        Ok(()) => Ok(()),
        Err(_) if t.is_file() => fs::copy(src, dst).map(|_| ()),
        Err(e) => Err(e),
    }
}

/// Remove a folder and everything in it, making its folders writable first (a read-only folder
/// among the kept entries must not leave the old DIR behind).
fn remove_tree(path: &Path) -> io::Result<()> {
    #[cfg(unix)]
    fn writable(p: &Path) {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(m) = fs::symlink_metadata(p) {
            if m.is_dir() && m.permissions().mode() & 0o700 != 0o700 {
                let _ = fs::set_permissions(p, fs::Permissions::from_mode(m.permissions().mode() | 0o700));
            }
        }
    }
    #[cfg(not(unix))]
    fn writable(_: &Path) {}
    fn walk(p: &Path) {
        writable(p);
        if let Ok(entries) = fs::read_dir(p) {
            for e in entries.flatten() {
                if e.file_type().is_ok_and(|t| t.is_dir()) {
                    walk(&e.path());
                }
            }
        }
    }
    walk(path);
    fs::remove_dir_all(path)
}
