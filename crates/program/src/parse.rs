//! The S-expression parser: program text to a checked [`Program`].
//!
//! It reports every error it can find in one pass, each with line:column, what
//! was wrong and what was expected. Limits on depth and size keep hostile input
//! from exhausting the stack or memory.

use crate::primitive::{suggest, Op};
use crate::primset::PrimitiveSet;
use crate::tree::{Node, Program};
use std::fmt;
use std::sync::Arc;

/// Limits a parsed program must respect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParseLimits {
    /// Deepest nesting allowed (a lone leaf has depth 1).
    pub max_depth: usize,
    /// Most nodes allowed, macro bodies included.
    pub max_nodes: usize,
}

impl ParseLimits {
    /// How tools read programs they did not just write (checkpoints, run
    /// outcomes, winners, evaluation goals): deeper and larger than any GP
    /// setting makes them, far below what could exhaust the stack.
    pub const TOOLS: ParseLimits = ParseLimits { max_depth: 256, max_nodes: 100_000 };
}

/// The deepest nesting any limit may allow: deeper recursion could overflow the stack.
pub const HARD_MAX_DEPTH: usize = 10_000;

/// The longest program text read (1 MiB; the largest program allowed,
/// 10,000 nodes, takes well under 200 KiB): longer text is refused before it
/// is tokenised.
pub const MAX_PROGRAM_BYTES: usize = 1 << 20;

impl Default for ParseLimits {
    fn default() -> Self {
        ParseLimits { max_depth: 64, max_nodes: 10_000 }
    }
}

/// A position in program text (1-based line and column, counted in characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Pos {
    pub line: u32,
    pub col: u32,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// What went wrong at a position.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParseErrorKind {
    #[error("empty program: expected an expression such as (Move 0.8)")]
    Empty,
    #[error("unknown primitive \"{name}\"{}", did_you_mean(.suggestion))]
    UnknownPrimitive { name: String, suggestion: Option<String> },
    #[error("{name} is not in primitive set \"{set}\"")]
    NotInSet { name: String, set: String },
    #[error("{name} takes {expected}, got {got}")]
    Arity { name: String, expected: String, got: usize },
    #[error("\"{text}\" is not a finite number")]
    NotFinite { text: String },
    #[error("expected a primitive name after '(', found {found}")]
    ExpectedName { found: String },
    #[error("unbalanced parentheses: unexpected ')'")]
    UnexpectedClose,
    #[error("unbalanced parentheses: '(' at {open} is never closed")]
    Unclosed { open: Pos },
    #[error("unexpected {found} after the end of the program")]
    Trailing { found: String },
    #[error("program nests deeper than the limit of {limit}")]
    TooDeep { limit: usize },
    #[error("program has more than the limit of {limit} nodes")]
    TooLarge { limit: usize },
    #[error("program text of {bytes} bytes is longer than the limit of {limit}")]
    TooLong { bytes: usize, limit: usize },
}

impl ParseErrorKind {
    /// The error without any of the text it was found in (an unknown name, a
    /// token): what a node may say about a file a remote peer named, whose
    /// contents are not the peer's to read.
    pub fn redacted(&self) -> String {
        match self {
            ParseErrorKind::UnknownPrimitive { .. } => "unknown primitive".to_string(),
            ParseErrorKind::NotFinite { .. } => "not a finite number".to_string(),
            ParseErrorKind::ExpectedName { .. } => "expected a primitive name after '('".to_string(),
            ParseErrorKind::Trailing { .. } => "unexpected text after the end of the program".to_string(),
            ParseErrorKind::NotInSet { .. } => "a primitive not in the primitive set".to_string(),
            ParseErrorKind::Arity { .. } => "a primitive with the wrong number of arguments".to_string(),
            other => other.to_string(),
        }
    }
}

impl ParseErrors {
    /// Every error as `line:col: what`, none quoting the text ([`ParseErrorKind::redacted`]).
    pub fn redacted(&self) -> String {
        self.0.iter().map(|e| format!("{}: {}", e.pos, e.kind.redacted())).collect::<Vec<_>>().join("\n")
    }
}

