//! Decoding values into directions, register indices and message types, exactly
//! as the contract states: a value v selects index `min(n-1, floor(clamp(v,0,1)*n))`.

/// One of the six face directions: 0:+Z (up) 1:-Z (down) 2:+Y 3:-Y 4:+X 5:-X.
/// Z is up and gravity pulls along -Z (REP 103). Index 0 is up because the
/// paper's programs need it: its section 5.4 filter looks up with direction 0.0
/// and moves sideways with 0.4, 0.8 and 1.0, and its section 5.2 disconnect
/// subtree names 0.0..0.6 as the four directions perpendicular to X.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Dir(u8);

impl Dir {
    pub const PZ: Dir = Dir(0);
    pub const NZ: Dir = Dir(1);
    pub const PY: Dir = Dir(2);
    pub const NY: Dir = Dir(3);
    pub const PX: Dir = Dir(4);
    pub const NX: Dir = Dir(5);
    pub const ALL: [Dir; 6] = [Dir(0), Dir(1), Dir(2), Dir(3), Dir(4), Dir(5)];
    /// The four directions that do not point up or down.
    pub const HORIZONTAL: [Dir; 4] = [Dir::PY, Dir::NY, Dir::PX, Dir::NX];

    /// The direction with this index; `None` outside 0..6.
    pub fn from_index(i: usize) -> Option<Dir> {
        (i < 6).then_some(Dir(i as u8))
    }

    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The value `i/5` that decodes back to this direction.
    pub fn value(self) -> f64 {
        self.0 as f64 / 5.0
    }

    pub fn opposite(self) -> Dir {
        Dir(self.0 ^ 1)
    }

    /// Unit lattice offset (x, y, z).
    #[inline]
    pub fn offset(self) -> [i32; 3] {
        const OFFSETS: [[i32; 3]; 6] = [[0, 0, 1], [0, 0, -1], [0, 1, 0], [0, -1, 0], [1, 0, 0], [-1, 0, 0]];
        OFFSETS[self.index()]
    }

    /// Axis of this direction: 0 = X, 1 = Y, 2 = Z.
    pub fn axis(self) -> usize {
        match self.0 {
            0 | 1 => 2,
            2 | 3 => 1,
            _ => 0,
        }
    }

    /// The four directions perpendicular to this one, in index order.
    #[inline]
    pub fn perpendicular(self) -> impl Iterator<Item = Dir> {
        const Z: [Dir; 4] = [Dir::PY, Dir::NY, Dir::PX, Dir::NX];
        const Y: [Dir; 4] = [Dir::PZ, Dir::NZ, Dir::PX, Dir::NX];
        const X: [Dir; 4] = [Dir::PZ, Dir::NZ, Dir::PY, Dir::NY];
        [Z, Y, X][self.index() / 2].into_iter()
    }

    /// Short label such as `+Z`.
    pub fn label(self) -> &'static str {
        ["+Z", "-Z", "+Y", "-Y", "+X", "-X"][self.index()]
    }
}

/// `min(n-1, floor(clamp(v, 0, 1) * n))`; NaN decodes to 0. `n` must be at least 1.
#[inline]
pub fn index(v: f64, n: usize) -> usize {
    // The same as clamping first (tested against that form): v * n equals
    // clamp(v) * n on [0, 1], is below 0 below it and at least n above it,
    // and a saturating cast to i32 (NaN to 0) then a clamp to 0..n-1 floors
    // what is left. Cheaper than a cast to usize; directions and registers
    // are decoded on nearly every node a program runs.
    if n > i32::MAX as usize {
        return ((v.clamp(0.0, 1.0) * n as f64) as usize).min(n - 1);
    }
    ((v * n as f64) as i32).clamp(0, n.saturating_sub(1) as i32) as usize
}

/// [`index`] as the contract states it: the reference the fast form is tested against.
#[cfg(test)]
fn index_as_stated(v: f64, n: usize) -> usize {
    let c = v.clamp(0.0, 1.0);
    ((c * n as f64) as usize).min(n.saturating_sub(1))
}

/// The direction a value selects.
#[inline]
pub fn direction(v: f64) -> Dir {
    Dir(index(v, 6) as u8)
}

