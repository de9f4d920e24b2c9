//! Reading the files the commands take: programs (a path or `-` for stdin),
//! primitive sets, tasks, GP settings and experiments, with the file name in
//! every error, and at most [`MAX_FILE_BYTES`] of each (`/dev/zero` is an
//! error, not an exhausted memory).

use anyhow::{Context, Result};
use std::io::Read;
use std::path::Path;
use telecube_program::{parse, ParseErrors, ParseLimits, PrimitiveSet, Program};
use telecube_world::limits::MAX_FILE_BYTES;

/// Reads a whole text file, or stdin for `-`, of at most [`MAX_FILE_BYTES`].
pub fn read_text(path: &str) -> Result<String> {
    if path == "-" {
        return bounded(std::io::stdin(), "standard input");
    }
    read_file(Path::new(path))
}

/// Reads a whole text file of at most [`MAX_FILE_BYTES`].
pub fn read_file(path: &Path) -> Result<String> {
    let file = std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    bounded(file, &path.display().to_string())
}

fn bounded(from: impl Read, name: &str) -> Result<String> {
    let mut bytes = Vec::new();
    from.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).with_context(|| format!("cannot read {name}"))?;
    anyhow::ensure!(
        bytes.len() as u64 <= MAX_FILE_BYTES,
        "{name} is larger than the limit of {MAX_FILE_BYTES} bytes"
    );
    String::from_utf8(bytes).map_err(|_| anyhow::anyhow!("{name} is not UTF-8 text"))
}

/// The named primitive set, or every primitive when none is named.
pub fn primitive_set(path: Option<&Path>) -> Result<PrimitiveSet> {
    match path {
        None => Ok(PrimitiveSet::full()),
        Some(p) => {
            let text = read_file(p)?;
            PrimitiveSet::from_yaml(&text).with_context(|| format!("{}", p.display()))
        }
    }
}

/// Prefixes each `line:col: message` with the file name, as compilers do.
pub fn describe_errors(path: &str, errors: &ParseErrors) -> String {
    let name = if path == "-" { "<stdin>" } else { path };
    errors.0.iter().map(|e| format!("{name}:{e}")).collect::<Vec<_>>().join("\n")
}

/// Reads and parses one program file; the error lists every problem found.
pub fn program(path: &str, set: &PrimitiveSet, limits: ParseLimits) -> Result<Program> {
    let text = read_text(path)?;
    parse(&text, set, limits).map_err(|e| anyhow::anyhow!("{}", describe_errors(path, &e)))
}
