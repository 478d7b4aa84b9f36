//! What the wind asks of a plan: the reserve of acceleration and speed it leaves its UAVs so
//! that the autopilot can reject the gusts of the wind the plan is made for.
//!
//! The twin's wind acts through linear drag, a push k·(w − v) on the airspeed; the autopilot
//! cancels the drag at the design mean wind (it is planned with), so what it must reject is
//! k·g, g the gust. A plan that uses the full a_max and v_max leaves the loop nothing to push
//! back with, and once a UAV falls behind a reference at v_max it never catches up.

use serde::Serialize;

/// The autopilot's position loop, a PD on the tracking error (the twin's controller,
/// `twin::flight::command`): natural frequency and damping (critically damped).
pub const TRACKING_OMEGA_RAD_S: f64 = 3.0;
pub const TRACKING_DAMPING: f64 = 1.0;

/// The gust a reserve covers, in gust standard deviations σ: twice σ, which the horizontal
/// gust's magnitude passes 13.5 % of the time (Rayleigh: e⁻²). The loop rides out the rest,
/// since a plan asks for a_max only in turns shorter than a gust lasts; each σ of reserve
/// costs the plan a few per cent of mAEE (docs/RESULTS.md, "Wind", measures both).
pub const GUST_QUANTILE: f64 = 2.0;

/// What a plan leaves of a UAV's limits for its autopilot: it flies at most v_max − speed and
/// accelerates at most a_max − accel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Reserve {
    pub speed_mps: f64,
    pub accel_mps2: f64,
}

impl Reserve {
    /// The reserve against gusts of standard deviation σ per horizontal axis through drag k:
    /// the push k·σ at [`GUST_QUANTILE`], and the speed a/ω with which the loop takes back the
    /// error such a push makes (after a step push of a its velocity error peaks at a/(ω·e)).
    pub fn for_gusts(gust_std_mps: f64, drag_per_s: f64) -> Reserve {
        let accel_mps2 = drag_per_s * gust_std_mps * GUST_QUANTILE;
        Reserve { speed_mps: accel_mps2 / TRACKING_OMEGA_RAD_S, accel_mps2 }
    }

    pub fn is_none(&self) -> bool {
        self.speed_mps == 0.0 && self.accel_mps2 == 0.0
    }

    /// The tracking error the loop holds a UAV to under the push the reserve covers, held
    /// (a/ω²): how far a flown position may be off its reference in the design gusts.
    pub fn tracking_m(&self) -> f64 {
        self.accel_mps2 / (TRACKING_OMEGA_RAD_S * TRACKING_OMEGA_RAD_S)
    }
}