/// Truth of a value: true when it is greater than 0 (so NaN is false).
///
/// Not `>= 0.5`: with that rule a sensed value such as `(ReadObjectVal 0.0)`
/// was the filter's acceptance test by itself, where the paper's GP had to
/// build `(LT (Add 0.4 0.1) (ReadObjectVal d))` (docs/MODEL.md, "Values").
#[inline]
pub fn truth(v: f64) -> bool {
    v > 0.0
}

/// A boolean as a value.
#[inline]
pub fn boolean(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20_000))]

        /// The fast decoding is the stated one for every value, NaNs and infinities included.
        #[test]
        fn index_is_the_stated_decoding(bits in proptest::prelude::any::<u64>(), v in -3.0f64..3.0, n in 1usize..300) {
            for x in [f64::from_bits(bits), v, v.fract(), v / 1e300] {
                proptest::prop_assert_eq!(index(x, n), index_as_stated(x, n), "{} over {}", x, n);
            }
        }
    }

    #[test]
    fn index_edges_and_perpendiculars() {
        for x in [
            0.0,
            -0.0,
            1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            1.0 - f64::EPSILON,
            0.5,
            1.0 / 6.0,
            f64::MAX,
        ] {
            for n in [1, 2, 4, 6, 255, 256, usize::MAX >> 1] {
                assert_eq!(index(x, n), index_as_stated(x, n), "{x} over {n}");
            }
        }
        for d in Dir::ALL {
            let filtered: Vec<Dir> = Dir::ALL.into_iter().filter(|p| p.axis() != d.axis()).collect();
            assert_eq!(d.perpendicular().collect::<Vec<_>>(), filtered);
        }
    }

    #[test]
    fn paper_constants_decode_to_indices() {
        let got: Vec<usize> =
            [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 0.1].iter().map(|&v| direction(v).index()).collect();
        assert_eq!(got, vec![0, 1, 2, 3, 4, 5, 0]);
        assert_eq!(direction(-3.0), Dir::PZ);
        assert_eq!(direction(7.0), Dir::NX);
        assert_eq!(direction(f64::NAN), Dir::PZ);
    }

    #[test]
    fn opposite_and_value_round_trip() {
        for d in Dir::ALL {
            assert_eq!(direction(d.value()), d);
            assert_eq!(d.opposite().opposite(), d);
            let o = d.offset();
            let p = d.opposite().offset();
            assert_eq!([o[0] + p[0], o[1] + p[1], o[2] + p[2]], [0, 0, 0]);
        }
        // The contract's table, index by index: 0:+Z (up) 1:-Z 2:+Y 3:-Y 4:+X 5:-X.
        let table: Vec<[i32; 3]> = Dir::ALL.iter().map(|d| d.offset()).collect();
        assert_eq!(table, vec![[0, 0, 1], [0, 0, -1], [0, 1, 0], [0, -1, 0], [1, 0, 0], [-1, 0, 0]]);
        assert_eq!(direction(0.0).label(), "+Z");
        // The paper's disconnect subtree: 0.0, 0.2, 0.4, 0.6 are perpendicular to X.
        let perp: Vec<Dir> = [0.0, 0.2, 0.4, 0.6].iter().map(|&v| direction(v)).collect();
        assert!(perp.iter().all(|d| d.axis() != Dir::PX.axis()));
    }

    #[test]
    fn register_decoding() {
        assert_eq!(index(0.5, 4), 2);
        assert_eq!(index(1.0, 4), 3);
        assert_eq!(index(0.99, 1), 0);
    }

    #[test]
    fn a_value_is_true_when_it_is_greater_than_zero() {
        for v in [1.0, 0.5, 0.49, 0.1, f64::MIN_POSITIVE, 5e-324, 7.0, f64::INFINITY] {
            assert!(truth(v), "{v} is true");
        }
        for v in [0.0, -0.0, -5e-324, -0.1, -1.0, f64::NEG_INFINITY, f64::NAN] {
            assert!(!truth(v), "{v} is false");
        }
        assert!(truth(boolean(true)) && !truth(boolean(false)));
    }
}
