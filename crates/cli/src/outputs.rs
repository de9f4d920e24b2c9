//! Every file the command writes, through `telecube_files`: a file the user
//! names (`--out`, `--trace`, `--mcap`, `--frames`) is refused when it exists
//! unless `--force` is given; files inside a run's folder are replaced as the
//! run goes on, the folder locked against a second run; each is written to a
//! temporary file and renamed, so a reader or a crash sees the old file or
//! the new one, never half of one.

use anyhow::{Context as _, Result};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use telecube_files::Existing;
pub use telecube_files::{lock_folder, Pending};

static FORCE: AtomicBool = AtomicBool::new(false);

/// `--force`: files the user names may replace existing ones.
pub fn set_force(force: bool) {
    FORCE.store(force, Ordering::Relaxed);
}

fn named_existing() -> Existing {
    if FORCE.load(Ordering::Relaxed) {
        Existing::Replace
    } else {
        Existing::Refuse { hint: "pass --force" }
    }
}

/// Starts writing a file the user named.
pub fn named(path: &Path) -> Result<Pending> {
    Ok(telecube_files::begin(path, named_existing(), None)?)
}

/// Writes a file the user named, whole.
pub fn write_named(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    Ok(telecube_files::write(path, bytes, named_existing(), None)?)
}

/// Writes a file of a run's (locked) folder, whole, replacing the last one.
pub fn write_in_run(path: &Path, text: &str) -> Result<()> {
    telecube_files::write(path, text.as_bytes(), Existing::Replace, None)?;
    Ok(())
}

/// Draws a picture with `draw` (which writes the path it is given: plotters
/// picks the format by its extension, which the temporary file keeps), then
/// puts it in place; `in_run`: a run's own picture, replaced.
pub fn picture(path: &Path, in_run: bool, draw: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let existing = if in_run { Existing::Replace } else { named_existing() };
    let pending = telecube_files::begin(path, existing, None)?;
    draw(pending.temp_path())?;
    pending.commit()?;
    Ok(())
}

/// A file the user named, written line by line through a buffer; `finish`
/// puts it in place.
pub struct NamedStream {
    pending: Pending,
    pub out: std::io::BufWriter<std::fs::File>,
}

impl NamedStream {
    pub fn create(path: &Path) -> Result<NamedStream> {
        let pending = named(path)?;
        let out = std::io::BufWriter::new(pending.reopen()?);
        Ok(NamedStream { pending, out })
    }

    pub fn finish(mut self) -> Result<()> {
        self.out.flush().context("writing")?;
        self.pending.commit()?;
        Ok(())
    }
}

/// What a run writes into its output folder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FolderKind {
    /// `telecube evolve`: checkpoint.json, best.sexp, stats.jsonl at the top.
    Evolve,
    /// `telecube experiment`: summary.json or shard.json at the top, runs in folders.
    Experiment,
}

impl FolderKind {
    /// The file at a folder's top that says a run of this kind wrote it.
    fn mark(self) -> &'static str {
        match self {
            FolderKind::Evolve => "checkpoint.json",
            FolderKind::Experiment => "summary.json",
        }
    }
}

/// Refuses a folder another kind of run has written: an experiment's
/// results mixed with a single run's could be read as either.
pub fn refuse_other_kind(folder: &Path, kind: FolderKind) -> Result<()> {
    let (other, name) = match kind {
        FolderKind::Evolve => (FolderKind::Experiment, "an experiment"),
        FolderKind::Experiment => (FolderKind::Evolve, "a `telecube evolve` run"),
    };
    let marks: &[&str] = match other {
        FolderKind::Experiment => &[other.mark(), "shard.json"],
        FolderKind::Evolve => &[other.mark()],
    };
    if let Some(mark) = marks.iter().find(|m| folder.join(m).exists()) {
        anyhow::bail!(
            "{} holds {name} ({mark}): choose another --out (each run writes its own folder)",
            folder.display()
        );
    }
    Ok(())
}
