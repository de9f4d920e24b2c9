//! Statistics: per-generation records, summaries over runs, and the Mann-Whitney
//! U test the experiment tables use to compare conditions.

use serde::{Deserialize, Serialize};

/// Serde for a number that may not be finite (a cost from a faulty or hostile
/// evaluator, a rate over no time). JSON has no NaN or infinity, and
/// serde_json writes them as `null`, which does not read back as a number: a
/// file holding one could not be resumed from. Finite values are written as
/// numbers, as before; NaN, infinity and -infinity as the strings "NaN",
/// "inf" and "-inf"; all of these read back, and `null` reads as NaN (what
/// such files held before).
pub mod any_f64 {
    use serde::{de, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            v if v.is_finite() => s.serialize_f64(v),
            v if v.is_nan() => s.serialize_str("NaN"),
            v if v > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        struct Any;
        impl de::Visitor<'_> for Any {
            type Value = f64;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, \"NaN\", \"inf\", \"-inf\" or null")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
                Ok(v)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
                match v {
                    "NaN" => Ok(f64::NAN),
                    "inf" => Ok(f64::INFINITY),
                    "-inf" => Ok(f64::NEG_INFINITY),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_unit<E: de::Error>(self) -> Result<f64, E> {
                Ok(f64::NAN)
            }
            fn visit_none<E: de::Error>(self) -> Result<f64, E> {
                Ok(f64::NAN)
            }
        }
        d.deserialize_any(Any)
    }

    /// A program's text with its cost, as checkpoints hold the best and the finalists.
    #[derive(serde::Serialize, serde::Deserialize)]
    struct Costed(String, #[serde(with = "super::any_f64")] f64);

    /// [`any_f64`](self) for `Vec<(String, f64)>`.
    pub mod costed {
        use super::Costed;
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        pub fn serialize<S: Serializer>(v: &[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
            v.iter().map(|(p, c)| Costed(p.clone(), *c)).collect::<Vec<_>>().serialize(s)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<(String, f64)>, D::Error> {
            Ok(Vec::<Costed>::deserialize(d)?.into_iter().map(|Costed(p, c)| (p, c)).collect())
        }
    }

    /// [`any_f64`](self) for `Option<(String, f64)>`.
    pub mod costed_option {
        use super::Costed;
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        pub fn serialize<S: Serializer>(v: &Option<(String, f64)>, s: S) -> Result<S::Ok, S::Error> {
            v.as_ref().map(|(p, c)| Costed(p.clone(), *c)).serialize(s)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<(String, f64)>, D::Error> {
            Ok(Option::<Costed>::deserialize(d)?.map(|Costed(p, c)| (p, c)))
        }
    }
}

/// One generation of one run (a line of stats.jsonl / a row of stats.csv).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    pub generation: u32,
    #[serde(with = "any_f64")]
    pub best: f64,
    #[serde(with = "any_f64")]
    pub mean: f64,
    #[serde(with = "any_f64")]
    pub median: f64,
    #[serde(with = "any_f64")]
    pub worst: f64,
    pub best_size: usize,
    pub best_depth: usize,
    #[serde(with = "any_f64")]
    pub mean_size: f64,
    /// Distinct programs / population size.
    #[serde(with = "any_f64")]
    pub diversity: f64,
    /// Individuals whose cost came from an equal program of the same
    /// generation instead of an evaluation of their own (absent before: 0).
    #[serde(default)]
    pub cache_hits: u64,
    /// Evaluations (distinct programs) per second of the generation.
    #[serde(with = "any_f64")]
    pub evaluations_per_second: f64,
    #[serde(with = "any_f64")]
    pub module_ticks_per_second: f64,
    #[serde(with = "any_f64")]
    pub seconds: f64,
}

impl GenerationStats {
    pub const CSV_HEADER: &'static str = "generation,best,mean,median,worst,best_size,best_depth,mean_size,diversity,cache_hits,evaluations_per_second,module_ticks_per_second,seconds";

    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{:.1},{:.0},{:.4}",
            self.generation,
            self.best,
            self.mean,
            self.median,
            self.worst,
            self.best_size,
            self.best_depth,
            self.mean_size,
            self.diversity,
            self.cache_hits,
            self.evaluations_per_second,
            self.module_ticks_per_second,
            self.seconds
        )
    }
}

/// Median of a non-empty slice (NaN-free by construction of costs).
pub fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Mean and sample standard deviation.
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// Half-width of the 95% confidence interval of the mean (normal approximation).
pub fn ci95(xs: &[f64]) -> f64 {
    let (_, sd) = mean_sd(xs);
    1.96 * sd / (xs.len().max(1) as f64).sqrt()
}

/// Result of a two-sided Mann-Whitney U test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MannWhitney {
    /// U of the first sample.
    pub u: f64,
    /// Normal approximation with tie correction.
    pub z: f64,
    pub p: f64,
}

/// Two-sided Mann-Whitney U test of `a` against `b` (normal approximation, ties corrected).
pub fn mann_whitney(a: &[f64], b: &[f64]) -> MannWhitney {
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let mut all: Vec<(f64, usize)> = a.iter().map(|&x| (x, 0)).chain(b.iter().map(|&x| (x, 1))).collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    let n = all.len();
    let mut ranks = vec![0.0; n];
    let mut tie_term = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for r in ranks.iter_mut().take(j + 1).skip(i) {
            *r = rank;
        }
        let t = (j - i + 1) as f64;
        tie_term += t * t * t - t;
        i = j + 1;
    }
    let r1: f64 = all.iter().zip(&ranks).filter(|(x, _)| x.1 == 0).map(|(_, r)| r).sum();
    let u = r1 - n1 * (n1 + 1.0) / 2.0;
    let nn = n1 + n2;
    let sigma = (n1 * n2 / 12.0 * ((nn + 1.0) - tie_term / (nn * (nn - 1.0)))).sqrt();
    if sigma == 0.0 || !sigma.is_finite() {
        return MannWhitney { u, z: 0.0, p: 1.0 };
    }
    let z = (u - n1 * n2 / 2.0) / sigma;
    MannWhitney { u, z, p: (2.0 * (1.0 - normal_cdf(z.abs()))).clamp(0.0, 1.0) }
}

