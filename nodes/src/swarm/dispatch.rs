//! [`Dispatch`]: the tick's bodies and views to the module tasks of the
//! process. Bodies (`world/bodies`, once per tick for all modules) and views
//! (`world/views`, one per module) travel on different topics and may arrive
//! in either order: a view waits for its bodies (within reason), each module
//! gets its view cut from them, and a program swap applies to every module at
//! the first view of a new tick.

use super::exchange::Exchange;
use super::module::{Assignment, TickBodies};
use crate::shell::Throttle;
use crate::stamp::Stamp;
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;
use telecube_msgs::protocol::{bodies_from_message, view_from_message};
use telecube_msgs::{ModuleView, WorldBodies};
use telecube_program::Program;
use telecube_world::Occupant;
use tokio::sync::{mpsc, watch};

pub struct Dispatch {
    routes: HashMap<u32, mpsc::UnboundedSender<Assignment>>,
    programs: watch::Receiver<Arc<Program>>,
    /// The program of the current tick, and that tick.
    program: Arc<Program>,
    current: Option<Stamp>,
    /// The bodies of the last few ticks, and views that came before theirs.
    recent: VecDeque<Arc<TickBodies>>,
    pending: Vec<ModuleView>,
    /// Malformed bodies and views, said at most once a second each.
    bad_bodies: Throttle,
    bad_views: Throttle,
}

/// Ticks of bodies kept for views that arrive late.
const RECENT_TICKS: usize = 3;

impl Dispatch {
    pub fn new(
        routes: HashMap<u32, mpsc::UnboundedSender<Assignment>>,
        programs: watch::Receiver<Arc<Program>>,
    ) -> Dispatch {
        let program = programs.borrow().clone();
        Dispatch {
            routes,
            programs,
            program,
            current: None,
            recent: VecDeque::new(),
            pending: Vec::new(),
            bad_bodies: Throttle::default(),
            bad_views: Throttle::default(),
        }
    }

    /// A tick's bodies arrived: the board moves on (if the tick is new) and
    /// views that waited for them go out. The board is locked only to move it
    /// on: decoding bodies and handing out views must not stall the modules.
    pub fn on_bodies(&mut self, b: WorldBodies, exchange: &Exchange) {
        let bodies = match bodies_from_message(&b) {
            Ok((bodies, physics)) => {
                let mut silent = b.silent;
                silent.sort_unstable();
                Arc::new(TickBodies { episode: b.episode, seed: b.seed, bodies, physics, silent })
            }
            Err(e) => {
                if let Some(also) = self.bad_bodies.may_say() {
                    log::warn!("refused: {e}{also}");
                }
                return;
            }
        };
        let stamp = bodies.stamp();
        if !self.recent.iter().any(|f| f.stamp() == stamp) {
            let modules = bodies.bodies.cells.iter().filter_map(|(_, o)| match o {
                Occupant::Module(m) => Some(*m as usize + 1),
                _ => None,
            });
            let limit = modules.max().unwrap_or(1);
            exchange.board().next_tick(stamp, limit);
        }
        self.recent.retain(|f| f.stamp() != stamp);
        self.recent.push_back(bodies.clone());
        if self.recent.len() > RECENT_TICKS {
            self.recent.pop_front();
        }
        let (ready, waiting): (Vec<_>, Vec<_>) =
            self.pending.drain(..).partition(|v| Stamp::new(v.episode, v.tick) == stamp);
        self.pending = waiting;
        for v in ready {
            self.deliver(v, &bodies);
        }
    }

    /// A view arrived: to its module now if its bodies are here, else held.
    pub fn on_view(&mut self, v: ModuleView) {
        let stamp = Stamp::new(v.episode, v.tick);
        match self.recent.iter().rev().find(|f| f.stamp() == stamp) {
            Some(bodies) => {
                let bodies = bodies.clone();
                self.deliver(v, &bodies)
            }
            None if self.routes.contains_key(&v.module_id) => {
                // Its bodies are on the way (another topic): hold it, within
                // reason (the newest tick's views come first).
                if self.pending.len() >= 4 * self.routes.len().max(16) {
                    self.pending.retain(|p| Stamp::new(p.episode, p.tick) == stamp);
                }
                self.pending.push(v);
            }
            None => {}
        }
    }

    fn deliver(&mut self, view: ModuleView, bodies: &Arc<TickBodies>) {
        let Some(route) = self.routes.get(&view.module_id) else { return };
        let stamp = Stamp::new(view.episode, view.tick);
        if self.current != Some(stamp) {
            self.current = Some(stamp);
            self.program = self.programs.borrow().clone();
        }
        match view_from_message(&view, &bodies.bodies, &bodies.physics) {
            Ok(local) => {
                let _ = route.send(Assignment {
                    bodies: bodies.clone(),
                    view: local,
                    message_from: view.message_from,
                    program: self.program.clone(),
                });
            }
            Err(e) => {
                if let Some(also) = self.bad_views.may_say() {
                    log::warn!("refused: {e}{also}");
                }
            }
        }
    }
}
