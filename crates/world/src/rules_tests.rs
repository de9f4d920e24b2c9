//! One test per rule of docs/MODEL.md, on small hand-built worlds.

use crate::lattice::Occupant;
use crate::{Physics, World};
use telecube_program::{parse_any, Interpreter, Program};

fn prog(src: &str) -> Program {
    parse_any(src).unwrap()
}

fn world(size: [i32; 3], modules: &[[i32; 3]]) -> World {
    let mut w = World::new(size, Physics::default()).unwrap();
    for &c in modules {
        w.add_module(c, 7).unwrap();
    }
    w
}

fn step(w: &mut World, src: &str) -> crate::TickReport {
    w.step(&prog(src), &mut Interpreter::default())
}

fn cells(w: &World) -> Vec<[i32; 3]> {
    w.modules.iter().map(|m| m.cell).collect()
}

#[test]
fn a_module_on_the_floor_slides_and_a_lone_module_in_the_air_cannot() {
    let mut w = world([5, 5, 5], &[[0, 0, 0], [2, 2, 2]]);
    step(&mut w, "(Move 0.8)");
    assert_eq!(cells(&w), vec![[1, 0, 0], [2, 2, 2]]);
}

#[test]
fn a_move_into_an_occupied_cell_fails_and_changes_nothing() {
    let mut w = world([5, 1, 1], &[[0, 0, 0], [1, 0, 0]]);
    let before = cells(&w);
    // Module 0 tries +X into module 1; module 1 tries -X into module 0.
    let r = step(&mut w, "(If (LT (GetX) 0.5) (Move 0.8) (Move 1.0))");
    assert_eq!(cells(&w), before);
    assert_eq!(r.moves, 0);
    assert_eq!(w.lattice.get([0, 0, 0]), Occupant::Module(0));
}

#[test]
fn two_modules_claiming_one_cell_both_stay() {
    let mut w = world([3, 1, 1], &[[0, 0, 0], [2, 0, 0]]);
    let r = step(&mut w, "(If (LT (GetX) 0.5) (Move 0.8) (Move 1.0))");
    assert_eq!(cells(&w), vec![[0, 0, 0], [2, 0, 0]]);
    assert_eq!(r.conflicts, 2);
    assert_eq!(w.lattice.get([1, 0, 0]), Occupant::Empty);
}

#[test]
fn a_module_moves_at_most_one_cell_per_tick() {
    let mut w = world([5, 1, 1], &[[0, 0, 0]]);
    step(&mut w, "(ProgN (Move 0.8) (Move 0.8) (Move 0.8))");
    assert_eq!(cells(&w), vec![[1, 0, 0]]);
}

#[test]
fn sliding_needs_support_on_the_same_side_of_both_cells() {
    // A column of two on the floor: the top one cannot step sideways off the
    // bottom one (nothing beside its target cell), but can slide along a wall.
    let mut w = world([3, 3, 3], &[[1, 1, 0], [1, 1, 1]]);
    step(&mut w, "(If (LT 0.5 (GetZ)) (Move 0.8) 0.0)");
    assert_eq!(cells(&w), vec![[1, 1, 0], [1, 1, 1]]);
    let mut w = world([3, 3, 3], &[[0, 1, 0], [0, 1, 1]]);
    step(&mut w, "(If (LT 0.5 (GetZ)) (Move 0.0) 0.0)"); // +Z along the -X wall
    assert_eq!(cells(&w), vec![[0, 1, 0], [0, 1, 2]]);
}

#[test]
fn an_unsupported_object_falls_one_cell_per_tick() {
    let mut w = world([3, 3, 4], &[[0, 0, 0]]);
    w.add_object([1, 1, 3], 0.7, false).unwrap();
    step(&mut w, "0.0");
    assert_eq!(w.objects[0].cell, [1, 1, 2]);
    step(&mut w, "0.0");
    step(&mut w, "0.0");
    assert_eq!(w.objects[0].cell, [1, 1, 0]);
    step(&mut w, "0.0");
    assert_eq!(w.objects[0].cell, [1, 1, 0], "the floor holds it");
}

