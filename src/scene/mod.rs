//! Scene files (TOML) → a validated [`Scene`]. Every error names the file, the field and what
//! is wrong with it; no input file makes this module panic.

//!
//! Rooms: [`file`] (the schema as written), [`validate`] (file → scene), [`limits`] (what a
//! scene is held to) and [`domain`] (the scene's parts).

mod coords;
pub mod domain;
mod file;
pub mod limits;
mod validate;

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Serialize;

use crate::model::Irs;
use crate::settings::SolverSettings;
pub use domain::{
    Building, Craft, DesignWind, Event, Happening, Leg, PowerBudget, Radio, Replanning, SimulationSettings, Uav, Wind,
};
pub use limits::*;

/// A scene that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{file}: cannot read: {source}")]
    Io { file: PathBuf, source: std::io::Error },
    /// Syntax or type error, located by the TOML parser.
    #[error("{file}: {location}field `{field}`: {problem}")]
    Parse { file: PathBuf, location: String, field: String, problem: String },
    /// A value that parses but is not acceptable.
    #[error("{file}: field `{field}`: {problem}")]
    Invalid { file: PathBuf, field: String, problem: String },
}

impl SceneError {
    /// The dotted path of the offending field.
    pub fn field(&self) -> Option<&str> {
        match self {
            SceneError::Io { .. } => None,
            SceneError::Parse { field, .. } | SceneError::Invalid { field, .. } => Some(field),
        }
    }
}

/// A validated scene: everything the planner, the twin and the recording need.
#[derive(Debug, Clone, Serialize)]
pub struct Scene {
    pub name: String,
    /// The file it was read from.
    pub source: PathBuf,
    pub duration_s: f64,
    pub slot_s: f64,
    /// N = T/δt.
    pub slots: usize,
    /// D_s, the least UIRS–UCJ distance.
    pub safety_distance_m: f64,
    /// R_o: horizontal radius of the permitted zone about the AP.
    pub zone_radius_m: f64,
    pub ap: Vector3<f64>,
    pub ues: Vec<Vector3<f64>>,
    /// Willies that are no UE, listening in every slot (`[wardens]`; a re-plan's, those that
    /// have appeared). Listener m is UE m for m < K and warden m − K after.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wardens: Vec<Vector3<f64>>,
    pub uirs: Uav,
    pub ucj: Uav,
    pub irs: Irs,
    pub radio: Radio,
    pub power: PowerBudget,
    /// Covertness requirement ε: every Willie's ζ* ≥ 1 − ε.
    pub epsilon: f64,
    /// The wind plans are made for; None in still air (and then not among a plan's inputs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design_wind: Option<DesignWind>,
    pub simulation: SimulationSettings,
    pub buildings: Vec<Building>,
    /// A re-plan's scene: the rest of a mission in flight (None for a whole mission, and then
    /// not among a plan's inputs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<Leg>,
    /// What happens in flight that the plan was not made for, in time order (not among a
    /// plan's inputs: the twin flies them).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<Event>,
}

impl Scene {
    /// What a plan depends on, as dotted paths to values (`uirs.v_max_mps`, `ues[3]`, …):
    /// every validated field but the name, the source file and `[simulation]` (so that one
    /// plan can be flown under other wind, trials or seeds), the design wind included (which
    /// `[simulation.wind]` gives where `[mission.design_wind]` does not). `[solver]` is not the scene's: it
    /// says how a plan is found, and the plan records it.
    pub fn plan_inputs(&self) -> std::collections::BTreeMap<String, serde_json::Value> {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(map) = v.as_object_mut() {
            for key in ["name", "source", "simulation", "events"] {
                map.remove(key);
            }
        }
        let mut out = std::collections::BTreeMap::new();
        flatten(String::new(), &v, &mut out);
        out
    }

    /// A fingerprint of [`Scene::plan_inputs`]: FNV-1a (64 bit) of their canonical JSON, in
    /// hex. Not cryptographic: it tells plans of one scene from another's.
    pub fn fingerprint(&self) -> String {
        crate::io::fnv1a_hex(&serde_json::to_string(&self.plan_inputs()).unwrap_or_default())
    }
}

fn flatten(prefix: String, v: &serde_json::Value, out: &mut std::collections::BTreeMap<String, serde_json::Value>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                flatten(if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, x, out);
            }
        }
        // Arrays of numbers (positions) stay whole; arrays of tables are indexed.
        serde_json::Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            for (i, x) in a.iter().enumerate() {
                flatten(format!("{prefix}[{i}]"), x, out);
            }
        }
        _ => {
            out.insert(prefix, v.clone());
        }
    }
}

