//! The validated scene's parts: the UAVs, the radio, the power budget, the wind, the twin's
//! settings and the buildings.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::coords;
use crate::model::radiometer::ChannelUses;
use crate::model::thz::{Atmosphere, Propagation};
use crate::model::{Propulsion, Reserve};

/// One rotorcraft at fixed altitude (the altitude is the start's z).
#[derive(Debug, Clone, Serialize)]
pub struct Uav {
    pub start: Vector3<f64>,
    pub v_max_mps: f64,
    pub a_max_mps2: f64,
    pub body_radius_m: f64,
    pub body_height_m: f64,
    pub mass_kg: f64,
    /// The twin's thrust authority: the largest horizontal acceleration the vehicle's thrust
    /// can give, drag compensation included (a_max is the plan's kinematic limit). None: the
    /// twin's default, a_max plus the drag at v_max in the scene's wind (see
    /// `Scene::thrust_authority_mps2`).
    pub max_thrust_accel_mps2: Option<f64>,
    pub propulsion: Propulsion,
    /// What plans leave of v_max and a_max for the autopilot in the scene's design wind
    /// (none in still air, and then not among a plan's inputs).
    #[serde(skip_serializing_if = "Reserve::is_none")]
    pub reserve: Reserve,
}

impl Uav {
    pub fn altitude_m(&self) -> f64 {
        self.start.z
    }

    /// The speed a plan may fly: v_max less the reserve.
    pub fn plan_v_max_mps(&self) -> f64 {
        self.v_max_mps - self.reserve.speed_mps
    }

    /// The acceleration a plan may ask: a_max less the reserve.
    pub fn plan_a_max_mps2(&self) -> f64 {
        self.a_max_mps2 - self.reserve.accel_mps2
    }
}

/// Which of the two UAVs: the one carrying the IRS, or the cooperative jammer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Craft {
    Uirs,
    Ucj,
}

impl Craft {
    pub const BOTH: [Craft; 2] = [Craft::Uirs, Craft::Ucj];

    pub fn name(self) -> &'static str {
        match self {
            Craft::Uirs => "uirs",
            Craft::Ucj => "ucj",
        }
    }

    pub fn other(self) -> Craft {
        match self {
            Craft::Uirs => Craft::Ucj,
            Craft::Ucj => Craft::Uirs,
        }
    }
}

/// Radio parameters; κ resolved from the atmosphere where one was given.
#[derive(Debug, Clone, Serialize)]
pub struct Radio {
    pub carrier_hz: f64,
    pub bandwidth_hz: f64,
    /// σ², dBm: as the file gave it, or the density's over the bandwidth plus the noise figure.
    pub noise_dbm: f64,
    /// σ² in watts, the same for every UE.
    pub noise_w: f64,
    /// (dBm/Hz, noise figure dB) where the file gave σ² as a density. Left out of the plan's
    /// inputs: σ² is what a plan depends on, not how it was written.
    #[serde(skip)]
    pub noise_density: Option<(f64, f64)>,
    pub propagation: Propagation,
    pub atmosphere: Option<Atmosphere>,
}

/// C6: per-slot caps and the mission budget.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerBudget {
    pub p_a_max_w: f64,
    pub p_j_max_w: f64,
    pub p_total_w: f64,
}

/// A wind disturbance on both UAVs: a constant mean plus seeded gusts (a first-order
/// Gauss–Markov process per axis), acting through linear drag a = k·(w − v).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    #[serde(deserialize_with = "coords::exact")]
    pub mean_mps: [f64; 3],
    /// Standard deviation of the gust speed per horizontal axis (vertical: a third of it).
    pub gust_std_mps: f64,
    /// Correlation time of the gusts.
    pub gust_time_constant_s: f64,
    /// k, per second: how strongly the air drags a UAV toward the wind's velocity.
    pub drag_per_s: f64,
}

/// The wind a plan is made for (`[mission.design_wind]`, by default the mean, gusts and drag
/// of `[simulation.wind]`): its mean is planned with (propulsion at the airspeed, the thrust
/// it takes), its gusts are left to the autopilot within the UAVs' [`Reserve`].
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DesignWind {
    #[serde(deserialize_with = "coords::exact")]
    pub mean_mps: [f64; 3],
    /// Per horizontal axis, as `Wind::gust_std_mps`.
    pub gust_std_mps: f64,
    pub drag_per_s: f64,
}

impl DesignWind {
    /// Still air as far as a plan counts it: no mean, and no gust that drag pushes with.
    pub fn is_still(&self) -> bool {
        self.mean_mps == [0.0; 3] && !self.has_gusts()
    }

