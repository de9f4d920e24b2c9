//! Test helpers shared by the program crate's unit tests.

use crate::Dir;

/// A module whose sensors answer as a pure function of the question and of
/// the state effects changed (so dropping a read changes nothing), and
/// which logs every effect in order; random draws come from its own stream.
pub struct Logger {
    pub regs: [f64; 4],
    pub log: Vec<(u8, u8, u64)>,
    rng: rand_pcg::Pcg64Mcg,
    moved: u32,
}

impl Logger {
    pub fn new(seed: u64) -> Logger {
        use rand::SeedableRng;
        Logger { regs: [0.0; 4], log: Vec::new(), rng: rand_pcg::Pcg64Mcg::seed_from_u64(seed), moved: 0 }
    }
    fn effect(&mut self, what: u8, d: Dir) -> bool {
        self.log.push((what, d.index() as u8, 0));
        self.moved += 1;
        !(self.log.len() + d.index()).is_multiple_of(3)
    }
    fn sense(&self, what: u32, d: Dir) -> f64 {
        let x = (what * 7 + d.index() as u32 * 3 + self.moved) % 5;
        [0.0, 0.5, 1.0, -0.5, 0.25][x as usize]
    }
}

impl crate::ModuleContext for Logger {
    fn registers(&mut self) -> &mut [f64] {
        &mut self.regs
    }
    fn message_types(&self) -> usize {
        2
    }
    fn random_direction(&mut self) -> Dir {
        use rand::Rng;
        Dir::from_index(self.rng.random_range(0..6)).unwrap()
    }
    fn position(&self) -> [i32; 3] {
        [self.moved as i32 % 4, 2, 1]
    }
    fn extend_arm(&mut self, d: Dir) -> bool {
        self.effect(0, d)
    }
    fn retract_arm(&mut self, d: Dir) -> bool {
        self.effect(1, d)
    }
    fn connect(&mut self, d: Dir) -> bool {
        self.effect(2, d)
    }
    fn disconnect(&mut self, d: Dir) -> bool {
        self.effect(3, d)
    }
    fn send_message(&mut self, d: Dir, t: usize, v: f64) -> bool {
        self.log.push((4, d.index() as u8 * 2 + t as u8, v.to_bits()));
        self.effect(4, d)
    }
    fn get_message(&mut self, d: Dir, t: usize) -> f64 {
        self.sense(1 + t as u32, d)
    }
    fn has_neighbor(&mut self, d: Dir) -> bool {
        self.sense(3, d) > 0.0
    }
    fn neighbor_nearness(&mut self, d: Dir) -> f64 {
        self.sense(4, d)
    }
    fn object_nearness(&mut self, d: Dir) -> f64 {
        self.sense(5, d)
    }
    fn object_value(&mut self, d: Dir) -> f64 {
        self.sense(6, d)
    }
    fn is_object(&mut self, d: Dir) -> bool {
        self.sense(7, d) > 0.5
    }
    fn slide(&mut self, d: Dir) -> bool {
        self.effect(5, d)
    }
    fn send_gradient(&mut self, positive: bool) -> bool {
        self.effect(6, Dir::from_index(positive as usize).unwrap())
    }
    fn handle_gradient(&mut self) -> bool {
        self.effect(7, Dir::from_index(0).unwrap())
    }
    fn drop_object(&mut self) -> bool {
        self.effect(8, Dir::from_index(0).unwrap())
    }
    fn normalize_density(&mut self) -> bool {
        self.effect(9, Dir::from_index(0).unwrap())
    }
}

/// A random program of the full primitive set, `depth` deep at most.
pub fn random_program(seed: u64, depth: usize) -> crate::Program {
    use rand::SeedableRng;
    let generator = crate::Generator::new(&crate::PrimitiveSet::full());
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let method = if seed.is_multiple_of(2) { crate::Method::Grow } else { crate::Method::Full };
    generator.tree(&mut rng, depth, method)
}
