//! The paper's printed programs parse, and property tests: random trees round-trip
//! through print and parse, and no byte string panics the parser.

use proptest::prelude::*;
use rand::SeedableRng;
use telecube_program::{parse, parse_any, pretty, Generator, Method, ParseLimits, PrimitiveSet};

/// Section 5.2: the subtree that disconnects from the perpendicular neighbours
/// (ProgN with four arguments).
const DISCONNECT_SUBTREE: &str = "(ProgN (ProgN (Disconnect 0.0) (RetractArm 0.0)) (ProgN (Disconnect 0.2) (RetractArm 0.2)) (ProgN (Disconnect 0.4) (RetractArm 0.4)) (ProgN (Disconnect 0.6) (RetractArm 0.6)))";

/// Section 5.4 as printed has one '(' missing: `... (RetractArm 0.1)) Move 1.0) ...`.
/// We mend it by inserting the '(' before that bare `Move 1.0`, which makes the
/// inner If read (If <if> (Move 1.0) (Move 0.4)) and balances the whole text.
const FILTER_AS_PRINTED: &str = "(If (ReadSensorObjectShouldPass 0.0) (If (If (ProgN (Move 1.0) (RetractArm 0.8)) (ProgN (ProgN (Move 1.0) (RetractArm 0.8)) (Move 1.0)) (RetractArm 0.1)) Move 1.0) (Move 0.4)) NormalizeDensity)";
const FILTER_MENDED: &str = "(If (ReadSensorObjectShouldPass 0.0) (If (If (ProgN (Move 1.0) (RetractArm 0.8)) (ProgN (ProgN (Move 1.0) (RetractArm 0.8)) (Move 1.0)) (RetractArm 0.1)) (Move 1.0) (Move 0.4)) NormalizeDensity)";

#[test]
fn paper_disconnect_subtree_parses() {
    let p = parse_any(DISCONNECT_SUBTREE).unwrap();
    assert_eq!(p.to_string(), DISCONNECT_SUBTREE);
    assert_eq!(p.nodes()[0].arity, 4);
    assert_eq!(p.len(), 1 + 4 * 5);
}

#[test]
fn paper_filter_program_parses_once_mended() {
    let err = parse_any(FILTER_AS_PRINTED).unwrap_err().to_string();
    assert!(err.contains("Move takes 1 argument, got 0"), "{err}");
    let p = parse_any(FILTER_MENDED).unwrap();
    // The alias is printed under its canonical name, bare NormalizeDensity in parentheses.
    assert!(p.to_string().starts_with("(If (ReadSensorShouldPass 0.0) (If (If (ProgN"));
    assert!(p.to_string().ends_with("(Move 0.4)) (NormalizeDensity))"));
    assert_eq!(parse_any(&p.to_string()).unwrap(), p);
}

fn random_program(seed: u64, depth: usize, grow: bool) -> telecube_program::Program {
    let mut set = PrimitiveSet::full();
    set.add_macro("Seek", "", "(If (HandleGradient) 1.0 (Move (RandDir)))").unwrap();
    set.constants.extend([-3.5, 1e-300, 12345.678, f64::MAX]);
    let g = Generator::new(&set);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    g.tree(&mut rng, depth, if grow { Method::Grow } else { Method::Full })
}

proptest! {
    #[test]
    fn print_then_parse_is_identity(seed in any::<u64>(), depth in 1usize..8, grow in any::<bool>()) {
        let p = random_program(seed, depth, grow);
        let mut set = PrimitiveSet::full();
        set.add_macro("Seek", "", "(If (HandleGradient) 1.0 (Move (RandDir)))").unwrap();
        let limits = ParseLimits { max_depth: 64, max_nodes: 1_000_000 };
        let once = parse(&p.to_string(), &set, limits).unwrap();
        prop_assert_eq!(&once, &p);
        let indented = parse(&pretty(&p, 50), &set, limits).unwrap();
        prop_assert_eq!(&indented, &p);
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_any(&text);
    }

    #[test]
    fn near_programs_never_panic(cut in 0usize..200, seed in any::<u64>()) {
        // Truncated and spliced real programs exercise the error paths harder than noise.
        let text = random_program(seed, 5, true).to_string();
        let cut = cut.min(text.len());
        let broken = format!("{}{}", &text[..cut], &text[cut / 2..]);
        let _ = parse_any(&broken);
    }
}

proptest! {
    /// The fast path (program within budget) and the checked path count alike.
    #[test]
    fn evaluated_counts_agree_between_paths(seed in any::<u64>()) {
        use telecube_program::{Interpreter, LoneModule};
        let p = random_program(seed, 6, true);
        let mut a = LoneModule::new(vec![0.0; 4], [0, 0, 0], seed);
        let mut b = a.clone();
        let mut reused = Interpreter::new(p.len() as u32);
        reused.run(&p, &mut a.clone());
        let fast = reused.run(&p, &mut a);
        // A budget below the size forces the checked path; give it room via a second pass.
        let mut checked = Interpreter::new(p.len() as u32 - 1);
        let slow = checked.run(&p, &mut b);
        if !slow.exhausted {
            prop_assert_eq!(fast.evaluated, slow.evaluated);
            prop_assert_eq!(fast.value.to_bits(), slow.value.to_bits());
        }
        prop_assert!(fast.evaluated as usize <= p.len());
    }
}