fn did_you_mean(s: &Option<String>) -> String {
    s.as_ref().map(|s| format!(" (did you mean \"{s}\"?)")).unwrap_or_default()
}

/// One error with its position: displays as `line:col: message`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{pos}: {kind}")]
pub struct ParseError {
    pub pos: Pos,
    pub kind: ParseErrorKind,
}

/// Every error found in one text; never empty.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
pub struct ParseErrors(pub Vec<ParseError>);

#[derive(Clone, Debug, PartialEq)]
enum Tok<'a> {
    Open,
    Close,
    Atom(&'a str),
}

impl Tok<'_> {
    fn describe(&self) -> String {
        match self {
            Tok::Open => "'('".into(),
            Tok::Close => "')'".into(),
            Tok::Atom(a) => format!("\"{a}\""),
        }
    }
}

fn lex(src: &str) -> Vec<(Tok<'_>, Pos)> {
    let mut out = Vec::new();
    let mut line = 1u32;
    let mut col = 1u32;
    let mut chars = src.char_indices().peekable();
    while let Some(&(i, c)) = chars.peek() {
        let pos = Pos { line, col };
        let mut advance = |chars: &mut std::iter::Peekable<std::str::CharIndices<'_>>| {
            let (_, c) = chars.next().expect("peeked");
            if c == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        };
        match c {
            '(' => {
                advance(&mut chars);
                out.push((Tok::Open, pos));
            }
            ')' => {
                advance(&mut chars);
                out.push((Tok::Close, pos));
            }
            ';' => {
                while chars.peek().is_some_and(|&(_, c)| c != '\n') {
                    advance(&mut chars);
                }
            }
            c if c.is_whitespace() => advance(&mut chars),
            _ => {
                let start = i;
                let mut end = i;
                while let Some(&(j, c)) = chars.peek() {
                    if c.is_whitespace() || c == '(' || c == ')' || c == ';' {
                        break;
                    }
                    end = j + c.len_utf8();
                    advance(&mut chars);
                }
                out.push((Tok::Atom(&src[start..end]), pos));
            }
        }
    }
    out
}

/// An error that stops parsing (the rest of the text cannot be read sensibly).
struct Fatal;

struct Parser<'a, 's> {
    tokens: Vec<(Tok<'a>, Pos)>,
    at: usize,
    set: &'s PrimitiveSet,
    limits: ParseLimits,
    nodes: Vec<Node>,
    macro_names: Vec<Arc<str>>,
    errors: Vec<ParseError>,
}

impl Parser<'_, '_> {
    fn error(&mut self, pos: Pos, kind: ParseErrorKind) {
        self.errors.push(ParseError { pos, kind });
    }

    fn fatal(&mut self, pos: Pos, kind: ParseErrorKind) -> Fatal {
        self.error(pos, kind);
        Fatal
    }

    fn push(&mut self, node: Node, pos: Pos) -> Result<usize, Fatal> {
        if self.nodes.len() >= self.limits.max_nodes {
            let limit = self.limits.max_nodes;
            return Err(self.fatal(pos, ParseErrorKind::TooLarge { limit }));
        }
        self.nodes.push(node);
        Ok(self.nodes.len() - 1)
    }

    /// Pushes a macro node and its inline body.
    /// A macro counts as a leaf for the depth limit (as in [`Program::depth`]); its
    /// body's own nesting is bounded when the macro is defined.
    fn push_macro(&mut self, index: usize, pos: Pos) -> Result<(), Fatal> {
        let def = &self.set.macros()[index];
        if self.nodes.len() + def.body.len() + 1 > self.limits.max_nodes {
            let limit = self.limits.max_nodes;
            return Err(self.fatal(pos, ParseErrorKind::TooLarge { limit }));
        }
        crate::tree::push_macro(&mut self.nodes, &mut self.macro_names, &def.name, &def.body);
        Ok(())
    }

