//! Rotary-wing propulsion power P(v), eqs. `flightpow_uirs`/`flightpow_ucj`.

use serde::{Deserialize, Serialize};

/// tr Σ / σ² of the gusts (σ on each horizontal axis, σ/3 vertically), and the cubic term's
/// second-order coefficient (3/2)(tr Σ + σ²)/σ² ([`Propulsion::mean_power_in_gusts`]).
const GUST_TRACE: f64 = 2.0 + 1.0 / 9.0;
const GUST_CUBIC: f64 = 1.5 * (GUST_TRACE + 1.0);

/// Constants of the propulsion model of one UAV.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Propulsion {
    /// Blade-profile power in hover P_o, W.
    pub blade_profile_w: f64,
    /// Induced power in hover P_i, W.
    pub induced_w: f64,
    /// c0 in s²/m² (3/U_tip²).
    pub c0: f64,
    /// c1 in W·s³/m³ (fuselage drag).
    pub c1: f64,
    /// c2 in s²/m² (1/(2v₀²)).
    pub c2: f64,
}

impl Propulsion {
    /// P(v) = P_o(1 + c0 v²) + c1 v³ + P_i (√(1 + c2² v⁴) − c2 v²)^{1/2}.
    pub fn power(&self, speed_mps: f64) -> f64 {
        let v2 = speed_mps * speed_mps;
        self.blade_profile_w * (1.0 + self.c0 * v2)
            + self.c1 * v2 * speed_mps
            + self.induced_w * self.induced_factor(speed_mps)
    }

    /// The mean of P over gusts about airspeed u (m/s), to second order in the gust: gusts of
    /// σ per horizontal axis and σ/3 vertically (covariance Σ, tr Σ = 19σ²/9) add c0·tr Σ to
    /// the profile term exactly and (3/2)(tr Σ + ûᵀΣû)‖u‖ ≤ (14/3)σ²‖u‖ to the cubic one (its
    /// Hessian 3‖u‖(I + ûûᵀ)); the induced term is taken at ‖u‖. σ = 0 gives P(u).
    pub fn mean_power_in_gusts(&self, airspeed_mps: f64, gust_std_mps: f64) -> f64 {
        if gust_std_mps == 0.0 {
            return self.power(airspeed_mps);
        }
        let (constant_w, per_mps) = self.gust_excess(gust_std_mps);
        self.power(airspeed_mps) + constant_w + per_mps * airspeed_mps
    }

    /// The gusts' mean excess over P(u) in [`Propulsion::mean_power_in_gusts`], affine in ‖u‖:
    /// (W, W per m/s of airspeed).
    pub fn gust_excess(&self, gust_std_mps: f64) -> (f64, f64) {
        let var = gust_std_mps * gust_std_mps;
        (self.blade_profile_w * self.c0 * GUST_TRACE * var, self.c1 * GUST_CUBIC * var)
    }

    /// t(v) = (√(1 + c2² v⁴) − c2 v²)^{1/2}, the induced-power factor; it satisfies
    /// t² + 2 c2 v² = 1/t² (erratum E4).
    pub fn induced_factor(&self, speed_mps: f64) -> f64 {
        let c2v2 = self.c2 * speed_mps * speed_mps;
        // √(1+x²) − x written as 1/(√(1+x²) + x) keeps precision at high speed.
        (1.0 / ((1.0 + c2v2 * c2v2).sqrt() + c2v2)).sqrt()
    }

    /// Hover power P(0) = P_o + P_i.
    pub fn hover_power(&self) -> f64 {
        self.power(0.0)
    }

    /// Speed of least power on [0, v_max] and the power there. P is unimodal on the
    /// speeds of interest; a golden-section search on a bracketing grid finds it.
    pub fn min_power_speed(&self, v_max_mps: f64) -> (f64, f64) {
        let grid = 400;
        let (mut best_i, mut best_p) = (0, f64::INFINITY);
        for i in 0..=grid {
            let p = self.power(v_max_mps * i as f64 / grid as f64);
            if p < best_p {
                best_p = p;
                best_i = i;
            }
        }
        let step = v_max_mps / grid as f64;
        let (mut a, mut b) = ((best_i as f64 - 1.0).max(0.0) * step, (best_i as f64 + 1.0).min(grid as f64) * step);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..100 {
            let c = b - g * (b - a);
            let d = a + g * (b - a);
            if self.power(c) < self.power(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let v = 0.5 * (a + b);
        (v, self.power(v))
    }
}
