//! Reading the files the commands take: programs (a path or `-` for stdin) and
//! primitive sets, with the file name in every error.

use anyhow::{Context, Result};
use std::io::Read;
use std::path::Path;
use telecube_program::{parse, ParseErrors, ParseLimits, PrimitiveSet, Program};

/// Reads a whole text file, or stdin for `-`.
pub fn read_text(path: &str) -> Result<String> {
    if path == "-" {
        let mut s = String::new();
        std::io::stdin().read_to_string(&mut s).context("reading standard input")?;
        return Ok(s);
    }
    std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))
}

/// The named primitive set, or every primitive when none is named.
pub fn primitive_set(path: Option<&Path>) -> Result<PrimitiveSet> {
    match path {
        None => Ok(PrimitiveSet::full()),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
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
