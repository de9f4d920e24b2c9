//! The Telecube program language: the paper's LISP-like controller trees.
//!
//! A program is text such as `(If (ReadSensorShouldPass 0.0) (Move 1.0) (Move 0.4))`.
//! This crate turns text into a checked [`Program`] ([`parse`]), prints it back
//! ([`Program`]'s `Display`, [`pretty`], [`to_dot`]), and runs it once per tick
//! against a module ([`Interpreter`] over a [`ModuleContext`]).
//!
//! - [`primitive`]: the static registry of every primitive (name, arity, meaning).
//! - [`primset`]: primitive sets as data: allowed primitives, constants, macros.
//! - [`setfile`]: primitive sets as YAML, checked, macro bodies parsed.
//! - [`tree`]: flat prefix trees; a subtree is a slice, crossover is a splice.
//! - [`parse`] / [`print`]: text in and out, with line:column errors.
//! - [`fold`]: exact simplification of a program about to run many times.
//! - [`compiled`]: a program as flat postfix code with jumps, run without recursion.
//! - [`interp`]: the allocation-free interpreter with a per-tick budget.
//! - [`decode`]: values to directions, registers and message types.
//! - [`lone`]: a module alone in space, for trying programs out.
//!
//! The crate is pure: no I/O, no threads, no DDS.

pub mod compiled;
pub mod decode;
pub mod fold;
pub mod gen;
pub mod interp;
pub mod lone;
pub mod parse;
pub mod primitive;
pub mod primset;
pub mod print;
pub mod setfile;
pub mod tree;
pub mod yaml_depth;

#[cfg(test)]
mod testing;

pub use compiled::{Compiled, Runnable};
pub use decode::Dir;
pub use fold::fold;
pub use gen::{Generator, Method};
pub use interp::{Interpreter, ModuleContext, Outcome, DEFAULT_BUDGET};
pub use lone::LoneModule;
pub use parse::{parse, ParseError, ParseErrorKind, ParseErrors, ParseLimits, Pos, MAX_PROGRAM_BYTES};
pub use primitive::{ArgKind, Family, Op, PrimitiveInfo, PRIMITIVES};
pub use primset::{MacroDef, PrimitiveSet, PAPER_CONSTANTS};
pub use print::{pretty, subtree_text, to_dot};
pub use setfile::{PrimitiveSetError, PrimitiveSetFile};
pub use tree::{Node, Program, TreeError};

/// Parses with every primitive allowed and the default limits.
pub fn parse_any(src: &str) -> Result<Program, ParseErrors> {
    parse(src, &PrimitiveSet::full(), ParseLimits::default())
}
