//! The farm's decisions, with no DDS in them: who gets which piece of a batch,
//! when a piece expires and goes back, when an evaluator is given up, what a
//! late answer fills. [`Schedule`] is driven by the shell (`farm.rs`), which
//! owns the clients and the clock and passes `now` in; every guarantee
//! docs/ARCHITECTURE.md states for the farm has a unit test below.
//!
//! Pieces are cut by guided self-scheduling: a taker gets about half the
//! unassigned programs times its share of the farm's throughput, capped at
//! `batch_seconds` of its own work, so pieces shrink toward a batch's end and
//! nobody is left waiting on a big last piece. A cost is a pure function of
//! the batch, so whoever answers a program first, the run's result is the
//! local run's.
//!
//! Stragglers are re-run speculatively (as Hadoop and Spark do): once a
//! batch has nothing left to hand out, a piece whose evaluator would need
//! [`SPECULATE_WHEN_SLOWER`] times longer to finish it than the fastest other
//! taker (this host, or an evaluator of known rate) needs for all of it goes
//! back in line while it stays in flight; the first answer fills its costs,
//! and the slow evaluator gets nothing more until it answers.

use std::collections::{BTreeMap, HashSet, VecDeque};
use std::ops::Range;
use std::time::{Duration, Instant};

/// Goals in flight per evaluator: the next one waits in the evaluator's queue
/// while the current one runs, so no round trip leaves it idle.
pub const SLOTS: usize = 2;

/// Programs in the first goal to an evaluator nothing is known of yet: a
/// probe, small enough to cost little if it is slow or silent.
pub const PROBE_PROGRAMS: usize = 4;

/// Pieces per thread this host takes before it knows its own rate.
pub const FIRST_LOCAL_PIECES_PER_THREAD: usize = 2;

/// A goal's own deadline times this: then its evaluator is given up (its
/// clients made anew when discovery finds it again).
pub const GIVE_UP_AFTER_DEADLINES: u32 = 4;

/// How much of the old estimate a new measurement of a rate keeps: smooth
/// enough that one slow piece does not halve the next, quick enough to follow
/// a host that gets busy.
pub const RATE_MEMORY: f64 = 0.6;

/// Matching a new evaluator's endpoints takes a moment after discovery: no
/// goal goes to it before this.
pub const READY_AFTER_DISCOVERY: Duration = Duration::from_millis(500);

/// A piece in flight is re-run elsewhere when its evaluator's expected time
/// left is this many times what the fastest other taker needs for it.
pub const SPECULATE_WHEN_SLOWER: f64 = 3.0;

/// No piece is re-run with less than this left at its evaluator: a re-run
/// costs a goal and its answer.
pub const SPECULATE_AT_LEAST: Duration = Duration::from_millis(250);

/// Evaluators that abort one batch before the batch fails (when this host
/// does not evaluate: else it finishes the batch itself).
pub const ABORTS_BEFORE_FAILING: u32 = 3;

/// How a schedule cuts and times pieces.
#[derive(Clone, Debug)]
pub struct ScheduleSettings {
    /// This host evaluates too.
    pub local: bool,
    /// The least time a piece is given before it is sent again elsewhere.
    pub deadline: Duration,
    /// The most work (at the taker's rate) one piece holds.
    pub batch_seconds: f64,
}

/// Who evaluated what, for the farm's report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    pub pieces: u64,
    pub programs: u64,
}

/// What a farm has done so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FarmReport {
    pub local: Tally,
    /// By evaluator (its action name).
    pub remote: BTreeMap<String, Tally>,
    /// Pieces sent again after a deadline or a failure.
    pub resent: u64,
    /// Pieces of slow evaluators run again elsewhere while still in flight.
    pub speculated: u64,
    /// Answers that came after their piece was done elsewhere (ignored).
    pub late: u64,
    /// Evaluators that refused a digest (by action name).
    pub refused: BTreeMap<String, u64>,
    /// Serialized (CDR) bytes of the goals sent and of the results received.
    pub goal_bytes: u64,
    pub result_bytes: u64,
}