#[test]
fn an_object_resting_on_a_module_stays_and_falls_once_it_leaves() {
    let mut w = world([3, 1, 3], &[[0, 0, 0], [1, 0, 0]]);
    w.add_object([1, 0, 1], 0.7, false).unwrap();
    step(&mut w, "0.0");
    assert_eq!(w.objects[0].cell, [1, 0, 1]);
    // Module 1 senses the object on top and slides out (+X along the floor).
    step(&mut w, "(If (ReadSensorIsObject 0.0) (Move 0.8) 0.0)");
    assert_eq!(cells(&w), vec![[0, 0, 0], [2, 0, 0]]);
    assert_eq!(w.objects[0].cell, [1, 0, 0], "fell into the vacated cell in the same tick");
}

#[test]
fn a_move_into_an_object_pushes_it_when_the_cell_beyond_is_free() {
    let mut w = world([4, 1, 1], &[[0, 0, 0]]);
    w.add_object([1, 0, 0], 0.2, false).unwrap();
    step(&mut w, "(Move 0.8)");
    assert_eq!(cells(&w), vec![[1, 0, 0]]);
    assert_eq!(w.objects[0].cell, [2, 0, 0]);
    step(&mut w, "(Move 0.8)");
    step(&mut w, "(Move 0.8)");
    assert_eq!(cells(&w), vec![[2, 0, 0]], "the wall stops the object, so the pusher too");
    assert_eq!(w.objects[0].cell, [3, 0, 0]);
}

#[test]
fn an_embedded_object_is_sensed_and_never_blocks() {
    let mut w = world([3, 2, 1], &[[0, 0, 0]]);
    w.add_object([1, -1, 0], 0.9, true).unwrap();
    // Sensed two cells away along +X? No: it is in the -Y wall, beside cell (1, 0, 0).
    step(&mut w, "(SetReg 0.0 (ReadSensorObjectDist 0.6))");
    assert_eq!(w.registers_of(0)[0], 0.0);
    step(&mut w, "(Move 0.8)");
    step(&mut w, "(ProgN (SetReg 0.0 (ReadSensorObjectDist 0.6)) (SetReg 0.3 (ReadObjectVal 0.6)))");
    assert_eq!(w.registers_of(0)[..2], [1.0, 0.9]);
    step(&mut w, "(Move 0.8)");
    assert_eq!(cells(&w), vec![[2, 0, 0]], "moved past it");
}

#[test]
fn sensors_report_nearness_within_range() {
    let mut w = world([5, 1, 1], &[[0, 0, 0], [2, 0, 0]]);
    step(&mut w, "(SetReg (GetX) (ReadSensorNeighborDist 0.8))");
    assert_eq!(w.registers_of(0)[0], 0.5, "two cells away");
    assert_eq!(w.registers_of(1)[0], 0.0, "nothing at +X of module 1");
    step(&mut w, "(SetReg 0.0 (HasNeighbor 0.8))");
    assert_eq!(w.registers_of(0)[0], 0.0, "not adjacent");
}

#[test]
fn a_message_sent_in_tick_t_is_read_in_tick_t_plus_1_only() {
    let mut w = world([2, 1, 1], &[[0, 0, 0], [1, 0, 0]]);
    // Module 0 sends (type 1, 0.75) toward +X; module 1 reads from -X, type 1.
    let p = "(If (LT (GetX) 0.5) (SendMessage 0.8 0.9 0.75) (SetReg 0.0 (GetMessage 1.0 0.9)))";
    step(&mut w, p);
    assert_eq!(w.registers_of(1)[0], 0.0, "not yet");
    step(&mut w, p);
    assert_eq!(w.registers_of(1)[0], 0.75);
    step(&mut w, "(SetReg 0.0 (GetMessage 1.0 0.9))");
    step(&mut w, "(SetReg 0.0 (GetMessage 1.0 0.9))");
    assert_eq!(w.registers_of(1)[0], 0.0, "messages last one tick");
}

