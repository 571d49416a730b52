//! Summaries over seeds: mean and spread of one score, and paired differences between two
//! variants run on the same twins with their 95% confidence interval (Student's t).

use serde::Serialize;

/// Mean and sample standard deviation of one score over seeds.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
}

impl Spread {
    pub fn of(v: &[f64]) -> Spread {
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        Spread { mean, std: var.sqrt() }
    }

    pub fn percent(&self) -> String {
        format!("{:.1} ± {:.1}%", 100.0 * self.mean, 100.0 * self.std)
    }
}

/// The mean of per-seed differences `a - b` and its 95% confidence interval: the paired test
/// that one variant beats another on the same twins, free of the spread between twins.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PairedDifference {
    pub mean: f64,
    /// The 95% interval of the mean (`mean ± t(0.975, n - 1) s / sqrt(n)`); both ends equal the
    /// mean with a single seed, where nothing can be said of the spread.
    pub low: f64,
    pub high: f64,
    /// Seeds paired.
    pub n: usize,
}

impl PairedDifference {
    /// Pairs `a[i]` with `b[i]` (the same seed); `None` when the lengths differ or are zero.
    pub fn of(a: &[f64], b: &[f64]) -> Option<PairedDifference> {
        if a.len() != b.len() || a.is_empty() {
            return None;
        }
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        let s = Spread::of(&d);
        let half = if d.len() > 1 {
            t_975(d.len() - 1) * s.std / (d.len() as f64).sqrt()
        } else {
            0.0
        };
        Some(PairedDifference {
            mean: s.mean,
            low: s.mean - half,
            high: s.mean + half,
            n: d.len(),
        })
    }

    /// `+1.2 [+0.3, +2.1]` points (scores are shares, printed as percentage points).
    pub fn points(&self) -> String {
        format!(
            "{:+.1} [{:+.1}, {:+.1}]",
            100.0 * self.mean,
            100.0 * self.low,
            100.0 * self.high
        )
    }
}

/// The 97.5% quantile of Student's t with `df` degrees of freedom (two-sided 95%), from the
/// standard table; above 30 degrees of freedom the normal quantile's 1.96 is within 2%.
pub fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => TABLE[df - 1],
        _ => 1.96,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paired_difference_sees_a_shift_the_spread_between_seeds_hides() {
        // Scores spread over 20 points between seeds, one variant 2 points above on each.
        let b = [0.60, 0.70, 0.80, 0.65, 0.75, 0.72, 0.68, 0.78, 0.62, 0.74];
        let a: Vec<f64> = b
            .iter()
            .enumerate()
            .map(|(i, x)| x + 0.02 + 0.002 * (i % 3) as f64)
            .collect();
        let d = PairedDifference::of(&a, &b).unwrap();
        assert!((d.mean - 0.022).abs() < 1e-3, "{d:?}");
        assert!(d.low > 0.0 && d.high < 0.03, "{d:?}");
        assert_eq!(d.n, 10);
        // Unpaired, the spreads overlap: the shift is well below either standard deviation.
        assert!(Spread::of(&b).std > 2.5 * d.mean, "{:?} vs {d:?}", Spread::of(&b));
        assert_eq!(PairedDifference::of(&a, &b[..3]), None);
        assert_eq!(PairedDifference::of(&[], &[]), None);
    }

    #[test]
    fn the_interval_follows_students_t() {
        // Differences 1, 2, 3: mean 2, s = 1, t(0.975, 2) = 4.303.
        let d = PairedDifference::of(&[1.0, 2.0, 3.0], &[0.0; 3]).unwrap();
        let half = 4.303 / 3f64.sqrt();
        assert!((d.low - (2.0 - half)).abs() < 1e-9 && (d.high - (2.0 + half)).abs() < 1e-9);
        assert_eq!(t_975(9), 2.262);
        assert_eq!(t_975(100), 1.96);
        let one = PairedDifference::of(&[0.5], &[0.25]).unwrap();
        assert_eq!((one.low, one.mean, one.high), (0.25, 0.25, 0.25));
    }
}