impl std::fmt::Display for FarmReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "evaluated here: {} programs in {} pieces", self.local.programs, self.local.pieces)?;
        for (name, t) in &self.remote {
            write!(f, "; by {name}: {} programs in {} pieces", t.programs, t.pieces)?;
        }
        write!(f, "; sent again: {}; late answers ignored: {}", self.resent, self.late)?;
        if self.speculated > 0 {
            write!(f, "; pieces of slow evaluators run again elsewhere: {}", self.speculated)?;
        }
        for (name, n) in &self.refused {
            write!(f, "; refused by {name}: {n} goals")?;
        }
        Ok(())
    }
}

/// One batch in progress.
#[derive(Debug)]
struct Job {
    id: u64,
    /// What evaluators check the batch by; none while no evaluator is known
    /// (a batch that starts so stays here: the next one goes out).
    digest: Option<String>,
    costs: Vec<Option<f64>>,
    missing: usize,
    unassigned: VecDeque<Range<usize>>,
    aborts: u32,
    error: Option<String>,
}

impl Job {
    fn new(id: u64, n: usize, digest: Option<String>) -> Job {
        let mut unassigned = VecDeque::new();
        if n > 0 {
            unassigned.push_back(0..n);
        }
        Job { id, digest, costs: vec![None; n], missing: n, unassigned, aborts: 0, error: None }
    }

    fn unassigned_count(&self) -> usize {
        self.unassigned.iter().map(|r| r.len()).sum()
    }

    /// The next piece for a taker with `share` of the farm's rate and `cap` programs at most.
    fn take(&mut self, share: f64, cap: usize) -> Option<Range<usize>> {
        let left = self.unassigned_count();
        let front = self.unassigned.pop_front()?;
        let want = ((left as f64 * share / 2.0).ceil() as usize).clamp(1, cap.max(1));
        let n = want.min(front.len());
        if n < front.len() {
            self.unassigned.push_front(front.start + n..front.end);
        }
        Some(front.start..front.start + n)
    }

    /// Stores costs for `range` where none is yet; returns how many that was.
    fn fill(&mut self, range: Range<usize>, costs: &[f64]) -> usize {
        let mut filled = 0;
        for (slot, &c) in self.costs[range].iter_mut().zip(costs) {
            if slot.is_none() {
                *slot = Some(c);
                filled += 1;
            }
        }
        self.missing -= filled;
        filled
    }

    /// Puts back what is still missing of `range`, first in line.
    fn give_back(&mut self, range: Range<usize>) {
        let mut runs = Vec::new();
        let mut i = range.start;
        while i < range.end {
            if self.costs[i].is_some() {
                i += 1;
                continue;
            }
            let start = i;
            while i < range.end && self.costs[i].is_none() {
                i += 1;
            }
            runs.push(start..i);
        }
        for r in runs.into_iter().rev() {
            self.unassigned.push_front(r);
        }
    }
}

/// A throughput estimate, programs per second.
#[derive(Clone, Copy, Debug, Default)]
struct Rate(Option<f64>);

impl Rate {
    fn observe(&mut self, programs: usize, took: Duration) {
        let r = programs as f64 / took.as_secs_f64().max(1e-6);
        self.0 = Some(match self.0 {
            Some(old) => RATE_MEMORY * old + (1.0 - RATE_MEMORY) * r,
            None => r,
        });
    }
}

#[derive(Clone, Debug)]
enum Busy {
    Idle,
    /// A goal in flight: its job and piece, when it was sent, its deadline.
    Working {
        job: u64,
        range: Range<usize>,
        sent: Instant,
        deadline: Instant,
        expired: bool,
        /// Run again elsewhere (still in flight: its answer still counts).
        speculated: bool,
    },
}

#[derive(Debug)]
struct Remote {
    slots: [Busy; SLOTS],
    ready_at: Instant,
    /// When its last answer came (its rate counts from the later of this and a goal's sending).
    last_answer: Option<Instant>,
    rate: Rate,
    refused: HashSet<String>,
    /// Whether discovery still sees it.
    seen: bool,
}

impl Remote {
    /// An evaluator that has not answered in time gets nothing more until it does.
    fn late(&self) -> bool {
        self.slots.iter().any(|s| {
            matches!(s, Busy::Working { expired: true, .. } | Busy::Working { speculated: true, .. })
        })
    }
}

