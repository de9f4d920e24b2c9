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
//!
//! Answers are checked before they count, because any process on the domain
//! may serve the action. A cost must be finite and at least 0 (the tasks'
//! contract, [`telecube_world::task::is_valid_cost`]) and an answer must have
//! one cost per program; an evaluator that breaks either is dropped for the
//! run. Evaluation is deterministic, so a check is exact: every cost of an
//! evaluator's first piece, and each later one with chance `check_share`
//! (1 by default: every cost, so the result is shown to be the local run's
//! whatever an evaluator answers; below 1 drawn from the OS's randomness, so
//! no evaluator can tell which), is evaluated again by a second taker (this
//! host or another evaluator, never the one checked) and compared bit for
//! bit; so are a batch's best `confirm` programs before the batch is answered
//! (the generation's best and finalists, the winner). Two evaluators that
//! disagree are settled by a third taker (this host first): whoever differs
//! from it is dropped, as replication with a quorum does in volunteer
//! computing (BOINC). A dropped evaluator's costs in open batches are
//! evaluated again, and the costs it gave answered batches are withdrawn
//! from the memo ([`Schedule::withdrawals`]), so a run that used them starts
//! again and gets everything else from the memo at once.
//! [`FarmReport::exactness`] says whether a run's costs were all so shown.

use sha2::Digest as _;
use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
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

/// The share of an evaluator's costs checked (after its first piece, which is
/// checked whole) unless the settings say otherwise: every cost. A raised
/// cost hides a good program from the batch's best, so only checking every
/// cost shows a result to be the local run's (docs/EVALUATORS.md "Checked answers").
pub const CHECK_SHARE: f64 = 1.0;

/// What a cost is remembered by: the SHA-256 of the batch's digest, seed,
/// trials and the program's text ([`memo_key`]).
pub type MemoKey = [u8; 32];

/// The memo key of `program` (as text) in a batch of `digest`, `seed` and `trials`.
pub fn memo_key(digest: &str, seed: u64, trials: u32, program: &str) -> MemoKey {
    let mut h = sha2::Sha256::new();
    h.update(digest.as_bytes());
    h.update(seed.to_le_bytes());
    h.update(trials.to_le_bytes());
    h.update(program.as_bytes());
    h.finalize().into()
}

/// How a schedule cuts and times pieces.
#[derive(Clone, Debug)]
pub struct ScheduleSettings {
    /// This host evaluates too.
    pub local: bool,
    /// The least time a piece is given before it is sent again elsewhere.
    pub deadline: Duration,
    /// The most work (at the taker's rate) one piece holds.
    pub batch_seconds: f64,
    /// The chance each cost of an evaluator's later pieces is checked (0..=1).
    pub check_share: f64,
}

/// Who evaluated what, for the farm's report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    pub pieces: u64,
    pub programs: u64,
    /// Of its costs, those evaluated again by a trusted taker and found equal.
    pub checked: u64,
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
    /// Evaluators dropped for the run, and why (an answer refused or found wrong).
    pub dropped: BTreeMap<String, String>,
    /// Costs withdrawn from batches already answered (their evaluator was dropped).
    pub withdrawn: u64,
    /// Costs that were to be checked but nobody could (no trusted taker).
    pub unchecked: u64,
    /// The share of evaluators' costs drawn to be checked (the settings').
    pub check_share: f64,
}

impl FarmReport {
    /// Costs evaluators gave that filled a batch or answered a check.
    pub fn remote_programs(&self) -> u64 {
        self.remote.values().map(|t| t.programs).sum()
    }

    /// Whether every cost of the run is shown to be the one this host would
    /// compute (`Ok`, with how), or why that is not shown (`Err`).
    pub fn exactness(&self) -> Result<String, String> {
        if self.remote_programs() == 0 {
            return Ok("every cost was evaluated on this host".into());
        }
        if self.unchecked > 0 {
            return Err(format!(
                "{} costs evaluators gave could not be checked (nobody else could evaluate them), and a wrong one may have changed the result",
                self.unchecked
            ));
        }
        if self.check_share < 1.0 {
            let checked: u64 = self.remote.values().map(|t| t.checked).sum();
            return Err(format!(
                "{checked} of the evaluators' costs were checked (check share {}), the others taken on trust: an evaluator that raises the costs of good programs can change the winner unseen (check share 1 checks every cost)",
                self.check_share
            ));
        }
        Ok("every cost an evaluator gave was evaluated again by another taker and agreed bit for bit".into())
    }
}

impl std::fmt::Display for FarmReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "evaluated here: {} programs in {} pieces", self.local.programs, self.local.pieces)?;
        for (name, t) in &self.remote {
            write!(f, "; by {name}: {} programs in {} pieces, {} checked", t.programs, t.pieces, t.checked)?;
        }
        write!(f, "; sent again: {}; late answers ignored: {}", self.resent, self.late)?;
        if self.speculated > 0 {
            write!(f, "; pieces of slow evaluators run again elsewhere: {}", self.speculated)?;
        }
        for (name, n) in &self.refused {
            write!(f, "; refused by {name}: {n} goals")?;
        }
        for (name, why) in &self.dropped {
            write!(f, "; dropped {name}: {why}")?;
        }
        if self.withdrawn > 0 {
            write!(f, "; costs withdrawn: {}", self.withdrawn)?;
        }
        if self.unchecked > 0 {
            write!(f, "; costs nobody could check: {}", self.unchecked)?;
        }
        Ok(())
    }
}

/// Who a cost came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum By {
    Nobody,
    /// This host, or an evaluator whose answer a trusted taker checked.
    Trusted,
    /// Evaluator `Schedule::names[i]`, not checked.
    Remote(usize),
}

/// Costs of evaluator `of` to evaluate again and compare bit for bit.
#[derive(Clone, Debug)]
struct Check {
    id: u64,
    of: usize,
    indices: Vec<usize>,
    claimed: Vec<f64>,
    /// A disagreement to settle: evaluator `.0` answered `.1` for the same
    /// programs when it checked them.
    against: Option<(usize, Vec<f64>)>,
}

impl Check {
    fn new(id: u64, of: usize, indices: Vec<usize>, claimed: Vec<f64>) -> Check {
        Check { id, of, indices, claimed, against: None }
    }

    /// Evaluators whose answers this check compares: none of them may take it.
    fn parties(&self) -> Vec<usize> {
        std::iter::once(self.of).chain(self.against.as_ref().map(|(a, _)| *a)).collect()
    }
}

/// The first cost of `claimed` whose bits differ from `truth`'s: (claimed, truth).
fn first_difference(claimed: &[f64], truth: &[f64]) -> Option<(f64, f64)> {
    claimed.iter().zip(truth).find(|(c, t)| c.to_bits() != t.to_bits()).map(|(c, t)| (*c, *t))
}

/// Programs of a batch to evaluate: a piece of it, or a check of some costs.
#[derive(Clone, Debug, PartialEq)]
pub enum Work {
    Piece(Range<usize>),
    /// Check `id`: these programs' costs are compared with what another evaluator answered.
    Check(u64, Vec<usize>),
}

