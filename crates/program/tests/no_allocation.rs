//! The interpreter allocates nothing per evaluation: after the first run has
//! sized its stack, running programs (every primitive family, deep and wide
//! trees) makes no heap allocation at all. A counting global
//! allocator watches this test binary's allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use telecube_program::{parse_any, Interpreter, LoneModule, DEFAULT_BUDGET};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn running_a_program_allocates_nothing() {
    let programs: Vec<_> = [
        "(If (ReadSensorShouldPass 0.0) (If (If (ProgN (Move 1.0) (RetractArm 0.8)) (ProgN (ProgN (Move 1.0) (RetractArm 0.8)) (Move 1.0)) (RetractArm 0.1)) (Move 1.0) (Move 0.4)) (NormalizeDensity))",
        "(ProgN (SetReg 0.0 (Add (ReadReg 0.0) 1.0)) (If (LT (ReadReg 0.0) 3.0) (ReadReg 0.3) (ProgN (SetReg 0.0 0.0) (SetReg 0.3 (Add (ReadReg 0.3) 1.0)))))",
        "(And (Not (HasNeighbor (RandDir))) (SendMessage (OppDir (GetX)) 0.5 (GetMessage 0.2 (Sub (GetY) (GetZ)))))",
        "(ProgN (ExtendArm 0.8) (Connect 0.0) (Disconnect 0.2) (SendPositiveGradient) (HandleGradient) (Drop) (ReadSensorObjectDist 0.4) (ReadObjectVal 0.6) (ReadSensorIsObject 0.0) (ReadSensorNeighborDist 1.0))",
    ]
    .iter()
    .map(|t| parse_any(t).unwrap())
    .collect();
    let mut module = LoneModule::new(vec![0.0; 4], [1, 2, 3], 7);
    let mut interp = Interpreter::new(DEFAULT_BUDGET);
    for p in &programs {
        interp.run(p, &mut module); // sizes the stack
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut evaluated = 0;
    for _ in 0..1000 {
        for p in &programs {
            evaluated += interp.run(p, &mut module).evaluated;
        }
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(evaluated > 10_000);
    assert_eq!(after - before, 0, "{} allocations in {evaluated} node evaluations", after - before);
}