/// A piece to send: to `evaluator`'s `slot`, programs `range` of job `job`.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub evaluator: String,
    pub slot: usize,
    pub job: u64,
    pub range: Range<usize>,
    /// How long the shell waits for the whole exchange before it calls it failed.
    pub give_up: Duration,
}

/// What a goal came to.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// The costs, and the result's size in CDR.
    Costs(Vec<f64>, usize),
    /// The evaluator refused the goal (another task or set, over its limits).
    Refused,
    /// The evaluator answered that it could not evaluate the piece (it is kept).
    Aborted(String),
    /// No usable answer: the exchange failed or timed out (it is given up).
    Failed(String),
}

/// What the shell should tell the user about a step of the schedule.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// An evaluator missed a piece's deadline: the piece goes out again.
    Expired { evaluator: String, programs: usize },
    /// It refused a batch: it is not used for that digest again.
    Refused { evaluator: String },
    /// It aborted or failed a piece: the piece goes out again.
    Failed { evaluator: String, reason: String, programs: usize },
    /// It is slow: its piece is run again elsewhere, the first answer counts.
    Speculated { evaluator: String, programs: usize, left: Duration },
}

/// Where a batch stands.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    Pending,
    Done(Vec<f64>),
    Failed(String),
}

/// Every batch in progress and every evaluator known.
#[derive(Debug)]
pub struct Schedule {
    settings: ScheduleSettings,
    jobs: Vec<Job>,
    next_job: u64,
    remotes: BTreeMap<String, Remote>,
    local_rate: Rate,
    report: FarmReport,
}

impl Schedule {
    pub fn new(settings: ScheduleSettings) -> Schedule {
        Schedule {
            settings,
            jobs: Vec::new(),
            next_job: 0,
            remotes: BTreeMap::new(),
            local_rate: Rate::default(),
            report: FarmReport::default(),
        }
    }

    pub fn settings(&self) -> &ScheduleSettings {
        &self.settings
    }

    pub fn report(&self) -> &FarmReport {
        &self.report
    }

    /// Counts bytes of a goal sent.
    pub fn sent_bytes(&mut self, bytes: usize) {
        self.report.goal_bytes += bytes as u64;
    }

    /// A batch of `n` programs; evaluators may take pieces of it when it has a `digest`.
    pub fn submit(&mut self, n: usize, digest: Option<String>) -> u64 {
        let id = self.next_job;
        self.next_job += 1;
        self.jobs.push(Job::new(id, n, digest));
        id
    }

    /// Forgets a batch (its caller has its costs, or gave up).
    pub fn remove(&mut self, job: u64) {
        self.jobs.retain(|j| j.id != job);
    }

    pub fn status(&self, job: u64) -> Status {
        match self.jobs.iter().find(|j| j.id == job) {
            None => Status::Failed(format!("batch {job} is not in the schedule")),
            Some(j) if j.error.is_some() => Status::Failed(j.error.clone().unwrap_or_default()),
            Some(j) if j.missing == 0 => Status::Done(j.costs.iter().flatten().copied().collect()),
            Some(_) => Status::Pending,
        }
    }

    /// Evaluators in use now (action names).
    pub fn evaluators(&self) -> Vec<String> {
        self.remotes.iter().filter(|(_, r)| r.seen).map(|(n, _)| n.clone()).collect()
    }

    /// What discovery sees now: the known ones are seen, the others not; the
    /// names returned are new (the shell makes their clients, then [`Schedule::add`]).
    pub fn discovered(&mut self, found: &[String]) -> Vec<String> {
        for (name, r) in self.remotes.iter_mut() {
            r.seen = found.contains(name);
        }
        found.iter().filter(|n| !self.remotes.contains_key(*n)).cloned().collect()
    }

    /// A new evaluator, found at `now`.
    pub fn add(&mut self, name: &str, now: Instant) {
        self.remotes.insert(
            name.to_string(),
            Remote {
                slots: std::array::from_fn(|_| Busy::Idle),
                ready_at: now + READY_AFTER_DISCOVERY,
                last_answer: None,
                rate: Rate::default(),
                refused: HashSet::new(),
                seen: true,
            },
        );
    }

