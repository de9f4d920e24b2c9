//! Files that parameters and services name (`task`, `primitives`,
//! `program_file`, `gp`, `~/reset`'s `task_file`): what any peer on the DDS
//! domain can make a node read. A node reads only regular files (no FIFO,
//! device or directory), at most [`MAX_FILE_BYTES`], inside its `file_roots`
//! (default: the working directory and the install's share directory); its
//! errors name the file and a line:col, never what the file holds.
//!
//! Files a node writes (`record`, `trace`) go through [`output`]: the same
//! roots, and `telecube_files`' care (no existing file replaced unless
//! `overwrite` is on, no FIFO or device opened, written to a temporary file
//! and renamed when complete).

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
pub use telecube_world::limits::MAX_FILE_BYTES;

/// Why a file was not read. No variant carries any of the file's contents.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    #[error("cannot read {path}: {reason}")]
    Unreadable { path: String, reason: String },
    #[error("{path} is not a regular file")]
    NotRegular { path: String },
    #[error("{path} is larger than the limit of {limit} bytes")]
    TooLarge { path: String, limit: u64 },
    #[error("{path} is outside file_roots ({roots})")]
    Outside { path: String, roots: String },
    #[error("{path} is not UTF-8 text")]
    NotText { path: String },
    #[error("file_roots: {root}: {reason}")]
    BadRoot { root: String, reason: String },
}

static ROOTS: OnceLock<Vec<PathBuf>> = OnceLock::new();

/// The working directory and the install's share directory (where installed
/// nodes find the shipped params), those that exist.
fn default_roots() -> Vec<PathBuf> {
    [std::env::current_dir().ok(), crate::shell::share_dir()]
        .into_iter()
        .flatten()
        .filter_map(|p| p.canonicalize().ok())
        .collect()
}

/// Sets the directories files may come from, from the `file_roots` parameter
/// (paths separated by `:`; empty: [`default_roots`]). Once per process, before
/// any file is read.
pub fn set_roots(param: &str) -> Result<(), FileError> {
    let roots = if param.trim().is_empty() {
        default_roots()
    } else {
        param
            .split(':')
            .filter(|r| !r.trim().is_empty())
            .map(|r| {
                Path::new(r.trim())
                    .canonicalize()
                    .map_err(|e| FileError::BadRoot { root: r.to_string(), reason: e.kind().to_string() })
            })
            .collect::<Result<Vec<_>, _>>()?
    };
    let _ = ROOTS.set(roots);
    Ok(())
}

fn roots() -> &'static [PathBuf] {
    ROOTS.get_or_init(default_roots)
}

/// Starts writing the file `path` names (relative to the working directory),
/// inside `file_roots`; an existing file is replaced only when `overwrite`.
pub fn output(path: &str, overwrite: bool) -> Result<telecube_files::Pending, telecube_files::OutputError> {
    let existing = if overwrite {
        telecube_files::Existing::Replace
    } else {
        telecube_files::Existing::Refuse { hint: "set overwrite:=true" }
    };
    telecube_files::begin(Path::new(path), existing, Some(roots()))
}

/// The text of the file `path` names (relative paths as [`crate::shell::resolve`]
/// finds them), checked as the module says.
pub fn read(path: &str) -> Result<String, FileError> {
    read_within(path, roots())
}

fn read_within(path: &str, roots: &[PathBuf]) -> Result<String, FileError> {
    use std::os::unix::fs::OpenOptionsExt as _;
    let unreadable =
        |e: std::io::Error| FileError::Unreadable { path: path.to_string(), reason: e.kind().to_string() };
    let real = crate::shell::resolve(path).canonicalize().map_err(unreadable)?;
    if !roots.iter().any(|r| real.starts_with(r)) {
        let roots = roots.iter().map(|r| r.display().to_string()).collect::<Vec<_>>().join(":");
        return Err(FileError::Outside { path: path.to_string(), roots });
    }
    // Opened before it is checked, and checked as opened (no swap in between);
    // non-blocking, so opening a FIFO does not wait for a writer.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(&real)
        .map_err(unreadable)?;
    if !file.metadata().map_err(unreadable)?.is_file() {
        return Err(FileError::NotRegular { path: path.to_string() });
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(unreadable)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(FileError::TooLarge { path: path.to_string(), limit: MAX_FILE_BYTES });
    }
    String::from_utf8(bytes).map_err(|_| FileError::NotText { path: path.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_small_regular_text_files_inside_the_roots() {
        // The tests run in nodes/: the default roots hold it, not /etc or /dev.
        assert!(read("Cargo.toml").unwrap().contains("telecube-nodes"));
        assert!(default_roots().contains(&std::env::current_dir().unwrap().canonicalize().unwrap()));
        for (path, wanted) in [
            ("/etc/hostname", "outside file_roots"),
            ("/dev/zero", "outside file_roots"),
            ("no-such-file.yaml", "cannot read no-such-file.yaml"),
        ] {
            let e = read(path).unwrap_err().to_string();
            assert!(e.contains(wanted), "{path}: {e}");
        }
        let dir = std::env::current_dir().unwrap().join("../target/tmp/files_test");
        std::fs::create_dir_all(&dir).unwrap();
        let roots = [dir.canonicalize().unwrap()];
        let read = |p: &Path| read_within(p.to_str().unwrap(), &roots);
        let big = dir.join("big.sexp");
        std::fs::write(&big, vec![b' '; MAX_FILE_BYTES as usize + 1]).unwrap();
        let e = read(&big).unwrap_err();
        assert!(matches!(e, FileError::TooLarge { .. }), "{e}");
        let binary = dir.join("binary.sexp");
        std::fs::write(&binary, [0xff, 0xfe, 0x00]).unwrap();
        assert!(matches!(read(&binary), Err(FileError::NotText { .. })));
        let fifo = dir.join("fifo.sexp");
        let _ = std::fs::remove_file(&fifo);
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        // A FIFO would block a read for ever: refused before any read.
        assert!(matches!(read(&fifo), Err(FileError::NotRegular { .. })));
        assert!(matches!(read(&dir), Err(FileError::NotRegular { .. })));
        let fine = dir.join("fine.sexp");
        std::fs::write(&fine, "(Move 0.8)").unwrap();
        assert_eq!(read(&fine).unwrap(), "(Move 0.8)");
        let e = read_within(fine.to_str().unwrap(), &[PathBuf::from("/nonexistent")]).unwrap_err();
        assert!(matches!(e, FileError::Outside { .. }), "{e}");
    }
}
