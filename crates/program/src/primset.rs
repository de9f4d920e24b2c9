//! Primitive sets as data: which primitives and constants a program may use, the
//! range of `ProgN` arities the GP draws from, and named macros (subtrees
//! promoted to primitives, like the paper's Drop built from an evolved filter).
//!
//! This module is what the parser looks names up in; it parses nothing itself.
//! Sets are read from YAML, and macro bodies parsed, in [`crate::setfile`]
//! (the dependency runs one way: setfile -> parse -> primset).

use crate::primitive::{Op, PRIMITIVES};
use crate::tree::Program;

/// The deepest a macro body may nest, macros it uses included. A program's real
/// nesting is then at most its parse limit plus this.
pub const MACRO_MAX_DEPTH: usize = 64;

/// The paper's numeric constants.
pub const PAPER_CONSTANTS: [f64; 7] = [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0];

/// A named subtree usable as a zero-argument primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct MacroDef {
    pub name: String,
    pub description: String,
    pub body: Program,
}

/// A checked primitive set.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimitiveSet {
    pub name: String,
    pub description: String,
    pub(crate) allowed: Vec<Op>,
    pub constants: Vec<f64>,
    /// Smallest and largest `ProgN` arity the GP generates.
    pub progn_arity: (u8, u8),
    pub(crate) macros: Vec<MacroDef>,
}

impl PrimitiveSet {
    /// Every registered primitive, the paper's constants, no macros.
    pub fn full() -> PrimitiveSet {
        PrimitiveSet {
            name: "all".into(),
            description: "every registered primitive".into(),
            allowed: PRIMITIVES.iter().map(|p| p.op).collect(),
            constants: PAPER_CONSTANTS.to_vec(),
            progn_arity: (2, 4),
            macros: Vec::new(),
        }
    }

    pub fn allows(&self, op: Op) -> bool {
        self.allowed.binary_search(&op).is_ok()
    }

    /// The allowed primitives in registry order.
    pub fn allowed(&self) -> &[Op] {
        &self.allowed
    }

    pub fn macros(&self) -> &[MacroDef] {
        &self.macros
    }

    /// Looks a macro up by name in any letter case.
    pub fn macro_index(&self, name: &str) -> Option<usize> {
        self.macros.iter().position(|m| m.name.eq_ignore_ascii_case(name))
    }
}