    /// Resolves a name to an op (or macro index), recording an error when it is not allowed.
    fn resolve(&mut self, name: &str, pos: Pos) -> Option<Resolved> {
        if let Some(i) = self.set.macro_index(name) {
            return Some(Resolved::Macro(i));
        }
        match Op::from_name(name) {
            Some(op) if self.set.allows(op) => Some(Resolved::Op(op)),
            Some(op) => {
                let (name, set) = (op.name().to_string(), self.set.name.clone());
                self.error(pos, ParseErrorKind::NotInSet { name, set });
                Some(Resolved::Op(op))
            }
            None => {
                let names: Vec<&str> = self.set.macros().iter().map(|m| m.name.as_str()).collect();
                let suggestion = suggest(name, &names);
                self.error(pos, ParseErrorKind::UnknownPrimitive { name: name.to_string(), suggestion });
                None
            }
        }
    }

    fn expr(&mut self, depth: usize) -> Result<(), Fatal> {
        let Some((tok, pos)) = self.tokens.get(self.at).cloned() else {
            unreachable!("callers check for end of input");
        };
        if depth > self.limits.max_depth {
            let limit = self.limits.max_depth;
            return Err(self.fatal(pos, ParseErrorKind::TooDeep { limit }));
        }
        self.at += 1;
        match tok {
            Tok::Close => Err(self.fatal(pos, ParseErrorKind::UnexpectedClose)),
            Tok::Atom(text) => {
                if let Some(value) = parse_number(text) {
                    if !value.is_finite() {
                        self.error(pos, ParseErrorKind::NotFinite { text: text.to_string() });
                    }
                    self.push(Node::constant(value), pos)?;
                    return Ok(());
                }
                match self.resolve(text, pos) {
                    Some(Resolved::Macro(i)) => self.push_macro(i, pos)?,
                    Some(Resolved::Op(op)) => {
                        let info = op.info().expect("registered");
                        if info.min_arity > 0 {
                            self.arity_error(op, 0, pos);
                        }
                        self.push(Node::prim(op, 0), pos)?;
                    }
                    None => {
                        self.push(Node::constant(0.0), pos)?;
                    }
                }
                Ok(())
            }
            Tok::Open => {
                let (head, head_pos) = match self.tokens.get(self.at).cloned() {
                    None => return Err(self.fatal(pos, ParseErrorKind::Unclosed { open: pos })),
                    Some((Tok::Atom(a), p)) if parse_number(a).is_none() => (a, p),
                    Some((t, p)) => {
                        return Err(self.fatal(p, ParseErrorKind::ExpectedName { found: t.describe() }))
                    }
                };
                self.at += 1;
                let resolved = self.resolve(head, head_pos);
                let index = match resolved {
                    Some(Resolved::Macro(i)) => {
                        self.push_macro(i, head_pos)?;
                        None
                    }
                    Some(Resolved::Op(op)) => Some(self.push(Node::prim(op, 0), head_pos)?),
                    None => Some(self.push(Node::constant(0.0), head_pos)?),
                };
                let mut args = 0usize;
                loop {
                    match self.tokens.get(self.at) {
                        None => return Err(self.fatal(pos, ParseErrorKind::Unclosed { open: pos })),
                        Some((Tok::Close, _)) => {
                            self.at += 1;
                            break;
                        }
                        Some(_) => {
                            self.expr(depth + 1)?;
                            args += 1;
                        }
                    }
                }
                match (resolved, index) {
                    (Some(Resolved::Op(op)), Some(i)) => {
                        let info = op.info().expect("registered");
                        if args < info.min_arity as usize || args > info.max_arity as usize {
                            self.arity_error(op, args, head_pos);
                        }
                        self.nodes[i].arity = args.min(u8::MAX as usize) as u8;
                    }
                    (Some(Resolved::Macro(m)), _) if args > 0 => {
                        let name = self.set.macros()[m].name.clone();
                        self.error(
                            head_pos,
                            ParseErrorKind::Arity { name, expected: "no arguments".into(), got: args },
                        );
                    }
                    _ => {}
                }
                Ok(())
            }
        }
    }