#[test]
fn a_gradient_spreads_one_hop_per_tick_and_decays_per_hop() {
    // A line with gaps of one cell: hops of two cells, within sensor range 2.
    let mut w = world([9, 1, 1], &[[0, 0, 0], [2, 0, 0], [4, 0, 0], [6, 0, 0]]);
    let p = "(If (LT (GetX) 0.5) (SendPositiveGradient) 0.0)";
    step(&mut w, p);
    let level = |w: &World| w.gradients.iter().map(|g| (g[0] * 100.0).round() / 100.0).collect::<Vec<_>>();
    assert_eq!(level(&w), vec![1.0, 0.0, 0.0, 0.0]);
    step(&mut w, p);
    assert_eq!(level(&w), vec![1.0, 0.9, 0.0, 0.0]);
    step(&mut w, p);
    step(&mut w, p);
    assert_eq!(level(&w), vec![1.0, 0.9, 0.8, 0.7]);
}

#[test]
fn handle_gradient_moves_toward_the_stronger_neighbour() {
    let mut w = world([9, 1, 1], &[[0, 0, 0], [2, 0, 0]]);
    let p = "(If (LT (GetX) 0.5) (SendPositiveGradient) (SetReg 0.0 (HandleGradient)))";
    step(&mut w, p);
    assert_eq!(cells(&w)[1], [2, 0, 0], "nothing sensed yet");
    step(&mut w, p);
    assert_eq!(cells(&w)[1], [1, 0, 0]);
    assert_eq!(w.registers_of(1)[0], 1.0);
}

#[test]
fn registers_start_at_zero_and_persist() {
    let mut w = world([2, 1, 1], &[[0, 0, 0]]);
    assert_eq!(w.registers_of(0), [0.0; 4]);
    for _ in 0..3 {
        step(&mut w, "(SetReg 0.0 (Add (ReadReg 0.0) 1.0))");
    }
    assert_eq!(w.registers_of(0)[0], 3.0);
}

#[test]
fn latches_hold_neighbours_and_open_when_they_leave() {
    let mut w = world([4, 1, 1], &[[0, 0, 0], [1, 0, 0]]);
    step(&mut w, "(If (LT (GetX) 0.5) (Connect 0.8) 0.0)");
    assert_eq!(w.modules[0].latches, 1 << 4);
    step(&mut w, "(If (LT (GetX) 0.5) 0.0 (Move 0.8))");
    assert_eq!(w.modules[0].latches, 0, "the neighbour left");
}

#[test]
fn extending_an_arm_against_a_body_pushes_the_module_away() {
    let mut w = world([4, 1, 1], &[[0, 0, 0], [1, 0, 0]]);
    // Module 1 pushes off module 0 (arm toward -X) and slides +X.
    step(&mut w, "(If (LT (GetX) 0.5) 0.0 (ExtendArm 1.0))");
    assert_eq!(cells(&w), vec![[0, 0, 0], [2, 0, 0]]);
    assert_eq!(w.modules[1].arms, 1 << 5);
    step(&mut w, "(If (LT (GetX) 0.5) 0.0 (ExtendArm 1.0))");
    assert_eq!(cells(&w)[1], [2, 0, 0], "already extended: nothing happens");
}

#[test]
fn the_swarm_counts_its_pieces() {
    let w = world([5, 1, 1], &[[0, 0, 0], [1, 0, 0], [3, 0, 0]]);
    assert_eq!(w.components(), 2);
}