impl Scene {
    /// Everyone who may listen, in listener order: the UEs (each a Willie while another is
    /// served), then the wardens (always Willies).
    pub fn listeners(&self) -> impl Iterator<Item = &Vector3<f64>> + Clone {
        self.ues.iter().chain(&self.wardens)
    }

    /// Listener m's position ([`Scene::listeners`]).
    pub fn listener(&self, m: usize) -> &Vector3<f64> {
        self.ues.get(m).unwrap_or_else(|| &self.wardens[m - self.ues.len()])
    }

    pub fn listener_count(&self) -> usize {
        self.ues.len() + self.wardens.len()
    }

    /// The Willies of a slot that serves `bob`: every listener but him.
    pub fn willies(&self, bob: usize) -> impl Iterator<Item = usize> + Clone {
        (0..self.listener_count()).filter(move |&m| m != bob)
    }

    /// A listener's name: "UE 3", or "warden 0".
    pub fn listener_name(&self, m: usize) -> String {
        let k = self.ues.len();
        if m < k {
            format!("UE {m}")
        } else {
            format!("warden {}", m - k)
        }
    }

    pub fn uav(&self, craft: Craft) -> &Uav {
        match craft {
            Craft::Uirs => &self.uirs,
            Craft::Ucj => &self.ucj,
        }
    }
}

impl Scene {
    /// Reads and validates a scene file: the scene, and the planner settings its `[solver]`
    /// gives (validated too, whether or not the caller plans).
    pub fn load(path: &Path) -> Result<(Scene, SolverSettings), SceneError> {
        let text = crate::io::read_limited(path, MAX_SCENE_BYTES)
            .map_err(|source| SceneError::Io { file: path.to_path_buf(), source })?;
        Scene::from_toml_str(&text, path)
    }

