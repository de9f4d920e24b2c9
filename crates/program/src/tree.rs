//! Flat prefix trees: a program is a `Vec<Node>` in prefix order where every node
//! stores its arity and the length of its subtree, so a subtree is a slice and
//! crossover and mutation are splices.
//!
//! A macro node (`Op::Macro`) is followed inline by its body as its single child;
//! it prints as the macro's bare name and evaluates as its body.

use crate::primitive::Op;
use std::sync::Arc;

/// One node of a flat prefix tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    pub op: Op,
    /// Number of children (for a macro, 1: its inline body).
    pub arity: u8,
    /// Index of the macro in [`Program::macro_names`] (macros only).
    pub macro_id: u16,
    /// Number of nodes in this subtree, itself included.
    pub len: u32,
    /// The value of a constant (constants only).
    pub value: f64,
}

impl Node {
    /// A constant leaf.
    pub fn constant(value: f64) -> Node {
        Node { op: Op::Const, arity: 0, macro_id: 0, len: 1, value }
    }

    /// A primitive node with `arity` children; `len` is fixed up by [`Program::from_nodes`].
    pub fn prim(op: Op, arity: u8) -> Node {
        Node { op, arity, macro_id: 0, len: 1, value: 0.0 }
    }
}

/// A program: a flat prefix tree plus the names of the macros it uses.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Program {
    nodes: Vec<Node>,
    macro_names: Vec<Arc<str>>,
}

/// A structural fault found by [`Program::from_nodes`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TreeError {
    #[error("empty program")]
    Empty,
    #[error("node {0} needs more children than the program has")]
    Truncated(usize),
    #[error("{0} nodes after the end of the root's subtree")]
    Trailing(usize),
    #[error("node {0} refers to macro {1}, which the program does not name")]
    UnknownMacro(usize, u16),
}

impl Program {
    /// Builds a program from prefix-ordered nodes, recomputing every subtree length.
    pub fn from_nodes(mut nodes: Vec<Node>, macro_names: Vec<Arc<str>>) -> Result<Program, TreeError> {
        if nodes.is_empty() {
            return Err(TreeError::Empty);
        }
        let end = fix_lengths(&mut nodes, 0)?;
        if end != nodes.len() {
            return Err(TreeError::Trailing(nodes.len() - end));
        }
        if let Some((i, n)) = nodes
            .iter()
            .enumerate()
            .find(|(_, n)| n.op == Op::Macro && n.macro_id as usize >= macro_names.len())
        {
            return Err(TreeError::UnknownMacro(i, n.macro_id));
        }
        Ok(Program { nodes, macro_names })
    }

    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    pub fn macro_names(&self) -> &[Arc<str>] {
        &self.macro_names
    }

    pub fn macro_name(&self, id: u16) -> &str {
        &self.macro_names[id as usize]
    }

    /// Number of nodes, macro bodies included.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Size as a user sees it: a macro counts as one node.
    pub fn visible_size(&self) -> usize {
        self.visible_points().count()
    }

    /// Depth of the tree; a lone leaf has depth 1 and a macro counts as a leaf.
    pub fn depth(&self) -> usize {
        subtree_depth(&self.nodes, 0)
    }

    /// Depth with macro bodies counted: how deep evaluation really recurses.
    pub fn nested_depth(&self) -> usize {
        nested_depth(&self.nodes, 0)
    }

    /// The subtree rooted at `i` as a slice.
    pub fn subtree(&self, i: usize) -> &[Node] {
        &self.nodes[i..i + self.nodes[i].len as usize]
    }

    /// Indices of the children of node `i`.
    pub fn children(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        children(&self.nodes, i)
    }

    /// Node indices a user (or the GP) can point at: every node outside macro bodies.
    pub fn visible_points(&self) -> impl Iterator<Item = usize> + '_ {
        let mut i = 0;
        std::iter::from_fn(move || {
            if i >= self.nodes.len() {
                return None;
            }
            let here = i;
            i += if self.nodes[i].op == Op::Macro { self.nodes[i].len as usize } else { 1 };
            Some(here)
        })
    }

    /// Depth of the node at `i` below the root (root = 0).
    pub fn depth_of(&self, target: usize) -> usize {
        let mut depth = 0;
        let mut i = 0;
        while i != target {
            // Descend into the child whose subtree holds `target`.
            let child = self
                .children(i)
                .find(|&c| c <= target && target < c + self.nodes[c].len as usize)
                .expect("target lies inside the tree");
            i = child;
            depth += 1;
        }
        depth
    }

    /// Replaces the subtree at `at` with the root subtree of `donor`, merging macro tables.
    pub fn splice(&self, at: usize, donor: &Program, donor_at: usize) -> Program {
        let mut macro_names = self.macro_names.clone();
        let remap: Vec<u16> =
            donor.macro_names.iter().map(|name| intern_macro(&mut macro_names, name)).collect();
        let old_len = self.nodes[at].len as usize;
        let graft = donor.subtree(donor_at);
        let mut nodes = Vec::with_capacity(self.nodes.len() - old_len + graft.len());
        nodes.extend_from_slice(&self.nodes[..at]);
        nodes.extend(graft.iter().map(|n| {
            let mut n = *n;
            if n.op == Op::Macro {
                n.macro_id = remap[n.macro_id as usize];
            }
            n
        }));
        nodes.extend_from_slice(&self.nodes[at + old_len..]);
        // Only ancestors of `at` change length; recomputing all is simple and O(n).
        let end = fix_lengths(&mut nodes, 0).expect("splice keeps the tree well formed");
        debug_assert_eq!(end, nodes.len());
        Program { nodes, macro_names }.without_unused_macros()
    }

    /// Drops macro names no node refers to any more, renumbering the rest.
    fn without_unused_macros(mut self) -> Program {
        let mut used = vec![false; self.macro_names.len()];
        for n in self.nodes.iter().filter(|n| n.op == Op::Macro) {
            used[n.macro_id as usize] = true;
        }
        if used.iter().all(|u| *u) {
            return self;
        }
        let mut remap = vec![0u16; used.len()];
        let mut names = Vec::new();
        for (i, name) in self.macro_names.iter().enumerate() {
            if used[i] {
                remap[i] = names.len() as u16;
                names.push(name.clone());
            }
        }
        for n in self.nodes.iter_mut().filter(|n| n.op == Op::Macro) {
            n.macro_id = remap[n.macro_id as usize];
        }
        self.macro_names = names;
        self
    }
}

