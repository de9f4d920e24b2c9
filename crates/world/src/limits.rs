//! The sizes every entry enforces, stated once: task files (CLI and nodes),
//! world bodies and decisions from DDS, the swarm's board, evaluation goals. Input over a limit
//! is refused before anything of its size is allocated, with the limit in the
//! error.

/// Largest world side, in cells.
pub const MAX_SIDE: i32 = 1 << 16;

/// Largest world, in cells (2^24: 16.8 M; 128 MiB of lattice).
pub const MAX_CELLS: i64 = 1 << 24;

/// Most modules a task may lay out (2^21: 2.1 M; the largest benchmark
/// membrane has 10^6).
pub const MAX_MODULES: usize = 1 << 21;

/// Largest weight of a task's cost term, and most terms a cost may have:
/// with them every cost stays finite (a term is at most about 2^43: a
/// distance across the largest world times the most modules).
pub const MAX_TERM_WEIGHT: f64 = 1e6;
pub const MAX_COST_TERMS: usize = 64;

/// Most neighbour messages one module may send in one tick (a decision's
/// `message_to`; the swarm's mailbox per module and tick holds as many).
pub const MAX_MESSAGES_PER_TICK: usize = 4096;

/// Longest program text ([`telecube_program::MAX_PROGRAM_BYTES`]).
pub use telecube_program::MAX_PROGRAM_BYTES;

/// Largest input file read: task, program, primitive set, GP settings,
/// experiment (1 MiB).
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Most worker threads an evaluation pool may be given.
pub const MAX_THREADS: usize = 1024;

/// How programs from outside are parsed (checkpoints, outcomes, winners,
/// evaluation goals): [`telecube_program::ParseLimits::TOOLS`].
pub const PROGRAM_LIMITS: telecube_program::ParseLimits = telecube_program::ParseLimits::TOOLS;

/// Most programs one evaluation goal may carry.
pub const MAX_BATCH: usize = 100_000;

/// Most trials per program one evaluation goal may ask for.
pub const MAX_TRIALS: u32 = 10_000;

/// Most work one evaluation goal may ask for: programs x trials x ticks x
/// modules (10^10 module-ticks, about a quarter of an hour on two cores). A
/// population of 10,000 on 4 trials of the tunnel needs 5.4 x 10^7; a goal
/// asking for more is refused, however it passes the other limits.
pub const MAX_GOAL_MODULE_TICKS: u64 = 10_000_000_000;

/// Most program text one evaluation goal may carry (4 MiB; 100,000 programs
/// of 40 bytes, or 10,000 of 400).
pub const MAX_GOAL_PROGRAM_BYTES: usize = 4 << 20;

/// Goals an evaluator holds accepted and not yet evaluated; one more is
/// refused as busy (a farm keeps two in flight per evaluator).
pub const MAX_QUEUED_GOALS: usize = 8;

/// Goals one client (a DDS participant) may hold at an evaluator, waiting
/// and executing together; one more is refused as busy. A farm keeps two in
/// flight per evaluator, and a goal it gave up on may still be there.
pub const MAX_GOALS_PER_CLIENT: usize = 4;

/// The longest an evaluator works on one goal unless its `max_goal_seconds`
/// says otherwise: then the goal is aborted with the reason (a farm's pieces
/// are about a second of work).
pub const DEFAULT_MAX_GOAL_SECONDS: f64 = 60.0;

/// Finished results an evaluator keeps for clients that have not asked for
/// them yet, and for how long (a client asks as soon as its goal is
/// accepted; one that vanished never does).
pub const MAX_KEPT_RESULTS: usize = 8;
pub const KEPT_RESULT_SECONDS: u64 = 60;
