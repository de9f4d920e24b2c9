//! Claims an experiment file makes about its conditions, and whether the runs
//! bear them out: each claim names two conditions, a measure of their winners
//! and a direction, and is decided by a two-sided test at the claim's level.
//!
//! ```yaml
//! claims:
//!   - better: with Move          # its winners cost less on validation than
//!     than: hardware only        # ... these (Mann-Whitney U, p < alpha)
//!   - not_worse: without HasNeighbor
//!     than: with HasNeighbor     # holds unless significantly worse
//!   - better: with Move
//!     than: hardware only
//!     on: moving                 # more winners move a module (Fisher's exact test)
//!   - none: hardware only        # no winner of it moves a module
//!     on: moving
//!   - some: without ShouldPass   # at least one of its winners is perfect
//!     on: perfect
//! ```
//!
//! Measures ([`Measure`]): `validation` (the winners' validation costs, lower
//! is better, Mann-Whitney U), `perfect` (winners with validation cost 0) and
//! `moving` (winners that move some module at least one cell net in a
//! validation trial), both counts, more is better, Fisher's exact test.

use crate::stats::{fisher_exact, mann_whitney, median};
use serde::{Deserialize, Serialize};

/// What a claim compares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// The winners' costs on the common validation trials (lower is better).
    #[default]
    Validation,
    /// How many winners cost 0 on every validation trial (more is better).
    Perfect,
    /// How many winners move some module at least one cell net in a validation trial (more is better).
    Moving,
}

impl Measure {
    fn property(self) -> &'static str {
        match self {
            Measure::Validation => "measured",
            Measure::Perfect => "perfect (validation cost 0)",
            Measure::Moving => "moving a module at least one cell net",
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Measure::Validation => "validation cost, Mann-Whitney U",
            Measure::Perfect => "perfect winners, Fisher's exact test",
            Measure::Moving => "winners that move a module, Fisher's exact test",
        }
    }
}

/// One claim of an experiment file: `better` (or `not_worse`) `than`, `on` a measure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// The condition claimed better: it must be significantly better.
    #[serde(default)]
    pub better: Option<String>,
    /// The condition claimed not worse: it must not be significantly worse.
    #[serde(default)]
    pub not_worse: Option<String>,
    /// A condition of which at least one winner has the property `on` names (`perfect`, `moving`).
    #[serde(default)]
    pub some: Option<String>,
    /// A condition of which no winner has the property `on` names.
    #[serde(default)]
    pub none: Option<String>,
    /// The condition `better` and `not_worse` are compared with.
    #[serde(default)]
    pub than: Option<String>,
    #[serde(default)]
    pub on: Measure,
    /// Significance level of the two-sided test.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// What the paper says, quoted beside the result.
    #[serde(default)]
    pub says: String,
}

fn default_alpha() -> f64 {
    0.05
}

impl Claim {
    /// The condition the claim is about.
    pub fn subject(&self) -> &str {
        [&self.better, &self.not_worse, &self.some, &self.none]
            .into_iter()
            .find_map(|c| c.as_deref())
            .unwrap_or("")
    }

    /// The condition it is compared with (`better` and `not_worse` only).
    pub fn other(&self) -> Option<&str> {
        self.than.as_deref()
    }

    /// Whether the claim is that the subject is better (else that it is not worse).
    pub fn strict(&self) -> bool {
        self.better.is_some()
    }

    /// Checks the claim's own form; condition names are checked by the experiment.
    pub fn check(&self) -> Result<(), String> {
        let kinds =
            [&self.better, &self.not_worse, &self.some, &self.none].iter().filter(|c| c.is_some()).count();
        if kinds != 1 {
            return Err(format!(
                "a claim names exactly one of `better`, `not_worse` (both with `than`), `some` and `none`; this one names {kinds}"
            ));
        }
        let compares = self.better.is_some() || self.not_worse.is_some();
        if compares != self.than.is_some() {
            return Err(format!(
                "claim about \"{}\": `than` goes with `better` and `not_worse`, and only with them",
                self.subject()
            ));
        }
        if !compares && self.on == Measure::Validation {
            return Err(format!(
                "claim about \"{}\": `some` and `none` count winners, so `on` is `perfect` or `moving`",
                self.subject()
            ));
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(format!("claim alpha must be between 0 and 1 (exclusive), got {}", self.alpha));
        }
        if Some(self.subject()) == self.other() {
            return Err(format!("claim compares condition \"{}\" with itself", self.subject()));
        }
        Ok(())
    }

