//! Every file dyndiag writes goes through this module, so that no command loses a user's file. The
//! rules (also in `docs/outputs.md`):
//!
//! - **Before any work**, every command passes its inputs and outputs to [`refuse_same_files`]: an
//!   output that is the same file as an input (same device and inode: also a hard link or a symlink
//!   to it), or two outputs that are one file, are refused with an error naming both, and nothing is
//!   written. So is an output that cannot be written at all (a folder given as a file, a file in a
//!   folder that does not exist).
//! - **One file** ([`write_with`], [`write_atomic`], [`write_json`]): `-` is standard output (so is
//!   a path that is the same file as standard output, e.g. `/dev/stdout`); an existing file that is
//!   not a regular file (a character or block device such as `/dev/null`, a FIFO) is opened and
//!   written in place, never replaced; a regular file, or a path where nothing is yet, is written
//!   into a temporary file in its own folder, flushed to disk and renamed over it, keeping the mode
//!   (and, where allowed, the owner) of the file it replaces. A symlink is followed to its end: its
//!   target is replaced and the link kept; a dangling link gets its target created. The bytes are
//!   written as they are produced, through a buffer.
//! - **A folder** (`--out DIR`, [`OutDir`]): checked before any work, written after it into a
//!   fresh staging folder `.DIR.staging-PID` next to DIR, and swapped in whole by
//!   [`Staged::commit`]. A failure before the swap leaves DIR as it was. Files already in DIR that
//!   the command does not write are kept (hard-linked into the new DIR).

mod dir;
mod file;
mod guard;
mod progress;

pub use dir::{OutDir, Staged};
pub use file::{write_atomic, write_json, write_with};
pub use guard::{Out, files, refuse_same_files};
pub use progress::{Progress, Settings, configure as configure_progress};