    /// Whether the schedule still uses `name` (a failed one is dropped).
    pub fn knows(&self, name: &str) -> bool {
        self.remotes.contains_key(name)
    }

    /// The farm's total rate and `taker`'s share of it (unknown rates count as the known mean).
    fn share(&self, taker: Option<&str>) -> (f64, f64) {
        let local = self.settings.local;
        let usable = |r: &&Remote| r.seen;
        let known: Vec<f64> = (self.remotes.values().filter(usable).filter_map(|r| r.rate.0))
            .chain(local.then_some(self.local_rate.0).flatten())
            .collect();
        let mean = if known.is_empty() { 1.0 } else { known.iter().sum::<f64>() / known.len() as f64 };
        let rate_of = |r: Rate| r.0.unwrap_or(mean);
        let total: f64 = self.remotes.values().filter(usable).map(|r| rate_of(r.rate)).sum::<f64>()
            + if local { rate_of(self.local_rate) } else { 0.0 };
        let mine = match taker {
            Some(name) => self.remotes.get(name).map_or(mean, |r| rate_of(r.rate)),
            None => rate_of(self.local_rate),
        };
        (mine, (mine / total.max(1e-9)).min(1.0))
    }

    /// This host's next piece of `job` (with `threads` threads), if it evaluates and any is left.
    pub fn take_local(&mut self, job: u64, threads: usize) -> Option<Range<usize>> {
        if !self.settings.local {
            return None;
        }
        let (rate, share) = self.share(None);
        let cap = match self.local_rate.0 {
            Some(_) => (rate * self.settings.batch_seconds) as usize,
            None => threads * FIRST_LOCAL_PIECES_PER_THREAD,
        };
        self.jobs.iter_mut().find(|j| j.id == job)?.take(share, cap.max(threads))
    }