#[test]
fn should_pass_and_is_object_read_the_object_above() {
    let mut w = world([3, 1, 3], &[[1, 0, 0]]);
    w.add_object([1, 0, 1], 0.8, false).unwrap();
    step(&mut w, "(ProgN (SetReg 0.0 (ReadSensorShouldPass 0.0)) (SetReg 0.3 (ReadSensorIsObject 0.0)))");
    assert_eq!(w.registers_of(0)[..2], [1.0, 1.0]);
    w.objects[0].value = 0.3;
    step(&mut w, "(ProgN (SetReg 0.0 (ReadSensorShouldPass 0.0)) (SetReg 0.3 (ReadSensorIsObject 0.2)))");
    assert_eq!(w.registers_of(0)[..2], [0.0, 0.0], "low value; nothing below");
}

#[test]
fn drop_steps_out_from_under_an_object_minus_x_first() {
    let mut w = world([3, 1, 3], &[[1, 0, 0]]);
    w.add_object([1, 0, 1], 0.8, false).unwrap();
    step(&mut w, "(SetReg 0.0 (Drop))");
    assert_eq!(cells(&w), vec![[0, 0, 0]]);
    assert_eq!(w.registers_of(0)[0], 1.0);
    assert_eq!(w.objects[0].cell, [1, 0, 0], "the object fell into the vacated cell");
}

#[test]
fn normalize_density_moves_toward_the_emptier_side() {
    // Module 0 at x=2 has three modules at -X within range and none at +X.
    let mut w = world([6, 2, 1], &[[2, 0, 0], [1, 0, 0], [0, 0, 0], [1, 1, 0]]);
    step(&mut w, "(If (LT 1.5 (GetX)) (NormalizeDensity) 0.0)");
    assert_eq!(cells(&w)[0], [3, 0, 0]);
    // Balanced: no move.
    let mut w = world([5, 1, 1], &[[2, 0, 0], [1, 0, 0], [3, 0, 0]]);
    step(&mut w, "(If (LT (GetX) 2.5) (If (LT 1.5 (GetX)) (NormalizeDensity) 0.0) 0.0)");
    assert_eq!(cells(&w)[0], [2, 0, 0]);
}

#[test]
fn two_pushes_of_one_object_are_both_refused() {
    let mut w = world([5, 3, 1], &[[1, 1, 0], [2, 0, 0]]);
    w.add_object([2, 1, 0], 0.5, false).unwrap();
    // Module 0 pushes the object +X (to (3,1)), module 1 pushes it +Y (to (2,2)):
    // both claim the object's cell as their own target, so both are refused.
    let r = step(&mut w, "(If (LT (GetX) 1.5) (Move 0.8) (Move 0.4))");
    assert_eq!(r.conflicts, 2);
    assert_eq!(cells(&w), vec![[1, 1, 0], [2, 0, 0]]);
    assert_eq!(w.objects[0].cell, [2, 1, 0]);
}

#[test]
fn task_costs_follow_their_definitions() {
    use crate::{Goal, TaskSpec, Term};
    let path = format!("{}/../../params/tasks/filter.yaml", env!("CARGO_MANIFEST_DIR"));
    let spec = TaskSpec::from_yaml(&std::fs::read_to_string(path).unwrap()).unwrap();
    let accept = spec.trial(0, 3).unwrap();
    let reject = spec.trial(1, 3).unwrap();
    assert!(accept.world.objects[0].value > 0.5 && reject.world.objects[0].value < 0.5);
    // At the start the object rests on top (z = 5): an accept trial is 4 cells from z < 2.
    assert_eq!(accept.goal.cost(&accept.world), 4.0);
    assert_eq!(reject.goal.cost(&reject.world), 0.0);
    // Tunnel: the sum of Euclidean distances to the object.
    let w = world([4, 1, 1], &[[0, 0, 0], [3, 0, 0]]);
    let mut w = w;
    w.add_object([0, -1, 0], 1.0, true).unwrap();
    let gather = Goal::resolve(&[Term::ModuleDistanceToObject { object: 0, weight: 1.0 }], 0, &w);
    assert_eq!(gather.cost(&w), 1.0 + 10f64.sqrt());
    assert_eq!(gather.breakdown(&w), vec![("module_distance_to_object".to_string(), 1.0 + 10f64.sqrt())]);
}