impl Work {
    pub fn len(&self) -> usize {
        match self {
            Work::Piece(r) => r.len(),
            Work::Check(_, i) => i.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The batch's programs this work is for, in order.
    pub fn indices(&self) -> Vec<usize> {
        match self {
            Work::Piece(r) => r.clone().collect(),
            Work::Check(_, i) => i.clone(),
        }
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
    by: Vec<By>,
    /// The programs' memo keys (none for a batch that stays here).
    keys: Vec<MemoKey>,
    missing: usize,
    unassigned: VecDeque<Range<usize>>,
    /// Checks waiting for a taker, and those taken.
    checks: VecDeque<Check>,
    checks_out: Vec<(Check, Option<usize>)>,
    /// How many of its best programs must be trusted before it is answered.
    confirm: usize,
    confirmed: bool,
    aborts: u32,
    error: Option<String>,
}

impl Job {
    fn new(id: u64, n: usize, digest: Option<String>, keys: Vec<MemoKey>, confirm: usize) -> Job {
        let mut unassigned = VecDeque::new();
        if n > 0 {
            unassigned.push_back(0..n);
        }
        Job {
            id,
            digest,
            costs: vec![None; n],
            by: vec![By::Nobody; n],
            keys,
            missing: n,
            unassigned,
            checks: VecDeque::new(),
            checks_out: Vec::new(),
            confirm,
            confirmed: false,
            aborts: 0,
            error: None,
        }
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

    /// Stores costs for `range` where none is yet, given `by`; returns the indices filled.
    fn fill(&mut self, range: Range<usize>, costs: &[f64], by: By) -> Vec<usize> {
        let mut filled = Vec::new();
        for (i, &c) in range.zip(costs) {
            if self.costs[i].is_none() {
                self.costs[i] = Some(c);
                self.by[i] = by;
                filled.push(i);
            }
        }
        self.missing -= filled.len();
        filled
    }

    /// Forgets every cost `of` gave (they go back first in line); returns how many.
    fn forget(&mut self, of: usize) -> usize {
        let mut runs: Vec<Range<usize>> = Vec::new();
        for i in 0..self.costs.len() {
            if self.by[i] == By::Remote(of) {
                self.costs[i] = None;
                self.by[i] = By::Nobody;
                match runs.last_mut() {
                    Some(r) if r.end == i => r.end = i + 1,
                    _ => runs.push(i..i + 1),
                }
            }
        }
        let forgotten: usize = runs.iter().map(|r| r.len()).sum();
        self.missing += forgotten;
        if forgotten > 0 {
            self.confirmed = false;
        }
        for r in runs.into_iter().rev() {
            self.give_back(r);
        }
        self.checks.retain(|c| c.of != of);
        // A disagreement with `of` leaves an ordinary check of the other's costs.
        for c in self.checks.iter_mut().filter(|c| c.against.as_ref().is_some_and(|(a, _)| *a == of)) {
            c.against = None;
        }
        // A check `of` was to pass, or one it was making, is moot (a taken check goes back in line).
        let (moot, kept): (Vec<_>, Vec<_>) =
            std::mem::take(&mut self.checks_out).into_iter().partition(|(c, _)| c.of == of);
        drop(moot);
        for (c, taker) in kept {
            if taker == Some(of) {
                self.checks.push_front(c);
            } else {
                self.checks_out.push((c, taker));
            }
        }
        forgotten
    }

    /// Puts back what is still missing of `range` and not already in line, first in line.
    fn give_back(&mut self, range: Range<usize>) {
        let in_line = |i: usize, line: &VecDeque<Range<usize>>| line.iter().any(|r| r.contains(&i));
        let mut runs = Vec::new();
        let mut i = range.start;
        while i < range.end {
            if self.costs[i].is_some() || in_line(i, &self.unassigned) {
                i += 1;
                continue;
            }
            let start = i;
            while i < range.end && self.costs[i].is_none() && !in_line(i, &self.unassigned) {
                i += 1;
            }
            runs.push(start..i);
        }
        for r in runs.into_iter().rev() {
            self.unassigned.push_front(r);
        }
    }

    /// The untrusted costs among the best `confirm` (and any tied with the last of them).
    fn unconfirmed_best(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.costs.len()).collect();
        let cost = |i: usize| self.costs[i].unwrap_or(f64::INFINITY);
        order.sort_by(|&a, &b| cost(a).total_cmp(&cost(b)));
        let k = self.confirm.min(order.len());
        let Some(&last) = k.checked_sub(1).and_then(|k| order.get(k)) else { return Vec::new() };
        let bar = cost(last);
        let mut out: Vec<usize> = (order.into_iter())
            .take_while(|&i| cost(i).total_cmp(&bar).is_le())
            .filter(|&i| matches!(self.by[i], By::Remote(_)))
            .collect();
        out.sort_unstable();
        out
    }
}

/// A throughput estimate, programs per second.
#[derive(Clone, Copy, Debug, Default)]
struct MeasuredRate(Option<f64>);

impl MeasuredRate {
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
    /// A goal in flight: its job and work, when it was sent, its deadline.
    Working {
        job: u64,
        work: Work,
        sent: Instant,
        deadline: Instant,
        expired: bool,
        /// Run again elsewhere (still in flight: its answer still counts).
        speculated: bool,
    },
}

#[derive(Debug)]
struct Remote {
    /// Its index in `Schedule::names`.
    id: usize,
    slots: [Busy; SLOTS],
    ready_at: Instant,
    /// When its last answer came (its rate counts from the later of this and a goal's sending).
    last_answer: Option<Instant>,
    rate: MeasuredRate,
    refused: HashSet<String>,
    /// Whether discovery still sees it.
    seen: bool,
    /// Whether it has answered a piece yet (its first is checked whole).
    answered: bool,
}

impl Remote {
    /// An evaluator that has not answered in time gets nothing more until it does.
    fn late(&self) -> bool {
        self.slots.iter().any(|s| {
            matches!(s, Busy::Working { expired: true, .. } | Busy::Working { speculated: true, .. })
        })
    }
}

/// Work to send: to `evaluator`'s `slot`, `work` of job `job`.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub evaluator: String,
    pub slot: usize,
    pub job: u64,
    pub work: Work,
    /// How long the shell waits for the whole exchange before it calls it failed.
    pub give_up: Duration,
}

/// What a goal came to.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// The costs (checked here: one per program, each valid), and the result's size in CDR.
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
    /// Its answer was refused or found wrong: it is dropped for the run, its
    /// costs in open batches are evaluated again and `withdrawn` costs it gave
    /// answered batches are forgotten.
    Dropped { evaluator: String, reason: String, withdrawn: usize },
}

/// Where a batch stands.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    Pending,
    Done(Vec<f64>),
    Failed(String),
}

/// Why an answer of `n` costs is refused, if it is.
fn refusal(costs: &[f64], n: usize) -> Option<String> {
    if costs.len() != n {
        return Some(format!("it answered {} costs for {n} programs", costs.len()));
    }
    let (i, c) = costs.iter().enumerate().find(|(_, c)| !telecube_world::task::is_valid_cost(**c))?;
    Some(format!(
        "it answered cost {c} for program {} of its piece, and no cost is below 0 or not finite",
        i + 1
    ))
}

/// Every batch in progress and every evaluator known.
#[derive(Debug)]
pub struct Schedule {
    settings: ScheduleSettings,
    jobs: Vec<Job>,
    next_job: u64,
    next_check: u64,
    remotes: BTreeMap<String, Remote>,
    /// Every evaluator ever added, by id (an evaluator found again keeps its id).
    names: Vec<String>,
    local_rate: MeasuredRate,
    report: FarmReport,
    /// Costs of batches answered, with whom they came from.
    memo: HashMap<MemoKey, (f64, By)>,
    withdrawals: u64,
    /// Which costs are checked: from the OS, so no evaluator can predict it.
    rng: rand::rngs::StdRng,
}

impl Schedule {
    pub fn new(settings: ScheduleSettings) -> Schedule {
        use rand::SeedableRng as _;
        Schedule::with_rng(settings, rand::rngs::StdRng::from_os_rng())
    }

    /// A schedule whose checks are drawn from `rng` (tests).
    pub fn with_rng(settings: ScheduleSettings, rng: rand::rngs::StdRng) -> Schedule {
        let check_share = settings.check_share;
        Schedule {
            settings,
            jobs: Vec::new(),
            next_job: 0,
            next_check: 0,
            remotes: BTreeMap::new(),
            names: Vec::new(),
            local_rate: MeasuredRate::default(),
            report: FarmReport { check_share, ..FarmReport::default() },
            memo: HashMap::new(),
            withdrawals: 0,
            rng,
        }
    }

    pub fn settings(&self) -> &ScheduleSettings {
        &self.settings
    }

    pub fn report(&self) -> &FarmReport {
        &self.report
    }

    /// How many times costs of answered batches were withdrawn: a run that
    /// started before the last time may have used them and must start again.
    pub fn withdrawals(&self) -> u64 {
        self.withdrawals
    }

    /// Counts bytes of a goal sent.
    pub fn sent_bytes(&mut self, bytes: usize) {
        self.report.goal_bytes += bytes as u64;
    }