    /// Gusts that drag pushes a UAV with (σ and k both above 0).
    pub fn has_gusts(&self) -> bool {
        self.gust_std_mps > 0.0 && self.drag_per_s > 0.0
    }
}

impl From<Wind> for DesignWind {
    /// The twin's wind as a design wind (what a scene without `[mission.design_wind]` plans for).
    fn from(w: Wind) -> DesignWind {
        DesignWind { mean_mps: w.mean_mps, gust_std_mps: w.gust_std_mps, drag_per_s: w.drag_per_s }
    }
}

/// Settings of the time-stepped twin.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SimulationSettings {
    /// Physics steps per slot.
    pub physics_substeps: usize,
    /// Positions per slot at which `verify` averages covertness over the slot (S, odd).
    pub slot_samples: usize,
    /// ℵ, the channel uses per slot a Willie's radiometer averages.
    pub channel_uses: ChannelUses,
    /// Monte-Carlo trials per hypothesis, per Willie, per slot.
    pub trials: usize,
    pub seed: u64,
    pub wind: Option<Wind>,
    /// The closed loop: re-plan every this many seconds of simulated time (None: open loop),
    /// and whenever a UAV strays this far from its reference.
    pub replan_every_s: Option<f64>,
    pub replan_tracking_m: f64,
    /// The surface the twin flies, where it is not the plan's (`[simulation.surface]`: a
    /// deliberate mismatch, such as an ideal-surface plan on a 1-bit surface).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface: Option<crate::model::irs::Surface>,
}

/// The rest of a mission in flight, as a re-plan plans it (the twin's closed loop): the leg's
/// slots are the mission's from `first_slot` on, its UAVs' `start` is where they will be at
/// the leg's first slot instant, they fly into it at `v_before` and end where the mission
/// ends; the slots already flown carry each UE's share of the objective.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Leg {
    /// The mission slot the leg's slot 0 is.
    pub first_slot: usize,
    /// N of the whole mission (the objective's 1/N).
    pub mission_slots: usize,
    /// The mission's end points, UIRS then UCJ (where it started).
    pub end: [Vector3<f64>; 2],
    /// Each UAV's velocity over the half slot before the leg's first instant.
    pub v_before: [Vector3<f64>; 2],
    /// Per UE, Σ α_k R^lb_k / (P_r + P_j) over the slots before the leg, bits/J.
    pub efficiency_before: Vec<f64>,
    /// Per UE, Σ α_k R^lb_k over the slots before the leg, bit/s.
    pub rate_before: Vec<f64>,
    /// Σ (P_r + P_j) over the slots before the leg, W.
    pub power_before: f64,
}

/// When a closed-loop flight re-plans.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Replanning {
    /// Every this many seconds of simulated time.
    pub every_s: f64,
    /// And whenever a UAV is this far from its reference.
    pub tracking_m: f64,
}

impl SimulationSettings {
    /// The scene's closed loop (None: open loop).
    pub fn replanning(&self) -> Option<Replanning> {
        self.replan_every_s.map(|every_s| Replanning { every_s, tracking_m: self.replan_tracking_m })
    }
}

/// Something that happens in flight that the plan was not made for (`[[events]]`). It takes
/// effect from the first slot whose window begins at or after `at_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Event {
    pub at_s: f64,
    pub what: Happening,
}

/// What an [`Event`] changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Happening {
    /// A Willie that is no UE begins to listen here (on the ground).
    WillieAppears { position_m: Vector3<f64> },
    /// UE `ue` leaves: it is served no more and listens no more.
    UeLeaves { ue: usize },
}

/// An axis-aligned box obstacle.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Building {
    #[serde(deserialize_with = "coords::exact")]
    pub min_m: [f64; 3],
    #[serde(deserialize_with = "coords::exact")]
    pub max_m: [f64; 3],
}

impl Building {
    /// The box as centre and half extents: the one conversion the twin's colliders, its
    /// line-of-sight casts and the recording share.
    pub fn centre_and_half(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (min, max) = (Vector3::from(self.min_m), Vector3::from(self.max_m));
        ((max + min) * 0.5, (max - min) * 0.5)
    }

    /// Whether the point lies inside the box grown by `margin` in every direction.
    pub fn contains(&self, p: &Vector3<f64>, margin: f64) -> bool {
        (0..3).all(|i| p[i] >= self.min_m[i] - margin && p[i] <= self.max_m[i] + margin)
    }
}
