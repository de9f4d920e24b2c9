//! Primitive-set files: the YAML form of a [`PrimitiveSet`] in and out,
//! checked, with macro bodies parsed (against every primitive and the macros
//! defined before them).
//!
//! The YAML form (see `params/primitives/*.yaml`):
//!
//! ```yaml
//! name: tunnel-gradient
//! description: Move plus positive gradients
//! primitives: [If, ProgN, Move, RandDir, SendPositiveGradient, HandleGradient]
//! constants: [0.0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]
//! progn_arity: [2, 3]
//! macros:
//!   - name: Seek
//!     description: follow the gradient, else wander
//!     body: (If (HandleGradient) 1.0 (Move (RandDir)))
//! ```

use crate::parse::{parse, ParseErrors, ParseLimits};
use crate::primitive::{Op, PRIMITIVES};
use crate::primset::{MacroDef, PrimitiveSet, MACRO_MAX_DEPTH, PAPER_CONSTANTS};
use serde::{Deserialize, Serialize};

/// Why a primitive-set file was refused.
#[derive(Debug, thiserror::Error)]
pub enum PrimitiveSetError {
    #[error("not a valid primitive-set file: {0}")]
    Yaml(#[from] serde_yaml_ng::Error),
    #[error("not a valid primitive-set file: {0}")]
    TooDeep(String),
    #[error("unknown primitive \"{name}\"{}", .suggestion.as_ref().map(|s| format!(" (did you mean \"{s}\"?)")).unwrap_or_default())]
    UnknownPrimitive { name: String, suggestion: Option<String> },
    #[error("constant {0} is not a finite number")]
    BadConstant(f64),
    #[error("progn_arity must be [min, max] with 2 <= min <= max <= 64, got [{0}, {1}]")]
    BadProgNArity(u8, u8),
    #[error("macro \"{0}\" is defined twice or shadows a primitive")]
    DuplicateMacro(String),
    #[error("macro name \"{0}\" must be a letter followed by letters, digits or '_'")]
    BadMacroName(String),
    #[error(
        "macro \"{name}\" nests {depth} deep with the macros it uses inlined; the limit is {MACRO_MAX_DEPTH}"
    )]
    MacroTooDeep { name: String, depth: usize },
    #[error("macro \"{name}\": {errors}")]
    MacroBody { name: String, errors: ParseErrors },
    #[error("the set allows nothing a program could be made of (no terminals: constants, zero-argument primitives or macros)")]
    NoTerminals,
}

/// The file form of a primitive set.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrimitiveSetFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Primitive names; `all` stands for the whole registry.
    pub primitives: Vec<String>,
    #[serde(default = "paper_constants")]
    pub constants: Vec<f64>,
    #[serde(default = "default_progn")]
    pub progn_arity: [u8; 2],
    #[serde(default)]
    pub macros: Vec<MacroFile>,
}

/// The file form of a macro.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MacroFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub body: String,
}

fn paper_constants() -> Vec<f64> {
    PAPER_CONSTANTS.to_vec()
}

fn default_progn() -> [u8; 2] {
    [2, 4]
}

impl PrimitiveSet {
    /// Parses and checks a primitive-set YAML document.
    pub fn from_yaml(text: &str) -> Result<PrimitiveSet, PrimitiveSetError> {
        crate::yaml_depth::check_yaml_nesting(text).map_err(PrimitiveSetError::TooDeep)?;
        let file: PrimitiveSetFile = serde_yaml_ng::from_str(text)?;
        PrimitiveSet::from_file(file)
    }

    /// Checks a deserialised file.
    pub fn from_file(file: PrimitiveSetFile) -> Result<PrimitiveSet, PrimitiveSetError> {
        let mut allowed = Vec::new();
        for name in &file.primitives {
            if name.eq_ignore_ascii_case("all") {
                allowed.extend(PRIMITIVES.iter().map(|p| p.op));
                continue;
            }
            match Op::from_name(name) {
                Some(op) => allowed.push(op),
                None => {
                    let suggestion = crate::primitive::suggest(name, &[]);
                    return Err(PrimitiveSetError::UnknownPrimitive { name: name.clone(), suggestion });
                }
            }
        }
        allowed.sort();
        allowed.dedup();
        if let Some(c) = file.constants.iter().find(|c| !c.is_finite()) {
            return Err(PrimitiveSetError::BadConstant(*c));
        }
        let [lo, hi] = file.progn_arity;
        if lo < 2 || lo > hi || hi > crate::primitive::PROGN_MAX_ARITY {
            return Err(PrimitiveSetError::BadProgNArity(lo, hi));
        }
        let mut set = PrimitiveSet {
            name: file.name,
            description: file.description,
            allowed,
            constants: file.constants,
            progn_arity: (lo, hi),
            macros: Vec::new(),
        };
        for m in file.macros {
            set.add_macro(&m.name, &m.description, &m.body)?;
        }
        if set.constants.is_empty()
            && set.macros.is_empty()
            && !set.allowed.iter().any(|op| op.info().is_some_and(|i| i.min_arity == 0))
        {
            return Err(PrimitiveSetError::NoTerminals);
        }
        Ok(set)
    }

