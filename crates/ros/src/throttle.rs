//! What a node says or sends at most so often: [`Throttle`] for lines (a flood
//! of bad input is one line a second), [`RateLimit`] for what observers watch.

/// At most one line a second of one kind: a flood of bad samples is one line
/// a second, with how many went unsaid.
#[derive(Default)]
pub struct Throttle {
    said_at: Option<std::time::Instant>,
    unsaid: u64,
}

impl Throttle {
    /// `Some(suffix)` when a line may be said now (the suffix counts those
    /// not said since the last), `None` when it is to be counted only.
    pub fn may_say(&mut self) -> Option<String> {
        if self.said_at.is_some_and(|t| t.elapsed() < std::time::Duration::from_secs(1)) {
            self.unsaid += 1;
            return None;
        }
        self.said_at = Some(std::time::Instant::now());
        Some(match std::mem::take(&mut self.unsaid) {
            0 => String::new(),
            n => format!(" ({n} more since the last report)"),
        })
    }
}

/// At most `rate` events a second on average, for what observers watch (world
/// and module states): a token bucket holding two, so a tick that comes a
/// little early at a steady tick rate near `rate` is not skipped. A rate of 0
/// lets everything through.
pub struct RateLimit {
    per_second: f64,
    tokens: f64,
    last: Option<std::time::Instant>,
}

impl RateLimit {
    const BURST: f64 = 2.0;

    pub fn new(per_second: f64) -> RateLimit {
        RateLimit { per_second, tokens: RateLimit::BURST, last: None }
    }

    /// Whether an event may happen now (and, if so, it is counted).
    pub fn due(&mut self) -> bool {
        self.due_at(std::time::Instant::now())
    }

    fn due_at(&mut self, now: std::time::Instant) -> bool {
        if self.per_second <= 0.0 {
            return true;
        }
        if let Some(last) = self.last {
            let refill = now.saturating_duration_since(last).as_secs_f64() * self.per_second;
            self.tokens = (self.tokens + refill).min(RateLimit::BURST);
        }
        self.last = Some(now);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rate_lets_through_its_rate_on_average_and_a_steady_stream_near_it_whole() {
        let start = std::time::Instant::now();
        let at = |s: f64| start + std::time::Duration::from_secs_f64(s);
        // 100 events a second through a rate of 10: 10 a second, and the first two at once.
        let mut r = RateLimit::new(10.0);
        let passed = (0..1000).filter(|&i| r.due_at(at(i as f64 * 0.01))).count();
        assert!((100..=103).contains(&passed), "{passed} of 1000 in 10 s at 10/s");
        // A steady 30 a second, each early or late by up to 20%, through a rate of 30: all of them.
        let mut r = RateLimit::new(30.0);
        let jitter = [0.0, 0.2, -0.2, 0.1, -0.1];
        assert!((0..300).all(|i| r.due_at(at((i as f64 + jitter[i % 5]) / 30.0))));
        let mut every = RateLimit::new(0.0);
        assert!((0..10).all(|_| every.due_at(start)), "0: every event");
    }
}
