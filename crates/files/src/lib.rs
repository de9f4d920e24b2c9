//! Every file the nodes and the `telecube` command write goes through here,
//! so each gets the same care:
//!
//! - Something at the path that is not a regular file (FIFO, device,
//!   directory, symbolic link) is refused, found with `lstat`, never opened:
//!   nothing can block.
//! - An existing file is refused unless the caller was told to replace it
//!   ([`Existing::Replace`]); the error says how to tell it.
//! - With roots, the path must lie inside one: first as written (`..`
//!   resolved in the text, before anything on disk is touched, so a refusal
//!   says nothing about what exists outside), then with its folder's symbolic
//!   links resolved.
//! - The content goes to a new temporary file beside the target
//!   (`.<stem>.partial-<pid>.<ext>`), which [`Pending::commit`] moves into
//!   place. Until then whatever was at the path stays as it was: a writer that
//!   is refused, fails or is killed never truncates or half-writes it (a
//!   killed one leaves its `.partial` file, which says what it is). A stream
//!   that readers follow as it grows (a trace) is [`create`]d at its path
//!   instead, once the writer has decided to run: a new file, never an old
//!   one truncated.
//! - An output folder is locked while a run writes it ([`FolderLock`]): a
//!   second writer is refused, with the holder's pid. The holder sweeps the
//!   `.partial` files that killed writers left in it (their pid is gone).
//! - JSON is written only if it reads back as what was written ([`to_json`]).
//!
//! Paths in errors are shortened ([`shown`]): a peer that names a path of a
//! megabyte gets back a line, not a megabyte.

use serde::{de::DeserializeOwned, Serialize};
use std::fs::File;
use std::io::{Read as _, Seek as _, Write as _};
use std::path::{Component, Path, PathBuf};

/// What to do when the target file already exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse; `hint` says how the user replaces it (`"pass --force"`).
    Refuse { hint: &'static str },
    /// Replace it (when the new one is complete).
    Replace,
}

/// Why a file was not written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path} exists; {hint} to replace it")]
    Exists { path: String, hint: &'static str },
    #[error("{path} is {kind}, not a regular file: only regular files are written")]
    NotRegular { path: String, kind: &'static str },
    #[error("{path} is outside file_roots ({roots})")]
    Outside { path: String, roots: String },
    #[error("cannot write {path}: {reason}")]
    Io { path: String, reason: String },
    #[error(
        "{folder} is being written by another run (pid {pid}): wait for it to end, or choose another folder"
    )]
    Locked { folder: String, pid: String },
    #[error("{what} would not read back as written ({reason}), so it was not written")]
    NotReadable { what: String, reason: String },
}

/// The longest path an error shows whole.
const SHOWN_PATH_CHARS: usize = 160;

/// `path` as errors show it: whole when short, else its start and end.
pub fn shown(path: &str) -> String {
    let chars = path.chars().count();
    if chars <= SHOWN_PATH_CHARS {
        return path.to_string();
    }
    let head: String = path.chars().take(SHOWN_PATH_CHARS / 2).collect();
    let tail: String = path.chars().skip(chars - SHOWN_PATH_CHARS / 2).collect();
    format!("{head}...({} characters)...{tail}", chars - SHOWN_PATH_CHARS)
}

fn show(path: &Path) -> String {
    shown(&path.to_string_lossy())
}

fn io_error(path: &Path, e: std::io::Error) -> OutputError {
    OutputError::Io { path: show(path), reason: e.kind().to_string() }
}

/// `path` made absolute against the working directory, with `.` and `..`
/// resolved in the text (nothing on disk is looked at).
pub fn lexical_absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_else(|_| PathBuf::from("/")).join(path)
    };
    let mut out = PathBuf::from("/");
    for c in joined.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::Normal(n) => out.push(n),
            Component::RootDir | Component::CurDir | Component::Prefix(_) => {}
        }
    }
    out
}

/// Whether `path` (absolute) lies in one of `roots`; `Err` names the roots.
fn check_inside(path: &Path, shown_as: &str, roots: &[PathBuf]) -> Result<(), OutputError> {
    if roots.iter().any(|r| path.starts_with(r)) {
        return Ok(());
    }
    let roots = roots.iter().map(|r| r.display().to_string()).collect::<Vec<_>>().join(":");
    Err(OutputError::Outside { path: shown(shown_as), roots })
}