    /// Adds a macro. Its body may use any registered primitive and earlier macros:
    /// encapsulating primitives the set itself leaves out is the point of a macro.
    pub fn add_macro(&mut self, name: &str, description: &str, body: &str) -> Result<(), PrimitiveSetError> {
        let mut chars = name.chars();
        let identifier = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !identifier || name.eq_ignore_ascii_case("all") {
            return Err(PrimitiveSetError::BadMacroName(name.to_string()));
        }
        if self.macro_index(name).is_some() || Op::from_name(name).is_some() {
            return Err(PrimitiveSetError::DuplicateMacro(name.to_string()));
        }
        let mut scope = PrimitiveSet::full();
        scope.macros = self.macros.clone();
        let body = parse(body, &scope, ParseLimits::default())
            .map_err(|errors| PrimitiveSetError::MacroBody { name: name.to_string(), errors })?;
        // Bodies are inlined, so chains of macros could otherwise nest without bound.
        let depth = body.nested_depth();
        if depth > MACRO_MAX_DEPTH {
            return Err(PrimitiveSetError::MacroTooDeep { name: name.to_string(), depth });
        }
        self.macros.push(MacroDef { name: name.to_string(), description: description.to_string(), body });
        Ok(())
    }

    /// The file form, for writing a set back out (e.g. after promoting a subtree).
    pub fn to_file(&self) -> PrimitiveSetFile {
        PrimitiveSetFile {
            name: self.name.clone(),
            description: self.description.clone(),
            primitives: self.allowed.iter().map(|op| op.name().to_string()).collect(),
            constants: self.constants.clone(),
            progn_arity: [self.progn_arity.0, self.progn_arity.1],
            macros: self
                .macros
                .iter()
                .map(|m| MacroFile {
                    name: m.name.clone(),
                    description: m.description.clone(),
                    body: m.body.to_string(),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_set_with_macro() {
        let set = PrimitiveSet::from_yaml(
            "name: t\nprimitives: [If, Move, HandleGradient, RandDir]\nmacros:\n  - name: Seek\n    body: (If (HandleGradient) 1.0 (Move (RandDir)))\n",
        )
        .unwrap();
        assert!(set.allows(Op::Move));
        assert!(!set.allows(Op::Add));
        assert_eq!(set.constants, PAPER_CONSTANTS.to_vec());
        let p = parse("(If Seek (Move 0.2) (seek))", &set, ParseLimits::default()).unwrap();
        assert_eq!(p.to_string(), "(If (Seek) (Move 0.2) (Seek))");
        assert_eq!(p.visible_size(), 5);
    }

    #[test]
    fn bad_files_get_clear_errors() {
        let e = PrimitiveSet::from_yaml("name: t\nprimitives: [Mvoe]\n").unwrap_err();
        assert_eq!(e.to_string(), "unknown primitive \"Mvoe\" (did you mean \"Move\"?)");
        let e = PrimitiveSet::from_yaml("name: t\nprimitives: [Move]\nprogn_arity: [1, 3]\n").unwrap_err();
        assert!(e.to_string().contains("progn_arity"));
        let e =
            PrimitiveSet::from_yaml("name: t\nprimitives: [Move]\nmacros: [{name: M, body: \"(Move\"}]\n")
                .unwrap_err();
        assert!(e.to_string().starts_with("macro \"M\": 1:1: unbalanced"), "{e}");
        let e = PrimitiveSet::from_yaml(
            "name: t\nprimitives: [Move]\nmacros: [{name: \"a b\", body: \"1.0\"}]\n",
        )
        .unwrap_err();
        assert!(e.to_string().contains("must be a letter"), "{e}");
        let deep = format!("{}1.0{}", "(Not ".repeat(40), ")".repeat(40));
        let mut set = PrimitiveSet::full();
        set.add_macro("A", "", &deep).unwrap();
        let e = set.add_macro("B", "", &format!("{}(A){}", "(Not ".repeat(30), ")".repeat(30))).unwrap_err();
        assert!(matches!(e, PrimitiveSetError::MacroTooDeep { .. }), "{e}");
        let e = PrimitiveSet::from_yaml("name: t\nprimitive: [Move]\n").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
    }
}
