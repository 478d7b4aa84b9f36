//! Sampling a Willie's radiometer statistic Ξ = Γ/ℵ (eq. `optimaldecision`) and Willie's best
//! threshold on the samples.
//!
//! With Gaussian signalling, AN and noise, the ℵ samples of a slot are i.i.d. CN(0, P) given
//! p_j, with P = p_j g_jm + σ² (+ p_a g_arm under H1), so Ξ ~ Gamma(ℵ, P/ℵ) exactly; as ℵ → ∞,
//! Ξ → P. The per-channel-use path draws the ℵ samples one by one and exists to check the
//! Gamma path at small ℵ.

use rand::Rng;
use rand_distr::{Distribution, Exp1, Gamma};
use serde::{Deserialize, Serialize};

use super::covert::WillieLink;

/// Number of channel uses ℵ a Willie averages over in one slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChannelUses {
    /// ℵ → ∞: the paper's analysis, Willie's best case.
    Infinite,
    /// A finite ℵ ≥ 1.
    Finite(u64),
}

/// The hypothesis a sample is drawn under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hypothesis {
    /// AP silent.
    H0,
    /// AP transmitting to Bob.
    H1,
}

/// How the statistic is drawn for finite ℵ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// One Gamma draw per trial: cost independent of ℵ.
    Gamma,
    /// ℵ exponential draws per trial (|CN(0,P)|² = P·Exp(1)).
    PerChannelUse,
}

/// Draws one radiometer statistic: p_j ~ U[0, p̂_j], then Ξ given p_j.
pub fn sample_statistic<R: Rng + ?Sized>(
    link: &WillieLink,
    hypothesis: Hypothesis,
    uses: ChannelUses,
    sampling: Sampling,
    rng: &mut R,
) -> f64 {
    let jam = link.jam_peak_w * rng.random::<f64>();
    let mut power = jam + link.noise_w;
    if hypothesis == Hypothesis::H1 {
        power += link.signal_w;
    }
    match uses {
        ChannelUses::Infinite => power,
        ChannelUses::Finite(n) => match sampling {
            Sampling::Gamma => {
                let n = n as f64;
                // Shape ℵ ≥ 1 and scale P/ℵ > 0 are always valid here.
                Gamma::new(n, power / n).map(|g| g.sample(rng)).unwrap_or(power)
            }
            Sampling::PerChannelUse => {
                let total: f64 = (0..n).map(|_| Exp1.sample(rng)).map(|e: f64| e * power).sum();
                total / n as f64
            }
        },
    }
}

/// Empirical error rates of a threshold test on samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmpiricalDetection {
    pub threshold: f64,
    pub false_alarm: f64,
    pub missed_detection: f64,
    pub trials_h0: usize,
    pub trials_h1: usize,
}

impl EmpiricalDetection {
    /// FA + MD.
    pub fn error(&self) -> f64 {
        self.false_alarm + self.missed_detection
    }

    /// 95 % Wilson score interval of the false-alarm rate.
    pub fn false_alarm_ci95(&self) -> [f64; 2] {
        wilson(self.false_alarm, self.trials_h0, Z_95)
    }

    /// 95 % Wilson score interval of the missed-detection rate.
    pub fn missed_detection_ci95(&self) -> [f64; 2] {
        wilson(self.missed_detection, self.trials_h1, Z_95)
    }

    /// A confidence interval of FA + MD with coverage of at least 95 %: 97.5 % Wilson
    /// intervals of the two independent rates, summed (Bonferroni). A plain normal interval of
    /// the sum covers only about 94 % here, since most Willies sit at FA + MD ≈ 1 where one
    /// rate is near 0 or 1.
    pub fn error_ci95(&self) -> [f64; 2] {
        let fa = wilson(self.false_alarm, self.trials_h0, Z_975);
        let md = wilson(self.missed_detection, self.trials_h1, Z_975);
        [fa[0] + md[0], fa[1] + md[1]]
    }
}

/// Two-sided normal quantiles for 95 % and 97.5 % coverage.
pub const Z_95: f64 = 1.959963984540054;
pub const Z_975: f64 = 2.241402727604947;

/// Wilson score interval of a binomial proportion p̂ from n trials.
pub fn wilson(p: f64, n: usize, z: f64) -> [f64; 2] {
    let n = n.max(1) as f64;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// FA and MD of the test "decide H1 when Ξ ≥ threshold".
pub fn evaluate_threshold(h0: &[f64], h1: &[f64], threshold: f64) -> EmpiricalDetection {
    let fa = h0.iter().filter(|&&x| x >= threshold).count() as f64 / h0.len().max(1) as f64;
    let md = h1.iter().filter(|&&x| x < threshold).count() as f64 / h1.len().max(1) as f64;
    EmpiricalDetection { threshold, false_alarm: fa, missed_detection: md, trials_h0: h0.len(), trials_h1: h1.len() }
}

/// Willie's best threshold on the samples: sorts both sets together and sweeps the
/// threshold across them, minimising FA + MD in O(M log M).
pub fn best_threshold(h0: &[f64], h1: &[f64]) -> EmpiricalDetection {
    let (m0, m1) = (h0.len().max(1) as f64, h1.len().max(1) as f64);
    let mut all: Vec<(f64, bool)> = h0.iter().map(|&x| (x, false)).chain(h1.iter().map(|&x| (x, true))).collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Threshold at the smallest sample: everything is declared H1 (a finite threshold, so
    // the report never carries −∞; any lower one gives the same error on these samples).
    let (mut fa, mut md) = (h0.len() as f64, 0.0);
    let lowest = all.first().map_or(0.0, |x| x.0);
    let mut best = (fa / m0 + md / m1, lowest, fa, md);
    let mut i = 0;
    while i < all.len() {
        let value = all[i].0;
        // Move the threshold just above `value`, passing all ties at once.
        while i < all.len() && all[i].0 == value {
            if all[i].1 {
                md += 1.0;
            } else {
                fa -= 1.0;
            }
            i += 1;
        }
        let err = fa / m0 + md / m1;
        if err < best.0 {
            let next = all.get(i).map_or(value * (1.0 + 1e-12) + f64::MIN_POSITIVE, |n| n.0);
            best = (err, 0.5 * (value + next), fa, md);
        }
    }
    EmpiricalDetection {
        threshold: best.1,
        false_alarm: best.2 / m0,
        missed_detection: best.3 / m1,
        trials_h0: h0.len(),
        trials_h1: h1.len(),
    }
}