    /// A batch of `n` programs; evaluators may take pieces of it when it has
    /// a `digest`. Costs the memo holds for its `keys` (one per program, or
    /// none) are filled at once; its best `confirm` costs must be trusted
    /// before it is done.
    pub fn submit(&mut self, n: usize, digest: Option<String>, keys: Vec<MemoKey>, confirm: usize) -> u64 {
        let id = self.next_job;
        self.next_job += 1;
        let mut job = Job::new(id, n, digest, keys, confirm);
        if job.keys.len() == n && !self.memo.is_empty() {
            for i in 0..n {
                if let Some(&(cost, by)) = self.memo.get(&job.keys[i]) {
                    job.fill(i..i + 1, &[cost], by);
                }
            }
            job.unassigned.clear();
            job.give_back(0..n);
        }
        self.jobs.push(job);
        id
    }

    /// Forgets a batch (its caller has its costs, or gave up); the costs of
    /// one that was done are remembered.
    pub fn remove(&mut self, job: u64) {
        let Some(at) = self.jobs.iter().position(|j| j.id == job) else { return };
        let j = self.jobs.swap_remove(at);
        if j.missing == 0 && j.keys.len() == j.costs.len() {
            for ((key, cost), by) in j.keys.into_iter().zip(j.costs).zip(j.by) {
                if let Some(cost) = cost {
                    self.memo.insert(key, (cost, by));
                }
            }
        }
    }

    /// Where `job` stands; a batch whose costs are all in gets its best confirmed first.
    pub fn status(&mut self, job: u64) -> Status {
        let Some(at) = self.jobs.iter().position(|j| j.id == job) else {
            return Status::Failed(format!("batch {job} is not in the schedule"));
        };
        if let Some(e) = &self.jobs[at].error {
            return Status::Failed(e.clone());
        }
        // Checks nobody can take any more (their takers dropped or refused the batch) are let go.
        let digest = self.jobs[at].digest.clone();
        let (takeable, orphans): (VecDeque<Check>, VecDeque<Check>) =
            std::mem::take(&mut self.jobs[at].checks)
                .into_iter()
                .partition(|c| self.can_check(&c.parties(), digest.as_ref()));
        self.report.unchecked += orphans.iter().map(|c| c.indices.len() as u64).sum::<u64>();
        self.jobs[at].checks = takeable;
        let j = &self.jobs[at];
        if j.missing > 0 || !j.checks.is_empty() || !j.checks_out.is_empty() {
            return Status::Pending;
        }
        if !j.confirmed {
            let best = j.unconfirmed_best();
            let digest = j.digest.clone();
            let mut by_owner: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
            for i in best {
                if let By::Remote(of) = j.by[i] {
                    by_owner.entry(of).or_default().push(i);
                }
            }
            let mut checks = Vec::new();
            for (of, indices) in by_owner {
                if self.can_check(&[of], digest.as_ref()) {
                    checks.push((of, indices));
                } else {
                    self.report.unchecked += indices.len() as u64;
                }
            }
            let j = &mut self.jobs[at];
            // Confirmed once these checks pass: a mismatch reopens the batch (`Job::forget`).
            j.confirmed = true;
            let pending = !checks.is_empty();
            for (of, indices) in checks {
                let claimed = indices.iter().map(|&i| j.costs[i].unwrap_or(f64::NAN)).collect();
                j.checks.push_back(Check::new(self.next_check, of, indices, claimed));
                self.next_check += 1;
            }
            if pending {
                return Status::Pending;
            }
        }
        let j = &self.jobs[at];
        Status::Done(j.costs.iter().flatten().copied().collect())
    }

    /// Whether anyone can check the answers of evaluators `parties` for a
    /// batch of `digest`: this host, or another evaluator in use that has not
    /// refused it.
    fn can_check(&self, parties: &[usize], digest: Option<&String>) -> bool {
        self.settings.local
            || (self.remotes.values())
                .any(|r| r.seen && !parties.contains(&r.id) && digest.is_some_and(|d| !r.refused.contains(d)))
    }

    /// Evaluators in use now (action names).
    pub fn evaluators(&self) -> Vec<String> {
        self.remotes.iter().filter(|(_, r)| r.seen).map(|(n, _)| n.clone()).collect()
    }

    /// What discovery sees now: the known ones are seen, the others not; the
    /// names returned are new (the shell makes their clients, then
    /// [`Schedule::add`]). A dropped evaluator is never new again.
    pub fn discovered(&mut self, found: &[String]) -> Vec<String> {
        for (name, r) in self.remotes.iter_mut() {
            r.seen = found.contains(name);
        }
        (found.iter())
            .filter(|n| !self.remotes.contains_key(*n) && !self.report.dropped.contains_key(*n))
            .cloned()
            .collect()
    }

    /// A new evaluator, found at `now`.
    pub fn add(&mut self, name: &str, now: Instant) {
        let id = self.names.iter().position(|n| n == name).unwrap_or_else(|| {
            self.names.push(name.to_string());
            self.names.len() - 1
        });
        self.remotes.insert(
            name.to_string(),
            Remote {
                id,
                slots: std::array::from_fn(|_| Busy::Idle),
                ready_at: now + READY_AFTER_DISCOVERY,
                last_answer: None,
                rate: MeasuredRate::default(),
                refused: HashSet::new(),
                seen: true,
                answered: false,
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
        let rate_of = |r: MeasuredRate| r.0.unwrap_or(mean);
        let total: f64 = self.remotes.values().filter(usable).map(|r| rate_of(r.rate)).sum::<f64>()
            + if local { rate_of(self.local_rate) } else { 0.0 };
        let mine = match taker {
            Some(name) => self.remotes.get(name).map_or(mean, |r| rate_of(r.rate)),
            None => rate_of(self.local_rate),
        };
        (mine, (mine / total.max(1e-9)).min(1.0))
    }

    /// This host's next work on `job` (with `threads` threads), if it
    /// evaluates and any is left: checks first, then pieces.
    pub fn take_local(&mut self, job: u64, threads: usize) -> Option<Work> {
        if !self.settings.local {
            return None;
        }
        let (rate, share) = self.share(None);
        let cap = match self.local_rate.0 {
            Some(_) => (rate * self.settings.batch_seconds) as usize,
            None => threads * FIRST_LOCAL_PIECES_PER_THREAD,
        };
        let j = self.jobs.iter_mut().find(|j| j.id == job)?;
        if let Some(c) = j.checks.pop_front() {
            let work = Work::Check(c.id, c.indices.clone());
            j.checks_out.push((c, None));
            return Some(work);
        }
        j.take(share, cap.max(threads)).map(Work::Piece)
    }

    /// This host evaluated `work` of `job` in `took`.
    pub fn local_done(&mut self, job: u64, work: Work, costs: &[f64], took: Duration) -> Vec<Event> {
        self.local_rate.observe(work.len(), took);
        self.report.local.pieces += 1;
        self.report.local.programs += work.len() as u64;
        match work {
            Work::Piece(range) => {
                if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
                    j.fill(range, costs, By::Trusted);
                }
                Vec::new()
            }
            Work::Check(id, _) => self.checked(job, id, costs, None),
        }
    }

    /// A check's answer, by this host (`None`) or evaluator `checker`.
    fn checked(&mut self, job: u64, id: u64, costs: &[f64], checker: Option<usize>) -> Vec<Event> {
        let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) else { return Vec::new() };
        let Some(at) = j.checks_out.iter().position(|(c, _)| c.id == id) else { return Vec::new() };
        let (check, _) = j.checks_out.swap_remove(at);
        let wrong = first_difference(&check.claimed, costs);
        let Some((second, second_claimed)) = check.against.clone() else {
            return match (wrong, checker) {
                (None, _) => {
                    self.trust(job, &check);
                    Vec::new()
                }
                (Some((claimed, truth)), None) => {
                    let reason =
                        format!("it answered cost {claimed} for a program this host evaluates to {truth}");
                    let event = self.drop_evaluator(&self.names[check.of].clone(), reason);
                    self.fill_trusted(job, &check.indices, costs);
                    vec![event]
                }
                (Some(difference), Some(other)) => {
                    self.dispute(job, check, other, costs.to_vec(), difference)
                }
            };
        };
        // A disagreement settled: whoever differs from this third taker is wrong.
        let second_wrong = first_difference(&second_claimed, costs);
        let names = (self.names[check.of].clone(), self.names[second].clone());
        let judge = checker.map_or("this host".to_string(), |c| self.names[c].clone());
        let mut events = Vec::new();
        let mut drop_liar = |s: &mut Schedule,
                             who: &str,
                             (claimed, truth): (f64, f64),
                             agrees: Option<&str>| {
            let reason = match (checker, agrees) {
                (None, _) => format!("it answered cost {claimed} for a program this host evaluates to {truth}"),
                (Some(_), Some(other)) => format!(
                    "it answered cost {claimed} for a program {other} and {judge} both evaluate to {truth}"
                ),
                (Some(_), None) => format!(
                    "it answered cost {claimed} for a program {judge} evaluates to {truth}, and no two of {}, {} and {judge} agree",
                    names.0, names.1
                ),
            };
            events.push(s.drop_evaluator(who, reason));
        };
        match (wrong, second_wrong) {
            (None, None) => self.trust(job, &check),
            (None, Some(w)) => {
                drop_liar(self, &names.1, w, Some(&names.0));
                self.trust(job, &check);
            }
            (Some(w), None) => {
                drop_liar(self, &names.0, w, Some(&names.1));
                self.fill_trusted(job, &check.indices, costs);
            }
            (Some(w), Some(v)) => {
                drop_liar(self, &names.0, w, None);
                drop_liar(self, &names.1, v, None);
                match checker {
                    // This host's costs are the truth.
                    None => self.fill_trusted(job, &check.indices, costs),
                    // No two agree: the judge is not believed either.
                    Some(c) => {
                        let judge = self.names[c].clone();
                        let reason = format!(
                            "it settled a disagreement between {} and {} with costs neither answered",
                            names.0, names.1
                        );
                        events.push(self.drop_evaluator(&judge, reason));
                    }
                }
            }
        }
        events
    }