/// What kind of thing `meta` describes, for errors.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_symlink() {
        "a symbolic link"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a regular file"
    }
}

/// A file being written: its content goes to a temporary file beside the
/// target, which [`Pending::commit`] moves into place. Dropped without a
/// commit, the temporary file is removed and the target is untouched.
#[derive(Debug)]
pub struct Pending {
    target: PathBuf,
    temp: PathBuf,
    file: Option<File>,
    existing: Existing,
    committed: bool,
}

/// Starts writing `path`, checked as the crate says (`roots`: the folders it
/// must lie in; `None`: anywhere).
pub fn begin(path: &Path, existing: Existing, roots: Option<&[PathBuf]>) -> Result<Pending, OutputError> {
    let target = check(path, existing, roots)?;
    let temp = temporary_beside(&target);
    let file = create_new(&temp)?;
    Ok(Pending { target, temp, file: Some(file), existing, committed: false })
}

/// Checks `path` as [`begin`] does, creating nothing; returns the real path
/// it names (its folder's links resolved).
pub fn check(path: &Path, existing: Existing, roots: Option<&[PathBuf]>) -> Result<PathBuf, OutputError> {
    let shown_as = path.to_string_lossy();
    let absolute = lexical_absolute(path);
    if let Some(roots) = roots {
        check_inside(&absolute, &shown_as, roots)?;
    }
    let name = absolute
        .file_name()
        .ok_or_else(|| OutputError::NotRegular { path: shown(&shown_as), kind: "a directory" })?;
    let folder = absolute.parent().unwrap_or(Path::new("/"));
    let real_folder = folder.canonicalize().map_err(|e| io_error(folder, e))?;
    let target = real_folder.join(name);
    if let Some(roots) = roots {
        check_inside(&target, &shown_as, roots)?;
    }
    check_target(&target, &shown_as, existing)?;
    Ok(target)
}

/// Refuses a target that is not a regular file, or that exists when it may not.
fn check_target(target: &Path, shown_as: &str, existing: Existing) -> Result<(), OutputError> {
    match std::fs::symlink_metadata(target) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_error(target, e)),
        Ok(meta) if !meta.file_type().is_file() => {
            Err(OutputError::NotRegular { path: shown(shown_as), kind: kind_of(&meta) })
        }
        Ok(_) => match existing {
            Existing::Replace => Ok(()),
            Existing::Refuse { hint } => Err(OutputError::Exists { path: shown(shown_as), hint }),
        },
    }
}

/// `.<stem>.partial-<pid>.<ext>` beside `target` (the extension kept, for
/// writers that choose a format by it).
fn temporary_beside(target: &Path) -> PathBuf {
    let stem = target.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = target.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    target.with_file_name(format!(".{stem}.partial-{}{ext}", std::process::id()))
}

/// A new file (never an existing one, never through a link). A temporary
/// file of the same name was left by a killed writer of the same pid: it is
/// removed first.
fn create_new(path: &Path) -> Result<File, OutputError> {
    use std::os::unix::fs::OpenOptionsExt as _;
    let open = || {
        std::fs::OpenOptions::new()
            .write(true)
            .read(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(path)
    };
    match open() {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(path).map_err(|e| io_error(path, e))?;
            open().map_err(|e| io_error(path, e))
        }
        other => other.map_err(|e| io_error(path, e)),
    }
}

impl Pending {
    /// Where the content goes until the commit (for writers that take a path).
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// The temporary file, to write the content to.
    pub fn file(&mut self) -> &mut File {
        self.file.as_mut().expect("open until committed")
    }

    /// Another handle to the temporary file, for a writer that owns its file
    /// (a buffered or seeking writer); flush it before the commit.
    pub fn reopen(&self) -> Result<File, OutputError> {
        let file = self.file.as_ref().expect("open until committed");
        file.try_clone().map_err(|e| io_error(&self.temp, e))
    }

