//! Covertness and rate analytics of Section II-F: a Willie's radiometer with jamming power
//! p_j ~ U[0, p̂_j] (eqs. `fa_analytical`, `md_analytical`, `zeta_min`) and Bob's rate
//! (eq. `rk_lb`) beside the exact mean over p_j.

use serde::{Deserialize, Serialize};

/// What one Willie receives in one slot, as powers at its antenna (W).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WillieLink {
    /// AP leakage via the IRS, p_a·g_arm (present only under H1).
    pub signal_w: f64,
    /// Peak received jamming, p̂_j·g_jm.
    pub jam_peak_w: f64,
    /// Noise power σ²_m.
    pub noise_w: f64,
}

impl WillieLink {
    /// P_FA(ϱ) = Pr{p_j g_jm + σ² ≥ ϱ}, eq. `fa_analytical`.
    pub fn false_alarm(&self, threshold: f64) -> f64 {
        1.0 - uniform_cdf(threshold - self.noise_w, self.jam_peak_w)
    }

    /// P_MD(ϱ) = Pr{p_a g_arm + p_j g_jm + σ² ≤ ϱ}, eq. `md_analytical`.
    pub fn missed_detection(&self, threshold: f64) -> f64 {
        uniform_cdf(threshold - self.signal_w - self.noise_w, self.jam_peak_w)
    }

    /// ζ(ϱ) = P_FA + P_MD, eq. `det_err`.
    pub fn detection_error(&self, threshold: f64) -> f64 {
        self.false_alarm(threshold) + self.missed_detection(threshold)
    }

    /// The interval of optimal thresholds [χ1, χ2] = [p_a g_arm + σ², p̂_j g_jm + σ²]. When the
    /// leakage exceeds the jamming (χ1 > χ2) every threshold in [χ2, χ1] separates the
    /// hypotheses perfectly; the interval is returned in increasing order either way.
    pub fn optimal_thresholds(&self) -> (f64, f64) {
        let chi1 = self.signal_w + self.noise_w;
        let chi2 = self.jam_peak_w + self.noise_w;
        (chi1.min(chi2), chi1.max(chi2))
    }

    /// Willie's minimum detection error ζ* = 1 − p_a g_arm / (p̂_j g_jm), eq. `zeta_min`,
    /// clipped at 0 where the leakage reaches the jamming (the paper's trivial case).
    pub fn zeta_star(&self) -> f64 {
        if self.signal_w <= 0.0 {
            return 1.0;
        }
        if self.jam_peak_w <= 0.0 {
            return 0.0;
        }
        (1.0 - self.signal_w / self.jam_peak_w).max(0.0)
    }
}

/// Pr{U·peak ≤ x} for U ~ U[0, 1]; a point mass at 0 when `peak` is 0.
fn uniform_cdf(x: f64, peak: f64) -> f64 {
    if peak <= 0.0 {
        return if x >= 0.0 { 1.0 } else { 0.0 };
    }
    (x / peak).clamp(0.0, 1.0)
}

/// What Bob receives in one slot (W).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BobLink {
    /// p_a·g_ark.
    pub signal_w: f64,
    /// Peak received jamming p̂_j·g_jk.
    pub jam_peak_w: f64,
    /// σ²_k.
    pub noise_w: f64,
}

impl BobLink {
    /// R^lb = W log2(1 + p_a g_ark / (p̂_j g_jk / 2 + σ²)), eq. `rk_lb` (Jensen over p_j).
    /// A negative power (a plan that breaks C6, flown with `--allow-violations`) transmits
    /// nothing: the rate is 0, never NaN.
    pub fn rate_lower_bound(&self, bandwidth_hz: f64) -> f64 {
        self.rate_at(bandwidth_hz, 0.5 * self.jam_peak_w)
    }

    /// The rate at one jamming draw p_j·g_jk = `jam_w`.
    pub fn rate_at(&self, bandwidth_hz: f64, jam_w: f64) -> f64 {
        let interference = jam_w.max(0.0) + self.noise_w;
        if !(self.signal_w > 0.0 && interference > 0.0) {
            return 0.0;
        }
        bandwidth_hz * (self.signal_w / interference).ln_1p() / std::f64::consts::LN_2
    }

    /// Exact mean rate E[W log2(1 + S/(J·U + σ²))], U ~ U[0, 1], in closed form.
    ///
    /// With a = S/J and c = σ²/J, (1/J)∫₀ᴶ ln(1 + S/(x+σ²))dx = G(1+a+c) − G(a+c) − G(1+c) + G(c)
    /// with G(x) = x ln x; regrouped below so that no two large terms cancel.
    pub fn mean_rate(&self, bandwidth_hz: f64) -> f64 {
        let (s, j, n) = (self.signal_w, self.jam_peak_w.max(0.0), self.noise_w);
        if !(s > 0.0) {
            return 0.0;
        }
        // Jamming negligible against noise: the rate hardly varies over U.
        if j <= 1e-12 * n {
            return self.rate_at(bandwidth_hz, 0.5 * j);
        }
        let a = s / j;
        let c = n / j;
        let mut nats = a * ((1.0 + a + c) / (a + c)).ln() + (1.0 + c) * (a / (1.0 + c)).ln_1p();
        if c > 0.0 {
            nats -= c * (a / c).ln_1p();
        }
        bandwidth_hz * nats / std::f64::consts::LN_2
    }
}