    /// This host evaluated `range` of `job` in `took`.
    pub fn local_done(&mut self, job: u64, range: Range<usize>, costs: &[f64], took: Duration) {
        self.local_rate.observe(range.len(), took);
        self.report.local.pieces += 1;
        self.report.local.programs += range.len() as u64;
        if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
            j.fill(range, costs);
        }
    }

    /// Pieces past their deadline go back to be taken again.
    pub fn expire(&mut self, now: Instant) -> Vec<Event> {
        let mut events = Vec::new();
        for (name, r) in self.remotes.iter_mut() {
            for busy in r.slots.iter_mut() {
                let Busy::Working { job, range, deadline, expired, speculated, .. } = busy else { continue };
                if *expired || now < *deadline {
                    continue;
                }
                *expired = true;
                if *speculated {
                    continue; // it went back in line already
                }
                if let Some(j) = self.jobs.iter_mut().find(|j| j.id == *job).filter(|j| j.missing > 0) {
                    events.push(Event::Expired { evaluator: name.clone(), programs: range.len() });
                    j.give_back(range.clone());
                    self.report.resent += 1;
                }
            }
        }
        events
    }

    /// The tail of a batch: pieces of slow evaluators go back in line (still
    /// in flight) when another taker would clearly finish them first.
    pub fn speculate(&mut self, now: Instant) -> Vec<Event> {
        let mut events = Vec::new();
        let idle_tail: Vec<u64> =
            self.jobs.iter().filter(|j| j.unassigned.is_empty() && j.missing > 0).map(|j| j.id).collect();
        if idle_tail.is_empty() {
            return events;
        }
        let names: Vec<String> = self.remotes.keys().cloned().collect();
        for name in names {
            // The fastest taker other than `name`: this host, or an evaluator of known rate.
            let others = (self.remotes.iter())
                .filter(|(n, r)| **n != name && r.seen && !r.late())
                .filter_map(|(_, r)| r.rate.0);
            let fastest =
                others.chain(self.settings.local.then_some(self.local_rate.0).flatten()).fold(0.0, f64::max);
            let remote = self.remotes.get_mut(&name).expect("listed");
            let (Some(own), true) = (remote.rate.0, fastest > 0.0) else { continue };
            for busy in remote.slots.iter_mut() {
                let Busy::Working {
                    job, range, sent, expired: false, speculated: speculated @ false, ..
                } = busy
                else {
                    continue;
                };
                if !idle_tail.contains(job) {
                    continue;
                }
                let left = Duration::from_secs_f64(range.len() as f64 / own)
                    .saturating_sub(now.duration_since(*sent));
                let elsewhere = Duration::from_secs_f64(range.len() as f64 / fastest);
                if left < SPECULATE_AT_LEAST
                    || left.as_secs_f64() < SPECULATE_WHEN_SLOWER * elsewhere.as_secs_f64()
                {
                    continue;
                }
                let Some(j) = self.jobs.iter_mut().find(|j| j.id == *job) else { continue };
                *speculated = true;
                j.give_back(range.clone());
                self.report.speculated += 1;
                events.push(Event::Speculated { evaluator: name.clone(), programs: range.len(), left });
            }
        }
        events
    }

    /// Idle evaluators get the next pieces.
    pub fn assign(&mut self, now: Instant) -> Vec<Assignment> {
        let free: Vec<(String, usize)> = (self.remotes.iter())
            .filter(|(_, r)| r.seen && now >= r.ready_at && !r.late())
            .flat_map(|(n, r)| {
                // Before its first answer, one probe at a time.
                let slots = if r.rate.0.is_some() { SLOTS } else { 1 };
                (0..slots).filter(|&i| matches!(r.slots[i], Busy::Idle)).map(move |i| (n.clone(), i))
            })
            .collect();
        let mut out = Vec::new();
        for (name, slot) in free {
            let (rate, share) = self.share(Some(&name));
            let remote = &self.remotes[&name];
            let known = remote.rate.0.is_some();
            let Some(job) = self.jobs.iter_mut().find(|j| {
                !j.unassigned.is_empty() && j.digest.as_ref().is_some_and(|d| !remote.refused.contains(d))
            }) else {
                continue;
            };
            let cap = if known { (rate * self.settings.batch_seconds) as usize } else { PROBE_PROGRAMS };
            let Some(range) = job.take(share, cap) else { continue };
            // Queued behind the goal in the other slot: up to SLOTS times its own time.
            let expected = if known { SLOTS as f64 * range.len() as f64 / rate } else { 0.0 };
            let allowed = self.settings.deadline + Duration::from_secs_f64(3.0 * expected);
            let job_id = job.id;
            let remote = self.remotes.get_mut(&name).expect("listed above");
            remote.slots[slot] = Busy::Working {
                job: job_id,
                range: range.clone(),
                sent: now,
                deadline: now + allowed,
                expired: false,
                speculated: false,
            };
            out.push(Assignment {
                evaluator: name,
                slot,
                job: job_id,
                range,
                give_up: GIVE_UP_AFTER_DEADLINES * allowed,
            });
        }
        out
    }

    /// An evaluator's answer: costs fill what is missing; a refusal or failure
    /// puts the piece back (unless it had expired: then it went back already).
    /// An evaluator given up meanwhile still has its answers taken.
    pub fn answer(
        &mut self,
        evaluator: &str,
        slot: usize,
        job: u64,
        range: Range<usize>,
        answer: Answer,
        now: Instant,
    ) -> Option<Event> {
        let was = self.remotes.get_mut(evaluator).map(|r| std::mem::replace(&mut r.slots[slot], Busy::Idle));
        let (sent, expired) = match was {
            // A piece run again elsewhere went back in line already, like an expired one.
            Some(Busy::Working { sent, expired, speculated, .. }) => (sent, expired || speculated),
            _ => (now, false),
        };
        let j = self.jobs.iter_mut().find(|j| j.id == job);
        match answer {
            Answer::Costs(costs, bytes) => {
                if let Some(remote) = self.remotes.get_mut(evaluator) {
                    let from = remote.last_answer.map_or(sent, |last| last.max(sent));
                    remote.rate.observe(range.len(), now.duration_since(from));
                    remote.last_answer = Some(now);
                }
                self.report.result_bytes += bytes as u64;
                let tally = self.report.remote.entry(evaluator.to_string()).or_default();
                tally.pieces += 1;
                tally.programs += range.len() as u64;
                let filled = j.map_or(0, |j| j.fill(range.clone(), &costs));
                if filled < range.len() {
                    self.report.late += 1;
                }
                None
            }
            Answer::Refused => {
                *self.report.refused.entry(evaluator.to_string()).or_default() += 1;
                let j = j?;
                if let (Some(remote), Some(d)) = (self.remotes.get_mut(evaluator), &j.digest) {
                    remote.refused.insert(d.clone());
                }
                if !expired {
                    j.give_back(range);
                }
                Some(Event::Refused { evaluator: evaluator.to_string() })
            }
            Answer::Aborted(reason) => {
                let event = Event::Failed {
                    evaluator: evaluator.to_string(),
                    reason: reason.clone(),
                    programs: range.len(),
                };
                if let Some(j) = j {
                    self.report.resent += u64::from(!expired && j.missing > 0);
                    if !expired {
                        j.give_back(range);
                    }
                    j.aborts += 1;
                    if j.aborts >= ABORTS_BEFORE_FAILING && !self.settings.local {
                        j.error = Some(format!("three evaluators failed a batch; the last said: {reason}"));
                    }
                }
                Some(event)
            }
            Answer::Failed(reason) => {
                if let Some(j) = j {
                    self.report.resent += u64::from(!expired && j.missing > 0);
                    if !expired {
                        j.give_back(range.clone());
                    }
                }
                // Given up: its clients are made anew when discovery finds it again.
                self.remotes.remove(evaluator);
                Some(Event::Failed { evaluator: evaluator.to_string(), reason, programs: range.len() })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule(local: bool) -> Schedule {
        Schedule::new(ScheduleSettings { local, deadline: Duration::from_secs(10), batch_seconds: 1.0 })
    }

    /// A schedule with evaluator `e` found at `t0` and ready.
    fn with_evaluator(local: bool, t0: Instant) -> (Schedule, Instant) {
        let mut s = schedule(local);
        assert_eq!(s.discovered(&["e".into()]), vec!["e".to_string()]);
        s.add("e", t0);
        (s, t0 + READY_AFTER_DISCOVERY)
    }

    fn costs(r: &Range<usize>) -> Vec<f64> {
        r.clone().map(|i| i as f64).collect()
    }

    #[test]
    fn pieces_shrink_toward_the_end_and_cover_every_program_once() {
        let mut j = Job::new(0, 100, Some("d".into()));
        let mut sizes = Vec::new();
        while let Some(r) = j.take(0.5, 1000) {
            sizes.push(r.len());
            let c = costs(&r);
            assert_eq!(j.fill(r, &c), c.len());
        }
        assert_eq!(j.missing, 0);
        assert_eq!(sizes.iter().sum::<usize>(), 100);
        assert!(sizes.windows(2).all(|w| w[0] >= w[1]), "{sizes:?}");
        assert_eq!(*sizes.last().unwrap(), 1);
        assert!(j.costs.iter().enumerate().all(|(i, c)| *c == Some(i as f64)));
    }

    #[test]
    fn a_piece_given_back_is_taken_again_and_a_late_answer_fills_nothing_twice() {
        let mut j = Job::new(0, 10, Some("d".into()));
        let a = j.take(1.0, 4).unwrap();
        assert_eq!(a, 0..4);
        let b = j.take(1.0, 4).unwrap();
        assert_eq!(b, 4..7, "half of what is left");
        j.fill(b.clone(), &[1.0; 3]);
        j.give_back(a.clone());
        let again = j.take(1.0, 4).unwrap();
        assert_eq!(again, a);
        assert_eq!(j.fill(again, &[2.0; 4]), 4);
        assert_eq!(j.fill(a, &[9.0; 4]), 0);
        assert_eq!(j.costs[0], Some(2.0));
        let rest = j.take(1.0, 10).unwrap();
        assert_eq!(rest, 7..9);
        j.fill(8..9, &[3.0]);
        j.give_back(rest);
        assert_eq!(j.unassigned, VecDeque::from([7..8, 9..10]));
    }

    #[test]
    fn a_new_evaluator_waits_for_matching_then_gets_one_small_probe() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(false, t0);
        let job = s.submit(100, Some("d".into()));
        assert!(s.assign(t0).is_empty(), "no goal before matching had time");
        let first = s.assign(ready);
        assert_eq!(first.len(), 1, "one probe at a time: {first:?}");
        assert_eq!(first[0].range, 0..PROBE_PROGRAMS);
        assert!(s.assign(ready).is_empty(), "the probe is still out");
        let answered = ready + Duration::from_millis(40);
        s.answer(
            "e",
            first[0].slot,
            job,
            first[0].range.clone(),
            Answer::Costs(costs(&first[0].range), 0),
            answered,
        );
        // 4 programs in 40 ms: 100 per second, so pieces of up to a second's work, SLOTS at once.
        let next = s.assign(answered);
        assert_eq!(next.len(), SLOTS, "{next:?}");
        assert!(next.iter().all(|a| a.range.len() <= 100));
    }

    #[test]
    fn a_batch_without_a_digest_stays_here_and_the_host_takes_it_all() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(10, None);
        assert!(s.assign(ready).is_empty());
        let mut covered = 0;
        while let Some(r) = s.take_local(job, 2) {
            covered += r.len();
            s.local_done(job, r.clone(), &costs(&r), Duration::from_millis(10));
        }
        assert_eq!(covered, 10);
        assert_eq!(s.status(job), Status::Done((0..10).map(|i| i as f64).collect()));
        assert_eq!(s.report().local.programs, 10);
    }

    #[test]
    fn a_piece_past_its_deadline_goes_back_and_its_evaluator_gets_nothing_until_it_answers() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(50, Some("d".into()));
        let probe = s.assign(ready).remove(0);
        let give_up = probe.give_up;
        assert_eq!(give_up, GIVE_UP_AFTER_DEADLINES * s.settings().deadline);
        let past = ready + s.settings().deadline;
        assert_eq!(s.expire(past), vec![Event::Expired { evaluator: "e".into(), programs: PROBE_PROGRAMS }]);
        assert!(s.expire(past).is_empty(), "expired once");
        assert!(s.assign(past).is_empty(), "a late evaluator gets nothing more");
        // This host takes everything, the expired piece first in line.
        let first = s.take_local(job, 1).unwrap();
        assert_eq!(first.start, 0);
        let mut r = Some(first);
        while let Some(piece) = r {
            s.local_done(job, piece.clone(), &costs(&piece), Duration::from_millis(5));
            r = s.take_local(job, 1);
        }
        assert!(matches!(s.status(job), Status::Done(_)));
        // The late answer fills nothing and is counted; then the evaluator is free again.
        let late = Answer::Costs(vec![99.0; PROBE_PROGRAMS], 0);
        s.answer("e", probe.slot, job, probe.range, late, past + Duration::from_secs(1));
        assert_eq!(s.report().late, 1);
        assert_eq!(s.report().resent, 1);
        assert_eq!(s.status(job), Status::Done((0..50).map(|i| i as f64).collect()));
        let next = s.submit(8, Some("d".into()));
        assert_eq!(s.assign(past + Duration::from_secs(1)).len(), SLOTS);
        s.remove(next);
    }

    #[test]
    fn a_slow_evaluators_piece_is_run_again_at_the_tail_and_the_first_answer_counts() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        // The evaluator answers its probe at one program a second; this host is far faster.
        let job = s.submit(40, Some("d".into()));
        let probe = s.assign(ready).remove(0);
        let answered = ready + Duration::from_secs(PROBE_PROGRAMS as u64);
        s.answer("e", probe.slot, job, probe.range.clone(), Answer::Costs(costs(&probe.range), 0), answered);
        let pieces = s.assign(answered);
        assert_eq!(pieces.len(), SLOTS);
        assert!(s.speculate(answered).is_empty(), "not while the batch has programs to hand out");
        let mut r = s.take_local(job, 1);
        while let Some(p) = r {
            s.local_done(job, p.clone(), &costs(&p), Duration::from_millis(10));
            r = s.take_local(job, 1);
        }
        assert_eq!(s.status(job), Status::Pending, "the slow pieces are still out");
        let events = s.speculate(answered);
        assert_eq!(events.len(), SLOTS, "{events:?}");
        assert!(events.iter().all(|e| matches!(e, Event::Speculated { evaluator, .. } if evaluator == "e")));
        assert!(s.speculate(answered).is_empty(), "once a piece");
        assert!(s.assign(answered).is_empty(), "the slow one gets nothing more meanwhile");
        // This host runs them again and finishes first; the slow answers fill nothing.
        let mut r = s.take_local(job, 1);
        while let Some(p) = r {
            s.local_done(job, p.clone(), &costs(&p), Duration::from_millis(10));
            r = s.take_local(job, 1);
        }
        assert_eq!(s.status(job), Status::Done((0..40).map(|i| i as f64).collect()));
        for p in &pieces {
            s.answer("e", p.slot, job, p.range.clone(), Answer::Costs(vec![7.0; p.range.len()], 0), answered);
        }
        assert_eq!(s.status(job), Status::Done((0..40).map(|i| i as f64).collect()));
        assert_eq!(s.report().late, SLOTS as u64);
        assert_eq!(s.report().speculated, SLOTS as u64);
        assert!(s.report().to_string().contains("run again elsewhere: 2"));
    }

    #[test]
    fn a_failed_exchange_drops_the_evaluator_and_its_piece_goes_back() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(20, Some("d".into()));
        let a = s.assign(ready).remove(0);
        let event = s.answer("e", a.slot, job, a.range.clone(), Answer::Failed("no answer".into()), ready);
        assert_eq!(
            event,
            Some(Event::Failed {
                evaluator: "e".into(),
                reason: "no answer".into(),
                programs: a.range.len()
            })
        );
        assert!(!s.knows("e") && s.evaluators().is_empty());
        assert_eq!(s.take_local(job, 1).map(|r| r.start), Some(0), "the piece is first in line");
        // Discovery finds it again: it is new, and starts over with a probe.
        assert_eq!(s.discovered(&["e".into()]), vec!["e".to_string()]);
    }

    #[test]
    fn an_evaluator_that_refuses_a_digest_gets_no_more_of_it_but_gets_others() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(20, Some("d1".into()));
        let a = s.assign(ready).remove(0);
        assert_eq!(
            s.answer("e", a.slot, job, a.range, Answer::Refused, ready),
            Some(Event::Refused { evaluator: "e".into() })
        );
        assert!(s.assign(ready).is_empty(), "not for d1 again");
        assert_eq!(s.report().refused["e"], 1);
        let other = s.submit(20, Some("d2".into()));
        let b = s.assign(ready);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].job, other);
    }

    #[test]
    fn aborts_fail_a_batch_only_when_this_host_does_not_evaluate() {
        for local in [false, true] {
            let t0 = Instant::now();
            let (mut s, ready) = with_evaluator(local, t0);
            let job = s.submit(20, Some("d".into()));
            for _ in 0..ABORTS_BEFORE_FAILING {
                let a = s.assign(ready).remove(0);
                s.answer("e", a.slot, job, a.range, Answer::Aborted("bad".into()), ready);
                assert!(s.knows("e"), "an evaluator that aborts is kept");
            }
            match (local, s.status(job)) {
                (false, Status::Failed(e)) => assert!(e.contains("bad"), "{e}"),
                (true, Status::Pending) => {}
                (l, st) => panic!("local {l}: {st:?}"),
            }
        }
    }

    #[test]
    fn an_evaluator_discovery_no_longer_sees_gets_nothing() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(false, t0);
        s.submit(20, Some("d".into()));
        assert!(s.discovered(&[]).is_empty());
        assert!(s.assign(ready).is_empty());
        assert!(s.evaluators().is_empty());
        s.discovered(&["e".into()]);
        assert_eq!(s.assign(ready).len(), 1);
    }

    #[test]
    fn rates_are_smoothed() {
        let mut r = Rate::default();
        r.observe(10, Duration::from_secs(1));
        assert_eq!(r.0, Some(10.0));
        r.observe(20, Duration::from_secs(1));
        assert_eq!(r.0, Some(RATE_MEMORY * 10.0 + (1.0 - RATE_MEMORY) * 20.0));
    }
}