    /// Moves the written content into place. Refusing an existing file, it
    /// is checked again at this instant (a hard link fails if one appeared).
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        if let Some(f) = self.file.take() {
            f.sync_all().map_err(|e| io_error(&self.temp, e))?;
        }
        let shown_as = self.target.to_string_lossy().into_owned();
        check_target(&self.target, &shown_as, self.existing)?;
        match self.existing {
            Existing::Replace => {
                std::fs::rename(&self.temp, &self.target).map_err(|e| io_error(&self.target, e))?
            }
            Existing::Refuse { hint } => match std::fs::hard_link(&self.temp, &self.target) {
                Ok(()) => std::fs::remove_file(&self.temp).map_err(|e| io_error(&self.temp, e))?,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    return Err(OutputError::Exists { path: shown(&shown_as), hint });
                }
                // A file system without hard links: the check above, then a rename.
                Err(_) => std::fs::rename(&self.temp, &self.target).map_err(|e| io_error(&self.target, e))?,
            },
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Checks `path` as [`begin`] does and creates it now, at its path, for a
/// stream that readers follow as it grows; returns the file and its real
/// path. An existing file (with [`Existing::Replace`]) is replaced by a new,
/// empty one in one rename: nothing is truncated through another link.
pub fn create(
    path: &Path,
    existing: Existing,
    roots: Option<&[PathBuf]>,
) -> Result<(File, PathBuf), OutputError> {
    let mut pending = begin(path, existing, roots)?;
    let file = pending.file.take().expect("just created");
    let target = pending.target.clone();
    // Committed with nothing written yet: the file is in place, open for the stream.
    pending.commit()?;
    Ok((file, target))
}

/// Writes `bytes` to `path` whole, as [`begin`] and [`Pending::commit`] do:
/// a reader (or a crash) sees the old file or the new one.
pub fn write(
    path: &Path,
    bytes: &[u8],
    existing: Existing,
    roots: Option<&[PathBuf]>,
) -> Result<PathBuf, OutputError> {
    let mut pending = begin(path, existing, roots)?;
    pending.file().write_all(bytes).map_err(|e| io_error(path, e))?;
    pending.commit()
}

/// `value` as pretty JSON, if it reads back as `T` (a NaN, written as
/// `null`, would not: such a file is refused, not written).
pub fn to_json<T: Serialize + DeserializeOwned>(value: &T, what: &str) -> Result<String, OutputError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| OutputError::NotReadable { what: what.into(), reason: e.to_string() })?;
    serde_json::from_str::<T>(&text)
        .map_err(|e| OutputError::NotReadable { what: what.into(), reason: e.to_string() })?;
    Ok(text)
}

/// A JSON number for `x`, or `"NaN"`, `"inf"`, `"-inf"` (JSON has no such
/// numbers; serde_json would write `null`, which reads back as nothing).
pub fn json_number(x: f64) -> serde_json::Value {
    match x {
        x if x.is_finite() => serde_json::json!(x),
        x if x.is_nan() => "NaN".into(),
        x if x > 0.0 => "inf".into(),
        _ => "-inf".into(),
    }
}

/// An output folder held by this process: `flock` on `<folder>/.lock`, which
/// holds the holder's pid. Released when dropped (or when the process ends,
/// however it ends).
#[derive(Debug)]
pub struct FolderLock {
    _file: File,
}

/// Creates `folder` if need be and locks it; another holder makes it
/// [`OutputError::Locked`].
pub fn lock_folder(folder: &Path) -> Result<FolderLock, OutputError> {
    use std::os::unix::fs::OpenOptionsExt as _;
    use std::os::unix::io::AsRawFd as _;
    std::fs::create_dir_all(folder).map_err(|e| io_error(folder, e))?;
    let path = folder.join(".lock");
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
        .open(&path)
        .map_err(|e| io_error(&path, e))?;
    // SAFETY: flock on a descriptor this function owns; it has no memory effects.
    if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
        let e = std::io::Error::last_os_error();
        if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
            let mut pid = String::new();
            let _ = file.read_to_string(&mut pid);
            let pid = pid.trim().chars().take(20).collect::<String>();
            return Err(OutputError::Locked {
                folder: show(folder),
                pid: if pid.is_empty() { "?".into() } else { pid },
            });
        }
        return Err(io_error(&path, e));
    }
    let said =
        file.set_len(0).and_then(|_| file.rewind()).and_then(|_| write!(file, "{}", std::process::id()));
    said.map_err(|e| io_error(&path, e))?;
    sweep_partials(folder, 3);
    Ok(FolderLock { _file: file })
}