    /// Two evaluators disagree about `check`'s programs (`other` answered
    /// `costs`; the first cost that differs, `of`'s and `other`'s): a third
    /// taker settles it, or, with none, both are dropped.
    fn dispute(
        &mut self,
        job: u64,
        mut check: Check,
        other: usize,
        costs: Vec<f64>,
        (claimed, truth): (f64, f64),
    ) -> Vec<Event> {
        let digest = self.jobs.iter().find(|j| j.id == job).and_then(|j| j.digest.clone());
        if self.can_check(&[check.of, other], digest.as_ref()) {
            check.against = Some((other, costs));
            if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
                j.checks.push_front(check);
            }
            return Vec::new();
        }
        let (of, other) = (self.names[check.of].clone(), self.names[other].clone());
        let reason = |who: &str, c: f64, d: f64| {
            format!("it answered cost {c} for a program {who} evaluates to {d}, and nobody else can evaluate it to tell which is right")
        };
        vec![
            self.drop_evaluator(&of, reason(&other, claimed, truth)),
            self.drop_evaluator(&other, reason(&of, truth, claimed)),
        ]
    }

    /// `check.of`'s costs passed: they count as trusted.
    fn trust(&mut self, job: u64, check: &Check) {
        if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
            for &i in &check.indices {
                if j.by[i] == By::Remote(check.of) {
                    j.by[i] = By::Trusted;
                }
            }
        }
        let name = &self.names[check.of];
        self.report.remote.entry(name.clone()).or_default().checked += check.indices.len() as u64;
    }

    /// Costs shown true fill what a dropped evaluator gave.
    fn fill_trusted(&mut self, job: u64, indices: &[usize], costs: &[f64]) {
        if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
            for (&i, &c) in indices.iter().zip(costs) {
                j.fill(i..i + 1, &[c], By::Trusted);
            }
        }
    }

    /// Drops `name` for the run: its work in flight and its costs in open
    /// batches go back in line, and the costs it gave answered batches are forgotten.
    fn drop_evaluator(&mut self, name: &str, reason: String) -> Event {
        let id = self.names.iter().position(|n| n == name);
        if let Some(r) = self.remotes.remove(name) {
            for busy in r.slots {
                let Busy::Working { job, work, expired, speculated, .. } = busy else { continue };
                let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) else { continue };
                match work {
                    Work::Piece(range) if !expired && !speculated => j.give_back(range),
                    Work::Piece(_) => {}
                    Work::Check(check, _) => {
                        if let Some(at) = j.checks_out.iter().position(|(c, _)| c.id == check) {
                            let (c, _) = j.checks_out.swap_remove(at);
                            j.checks.push_front(c);
                        }
                    }
                }
            }
        }
        let mut withdrawn = 0;
        if let Some(id) = id {
            for j in self.jobs.iter_mut() {
                j.forget(id);
            }
            let before = self.memo.len();
            self.memo.retain(|_, (_, by)| *by != By::Remote(id));
            withdrawn = before - self.memo.len();
        }
        if withdrawn > 0 {
            self.withdrawals += 1;
            self.report.withdrawn += withdrawn as u64;
        }
        self.report.dropped.entry(name.to_string()).or_insert_with(|| reason.clone());
        Event::Dropped { evaluator: name.to_string(), reason, withdrawn }
    }

    /// Pieces past their deadline go back to be taken again.
    pub fn expire(&mut self, now: Instant) -> Vec<Event> {
        let mut events = Vec::new();
        for (name, r) in self.remotes.iter_mut() {
            for busy in r.slots.iter_mut() {
                let Busy::Working { job, work, deadline, expired, speculated, .. } = busy else { continue };
                if *expired || now < *deadline {
                    continue;
                }
                *expired = true;
                if *speculated {
                    continue; // it went back in line already
                }
                let Some(j) = self.jobs.iter_mut().find(|j| j.id == *job) else { continue };
                match work {
                    Work::Piece(range) if j.missing > 0 => {
                        events.push(Event::Expired { evaluator: name.clone(), programs: range.len() });
                        j.give_back(range.clone());
                        self.report.resent += 1;
                    }
                    Work::Piece(_) => {}
                    Work::Check(id, indices) => {
                        if let Some(at) = j.checks_out.iter().position(|(c, _)| c.id == *id) {
                            let (c, _) = j.checks_out.swap_remove(at);
                            j.checks.push_front(c);
                            events.push(Event::Expired { evaluator: name.clone(), programs: indices.len() });
                        }
                    }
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
                    job,
                    work: Work::Piece(range),
                    sent,
                    expired: false,
                    speculated: speculated @ false,
                    ..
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

    /// Idle evaluators get the next work: checks of other evaluators' costs
    /// first (a disagreement it is not party to included).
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
            let (me, known) = (remote.id, remote.rate.0.is_some());
            let check = self.jobs.iter_mut().find_map(|j| {
                if j.digest.as_ref().is_none_or(|d| remote.refused.contains(d)) {
                    return None;
                }
                let at = j.checks.iter().position(|c| !c.parties().contains(&me))?;
                let c = j.checks.remove(at)?;
                let work = Work::Check(c.id, c.indices.clone());
                j.checks_out.push((c, Some(me)));
                Some((j.id, work))
            });
            let (job_id, work) = match check {
                Some(found) => found,
                None => {
                    let Some(job) = self.jobs.iter_mut().find(|j| {
                        !j.unassigned.is_empty()
                            && j.digest.as_ref().is_some_and(|d| !remote.refused.contains(d))
                    }) else {
                        continue;
                    };
                    let cap =
                        if known { (rate * self.settings.batch_seconds) as usize } else { PROBE_PROGRAMS };
                    let Some(range) = job.take(share, cap) else { continue };
                    (job.id, Work::Piece(range))
                }
            };
            // Queued behind the goal in the other slot: up to SLOTS times its own time.
            let expected = if known { SLOTS as f64 * work.len() as f64 / rate } else { 0.0 };
            let allowed = self.settings.deadline + Duration::from_secs_f64(3.0 * expected);
            let remote = self.remotes.get_mut(&name).expect("listed above");
            remote.slots[slot] = Busy::Working {
                job: job_id,
                work: work.clone(),
                sent: now,
                deadline: now + allowed,
                expired: false,
                speculated: false,
            };
            out.push(Assignment {
                evaluator: name,
                slot,
                job: job_id,
                work,
                give_up: GIVE_UP_AFTER_DEADLINES * allowed,
            });
        }
        out
    }

    /// An evaluator's answer: costs are checked, then fill what is missing
    /// (some drawn to be checked); a refusal or failure puts the work back
    /// (unless it had expired: then it went back already). An evaluator given
    /// up meanwhile still has its answers taken; a dropped one has not.
    pub fn answer(
        &mut self,
        evaluator: &str,
        slot: usize,
        job: u64,
        work: Work,
        answer: Answer,
        now: Instant,
    ) -> Vec<Event> {
        if self.report.dropped.contains_key(evaluator) {
            return Vec::new();
        }
        let was = self.remotes.get_mut(evaluator).map(|r| std::mem::replace(&mut r.slots[slot], Busy::Idle));
        let (sent, expired) = match was {
            // A piece run again elsewhere went back in line already, like an expired one.
            Some(Busy::Working { sent, expired, speculated, .. }) => (sent, expired || speculated),
            _ => (now, false),
        };
        let id = self.names.iter().position(|n| n == evaluator);
        let requeue = |j: &mut Job, work: &Work| match work {
            Work::Piece(range) => j.give_back(range.clone()),
            Work::Check(c, _) => {
                if let Some(at) = j.checks_out.iter().position(|(k, _)| k.id == *c) {
                    let (k, _) = j.checks_out.swap_remove(at);
                    j.checks.push_front(k);
                }
            }
        };
        match answer {
            Answer::Costs(costs, bytes) => {
                if let Some(reason) = refusal(&costs, work.len()) {
                    if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job).filter(|_| !expired) {
                        requeue(j, &work);
                    }
                    return vec![self.drop_evaluator(evaluator, reason)];
                }
                let Some(id) = id else { return Vec::new() };
                let first = self.remotes.get_mut(evaluator).is_some_and(|remote| {
                    let from = remote.last_answer.map_or(sent, |last| last.max(sent));
                    remote.rate.observe(work.len(), now.duration_since(from));
                    remote.last_answer = Some(now);
                    !std::mem::replace(&mut remote.answered, true)
                });
                self.report.result_bytes += bytes as u64;
                let tally = self.report.remote.entry(evaluator.to_string()).or_default();
                tally.pieces += 1;
                tally.programs += work.len() as u64;
                let range = match work {
                    Work::Check(check, _) => return self.checked(job, check, &costs, Some(id)),
                    Work::Piece(range) => range,
                };
                let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) else {
                    self.report.late += 1;
                    return Vec::new();
                };
                let filled = j.fill(range.clone(), &costs, By::Remote(id));
                if filled.len() < range.len() {
                    self.report.late += 1;
                }
                let share = if first { 1.0 } else { self.settings.check_share };
                let drawn: Vec<usize> = filled
                    .into_iter()
                    .filter(|_| rand::Rng::random_bool(&mut self.rng, share.clamp(0.0, 1.0)))
                    .collect();
                if drawn.is_empty() {
                    return Vec::new();
                }
                let digest = self.jobs.iter().find(|j| j.id == job).and_then(|j| j.digest.clone());
                if !self.can_check(&[id], digest.as_ref()) {
                    self.report.unchecked += drawn.len() as u64;
                    return Vec::new();
                }
                let j = self.jobs.iter_mut().find(|j| j.id == job).expect("found above");
                let claimed = drawn.iter().map(|&i| j.costs[i].unwrap_or(f64::NAN)).collect();
                j.checks.push_back(Check::new(self.next_check, id, drawn, claimed));
                self.next_check += 1;
                Vec::new()
            }
            Answer::Refused => {
                *self.report.refused.entry(evaluator.to_string()).or_default() += 1;
                let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) else { return Vec::new() };
                if let (Some(remote), Some(d)) = (self.remotes.get_mut(evaluator), &j.digest) {
                    remote.refused.insert(d.clone());
                }
                if !expired {
                    requeue(j, &work);
                }
                vec![Event::Refused { evaluator: evaluator.to_string() }]
            }
            Answer::Aborted(reason) => {
                let event = Event::Failed {
                    evaluator: evaluator.to_string(),
                    reason: reason.clone(),
                    programs: work.len(),
                };
                if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
                    self.report.resent += u64::from(!expired && j.missing > 0);
                    if !expired {
                        requeue(j, &work);
                    }
                    j.aborts += 1;
                    if j.aborts >= ABORTS_BEFORE_FAILING && !self.settings.local {
                        j.error = Some(format!("three evaluators failed a batch; the last said: {reason}"));
                    }
                }
                vec![event]
            }
            Answer::Failed(reason) => {
                if let Some(j) = self.jobs.iter_mut().find(|j| j.id == job) {
                    self.report.resent += u64::from(!expired && j.missing > 0);
                    if !expired {
                        requeue(j, &work);
                    }
                }
                // Given up: its clients are made anew when discovery finds it again.
                self.remotes.remove(evaluator);
                vec![Event::Failed { evaluator: evaluator.to_string(), reason, programs: work.len() }]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use rand::SeedableRng as _;

    fn settings(local: bool, check_share: f64) -> ScheduleSettings {
        ScheduleSettings { local, deadline: Duration::from_secs(10), batch_seconds: 1.0, check_share }
    }

    fn schedule(local: bool) -> Schedule {
        Schedule::with_rng(settings(local, 0.0), rand::rngs::StdRng::seed_from_u64(7))
    }

    /// Every taker's true costs: a program's cost is its index.
    fn truth(w: &Work) -> Vec<f64> {
        w.indices().into_iter().map(|i| i as f64).collect()
    }

    /// Runs this host's share of `job` to its end, answering truly.
    fn run_here(s: &mut Schedule, job: u64) -> Vec<Event> {
        let mut events = Vec::new();
        while let Some(w) = s.take_local(job, 1) {
            let c = truth(&w);
            events.extend(s.local_done(job, w, &c, Duration::from_millis(5)));
        }
        events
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
        let mut j = Job::new(0, 100, Some("d".into()), Vec::new(), 0);
        let mut sizes = Vec::new();
        while let Some(r) = j.take(0.5, 1000) {
            sizes.push(r.len());
            let c = costs(&r);
            assert_eq!(j.fill(r, &c, By::Trusted).len(), c.len());
        }
        assert_eq!(j.missing, 0);
        assert_eq!(sizes.iter().sum::<usize>(), 100);
        assert!(sizes.windows(2).all(|w| w[0] >= w[1]), "{sizes:?}");
        assert_eq!(*sizes.last().unwrap(), 1);
        assert!(j.costs.iter().enumerate().all(|(i, c)| *c == Some(i as f64)));
    }

    #[test]
    fn a_piece_given_back_is_taken_again_and_a_late_answer_fills_nothing_twice() {
        let mut j = Job::new(0, 10, Some("d".into()), Vec::new(), 0);
        let a = j.take(1.0, 4).unwrap();
        assert_eq!(a, 0..4);
        let b = j.take(1.0, 4).unwrap();
        assert_eq!(b, 4..7, "half of what is left");
        j.fill(b.clone(), &[1.0; 3], By::Trusted);
        j.give_back(a.clone());
        let again = j.take(1.0, 4).unwrap();
        assert_eq!(again, a);
        assert_eq!(j.fill(again, &[2.0; 4], By::Trusted).len(), 4);
        assert!(j.fill(a, &[9.0; 4], By::Trusted).is_empty());
        assert_eq!(j.costs[0], Some(2.0));
        let rest = j.take(1.0, 10).unwrap();
        assert_eq!(rest, 7..9);
        j.fill(8..9, &[3.0], By::Trusted);
        j.give_back(rest);
        assert_eq!(j.unassigned, VecDeque::from([7..8, 9..10]));
    }

    #[test]
    fn a_new_evaluator_waits_for_matching_then_gets_one_small_probe() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(false, t0);
        let job = s.submit(100, Some("d".into()), Vec::new(), 0);
        assert!(s.assign(t0).is_empty(), "no goal before matching had time");
        let first = s.assign(ready);
        assert_eq!(first.len(), 1, "one probe at a time: {first:?}");
        assert_eq!(first[0].work, Work::Piece(0..PROBE_PROGRAMS));
        assert!(s.assign(ready).is_empty(), "the probe is still out");
        let answered = ready + Duration::from_millis(40);
        s.answer(
            "e",
            first[0].slot,
            job,
            first[0].work.clone(),
            Answer::Costs(truth(&first[0].work), 0),
            answered,
        );
        // 4 programs in 40 ms: 100 per second, so pieces of up to a second's work, SLOTS at once.
        let next = s.assign(answered);
        assert_eq!(next.len(), SLOTS, "{next:?}");
        assert!(next.iter().all(|a| a.work.len() <= 100));
    }

    #[test]
    fn a_batch_without_a_digest_stays_here_and_the_host_takes_it_all() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(10, None, Vec::new(), 0);
        assert!(s.assign(ready).is_empty());
        let mut covered = 0;
        while let Some(r) = s.take_local(job, 2) {
            covered += r.len();
            s.local_done(job, r.clone(), &truth(&r), Duration::from_millis(10));
        }
        assert_eq!(covered, 10);
        assert_eq!(s.status(job), Status::Done((0..10).map(|i| i as f64).collect()));
        assert_eq!(s.report().local.programs, 10);
    }

    #[test]
    fn a_piece_past_its_deadline_goes_back_and_its_evaluator_gets_nothing_until_it_answers() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(50, Some("d".into()), Vec::new(), 0);
        let probe = s.assign(ready).remove(0);
        let give_up = probe.give_up;
        assert_eq!(give_up, GIVE_UP_AFTER_DEADLINES * s.settings().deadline);
        let past = ready + s.settings().deadline;
        assert_eq!(s.expire(past), vec![Event::Expired { evaluator: "e".into(), programs: PROBE_PROGRAMS }]);
        assert!(s.expire(past).is_empty(), "expired once");
        assert!(s.assign(past).is_empty(), "a late evaluator gets nothing more");
        // This host takes everything, the expired piece first in line.
        let first = s.take_local(job, 1).unwrap();
        assert_eq!(first.indices()[0], 0);
        let mut r = Some(first);
        while let Some(piece) = r {
            s.local_done(job, piece.clone(), &truth(&piece), Duration::from_millis(5));
            r = s.take_local(job, 1);
        }
        assert!(matches!(s.status(job), Status::Done(_)));
        // The late answer fills nothing and is counted; then the evaluator is free again.
        let late = Answer::Costs(vec![99.0; PROBE_PROGRAMS], 0);
        s.answer("e", probe.slot, job, probe.work, late, past + Duration::from_secs(1));
        assert_eq!(s.report().late, 1);
        assert_eq!(s.report().resent, 1);
        assert_eq!(s.status(job), Status::Done((0..50).map(|i| i as f64).collect()));
        let next = s.submit(8, Some("d".into()), Vec::new(), 0);
        assert_eq!(s.assign(past + Duration::from_secs(1)).len(), SLOTS);
        s.remove(next);
    }

    #[test]
    fn a_slow_evaluators_piece_is_run_again_at_the_tail_and_the_first_answer_counts() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        // The evaluator answers its probe at one program a second; this host is far faster.
        let job = s.submit(40, Some("d".into()), Vec::new(), 0);
        let probe = s.assign(ready).remove(0);
        let answered = ready + Duration::from_secs(PROBE_PROGRAMS as u64);
        s.answer("e", probe.slot, job, probe.work.clone(), Answer::Costs(truth(&probe.work), 0), answered);
        let pieces = s.assign(answered);
        assert_eq!(pieces.len(), SLOTS);
        assert!(s.speculate(answered).is_empty(), "not while the batch has programs to hand out");
        let mut r = s.take_local(job, 1);
        while let Some(p) = r {
            s.local_done(job, p.clone(), &truth(&p), Duration::from_millis(10));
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
            s.local_done(job, p.clone(), &truth(&p), Duration::from_millis(10));
            r = s.take_local(job, 1);
        }
        assert_eq!(s.status(job), Status::Done((0..40).map(|i| i as f64).collect()));
        for p in &pieces {
            s.answer("e", p.slot, job, p.work.clone(), Answer::Costs(vec![7.0; p.work.len()], 0), answered);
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
        let job = s.submit(20, Some("d".into()), Vec::new(), 0);
        let a = s.assign(ready).remove(0);
        let event = s.answer("e", a.slot, job, a.work.clone(), Answer::Failed("no answer".into()), ready);
        assert_eq!(
            event,
            vec![Event::Failed { evaluator: "e".into(), reason: "no answer".into(), programs: a.work.len() }]
        );
        assert!(!s.knows("e") && s.evaluators().is_empty());
        assert_eq!(s.take_local(job, 1).map(|r| r.indices()[0]), Some(0), "the piece is first in line");
        // Discovery finds it again: it is new, and starts over with a probe.
        assert_eq!(s.discovered(&["e".into()]), vec!["e".to_string()]);
    }

    #[test]
    fn an_evaluator_that_refuses_a_digest_gets_no_more_of_it_but_gets_others() {
        let t0 = Instant::now();
        let (mut s, ready) = with_evaluator(true, t0);
        let job = s.submit(20, Some("d1".into()), Vec::new(), 0);
        let a = s.assign(ready).remove(0);
        assert_eq!(
            s.answer("e", a.slot, job, a.work, Answer::Refused, ready),
            vec![Event::Refused { evaluator: "e".into() }]
        );
        assert!(s.assign(ready).is_empty(), "not for d1 again");
        assert_eq!(s.report().refused["e"], 1);
        let other = s.submit(20, Some("d2".into()), Vec::new(), 0);
        let b = s.assign(ready);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].job, other);
    }

    #[test]
    fn aborts_fail_a_batch_only_when_this_host_does_not_evaluate() {
        for local in [false, true] {
            let t0 = Instant::now();
            let (mut s, ready) = with_evaluator(local, t0);
            let job = s.submit(20, Some("d".into()), Vec::new(), 0);
            for _ in 0..ABORTS_BEFORE_FAILING {
                let a = s.assign(ready).remove(0);
                s.answer("e", a.slot, job, a.work, Answer::Aborted("bad".into()), ready);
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
        s.submit(20, Some("d".into()), Vec::new(), 0);
        assert!(s.discovered(&[]).is_empty());
        assert!(s.assign(ready).is_empty());
        assert!(s.evaluators().is_empty());
        s.discovered(&["e".into()]);
        assert_eq!(s.assign(ready).len(), 1);
    }

    /// `names` found at `t0`, ready at the returned instant.
    fn with_evaluators(names: &[&str], local: bool, check_share: f64) -> (Schedule, Instant) {
        let t0 = Instant::now();
        let mut s = Schedule::with_rng(settings(local, check_share), rand::rngs::StdRng::seed_from_u64(11));
        let found: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        for n in s.discovered(&found) {
            s.add(&n, t0);
        }
        (s, t0 + READY_AFTER_DISCOVERY)
    }

    fn keys(n: usize, seed: u64) -> Vec<MemoKey> {
        (0..n).map(|i| memo_key("d", seed, 1, &format!("program {i}"))).collect()
    }

    fn dropped(events: &[Event], who: &str) -> bool {
        events.iter().any(|e| matches!(e, Event::Dropped { evaluator, .. } if evaluator == who))
    }

    #[test]
    fn an_answer_below_0_not_finite_or_of_the_wrong_length_drops_its_evaluator_for_the_run() {
        let answers: [(&str, Vec<f64>); 5] = [
            ("answered 3 costs for 4 programs", vec![0.0, 1.0, 2.0]),
            ("cost NaN", vec![0.0, f64::NAN, 2.0, 3.0]),
            ("cost inf", vec![0.0, 1.0, f64::INFINITY, 3.0]),
            ("cost -inf", vec![f64::NEG_INFINITY, 1.0, 2.0, 3.0]),
            ("cost -1000", vec![0.0, 1.0, 2.0, -1000.0]),
        ];
        for (why, costs) in answers {
            let (mut s, ready) = with_evaluators(&["e"], true, 0.0);
            let job = s.submit(20, Some("d".into()), keys(20, 1), 1);
            let a = s.assign(ready).remove(0);
            assert_eq!(a.work, Work::Piece(0..PROBE_PROGRAMS));
            let events = s.answer("e", a.slot, job, a.work, Answer::Costs(costs, 0), ready);
            assert!(dropped(&events, "e"), "{why}: {events:?}");
            assert!(s.report().dropped["e"].contains(why), "{why}: {:?}", s.report().dropped);
            assert!(!s.knows("e"));
            assert!(s.discovered(&["e".into()]).is_empty(), "a dropped evaluator is never found again");
            run_here(&mut s, job);
            assert_eq!(s.status(job), Status::Done((0..20).map(|i| i as f64).collect()), "{why}");
        }
    }

    #[test]
    fn a_first_piece_is_checked_whole_and_a_forged_cost_in_it_drops_its_evaluator() {
        let (mut s, ready) = with_evaluators(&["e"], true, 0.0);
        let job = s.submit(20, Some("d".into()), keys(20, 1), 1);
        let a = s.assign(ready).remove(0);
        // One cost 1% below the truth: plausible, and wrong.
        let forged = vec![0.0, 1.0, 2.0 * 0.99, 3.0];
        assert!(s.answer("e", a.slot, job, a.work, Answer::Costs(forged, 0), ready).is_empty());
        let check = s.take_local(job, 1).unwrap();
        assert!(matches!(&check, Work::Check(_, i) if *i == vec![0, 1, 2, 3]), "{check:?}");
        let c = truth(&check);
        let events = s.local_done(job, check, &c, Duration::from_millis(1));
        assert!(dropped(&events, "e"), "{events:?}");
        assert!(s.report().dropped["e"].contains("cost 1.98 for a program this host evaluates to 2"));
        run_here(&mut s, job);
        assert_eq!(s.status(job), Status::Done((0..20).map(|i| i as f64).collect()));
    }

    #[test]
    fn a_batchs_best_are_confirmed_before_it_is_answered() {
        let (mut s, ready) = with_evaluators(&["e"], false, 0.0);
        // This host does not evaluate and no other evaluator can check: nothing is.
        let job = s.submit(4, Some("d".into()), Vec::new(), 2);
        let mut now = ready;
        while s.status(job) == Status::Pending {
            for a in s.assign(now) {
                let c = truth(&a.work);
                s.answer("e", a.slot, job, a.work, Answer::Costs(c, 0), now);
            }
            now += Duration::from_millis(10);
        }
        assert!(matches!(s.status(job), Status::Done(_)));
        let probe = PROBE_PROGRAMS.min(2); // half of the 4, the taker having all the farm's rate
        assert_eq!(s.report().unchecked as usize, probe + 2, "the first piece, then the batch's best two");

        let (mut s, ready) = with_evaluators(&["e"], true, 0.0);
        let job = s.submit(40, Some("d".into()), Vec::new(), 3);
        // e answers every piece it gets (its first is checked whole); this host does the rest.
        let mut answered = 0;
        for round in 0..10 {
            let now = ready + Duration::from_millis(10 * round);
            for a in s.assign(now) {
                let c: Vec<f64> = a.work.indices().iter().map(|&i| 40.0 - i as f64).collect();
                answered += a.work.len();
                s.answer("e", a.slot, job, a.work, Answer::Costs(c, 0), now);
            }
            let local = s.take_local(job, 1);
            if let Some(w) = local {
                let c: Vec<f64> = w.indices().iter().map(|&i| 40.0 - i as f64).collect();
                s.local_done(job, w, &c, Duration::from_millis(50));
            }
        }
        assert!(answered > PROBE_PROGRAMS, "e took more than its probe: {answered}");
        // The lowest costs are the last programs', whoever gave them: untrusted ones are checked now.
        assert_eq!(s.status(job), Status::Pending);
        let check = s.take_local(job, 1).unwrap();
        let Work::Check(_, indices) = &check else { panic!("{check:?}") };
        assert!(indices.iter().all(|&i| i >= 37), "{indices:?}");
        let c: Vec<f64> = indices.iter().map(|&i| 40.0 - i as f64).collect();
        s.local_done(job, check, &c, Duration::from_millis(1));
        assert_eq!(s.status(job), Status::Done((0..40).map(|i| 40.0 - i as f64).collect()));
        assert!(s.report().remote["e"].checked >= PROBE_PROGRAMS as u64);
    }

    #[test]
    fn costs_a_dropped_evaluator_gave_answered_batches_are_withdrawn_and_the_rest_come_from_the_memo() {
        let (mut s, ready) = with_evaluators(&["e"], true, 0.0);
        // Batch 1: e's probe is honest (and checked); its next pieces forge the last program of each.
        let first = s.submit(30, Some("d".into()), keys(30, 1), 0);
        let forge = |w: &Work| -> Vec<f64> {
            let idx = w.indices();
            let last = idx.len() - 1;
            idx.iter().enumerate().map(|(k, &i)| if k == last { i as f64 * 0.99 } else { i as f64 }).collect()
        };
        let probe = s.assign(ready).remove(0);
        let c = truth(&probe.work);
        s.answer("e", probe.slot, first, probe.work, Answer::Costs(c, 0), ready);
        let mut now = ready;
        while !matches!(s.status(first), Status::Done(_)) {
            now += Duration::from_millis(20);
            for a in s.assign(now) {
                let c = forge(&a.work);
                s.answer("e", a.slot, first, a.work, Answer::Costs(c, 0), now);
            }
            if let Some(w) = s.take_local(first, 1) {
                let c = truth(&w);
                s.local_done(first, w, &c, Duration::from_millis(40));
            }
        }
        let Status::Done(once) = s.status(first) else { unreachable!() };
        assert_ne!(
            once,
            (0..30).map(|i| i as f64).collect::<Vec<_>>(),
            "e's forged costs got through unchecked"
        );
        s.remove(first);
        assert_eq!(s.withdrawals(), 0);
        // Batch 2 must confirm all its costs: e's forgery is caught, and what it gave batch 1 withdrawn.
        let second = s.submit(8, Some("d".into()), keys(8, 2), usize::MAX);
        let mut events = Vec::new();
        while !matches!(s.status(second), Status::Done(_)) {
            now += Duration::from_millis(20);
            for a in s.assign(now) {
                let c = forge(&a.work);
                events.extend(s.answer("e", a.slot, second, a.work, Answer::Costs(c, 0), now));
            }
            if let Some(w) = s.take_local(second, 1) {
                let c = truth(&w);
                events.extend(s.local_done(second, w, &c, Duration::from_millis(40)));
            }
        }
        assert!(dropped(&events, "e"), "{events:?}");
        assert_eq!(s.status(second), Status::Done((0..8).map(|i| i as f64).collect()));
        assert_eq!(s.withdrawals(), 1);
        let withdrawn = s.report().withdrawn as usize;
        assert!(withdrawn > 0);
        // The run starts again: batch 1 comes from the memo but for what e gave it.
        let local_before = s.report().local.programs;
        let again = s.submit(30, Some("d".into()), keys(30, 1), 0);
        run_here(&mut s, again);
        assert_eq!(s.status(again), Status::Done((0..30).map(|i| i as f64).collect()));
        assert_eq!((s.report().local.programs - local_before) as usize, withdrawn);
    }

    #[test]
    fn without_this_host_another_evaluator_checks_and_a_disagreement_drops_both() {
        for honest in [true, false] {
            let (mut s, ready) = with_evaluators(&["e", "f"], false, 0.0);
            let job = s.submit(40, Some("d".into()), Vec::new(), 0);
            let (mut now, mut events, mut checks) = (ready, Vec::new(), Vec::new());
            while s.status(job) == Status::Pending && !s.evaluators().is_empty() {
                for a in s.assign(now) {
                    let mut c = truth(&a.work);
                    if let Work::Check(..) = a.work {
                        checks.push((a.evaluator.clone(), a.work.len()));
                        if !honest && a.evaluator == "f" {
                            c[0] += 1.0;
                        }
                    }
                    events.extend(s.answer(&a.evaluator, a.slot, job, a.work, Answer::Costs(c, 0), now));
                }
                now += Duration::from_millis(10);
            }
            // Each first piece is checked whole by the other evaluator.
            assert!(checks.iter().any(|(by, _)| by == "e") || !honest, "{checks:?}");
            assert!(checks.iter().any(|(by, _)| by == "f"), "{checks:?}");
            if honest {
                assert!(events.is_empty(), "{events:?}");
                let checked = |who: &str| s.report().remote[who].checked;
                assert!(checked("e") > 0 && checked("f") > 0, "{}", s.report());
                assert_eq!(s.status(job), Status::Done((0..40).map(|i| i as f64).collect()));
            } else {
                assert!(dropped(&events, "e") && dropped(&events, "f"), "{events:?}");
                assert!(s.report().dropped["e"].contains("nobody else can evaluate it"), "{}", s.report());
            }
        }
    }

    /// Runs `job` to its end: every evaluator answers as `answer` says (its
    /// name, the work, the true costs), this host (if it evaluates) truly.
    fn drive(
        s: &mut Schedule,
        ready: Instant,
        job: u64,
        answer: impl Fn(&str, &Work, Vec<f64>) -> Vec<f64>,
    ) -> Vec<Event> {
        let (mut now, mut events, mut out) = (ready, Vec::new(), Vec::new());
        for _ in 0..2000 {
            if s.status(job) != Status::Pending {
                break;
            }
            // Goals sent one step ago are answered now.
            for a in std::mem::take(&mut out) {
                let a: Assignment = a;
                let c = answer(&a.evaluator, &a.work, truth(&a.work));
                events.extend(s.answer(&a.evaluator, a.slot, job, a.work, Answer::Costs(c, 0), now));
            }
            out = s.assign(now);
            if let Some(w) = s.take_local(job, 1) {
                let c = truth(&w);
                events.extend(s.local_done(job, w, &c, Duration::from_millis(20)));
            }
            now += Duration::from_millis(10);
        }
        events
    }

    /// A saboteur that is honest for its first piece and then raises the
    /// lowest cost of each answer by half (the raised program never looks
    /// among the best, so confirming the best cannot catch it): every cost
    /// is checked by default, so it is caught and the batch is the truth.
    #[test]
    fn by_default_every_cost_is_checked_and_a_raising_evaluator_is_dropped() {
        assert_eq!(CHECK_SHARE, 1.0);
        for local in [true, false] {
            let names: &[&str] = if local { &["e"] } else { &["e", "f", "g"] };
            let (mut s, ready) = with_evaluators(names, local, CHECK_SHARE);
            let first = std::cell::Cell::new(true);
            let job = s.submit(200, Some("d".into()), Vec::new(), 1);
            let events = drive(&mut s, ready, job, |who, _, mut c| {
                if who == "e" && !first.replace(false) {
                    let low = (0..c.len()).min_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap();
                    c[low] = c[low] * 1.5 + 1.0;
                }
                c
            });
            let st = s.status(job);
            assert!(dropped(&events, "e"), "local {local}: {events:?} {} {st:?}", s.report());
            assert!(!names[1..].iter().any(|n| dropped(&events, n)), "{events:?}");
            assert_eq!(s.status(job), Status::Done((0..200).map(|i| i as f64).collect()));
            let why = &s.report().dropped["e"];
            let expected = if local { "this host evaluates to" } else { "both evaluate to" };
            assert!(why.contains(expected), "{why}");
            assert!(s.report().exactness().is_ok(), "{:?}", s.report().exactness());
        }
    }

    /// A saboteur may lie when it checks: the disagreement goes to a third
    /// taker (this host, else another evaluator), and only the liar is dropped.
    #[test]
    fn a_disagreement_between_two_evaluators_is_settled_by_a_third_taker() {
        for local in [true, false] {
            let names: &[&str] = if local { &["e", "f"] } else { &["e", "f", "g"] };
            let (mut s, ready) = with_evaluators(names, local, CHECK_SHARE);
            let job = s.submit(300, Some("d".into()), Vec::new(), 0);
            let f_checked = std::cell::Cell::new(0);
            let events = drive(&mut s, ready, job, |who, w, mut c| {
                if who == "f" && matches!(w, Work::Check(..)) {
                    f_checked.set(f_checked.get() + 1);
                    c[0] += 0.5;
                }
                c
            });
            assert!(f_checked.get() > 0, "local {local}: f never checked");
            assert!(dropped(&events, "f") && !dropped(&events, "e"), "local {local}: {events:?}");
            assert!(!dropped(&events, "g"), "{events:?}");
            assert_eq!(s.status(job), Status::Done((0..300).map(|i| i as f64).collect()));
            assert!(s.report().exactness().is_ok(), "{:?}", s.report().exactness());
        }
        // With nobody else to ask, neither is believed.
        let (mut s, ready) = with_evaluators(&["e", "f"], false, CHECK_SHARE);
        let job = s.submit(100, Some("d".into()), Vec::new(), 0);
        let events = drive(&mut s, ready, job, |who, w, mut c| {
            if who == "f" && matches!(w, Work::Check(..)) {
                c[0] += 0.5;
            }
            c
        });
        assert!(dropped(&events, "e") && dropped(&events, "f"), "{events:?}");
        assert!(s.report().dropped["e"].contains("nobody else can evaluate it"), "{}", s.report());
    }

    #[test]
    fn the_report_says_whether_every_cost_was_shown_true() {
        let honest = |_: &str, _: &Work, c: Vec<f64>| c;
        let (mut s, ready) = with_evaluators(&["e"], true, 0.05);
        let job = s.submit(400, Some("d".into()), Vec::new(), 0);
        drive(&mut s, ready, job, honest);
        assert!(s.report().remote_programs() > 0);
        let why = s.report().exactness().unwrap_err();
        assert!(why.contains("check share 0.05") && why.contains("raises the costs"), "{why}");

        let (mut s, ready) = with_evaluators(&["e"], false, CHECK_SHARE);
        let job = s.submit(40, Some("d".into()), Vec::new(), 0);
        drive(&mut s, ready, job, honest);
        let why = s.report().exactness().unwrap_err();
        assert!(why.contains("could not be checked"), "{why}");

        let (mut s, ready) = with_evaluators(&["e", "f"], false, CHECK_SHARE);
        let job = s.submit(40, Some("d".into()), Vec::new(), 0);
        drive(&mut s, ready, job, honest);
        assert!(s.report().exactness().unwrap().contains("agreed bit for bit"));
        assert!(schedule(true).report().exactness().unwrap().contains("on this host"));
    }

    #[test]
    fn an_evaluator_that_refused_a_batch_checks_none_of_it_and_the_batch_still_ends() {
        let (mut s, ready) = with_evaluators(&["e", "f"], false, 0.5);
        let job = s.submit(40, Some("d".into()), Vec::new(), 3);
        let mut now = ready;
        for _ in 0..200 {
            if s.status(job) != Status::Pending {
                break;
            }
            for a in s.assign(now) {
                assert!(a.evaluator == "e" || matches!(a.work, Work::Piece(_)), "f got a check: {a:?}");
                let answer =
                    if a.evaluator == "f" { Answer::Refused } else { Answer::Costs(truth(&a.work), 0) };
                s.answer(&a.evaluator, a.slot, job, a.work, answer, now);
            }
            now += Duration::from_millis(10);
        }
        assert_eq!(s.status(job), Status::Done((0..40).map(|i| i as f64).collect()));
        assert!(s.report().unchecked > 0, "{}", s.report());
    }

    #[test]
    fn the_checked_share_is_drawn_anew_by_every_schedule() {
        let drawn = |s: &mut Schedule| {
            let ready = Instant::now() + READY_AFTER_DISCOVERY;
            let job = s.submit(4000, Some("d".into()), Vec::new(), 0);
            let mut now = ready;
            let mut checked = std::collections::BTreeSet::new();
            while !matches!(s.status(job), Status::Done(_)) {
                now += Duration::from_millis(10);
                for a in s.assign(now) {
                    let c = truth(&a.work);
                    s.answer("e", a.slot, job, a.work, Answer::Costs(c, 0), now);
                }
                if let Some(w) = s.take_local(job, 1) {
                    if let Work::Check(_, i) = &w {
                        checked.extend(i.iter().copied().filter(|&i| i >= PROBE_PROGRAMS));
                    }
                    let c = truth(&w);
                    s.local_done(job, w, &c, Duration::from_millis(100));
                }
            }
            let remote = s.report().remote["e"].programs as usize - PROBE_PROGRAMS;
            (checked, remote)
        };
        let mut one = Schedule::new(settings(true, 0.25));
        let mut two = Schedule::new(settings(true, 0.25));
        for s in [&mut one, &mut two] {
            s.discovered(&["e".into()]);
            s.add("e", Instant::now());
        }
        let (a, remote_a) = drawn(&mut one);
        let (b, _) = drawn(&mut two);
        let share = a.len() as f64 / remote_a as f64;
        assert!(remote_a > 1000 && (0.2..0.3).contains(&share), "{} of {remote_a}", a.len());
        assert_ne!(a, b, "two schedules checked the same programs");
    }

    #[test]
    fn rates_are_smoothed() {
        let mut r = MeasuredRate::default();
        r.observe(10, Duration::from_secs(1));
        assert_eq!(r.0, Some(10.0));
        r.observe(20, Duration::from_secs(1));
        assert_eq!(r.0, Some(RATE_MEMORY * 10.0 + (1.0 - RATE_MEMORY) * 20.0));
    }
}
