//! The lattice world: TeleCube modules, objects, walls and gravity on a 3-D grid,
//! stepped in synchronous ticks, and the paper's tasks with their costs.
//!
//! - [`lattice`]: cells, occupants, objects; outside the bounds is wall.
//! - [`controller`]: one module's view during a tick ([`Controller`] implements the
//!   language's `ModuleContext`) and the [`Intent`] it hands the world.
//! - [`sensing`]: what a module senses at the start of a tick ([`Sensed`]), the
//!   one implementation both the world and a swarm process lend their bodies
//!   to, and the gradient rule ([`Sensed::level_after`]).
//! - [`start`]: a tick's start as a swarm process holds it: the world's
//!   [`Bodies`] indexed once for all its modules ([`SharedStart`], [`Levelled`]).
//! - [`mind`]: a module run elsewhere: its [`ModuleMind`], the [`Decision`] it
//!   answers, the [`Envelope`]s it sends.
//! - [`world`]: the world and its whole tick, decided in process
//!   ([`World::step`]) or elsewhere ([`World::step_decided`]): decide,
//!   arbitrate, move, latches, messages, gradients, gravity.
//!
//! Imports point one way: lattice, neighbourhood <- controller <- sensing <-
//! start <- mind <- world <- scene, cost <- task.
//! - [`scene`], [`cost`]: a task's scene (size, walls, bodies, objects) and
//!   its cost (named, weighted terms), both data.
//! - [`task`]: a task file (scene, cost, ticks, trials, physics), its trials and evaluation.
//! - [`trace`]: serialisable snapshots of the world for traces and pictures.
//! - [`seeds`]: seed derivation, so a run is a pure function of its seed.
//!
//! The crate is pure: no I/O, no threads, no DDS. docs/MODEL.md states every rule.

pub mod controller;
pub mod cost;
pub mod lattice;
pub mod limits;
pub mod mind;
pub mod neighbourhood;
pub mod scene;
pub mod seeds;
pub mod sensing;
pub mod start;
pub mod task;
pub mod trace;
pub mod world;

pub use controller::{Controller, Intent, Message, ModuleState, Physics, Surroundings};
pub use cost::{Goal, Region, Term};
pub use lattice::{Cell, Lattice, Object, Occupant};
pub use mind::{relayed_level, Decision, Envelope, ModuleMind};
pub use scene::{Scene, Shape};
pub use sensing::Sensed;
pub use start::{Bodies, Levelled, SharedStart};
pub use task::{Evaluation, TaskError, TaskSpec, Trial};
pub use trace::{Snapshot, TermCost, TraceError, TraceLine};
pub use world::{RestState, TickReport, World, WorldError};

#[cfg(test)]
mod rules_tests;