/// The pid in a temporary file's name (`.<stem>.partial-<pid>.<ext>`), if it is one.
fn partial_pid(name: &str) -> Option<i32> {
    let rest = name.strip_prefix('.')?.split_once(".partial-")?.1;
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok().filter(|&pid| pid > 0)
}

/// Removes, in `folder` and its folders `depth` deep, the temporary files of
/// writers that are gone (killed before their commit): the folder's lock
/// holder is the only writer now, and a live pid's file is left alone.
fn sweep_partials(folder: &Path, depth: u32) {
    let Ok(entries) = std::fs::read_dir(folder) else { return };
    for entry in entries.flatten().take(100_000) {
        let Ok(kind) = entry.file_type() else { continue };
        let path = entry.path();
        if kind.is_dir() && depth > 0 {
            sweep_partials(&path, depth - 1);
        } else if kind.is_file() {
            let Some(pid) = entry.file_name().to_str().and_then(partial_pid) else { continue };
            // SAFETY: kill with signal 0 only asks whether the process exists.
            let gone = unsafe { libc::kill(pid, 0) } != 0
                && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH);
            if gone {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/tmp/files").join(name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir.canonicalize().unwrap()
    }

    const REFUSE: Existing = Existing::Refuse { hint: "pass --force" };

    /// kill -9 between a write's start and its commit leaves a `.partial`
    /// file; the next run that locks the folder removes it, and only it.
    #[test]
    fn the_next_lock_holder_sweeps_the_partial_files_of_killed_writers() {
        let dir = scratch("sweep");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        std::fs::create_dir_all(dir.join("run-0")).unwrap();
        let stale =
            [dir.join(format!(".stats.partial-{dead}.jsonl")), dir.join(format!("run-0/.x.partial-{dead}"))];
        let live = dir.join(format!(".best.partial-{}.sexp", std::process::id()));
        let other = dir.join("notes.partial-1.txt");
        for p in stale.iter().chain([&live, &other]) {
            std::fs::write(p, b"half").unwrap();
        }
        let _lock = lock_folder(&dir).unwrap();
        assert!(stale.iter().all(|p| !p.exists()), "{stale:?}");
        assert!(live.exists() && other.exists());
        assert_eq!(partial_pid(".a.partial-12.json"), Some(12));
        assert_eq!(partial_pid("a.partial-12.json"), None);
        assert_eq!(partial_pid(".a.partial-x.json"), None);
    }

    #[test]
    fn an_existing_file_is_refused_unless_replaced_and_never_touched_before_the_commit() {
        let dir = scratch("existing");
        let path = dir.join("out.txt");
        write(&path, b"first", REFUSE, None).unwrap();
        let e = write(&path, b"second", REFUSE, None).unwrap_err();
        assert!(e.to_string().contains("exists; pass --force to replace it"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        // A replacement in progress leaves the old file whole until it is committed.
        let mut pending = begin(&path, Existing::Replace, None).unwrap();
        pending.file().write_all(b"third").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        pending.commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"third");
        // Dropped without a commit: nothing changes, nothing is left behind.
        let mut pending = begin(&path, Existing::Replace, None).unwrap();
        pending.file().write_all(b"lost").unwrap();
        let temp = pending.temp_path().to_path_buf();
        drop(pending);
        assert_eq!(std::fs::read(&path).unwrap(), b"third");
        assert!(!temp.exists());
        // A file that appears while another is written is not replaced.
        let late = dir.join("late.txt");
        let pending = begin(&late, REFUSE, None).unwrap();
        std::fs::write(&late, "theirs").unwrap();
        assert!(matches!(pending.commit(), Err(OutputError::Exists { .. })));
        assert_eq!(std::fs::read(&late).unwrap(), b"theirs");
        assert_eq!(temporary_beside(&dir.join("plot.png")).extension().unwrap(), "png");
    }

    #[test]
    fn a_stream_is_created_new_at_its_path() {
        let dir = scratch("stream");
        let path = dir.join("trace.jsonl");
        let (mut f, real) = create(&path, REFUSE, None).unwrap();
        assert_eq!(real, path);
        f.write_all(b"line\n").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"line\n", "readers see it grow");
        assert!(matches!(create(&path, REFUSE, None), Err(OutputError::Exists { .. })));
        // Replaced by a new file: a hard link to the old one keeps the old content.
        let other = dir.join("other-link");
        std::fs::hard_link(&path, &other).unwrap();
        let (mut f, _) = create(&path, Existing::Replace, None).unwrap();
        f.write_all(b"new\n").unwrap();
        assert_eq!(std::fs::read(&other).unwrap(), b"line\n");
        assert_eq!(std::fs::read(&path).unwrap(), b"new\n");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2, "no temporary file left");
    }

    #[test]
    fn fifos_directories_and_links_are_refused_without_opening_them() {
        let dir = scratch("special");
        let fifo = dir.join("fifo.mcap");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        for existing in [REFUSE, Existing::Replace] {
            let e = write(&fifo, b"x", existing, None).unwrap_err();
            assert!(e.to_string().contains("is a FIFO, not a regular file"), "{e}");
            let e = write(&dir, b"x", existing, None).unwrap_err();
            assert!(matches!(e, OutputError::NotRegular { kind: "a directory", .. }), "{e}");
        }
        std::os::unix::fs::symlink("/etc/passwd", dir.join("link")).unwrap();
        let e = write(&dir.join("link"), b"x", Existing::Replace, None).unwrap_err();
        assert!(e.to_string().contains("a symbolic link"), "{e}");
        let e = write(Path::new("/dev/null"), b"x", Existing::Replace, None).unwrap_err();
        assert!(e.to_string().contains("a device"), "{e}");
    }

    #[test]
    fn outputs_stay_inside_the_roots_and_the_refusal_touches_nothing_outside() {
        let dir = scratch("roots");
        let roots = [dir.join("inside")];
        std::fs::create_dir_all(&roots[0]).unwrap();
        std::os::unix::fs::symlink("/tmp", roots[0].join("escape")).unwrap();
        let inside = |p: &str| write(&roots[0].join(p), b"x", REFUSE, Some(&roots));
        assert!(inside("fine.txt").is_ok());
        for p in ["../out.txt", "escape/out.txt", "../../../../var/tmp/out.txt"] {
            assert!(matches!(inside(p), Err(OutputError::Outside { .. })), "{p}");
        }
        // Outside as written: refused the same whether the folder exists or not.
        let a = write(Path::new("/var/tmp/x.mcap"), b"x", REFUSE, Some(&roots)).unwrap_err().to_string();
        let b = write(Path::new("/no/such/x.mcap"), b"x", REFUSE, Some(&roots)).unwrap_err().to_string();
        assert!(a.contains("outside file_roots") && b.contains("outside file_roots"), "{a} / {b}");
    }

    #[test]
    fn a_folder_is_locked_once_and_released_when_dropped() {
        let dir = scratch("lock");
        let held = lock_folder(&dir.join("run")).unwrap();
        let e = lock_folder(&dir.join("run")).unwrap_err().to_string();
        assert!(
            e.contains("being written by another run") && e.contains(&std::process::id().to_string()),
            "{e}"
        );
        drop(held);
        assert!(lock_folder(&dir.join("run")).is_ok());
    }

    #[test]
    fn json_that_would_not_read_back_is_refused_and_long_paths_are_shortened() {
        #[derive(Serialize, serde::Deserialize)]
        struct Costs {
            cost: f64,
        }
        assert!(to_json(&Costs { cost: 1.5 }, "costs").is_ok());
        let e = to_json(&Costs { cost: f64::NAN }, "costs").unwrap_err();
        assert!(e.to_string().contains("costs would not read back"), "{e}");
        assert_eq!(json_number(f64::NAN), serde_json::json!("NaN"));
        assert_eq!(json_number(f64::NEG_INFINITY), serde_json::json!("-inf"));
        let long = "a".repeat(1 << 20);
        assert!(shown(&long).len() < 300);
        assert_eq!(shown("short/path"), "short/path");
    }
}
