//! [`Stamp`]: which tick of which episode a sample, a view or an answer belongs to.

/// Episode and tick. Episode numbers are the world node's (they start anew for
/// every run of it); ticks count from 0 within an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Stamp {
    pub episode: u32,
    pub tick: u64,
}

impl Stamp {
    pub fn new(episode: u32, tick: u64) -> Stamp {
        Stamp { episode, tick }
    }

    /// The tick before this one in the same episode, if any.
    pub fn previous(self) -> Option<Stamp> {
        self.tick.checked_sub(1).map(|tick| Stamp { tick, ..self })
    }

    /// Whether `self` directly follows `before` in the same episode.
    pub fn follows(self, before: Stamp) -> bool {
        self.episode == before.episode && before.tick.checked_add(1) == Some(self.tick)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_order_and_follow() {
        let a = Stamp::new(3, 7);
        assert_eq!(a.previous(), Some(Stamp::new(3, 6)));
        assert_eq!(Stamp::new(3, 0).previous(), None);
        assert!(Stamp::new(3, 8).follows(a) && !Stamp::new(4, 8).follows(a) && !a.follows(a));
        assert!(Stamp::new(3, 9) > a && Stamp::new(4, 0) > a);
    }
}
