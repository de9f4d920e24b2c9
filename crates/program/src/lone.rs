//! A module alone in empty space: no neighbours, nothing sensed, no support to
//! move against. It keeps registers, arm state and a seeded random stream, so
//! `telecube eval` can show what a program computes tick by tick.

use crate::decode::Dir;
use crate::interp::ModuleContext;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A module with no world around it.
#[derive(Clone, Debug)]
pub struct LoneModule {
    pub registers: Vec<f64>,
    pub position: [i32; 3],
    /// Bit `d` set when the arm on face `d` is extended.
    pub arms: u8,
    pub message_types: usize,
    rng: Pcg64Mcg,
}

impl LoneModule {
    /// `registers` must hold at least one register.
    pub fn new(registers: Vec<f64>, position: [i32; 3], seed: u64) -> LoneModule {
        let registers = if registers.is_empty() { vec![0.0] } else { registers };
        LoneModule { registers, position, arms: 0, message_types: 2, rng: Pcg64Mcg::seed_from_u64(seed) }
    }
}

impl ModuleContext for LoneModule {
    fn registers(&mut self) -> &mut [f64] {
        &mut self.registers
    }
    fn message_types(&self) -> usize {
        self.message_types
    }
    fn random_direction(&mut self) -> Dir {
        Dir::from_index(self.rng.random_range(0..6)).expect("in range")
    }
    fn position(&self) -> [i32; 3] {
        self.position
    }
    /// The arm extends freely (nothing to push against); true when it moved.
    fn extend_arm(&mut self, d: Dir) -> bool {
        let was = self.arms & (1 << d.index()) != 0;
        self.arms |= 1 << d.index();
        !was
    }
    fn retract_arm(&mut self, d: Dir) -> bool {
        let was = self.arms & (1 << d.index()) != 0;
        self.arms &= !(1 << d.index());
        was
    }
    fn connect(&mut self, _: Dir) -> bool {
        false
    }
    fn disconnect(&mut self, _: Dir) -> bool {
        false
    }
    fn send_message(&mut self, _: Dir, _: usize, _: f64) -> bool {
        false
    }
    fn get_message(&mut self, _: Dir, _: usize) -> f64 {
        0.0
    }
    fn has_neighbor(&mut self, _: Dir) -> bool {
        false
    }
    fn neighbor_nearness(&mut self, _: Dir) -> f64 {
        0.0
    }
    fn object_nearness(&mut self, _: Dir) -> f64 {
        0.0
    }
    fn object_value(&mut self, _: Dir) -> f64 {
        0.0
    }
    fn is_object(&mut self, _: Dir) -> bool {
        false
    }
    /// Nothing to slide along: a lone module cannot move.
    fn slide(&mut self, _: Dir) -> bool {
        false
    }
    /// Emitting works; nobody hears it.
    fn send_gradient(&mut self, _: bool) -> bool {
        true
    }
    fn handle_gradient(&mut self) -> bool {
        false
    }
    fn drop_object(&mut self) -> bool {
        false
    }
    fn normalize_density(&mut self) -> bool {
        false
    }
}