/// Index of `name` in a macro-name table, adding it when absent.
pub fn intern_macro(names: &mut Vec<Arc<str>>, name: &str) -> u16 {
    match names.iter().position(|m| &**m == name) {
        Some(p) => p as u16,
        None => {
            names.push(name.into());
            (names.len() - 1) as u16
        }
    }
}

/// Appends a macro node named `name` and, inline, its `body`, remapping the body's
/// own macro references into `names`.
pub fn push_macro(nodes: &mut Vec<Node>, names: &mut Vec<Arc<str>>, name: &str, body: &Program) {
    let mut node = Node::prim(Op::Macro, 1);
    node.macro_id = intern_macro(names, name);
    node.len = body.len() as u32 + 1;
    nodes.push(node);
    for n in body.nodes() {
        let mut n = *n;
        if n.op == Op::Macro {
            n.macro_id = intern_macro(names, body.macro_name(n.macro_id));
        }
        nodes.push(n);
    }
}

/// Indices of the children of node `i` in a well-formed slice.
pub fn children(nodes: &[Node], i: usize) -> impl Iterator<Item = usize> + '_ {
    let mut next = i + 1;
    (0..nodes[i].arity).map(move |_| {
        let c = next;
        next += nodes[c].len as usize;
        c
    })
}

fn subtree_depth(nodes: &[Node], i: usize) -> usize {
    if nodes[i].op == Op::Macro {
        return 1;
    }
    1 + children(nodes, i).map(|c| subtree_depth(nodes, c)).max().unwrap_or(0)
}

fn nested_depth(nodes: &[Node], i: usize) -> usize {
    1 + children(nodes, i).map(|c| nested_depth(nodes, c)).max().unwrap_or(0)
}

/// Recomputes `len` for the subtree starting at `i`; returns the index after it.
/// Iterative, so hostile inputs cannot overflow the stack.
fn fix_lengths(nodes: &mut [Node], start: usize) -> Result<usize, TreeError> {
    // Stack of (node index, children still to visit).
    let mut stack: Vec<(usize, u8)> = Vec::new();
    let mut i = start;
    loop {
        if i >= nodes.len() {
            return Err(TreeError::Truncated(stack.last().map_or(i, |s| s.0)));
        }
        stack.push((i, nodes[i].arity));
        i += 1;
        while let Some(top) = stack.last_mut() {
            if top.1 == 0 {
                let (node, _) = stack.pop().expect("non-empty");
                nodes[node].len = (i - node) as u32;
            } else {
                top.1 -= 1;
                break;
            }
        }
        if stack.is_empty() {
            return Ok(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn add_const() -> Program {
        Program::from_nodes(
            vec![Node::prim(Op::Add, 2), Node::constant(1.0), Node::prim(Op::Not, 1), Node::constant(0.0)],
            vec![],
        )
        .unwrap()
    }

    #[test]
    fn lengths_and_children() {
        let p = add_const();
        assert_eq!(p.nodes()[0].len, 4);
        assert_eq!(p.nodes()[2].len, 2);
        assert_eq!(p.children(0).collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(p.depth(), 3);
        assert_eq!(p.depth_of(3), 2);
    }

    #[test]
    fn malformed_node_lists_are_rejected() {
        assert_eq!(Program::from_nodes(vec![], vec![]), Err(TreeError::Empty));
        assert!(matches!(
            Program::from_nodes(vec![Node::prim(Op::Add, 2), Node::constant(1.0)], vec![]),
            Err(TreeError::Truncated(_))
        ));
        assert_eq!(
            Program::from_nodes(vec![Node::constant(1.0), Node::constant(1.0)], vec![]),
            Err(TreeError::Trailing(1))
        );
    }

    #[test]
    fn splice_replaces_a_subtree() {
        let p = add_const();
        let donor = Program::from_nodes(vec![Node::constant(7.0)], vec![]).unwrap();
        let q = p.splice(2, &donor, 0);
        assert_eq!(q.len(), 3);
        assert_eq!(q.nodes()[0].len, 3);
        assert_eq!(q.nodes()[2].value, 7.0);
    }
}
