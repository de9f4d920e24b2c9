//! Files that parameters and services name (`task`, `primitives`,
//! `program_file`, `gp`, `~/reset`'s `task_file`): what any peer on the DDS
//! domain can make a node read. A node reads only regular files (no FIFO,
//! device or directory, none with other hard links), at most
//! [`MAX_FILE_BYTES`], inside its `file_roots` (default: the working directory
//! and the install's share directory); its errors name the file (shortened,
//! [`telecube_files::shown`]) and a line:col, never what the file holds.
//!
//! A path is checked against the roots as written (`..` resolved in the text)
//! before anything on disk is looked at: a path outside answers the same
//! whether it exists or not, so the answers are no oracle of what exists
//! outside. Then the file's real path (links resolved) must be inside too.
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
    #[error("{path} has other hard links: it may be any file, so it is not read")]
    Linked { path: String },
    #[error("{path} is not UTF-8 text")]
    NotText { path: String },
    #[error("file_roots: {root}: {reason}")]
    BadRoot { root: String, reason: String },
}

/// The parameter's name.
pub const FILE_ROOTS: &str = "file_roots";

/// The parameter, as every node's table declares it.
pub const FILE_ROOTS_PARAM: crate::params::ParamSpec = crate::params::param(
    FILE_ROOTS,
    crate::params::Kind::Text(""),
    crate::params::Acts::AtStartup,
    "directories the files parameters and services name must be in (and those the node writes), ':'-separated; empty: the working directory and the install's share/telecube_nodes",
);

static ROOTS: OnceLock<Vec<PathBuf>> = OnceLock::new();

/// The working directory and the install's share directory (where installed
/// nodes find the shipped params), those that exist.
fn default_roots() -> Vec<PathBuf> {
    [std::env::current_dir().ok(), crate::node::share_dir()]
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

fn output_existing(overwrite: bool) -> telecube_files::Existing {
    if overwrite {
        telecube_files::Existing::Replace
    } else {
        telecube_files::Existing::Refuse { hint: "set overwrite:=true" }
    }
}

/// Starts writing the file `path` names (relative to the working directory),
/// inside `file_roots`, into a temporary file renamed by
/// [`telecube_files::Pending::commit`]; an existing file is replaced only when
/// `overwrite`.
pub fn output(path: &str, overwrite: bool) -> Result<telecube_files::Pending, telecube_files::OutputError> {
    telecube_files::begin(Path::new(path), output_existing(overwrite), Some(roots()))
}

/// Checks `path` as [`output`] does, creating nothing (a node checks its
/// outputs before it has decided to run).
pub fn check_output(path: &str, overwrite: bool) -> Result<(), telecube_files::OutputError> {
    telecube_files::check(Path::new(path), output_existing(overwrite), Some(roots())).map(drop)
}

/// Creates the file `path` names at its path, as [`output`] checks it, for a
/// stream read as it grows (a trace).
pub fn output_stream(path: &str, overwrite: bool) -> Result<std::fs::File, telecube_files::OutputError> {
    Ok(telecube_files::create(Path::new(path), output_existing(overwrite), Some(roots()))?.0)
}

/// The text of the file `path` names (a relative path from the working
/// directory, else from the install's share directory, so installed nodes
/// find the shipped params), checked as the module says.
pub fn read(path: &str) -> Result<String, FileError> {
    read_within(path, roots())
}

/// Where `path` may be, as written: itself (made absolute against the
/// working directory) and, when relative, the same under the install's share
/// directory; only those inside `roots`, in that order.
fn candidates_inside(path: &str, roots: &[PathBuf]) -> Vec<PathBuf> {
    use telecube_files::lexical_absolute;
    let given = Path::new(path);
    let mut all = vec![lexical_absolute(given)];
    if given.is_relative() {
        if let Some(share) = crate::node::share_dir().and_then(|s| s.canonicalize().ok()) {
            all.push(lexical_absolute(&share.join(given)));
        }
    }
    all.retain(|c| roots.iter().any(|r| c.starts_with(r)));
    all
}

fn read_within(path: &str, roots: &[PathBuf]) -> Result<String, FileError> {
    use std::os::unix::fs::{MetadataExt as _, OpenOptionsExt as _};
    let shown = telecube_files::shown(path);
    let unreadable =
        |e: std::io::Error| FileError::Unreadable { path: shown.clone(), reason: e.kind().to_string() };
    let outside = || {
        let roots = roots.iter().map(|r| r.display().to_string()).collect::<Vec<_>>().join(":");
        FileError::Outside { path: shown.clone(), roots }
    };
    let candidates = candidates_inside(path, roots);
    let Some(first) = candidates.first() else { return Err(outside()) };
    let chosen = candidates.iter().find(|c| c.exists()).unwrap_or(first);
    let real = chosen.canonicalize().map_err(unreadable)?;
    if !roots.iter().any(|r| real.starts_with(r)) {
        return Err(outside());
    }
    // Opened before it is checked, and checked as opened (no swap in between);
    // non-blocking, so opening a FIFO does not wait for a writer.
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(&real)
        .map_err(unreadable)?;
    let meta = file.metadata().map_err(unreadable)?;
    if !meta.is_file() {
        return Err(FileError::NotRegular { path: shown });
    }
    if meta.nlink() > 1 {
        return Err(FileError::Linked { path: shown });
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(unreadable)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(FileError::TooLarge { path: shown, limit: MAX_FILE_BYTES });
    }
    String::from_utf8(bytes).map_err(|_| FileError::NotText { path: shown })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_small_regular_text_files_inside_the_roots() {
        // The tests run in crates/ros/: the default roots hold it, not /etc or /dev.
        assert!(read("Cargo.toml").unwrap().contains("telecube-ros"));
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
        // No oracle: outside, what exists and what does not answer alike.
        let (there, not_there) = (read("/etc/hostname".as_ref()), read("/etc/no-such-file-here".as_ref()));
        assert_eq!(
            there.unwrap_err().to_string(),
            not_there.unwrap_err().to_string().replace("no-such-file-here", "hostname")
        );
        assert!(matches!(read(&dir.join("../../../../../etc/passwd")), Err(FileError::Outside { .. })));
        // A hard link is not read (it could be any file of the file system).
        let linked = dir.join("linked.sexp");
        let _ = std::fs::remove_file(&linked);
        std::fs::hard_link(&fine, &linked).unwrap();
        assert!(matches!(read(&linked), Err(FileError::Linked { .. })));
        std::fs::remove_file(&linked).unwrap();
        // A long path comes back shortened.
        let long = format!("{}/{}", dir.display(), "x".repeat(5000));
        assert!(read(Path::new(&long)).unwrap_err().to_string().len() < 400);
    }
}