/// Standard normal CDF via erfc (Numerical Recipes' erfcc, |error| < 1.2e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_that_are_not_finite_read_back() {
        let mut s = GenerationStats {
            generation: 3,
            best: f64::NEG_INFINITY,
            mean: f64::NAN,
            median: f64::INFINITY,
            worst: 7.25,
            best_size: 4,
            best_depth: 2,
            mean_size: 5.5,
            diversity: 1.0,
            cache_hits: 2,
            evaluations_per_second: 0.1 + 0.2,
            module_ticks_per_second: 1e300,
            seconds: -0.0,
        };
        let text = serde_json::to_string(&s).unwrap();
        assert!(
            text.contains("\"best\":\"-inf\"") && text.contains("\"mean\":\"NaN\"") && !text.contains("null"),
            "{text}"
        );
        // Finite values are plain numbers, as before.
        assert!(
            text.contains("\"worst\":7.25")
                && text.contains("\"evaluations_per_second\":0.30000000000000004"),
            "{text}"
        );
        let back: GenerationStats = serde_json::from_str(&text).unwrap();
        assert!(back.mean.is_nan());
        s.mean = 0.0;
        let back = GenerationStats { mean: 0.0, ..back };
        assert_eq!(serde_json::to_string(&back).unwrap(), serde_json::to_string(&s).unwrap());
        assert_eq!(back.seconds.to_bits(), (-0.0f64).to_bits());
        // What a NaN was written as before this fix: null, now read as NaN.
        let old = text.replace("\"NaN\"", "null");
        assert!(serde_json::from_str::<GenerationStats>(&old).unwrap().mean.is_nan());
        assert!(serde_json::from_str::<GenerationStats>(&text.replace("\"-inf\"", "\"minus\"")).is_err());
    }

    #[test]
    fn medians_and_spread() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        let (m, sd) = mean_sd(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m, 5.0);
        assert!((sd - 2.138).abs() < 1e-3);
    }

    #[test]
    fn normal_cdf_matches_tables() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.96) - 0.975).abs() < 1e-4);
        assert!((normal_cdf(-1.0) - 0.158_655).abs() < 1e-5);
    }

    #[test]
    fn mann_whitney_separates_and_does_not_overreach() {
        // By hand: 6 pairs with a > b plus 4 ties at 1/2 give U = 8; four tied pairs
        // give sigma = sqrt(64/12 * (17 - 24/240)) = 9.494, z = -2.528, p = 0.0115.
        let a: Vec<f64> = (1..=8).map(f64::from).collect();
        let b: Vec<f64> = (5..=12).map(f64::from).collect();
        let r = mann_whitney(&a, &b);
        assert_eq!(r.u, 8.0);
        assert!((r.z + 2.528).abs() < 1e-3 && (r.p - 0.0115).abs() < 1e-4, "{r:?}");
        let same = mann_whitney(&a, &a);
        assert!((same.p - 1.0).abs() < 1e-9);
    }
}

/// Two-sided Fisher's exact test of the 2x2 table [[a, b], [c, d]] (rows:
/// two conditions; columns: with and without the property): the probability,
/// with the margins fixed, of a table no more likely than the one seen.
pub fn fisher_exact(a: usize, b: usize, c: usize, d: usize) -> f64 {
    let ln_factorial = |n: usize| (1..=n).map(|k| (k as f64).ln()).sum::<f64>();
    let (row1, col1, n) = (a + b, a + c, a + b + c + d);
    let row2 = n - row1;
    // The probability of the table whose top-left cell is x (hypergeometric).
    let ln_p = |x: usize| {
        ln_factorial(row1) + ln_factorial(row2) + ln_factorial(col1) + ln_factorial(n - col1)
            - ln_factorial(n)
            - ln_factorial(x)
            - ln_factorial(row1 - x)
            - ln_factorial(col1 - x)
            - ln_factorial(row2 + x - col1)
    };
    let lo = col1.saturating_sub(row2);
    let hi = row1.min(col1);
    let seen = ln_p(a);
    // Tables as likely as the one seen count, up to rounding.
    let p: f64 = (lo..=hi).map(ln_p).filter(|&l| l <= seen + 1e-7).map(f64::exp).sum();
    p.clamp(0.0, 1.0)
}

#[cfg(test)]
mod fisher_tests {
    use super::fisher_exact;

    #[test]
    fn fisher_matches_known_values() {
        // R: fisher.test(matrix(c(3, 1, 1, 3), 2))$p.value = 0.4857143
        assert!((fisher_exact(3, 1, 1, 3) - 0.485_714_3).abs() < 1e-6);
        // R: fisher.test(matrix(c(10, 0, 0, 10), 2))$p.value = 1.082509e-05
        assert!((fisher_exact(10, 0, 0, 10) - 1.082_509e-5).abs() < 1e-9);
        // R: fisher.test(matrix(c(7, 3, 2, 8), 2))$p.value = 0.06978
        assert!((fisher_exact(7, 3, 2, 8) - 0.069_779).abs() < 1e-5);
        assert_eq!(fisher_exact(0, 5, 0, 5), 1.0);
        assert_eq!(fisher_exact(0, 0, 0, 0), 1.0);
    }
}