    /// The claim as a sentence.
    pub fn text(&self) -> String {
        match (&self.some, &self.none, self.other()) {
            (Some(c), _, _) => format!("some winners of {c} are {}", self.on.property()),
            (_, Some(c), _) => format!("no winner of {c} is {}", self.on.property()),
            (_, _, other) => {
                let how = if self.strict() { "better than" } else { "not worse than" };
                format!("{} {how} {} ({})", self.subject(), other.unwrap_or(""), self.on.describe())
            }
        }
    }
}

/// What a condition's winners measured, for its claims.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WinnerMeasures {
    pub validations: Vec<f64>,
    /// Per winner: whether it moved a module at least one cell net.
    pub moving: Vec<bool>,
}

impl WinnerMeasures {
    pub fn perfect(&self) -> usize {
        self.validations.iter().filter(|&&v| v == 0.0).count()
    }

    pub fn moving(&self) -> usize {
        self.moving.iter().filter(|&&m| m).count()
    }
}

/// A claim decided on the runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    pub claim: String,
    pub subject: String,
    pub than: String,
    pub on: Measure,
    /// The subject's and the other's figure: median validation cost, or the count.
    #[serde(with = "crate::stats::any_f64")]
    pub subject_value: f64,
    #[serde(with = "crate::stats::any_f64")]
    pub than_value: f64,
    pub runs: [usize; 2],
    #[serde(with = "crate::stats::any_f64")]
    pub p: f64,
    /// Whether the subject did better than the other (before the test).
    pub subject_ahead: bool,
    pub holds: bool,
    pub says: String,
}

impl Verdict {
    /// What was measured: the medians or the counts of both conditions.
    pub fn figures(&self) -> String {
        if self.than.is_empty() {
            return format!("{} of {} winners", self.subject_value, self.runs[0]);
        }
        match self.on {
            Measure::Validation => format!(
                "median {:.3} against {:.3} over {} and {} winners",
                self.subject_value, self.than_value, self.runs[0], self.runs[1]
            ),
            _ => format!(
                "{} of {} against {} of {}",
                self.subject_value, self.runs[0], self.than_value, self.runs[1]
            ),
        }
    }

    pub fn verdict(&self) -> &'static str {
        if self.holds {
            "holds"
        } else {
            "does not hold"
        }
    }

    /// One line, as `telecube experiment` ends: `claim: A better than B (...): ...; p = 0.0003, holds`.
    pub fn line(&self) -> String {
        let (figures, verdict) = (self.figures(), self.verdict());
        if self.p.is_nan() {
            return format!("claim: {}: {figures}, {verdict}", self.claim);
        }
        format!("claim: {}: {figures}; p = {:.4}, {verdict}", self.claim, self.p)
    }
}

/// Decides a `some` or `none` claim on its condition's measures: the count is the evidence.
pub fn decide_count(claim: &Claim, subject: &WinnerMeasures) -> Verdict {
    let count = match claim.on {
        Measure::Moving => subject.moving(),
        _ => subject.perfect(),
    };
    let holds = if claim.some.is_some() { count > 0 } else { count == 0 };
    Verdict {
        claim: claim.text(),
        subject: claim.subject().to_string(),
        than: String::new(),
        on: claim.on,
        subject_value: count as f64,
        than_value: f64::NAN,
        runs: [subject.validations.len(), 0],
        p: f64::NAN,
        subject_ahead: count > 0,
        holds,
        says: claim.says.clone(),
    }
}