    /// Parses and validates scene text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<(Scene, SolverSettings), SceneError> {
        let file = file::parse(text, origin)?;
        validate::Validator { file: origin }.scene(file)
    }

    /// The indices of the buildings whose footprint comes within `reach_m` of the zone's disc.
    /// Every link of a mission flown inside the zone joins two points of the disc (the AP, a
    /// UE, a UAV), and the disc is convex, so no such link crosses a box outside it; no UAV
    /// there meets one.
    pub fn buildings_near_zone(&self, reach_m: f64) -> Vec<usize> {
        let limit = self.zone_radius_m + reach_m;
        let (x, y) = (self.ap.x, self.ap.y);
        (0..self.buildings.len())
            .filter(|&i| {
                let b = &self.buildings[i];
                let dx = (b.min_m[0] - x).max(x - b.max_m[0]).max(0.0);
                let dy = (b.min_m[1] - y).max(y - b.max_m[1]).max(0.0);
                dx.hypot(dy) <= limit
            })
            .collect()
    }

    /// Horizontal distance of a point from the AP (the zone is a vertical cylinder about it).
    pub fn horizontal_distance_from_ap(&self, p: &Vector3<f64>) -> f64 {
        (p.xy() - self.ap.xy()).norm()
    }

    /// How far the twin's flown reference passes from a planned waypoint at most: at t = nδt
    /// it is off q[n] by (v[n] − v[n−1])·δt/8 (the velocity ramps between slot midpoints), and
    /// ‖v[n] − v[n−1]‖ ≤ a_max·δt (C1/C2, a_max the plan's), so a_max·δt²/8 for the
    /// faster-accelerating UAV.
    pub fn waypoint_deviation_m(&self) -> f64 {
        self.uirs.plan_a_max_mps2().max(self.ucj.plan_a_max_mps2()) * self.slot_s * self.slot_s / 8.0
    }

    /// How far a UAV moves from its waypoint within its slot at most, on the plan's path
    /// (the half-segments to the neighbouring slots' midpoints): v_max·δt/2 (the plan's).
    pub fn slot_travel_m(&self) -> f64 {
        self.uirs.plan_v_max_mps().max(self.ucj.plan_v_max_mps()) * self.slot_s / 2.0
    }

    /// How far the twin's flown position can be from its waypoint within the slot: the
    /// travel, the reference's ramp ([`Scene::waypoint_deviation_m`]; the reference moves at
    /// most v_max from its point at t_n) and [`Scene::tracking_allowance_m`].
    pub fn slot_reach_m(&self) -> f64 {
        self.slot_travel_m() + self.waypoint_deviation_m() + self.tracking_allowance_m()
    }

    /// How far a flown UAV may be off its reference: [`TRACKING_ALLOWANCE_M`], or in the
    /// design wind the error the autopilot holds it to against the gusts its reserve covers.
    pub fn tracking_allowance_m(&self) -> f64 {
        Craft::BOTH.into_iter().map(|c| self.uav(c).reserve.tracking_m()).fold(TRACKING_ALLOWANCE_M, f64::max)
    }

    /// The scene with its propulsion counted in still air: no design wind, the UAVs' reserve
    /// kept (so what is flyable in one is flyable in the other).
    pub fn in_still_air(&self) -> Scene {
        Scene { design_wind: None, ..self.clone() }
    }

    /// The design wind's mean, m/s (zero in still air).
    pub fn design_mean_wind(&self) -> Vector3<f64> {
        self.design_wind.map_or_else(Vector3::zeros, |w| Vector3::from(w.mean_mps))
    }

    /// A UAV's propulsion power at ground velocity `v` as plans count it: the paper's P at
    /// the airspeed in the design wind's mean, averaged over its gusts
    /// ([`crate::model::Propulsion::mean_power_in_gusts`]).
    pub fn propulsion_power(&self, craft: Craft, v: &Vector3<f64>) -> f64 {
        let u = self.uav(craft);
        match &self.design_wind {
            None => u.propulsion.power(v.norm()),
            Some(w) => u.propulsion.mean_power_in_gusts((v - Vector3::from(w.mean_mps)).norm(), w.gust_std_mps),
        }
    }

    /// The largest acceleration a UAV's thrust can give beyond gravity: its
    /// `max_thrust_accel_mps2`, or by default a_max plus the drag at v_max against the mean
    /// wind and three gust deviations, of the twin's wind or the design wind, whichever asks
    /// more (so that compensating drag never eats into a_max).
    pub fn thrust_authority_mps2(&self, craft: Craft) -> f64 {
        let uav = self.uav(craft);
        uav.max_thrust_accel_mps2.unwrap_or_else(|| {
            let drag_at = |mean: [f64; 3], gust: f64, drag: f64| {
                drag * (uav.v_max_mps + (Vector3::from(mean).norm() + 3.0 * gust))
            };
            let twin = self.simulation.wind.map_or(0.0, |w| drag_at(w.mean_mps, w.gust_std_mps, w.drag_per_s));
            let design = self.design_wind.map_or(0.0, |w| drag_at(w.mean_mps, w.gust_std_mps, w.drag_per_s));
            uav.a_max_mps2 + twin.max(design)
        })
    }

    /// Where a UAV's last slot ends the plan: its start, or a leg's mission end.
    pub fn end_point(&self, craft: Craft) -> Vector3<f64> {
        self.leg.as_ref().map_or(self.uav(craft).start, |l| l.end[craft as usize])
    }

    /// A UAV's velocity before the first slot: hovering, or a leg's flown velocity.
    pub fn velocity_before(&self, craft: Craft) -> Vector3<f64> {
        self.leg.as_ref().map_or_else(Vector3::zeros, |l| l.v_before[craft as usize])
    }

    /// Both UAVs' velocities before the first slot, UIRS then UCJ.
    pub fn velocities_before(&self) -> [Vector3<f64>; 2] {
        Craft::BOTH.map(|c| self.velocity_before(c))
    }

    /// The N of the objective's 1/N: the scene's slots, or a leg's whole mission's.
    pub fn objective_slots(&self) -> usize {
        self.leg.as_ref().map_or(self.slots, |l| l.mission_slots)
    }

    /// Each UE's share of mAEE from the slots before the first, (1/N) Σ α R^lb/(P_r + P_j) in
    /// bits/J: all 0 but in a leg, where the max–min programs add them as constants.
    pub fn maee_before(&self) -> Vec<f64> {
        let n = self.objective_slots().max(1) as f64;
        (0..self.ues.len())
            .map(|k| self.leg.as_ref().and_then(|l| l.efficiency_before.get(k).copied()).unwrap_or(0.0) / n)
            .collect()
    }

    /// Slot instants t_n = n·δt, n = 0..N−1 (the paper's n = 1..N).
    pub fn slot_time(&self, n: usize) -> f64 {
        n as f64 * self.slot_s
    }
}
