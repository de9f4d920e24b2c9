//! Printers: the canonical one-line form (`Display`), an indented multi-line form
//! and Graphviz. Parsing any of the text forms gives back the same tree.

use crate::primitive::Op;
use crate::tree::Program;
use std::fmt::{self, Write};

/// Writes a constant so that parsing it gives back exactly the same f64.
pub fn write_number(out: &mut impl Write, v: f64) -> fmt::Result {
    // Debug formatting of f64 is the shortest representation that round-trips.
    write!(out, "{v:?}")
}

fn write_node(p: &Program, i: usize, out: &mut impl Write) -> fmt::Result {
    let n = p.nodes()[i];
    match n.op {
        Op::Const => write_number(out, n.value),
        Op::Macro => write!(out, "({})", p.macro_name(n.macro_id)),
        op => {
            write!(out, "({}", op.name())?;
            for c in p.children(i) {
                out.write_char(' ')?;
                write_node(p, c, out)?;
            }
            out.write_char(')')
        }
    }
}

impl fmt::Display for Program {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return Ok(());
        }
        write_node(self, 0, f)
    }
}

/// One-line text of the subtree at `i`.
pub fn subtree_text(p: &Program, i: usize) -> String {
    let mut s = String::new();
    write_node(p, i, &mut s).expect("writing to a String cannot fail");
    s
}

/// Indented form: a subtree that fits in `width` columns stays on one line.
pub fn pretty(p: &Program, width: usize) -> String {
    let mut out = String::new();
    if !p.is_empty() {
        pretty_node(p, 0, 0, width, &mut out);
    }
    out
}

fn pretty_node(p: &Program, i: usize, indent: usize, width: usize, out: &mut String) {
    let flat = subtree_text(p, i);
    let n = p.nodes()[i];
    if indent + flat.len() <= width || n.arity == 0 || n.op == Op::Macro {
        out.push_str(&flat);
        return;
    }
    out.push('(');
    out.push_str(n.op.name());
    for c in p.children(i) {
        out.push('\n');
        out.push_str(&" ".repeat(indent + 2));
        pretty_node(p, c, indent + 2, width, out);
    }
    out.push(')');
}

/// Graphviz `digraph` of the tree (macros drawn as one box).
pub fn to_dot(p: &Program) -> String {
    let mut out = String::from("digraph program {\n  node [fontname=\"Helvetica\"];\n");
    for i in p.visible_points() {
        let n = p.nodes()[i];
        let (label, shape) = match n.op {
            Op::Const => (format!("{:?}", n.value), "plaintext"),
            Op::Macro => (p.macro_name(n.macro_id).to_string(), "box3d"),
            op => (op.name().to_string(), if n.arity == 0 { "box" } else { "ellipse" }),
        };
        let _ = writeln!(out, "  n{i} [label=\"{label}\", shape={shape}];");
        if n.op != Op::Macro {
            for c in p.children(i) {
                let _ = writeln!(out, "  n{i} -> n{c};");
            }
        }
    }
    out.push_str("}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{parse, ParseLimits, PrimitiveSet};

    #[test]
    fn pretty_breaks_long_lines_and_round_trips() {
        let src = "(If (ReadSensorShouldPass 0.0) (ProgN (Move 1.0) (RetractArm 0.8) (Move 1.0)) (NormalizeDensity))";
        let p = parse(src, &PrimitiveSet::full(), ParseLimits::default()).unwrap();
        let text = pretty(&p, 40);
        assert_eq!(
            text,
            "(If\n  (ReadSensorShouldPass 0.0)\n  (ProgN\n    (Move 1.0)\n    (RetractArm 0.8)\n    (Move 1.0))\n  (NormalizeDensity))"
        );
        assert_eq!(parse(&text, &PrimitiveSet::full(), ParseLimits::default()).unwrap(), p);
    }

    #[test]
    fn dot_has_a_node_per_visible_point() {
        let p = parse("(Add 1.0 (GetX))", &PrimitiveSet::full(), ParseLimits::default()).unwrap();
        let dot = to_dot(&p);
        assert!(dot.contains("n0 -> n1;") && dot.contains("n0 -> n2;"));
    }
}