/// Decides `claim` on the measures of its two conditions (`than`: None for `some` and `none`).
pub fn decide(claim: &Claim, subject: &WinnerMeasures, than: Option<&WinnerMeasures>) -> Verdict {
    let Some(than) = than.filter(|_| claim.other().is_some()) else { return decide_count(claim, subject) };
    let (subject_value, than_value, p, ahead, behind) = match claim.on {
        Measure::Validation => {
            let t = mann_whitney(&subject.validations, &than.validations);
            // z < 0: the subject's costs rank lower (better).
            (median(&subject.validations), median(&than.validations), t.p, t.z < 0.0, t.z > 0.0)
        }
        Measure::Perfect | Measure::Moving => {
            let (a, b) = match claim.on {
                Measure::Perfect => (subject.perfect(), than.perfect()),
                _ => (subject.moving(), than.moving()),
            };
            let (n, m) = (subject.validations.len(), than.validations.len());
            let p = fisher_exact(a, n - a.min(n), b, m - b.min(m));
            // Compare shares, as the runs per condition may differ.
            let (sa, sb) = (a as f64 / n.max(1) as f64, b as f64 / m.max(1) as f64);
            (a as f64, b as f64, p, sa > sb, sa < sb)
        }
    };
    let significant = p < claim.alpha;
    let holds = if claim.strict() { significant && ahead } else { !(significant && behind) };
    Verdict {
        claim: claim.text(),
        subject: claim.subject().to_string(),
        than: claim.other().unwrap_or("").to_string(),
        on: claim.on,
        subject_value,
        than_value,
        runs: [subject.validations.len(), than.validations.len()],
        p,
        subject_ahead: ahead,
        holds,
        says: claim.says.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(yaml: &str) -> Claim {
        let c: Claim = serde_yaml_ng::from_str(yaml).unwrap();
        c.check().unwrap();
        c
    }

    fn costs(v: &[f64]) -> WinnerMeasures {
        WinnerMeasures { validations: v.to_vec(), moving: v.iter().map(|&x| x < 5.0).collect() }
    }

    #[test]
    fn a_better_claim_needs_significance_in_its_direction() {
        let low = costs(&[1.0, 2.0, 3.0, 1.5, 2.5, 0.5, 1.2, 2.2, 0.8, 1.1]);
        let high = costs(&[10.0, 12.0, 11.0, 9.0, 13.0, 10.5, 9.5, 12.5, 11.5, 10.2]);
        let c = claim("better: a\nthan: b\n");
        let v = decide(&c, &low, Some(&high));
        assert!(v.holds && v.p < 0.001, "{v:?}");
        assert!(v.line().contains("holds"), "{}", v.line());
        // The other way round it is just as significant, but in the wrong direction.
        let v = decide(&c, &high, Some(&low));
        assert!(!v.holds && v.p < 0.001, "{v:?}");
        assert!(v.line().ends_with("does not hold"));
        // Equal samples: not significant, so `better` fails and `not_worse` holds.
        assert!(!decide(&c, &low, Some(&low)).holds);
        assert!(decide(&claim("not_worse: a\nthan: b\n"), &low, Some(&low)).holds);
        assert!(!decide(&claim("not_worse: a\nthan: b\n"), &high, Some(&low)).holds);
    }

    #[test]
    fn counts_are_compared_by_their_shares() {
        let none = WinnerMeasures { validations: vec![3.0; 12], moving: vec![false; 12] };
        let all = WinnerMeasures { validations: vec![0.0; 12], moving: vec![true; 12] };
        for on in ["moving", "perfect"] {
            let c = claim(&format!("better: a\nthan: b\non: {on}\n"));
            let v = decide(&c, &all, Some(&none));
            assert!(v.holds && v.p < 0.001, "{on}: {v:?}");
            assert_eq!((v.subject_value, v.than_value), (12.0, 0.0));
            assert!(!decide(&c, &none, Some(&all)).holds);
        }
    }

    #[test]
    fn some_and_none_count_winners() {
        let two = WinnerMeasures { validations: vec![0.0, 1.0, 0.0], moving: vec![false, false, false] };
        let v = decide(&claim("some: a\non: perfect\n"), &two, None);
        assert!(v.holds, "{v:?}");
        assert_eq!(
            v.line(),
            "claim: some winners of a are perfect (validation cost 0): 2 of 3 winners, holds"
        );
        assert!(decide(&claim("none: a\non: moving\n"), &two, None).holds);
        assert!(!decide(&claim("none: a\non: perfect\n"), &two, None).holds);
        assert!(!decide(&claim("some: a\non: moving\n"), &two, None).holds);
    }

    #[test]
    fn malformed_claims_are_refused() {
        for (yaml, says) in [
            ("than: b\n", "exactly one"),
            ("better: a\n", "`than` goes with"),
            ("some: a\nthan: b\non: perfect\n", "`than` goes with"),
            ("none: a\n", "count winners"),
            ("better: a\nnot_worse: a\nthan: b\n", "exactly one"),
            ("better: b\nthan: b\n", "itself"),
            ("better: a\nthan: b\nalpha: 1.5\n", "alpha"),
        ] {
            let c: Claim = serde_yaml_ng::from_str(yaml).unwrap();
            assert!(c.check().unwrap_err().contains(says), "{yaml}");
        }
        assert!(serde_yaml_ng::from_str::<Claim>("better: a\nthan: b\non: speed\n").is_err());
    }
}
