//! [`EpisodeSummary`]: the line the world node prints at the end of every
//! episode, defined once, and the `"episode"` record of its `report_file`
//! (the same fields, as JSON), which scripts read. The tests read the line
//! back with [`str::parse`] (tests/dds/common.rs `summaries`).
//!
//! ```text
//! trial 1 (seed 1): cost 107.719 after 150 ticks; 0 missed decisions, 0 gradient mismatches, 0 neighbour messages; 2508.9 ticks/s after tick 0
//! ```

use std::fmt;
use std::str::FromStr;

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EpisodeSummary {
    /// The task's trial the episode laid out, and the evaluation seed.
    pub trial: u32,
    pub seed: u64,
    /// The task's cost at the end (printed to 3 decimals).
    pub cost: f64,
    pub ticks: u32,
    /// Decisions that missed their deadline, over all modules and ticks.
    pub missed: u64,
    /// Module-computed gradient levels that differed from the world's.
    pub mismatches: u64,
    /// Neighbour messages of accepted decisions.
    pub messages: u64,
    /// Lockstep rate, leaving out tick 0 (discovery and start-up; printed to 1 decimal).
    pub ticks_per_second: f64,
}

impl fmt::Display for EpisodeSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "trial {} (seed {}): cost {:.3} after {} ticks; {} missed decisions, {} gradient mismatches, {} neighbour messages; {:.1} ticks/s after tick 0",
            self.trial,
            self.seed,
            self.cost,
            self.ticks,
            self.missed,
            self.mismatches,
            self.messages,
            self.ticks_per_second
        )
    }
}

/// A line that is not an episode summary.
#[derive(Debug, Clone, PartialEq)]
pub struct NotASummary(String);

impl fmt::Display for NotASummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "not an episode summary: {:?}", self.0)
    }
}

impl std::error::Error for NotASummary {}

impl FromStr for EpisodeSummary {
    type Err = NotASummary;

    fn from_str(line: &str) -> Result<EpisodeSummary, NotASummary> {
        let bad = || NotASummary(line.to_string());
        // Every number of the line, in order; the words between them must be the summary's.
        let words: Vec<&str> = line.split([' ', '(', ')', ':', ';', ',']).filter(|w| !w.is_empty()).collect();
        let expected = [
            "trial",
            "#",
            "seed",
            "#",
            "cost",
            "#",
            "after",
            "#",
            "ticks",
            "#",
            "missed",
            "decisions",
            "#",
            "gradient",
            "mismatches",
            "#",
            "neighbour",
            "messages",
            "#",
            "ticks/s",
            "after",
            "tick",
            "0",
        ];
        if words.len() != expected.len() {
            return Err(bad());
        }
        let mut numbers = Vec::new();
        for (w, e) in words.iter().zip(expected) {
            match e {
                "#" => numbers.push(*w),
                _ if *w == e => {}
                _ => return Err(bad()),
            }
        }
        let int = |i: usize| numbers[i].parse::<u64>().map_err(|_| bad());
        let num = |i: usize| numbers[i].parse::<f64>().map_err(|_| bad());
        Ok(EpisodeSummary {
            trial: u32::try_from(int(0)?).map_err(|_| bad())?,
            seed: int(1)?,
            cost: num(2)?,
            ticks: u32::try_from(int(3)?).map_err(|_| bad())?,
            missed: int(4)?,
            mismatches: int(5)?,
            messages: int(6)?,
            ticks_per_second: num(7)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summaries_print_and_parse_back() {
        let s = EpisodeSummary {
            trial: 1,
            seed: 9,
            cost: 63.361,
            ticks: 150,
            missed: 2,
            mismatches: 0,
            messages: 17,
            ticks_per_second: 2629.4,
        };
        let line = s.to_string();
        assert_eq!(
            line,
            "trial 1 (seed 9): cost 63.361 after 150 ticks; 2 missed decisions, 0 gradient mismatches, 17 neighbour messages; 2629.4 ticks/s after tick 0"
        );
        assert_eq!(line.parse::<EpisodeSummary>().unwrap(), s);
        let nan = EpisodeSummary { cost: f64::NAN, ..s.clone() }.to_string();
        assert!(nan.parse::<EpisodeSummary>().unwrap().cost.is_nan(), "{nan}");
        assert!("lattice_world: task tunnel (9 modules)".parse::<EpisodeSummary>().is_err());
        assert!(line.replace("missed", "lost").parse::<EpisodeSummary>().is_err());
        assert!(line.replace("150", "-1").parse::<EpisodeSummary>().is_err());
    }
}
