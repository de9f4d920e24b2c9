//! The lattice world: TeleCube modules, objects, walls and gravity on a 3-D grid,
//! stepped in synchronous ticks, and the paper's tasks with their costs.
//!
//! - [`lattice`]: cells, occupants, objects; outside the bounds is wall.
//! - [`controller`]: one module's view during a tick ([`Controller`] implements the
//!   language's `ModuleContext`) and the [`Intent`] it hands the world.
//! - [`remote`]: a module run elsewhere: the [`Bodies`] it is sent (once for
//!   all modules), its [`ModuleMind`], the [`Decision`] it answers, and
//!   [`World::step_decided`].
//! - [`shared`]: a tick's start as a swarm process indexes it once for all its
//!   modules ([`SharedStart`], [`Levelled`]).
//! - [`world`]: the world and its tick (decide, arbitrate, move, latches, messages,
//!   gradients, gravity).
//! - [`task`]: tunnel, filtering and sorting membranes as YAML, trials and costs.
//! - [`trace`]: serialisable snapshots of the world for traces and pictures.
//! - [`seeds`]: seed derivation, so a run is a pure function of its seed.
//!
//! The crate is pure: no I/O, no threads, no DDS. docs/MODEL.md states every rule.

pub mod controller;
pub mod lattice;
pub mod limits;
pub mod neighbourhood;
pub mod remote;
pub mod seeds;
pub mod shared;
pub mod task;
pub mod trace;
pub mod world;

pub use controller::{Controller, Intent, Message, ModuleState, Physics, Surroundings};
pub use lattice::{Cell, Lattice, Object, Occupant};
pub use remote::{relayed_level, Bodies, Decision, Envelope, ModuleMind};
pub use shared::{Levelled, SharedStart};
pub use task::{Evaluation, Goal, Membrane, TaskError, TaskKind, TaskSpec, Trial};
pub use trace::{Snapshot, TraceError, TraceLine};
pub use world::{TickReport, World, WorldError};

#[cfg(test)]
mod rules_tests;