    fn arity_error(&mut self, op: Op, got: usize, pos: Pos) {
        let info = op.info().expect("registered");
        let plural = |n: u8| if n == 1 { "argument" } else { "arguments" };
        let expected = if info.is_variadic() {
            format!("{} to {} arguments", info.min_arity, info.max_arity)
        } else if info.min_arity == 0 {
            "no arguments".to_string()
        } else {
            format!("{} {}", info.min_arity, plural(info.min_arity))
        };
        self.error(pos, ParseErrorKind::Arity { name: info.name.to_string(), expected, got });
    }
}

enum Resolved {
    Op(Op),
    Macro(usize),
}

/// Parses an atom as a number when it looks like one (names never do).
fn parse_number(text: &str) -> Option<f64> {
    let first = text.chars().next()?;
    if first.is_ascii_digit() || matches!(first, '-' | '+' | '.') {
        text.parse::<f64>().ok()
    } else {
        None
    }
}

/// Parses program text against a primitive set with the given limits.
pub fn parse(src: &str, set: &PrimitiveSet, limits: ParseLimits) -> Result<Program, ParseErrors> {
    let limits = ParseLimits { max_depth: limits.max_depth.min(HARD_MAX_DEPTH), ..limits };
    if src.len() > MAX_PROGRAM_BYTES {
        let kind = ParseErrorKind::TooLong { bytes: src.len(), limit: MAX_PROGRAM_BYTES };
        return Err(ParseErrors(vec![ParseError { pos: Pos { line: 1, col: 1 }, kind }]));
    }
    let tokens = lex(src);
    let mut p =
        Parser { tokens, at: 0, set, limits, nodes: Vec::new(), macro_names: Vec::new(), errors: Vec::new() };
    if p.tokens.is_empty() {
        let end = Pos { line: src.lines().count().max(1) as u32, col: 1 };
        return Err(ParseErrors(vec![ParseError { pos: end, kind: ParseErrorKind::Empty }]));
    }
    if p.expr(1).is_ok() {
        if let Some((tok, pos)) = p.tokens.get(p.at).cloned() {
            let kind = match tok {
                Tok::Close => ParseErrorKind::UnexpectedClose,
                t => ParseErrorKind::Trailing { found: t.describe() },
            };
            p.error(pos, kind);
        }
    }
    if !p.errors.is_empty() {
        return Err(ParseErrors(p.errors));
    }
    Program::from_nodes(p.nodes, p.macro_names)
        .map_err(|e| ParseErrors(vec![ParseError { pos: Pos { line: 1, col: 1 }, kind: internal(e) }]))
}

fn internal(e: crate::tree::TreeError) -> ParseErrorKind {
    // Unreachable for error-free parses; reported rather than panicking.
    ParseErrorKind::ExpectedName { found: format!("malformed tree ({e})") }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full() -> PrimitiveSet {
        PrimitiveSet::full()
    }

    fn errs(src: &str) -> Vec<String> {
        match parse(src, &full(), ParseLimits::default()) {
            Ok(p) => panic!("parsed: {p}"),
            Err(e) => e.0.iter().map(|e| e.to_string()).collect(),
        }
    }

    #[test]
    fn redacted_errors_keep_the_place_and_drop_the_text() {
        let secret = "root:*:20228:0:99999:7:::";
        let e = parse(secret, &full(), ParseLimits::default()).unwrap_err();
        assert!(e.to_string().contains("root"), "the full report names it");
        assert_eq!(e.redacted(), "1:1: unknown primitive");
        let e = parse("(Move 0.8) (secret 1.0)", &full(), ParseLimits::default()).unwrap_err();
        assert!(!e.redacted().contains("secret") && e.redacted().starts_with("1:12: "), "{}", e.redacted());
        let e = parse("(nan-ish 1e999)", &full(), ParseLimits::default()).unwrap_err();
        assert!(!e.redacted().contains("1e999") && !e.redacted().contains("nan-ish"), "{}", e.redacted());
    }

    #[test]
    fn text_longer_than_the_limit_is_refused_before_it_is_read() {
        let long = format!("(Move 0.8){}", " ".repeat(MAX_PROGRAM_BYTES));
        let e = parse(&long, &full(), ParseLimits::default()).unwrap_err();
        assert!(matches!(e.0[0].kind, ParseErrorKind::TooLong { .. }), "{e}");
        assert!(parse(&long[..MAX_PROGRAM_BYTES], &full(), ParseLimits::default()).is_ok());
    }

    #[test]
    fn contract_example_parses_and_prints() {
        let src = "(If (ReadSensorShouldPass 0.0) (Move 1.0) (Move 0.4))";
        let p = parse(src, &full(), ParseLimits::default()).unwrap();
        assert_eq!(p.to_string(), src);
    }

    #[test]
    fn any_case_and_bare_zero_arity() {
        let p = parse("(progn randdir (RANDDIR) (move 0.8))", &full(), ParseLimits::default()).unwrap();
        assert_eq!(p.to_string(), "(ProgN (RandDir) (RandDir) (Move 0.8))");
    }

    #[test]
    fn comments_are_ignored() {
        let p = parse("; a comment\n(Not ; inner\n 1.0)", &full(), ParseLimits::default()).unwrap();
        assert_eq!(p.to_string(), "(Not 1.0)");
    }

    #[test]
    fn unknown_primitive_with_suggestion_and_position() {
        assert_eq!(
            errs("(ProgN\n  (Move 0.2) (Mvoe 1.0))"),
            vec!["2:15: unknown primitive \"Mvoe\" (did you mean \"Move\"?)"]
        );
    }

    #[test]
    fn arity_errors_name_the_expectation() {
        assert_eq!(errs("(If (LT 0.1 0.2) (Move 0.4))"), vec!["1:2: If takes 3 arguments, got 2"]);
        assert_eq!(errs("(ProgN 1.0)"), vec!["1:2: ProgN takes 2 to 64 arguments, got 1"]);
        assert_eq!(errs("Move"), vec!["1:1: Move takes 1 argument, got 0"]);
        assert_eq!(errs("(RandDir 0.1)"), vec!["1:2: RandDir takes no arguments, got 1"]);
    }

    #[test]
    fn every_error_is_reported() {
        assert_eq!(errs("(Add (Mvoe 1) (If 1 2))").len(), 2);
    }

    #[test]
    fn structural_errors() {
        assert_eq!(errs(""), vec!["1:1: empty program: expected an expression such as (Move 0.8)"]);
        assert_eq!(
            errs("  ; only a comment"),
            vec!["1:1: empty program: expected an expression such as (Move 0.8)"]
        );
        assert_eq!(errs("(Not (Not 1.0)"), vec!["1:1: unbalanced parentheses: '(' at 1:1 is never closed"]);
        assert_eq!(errs("(Not 1.0))"), vec!["1:10: unbalanced parentheses: unexpected ')'"]);
        assert_eq!(errs("(Not 1.0) 2.0"), vec!["1:11: unexpected \"2.0\" after the end of the program"]);
        assert_eq!(errs("(Not 1e999)"), vec!["1:6: \"1e999\" is not a finite number"]);
        assert!(errs("(Not NaN)")[0].starts_with("1:6: unknown primitive \"NaN\""));
        assert_eq!(errs("(0.5)"), vec!["1:2: expected a primitive name after '(', found \"0.5\""]);
        assert_eq!(errs("()"), vec!["1:2: expected a primitive name after '(', found ')'"]);
    }

    #[test]
    fn limits_are_enforced() {
        let deep = format!("{}1.0{}", "(Not ".repeat(70), ")".repeat(70));
        assert_eq!(errs(&deep), vec!["1:321: program nests deeper than the limit of 64"]);
        let tight = ParseLimits { max_depth: 64, max_nodes: 3 };
        let e = parse("(Add 1 (Add 2 3))", &full(), tight).unwrap_err();
        assert_eq!(e.0[0].kind, ParseErrorKind::TooLarge { limit: 3 });
    }

    #[test]
    fn disallowed_primitive_names_the_set() {
        let set = PrimitiveSet::from_yaml("name: tiny\nprimitives: [Move, If]\n").unwrap();
        let e = parse("(If 1 (Move 0.2) (RandDir))", &set, ParseLimits::default()).unwrap_err();
        assert_eq!(e.to_string(), "1:19: RandDir is not in primitive set \"tiny\"");
    }
}
