//! Every file dyndiag writes goes through this module, so that no command loses a user's file.
//!
//! **One file** ([`write_with`], [`write_atomic`], [`write_json`]): `-` is standard output (so is a
//! path that is the same file as standard output, e.g. `/dev/stdout`); an existing file that is not
//! a regular file (a character or block device such as `/dev/null`, a FIFO) is opened and written in
//! place, never replaced; a regular file, or a path where nothing is yet, is written into a
//! temporary file in its own folder, flushed to disk and renamed over it, keeping the mode (and,
//! where allowed, the owner) of the file it replaces. A symlink is followed to its end: its target
//! is replaced and the link kept; a dangling link gets its target created. The bytes are written as
//! they are produced, through a buffer.

mod file;
mod progress;

pub use file::{write_atomic, write_json, write_with};
pub use progress::RunProgress;
