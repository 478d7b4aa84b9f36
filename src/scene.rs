//! Scene files (TOML) → a validated [`Scene`]. Every error names the file, the field and what
//! is wrong with it; no input file makes this module panic.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::model::radiometer::ChannelUses;
use crate::model::thz::{self, Atmosphere, Propagation};
use crate::model::{Irs, Propulsion};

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

// ---------------------------------------------------------------------------------------------
// The file as written. Units are in the key names.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    mission: MissionFile,
    zone: ZoneFile,
    ap: ApFile,
    ues: UesFile,
    uirs: UavFile,
    ucj: UavFile,
    irs: IrsFile,
    radio: RadioFile,
    power: PowerBudget,
    covertness: CovertnessFile,
    #[serde(default)]
    solver: SolverSettings,
    simulation: SimulationFile,
    #[serde(default)]
    buildings: Vec<Building>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MissionFile {
    duration_s: f64,
    slot_s: f64,
    safety_distance_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ZoneFile {
    radius_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ApFile {
    #[serde(deserialize_with = "coords::exact")]
    position_m: [f64; 3],
}

/// UEs on the ground: either explicit positions, or a count drawn uniformly in an annulus
/// about the AP with a seed.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct UesFile {
    #[serde(default, deserialize_with = "coords::exact_list")]
    positions_m: Option<Vec<[f64; 2]>>,
    count: Option<usize>,
    inner_radius_m: Option<f64>,
    outer_radius_m: Option<f64>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct UavFile {
    #[serde(deserialize_with = "coords::exact")]
    start_m: [f64; 3],
    v_max_mps: f64,
    a_max_mps2: f64,
    body_radius_m: f64,
    body_height_m: f64,
    mass_kg: f64,
    #[serde(default)]
    max_thrust_accel_mps2: Option<f64>,
    propulsion: Propulsion,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IrsFile {
    lx: usize,
    ly: usize,
    spacing_x_m: f64,
    spacing_y_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RadioFile {
    carrier_hz: f64,
    bandwidth_hz: f64,
    noise_dbm: f64,
    path_loss_exponent: f64,
    kappa_per_m: Option<f64>,
    atmosphere: Option<Atmosphere>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CovertnessFile {
    epsilon: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimulationFile {
    physics_substeps: usize,
    channel_uses: ChannelUsesFile,
    trials: usize,
    seed: u64,
    wind: Option<Wind>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ChannelUsesFile {
    Count(i64),
    Word(String),
}

/// Limits a 24 GiB machine plans and flies within: slots, IRS size (per side, in all, and
/// phases in one plan), UAV body size, and the size of a scene file.
pub const MAX_SLOTS: usize = 100_000;
pub const MAX_UES: usize = 1000;
pub const MAX_IRS_SIDE: usize = 1024;
pub const MAX_IRS_ELEMENTS: usize = 10_000;
pub const MAX_PLAN_PHASES: usize = 20_000_000;
pub const MAX_BODY_M: f64 = 50.0;
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
/// Monte-Carlo trials per hypothesis the twin takes at most.
pub const MAX_TRIALS: usize = 10_000_000;
/// The coarsest physics step (slot_s / physics_substeps) the twin's controller tracks with
/// (it checks its own gains against it).
pub const MAX_PHYSICS_STEP_S: f64 = 0.1;

/// Each numeric field's physical range, as (field as the user wrote it, value, [min, max]):
/// the README's table. Kept wide: what a THz UAV mission could be, not what the paper chose.
pub fn physical_ranges(s: &Scene) -> Vec<(String, f64, (f64, f64))> {
    let mut r: Vec<(String, f64, (f64, f64))> = vec![
        ("mission.duration_s".into(), s.duration_s, (0.01, 1e5)),
        ("mission.slot_s".into(), s.slot_s, (1e-3, 60.0)),
        ("mission.safety_distance_m".into(), s.safety_distance_m, (0.0, 1e3)),
        ("zone.radius_m".into(), s.zone_radius_m, (1.0, 1e5)),
        ("irs.spacing_x_m".into(), s.irs.spacing_x_m, (1e-6, 1.0)),
        ("irs.spacing_y_m".into(), s.irs.spacing_y_m, (1e-6, 1.0)),
        ("radio.carrier_hz".into(), s.radio.carrier_hz, (1e9, 1e13)),
        ("radio.bandwidth_hz".into(), s.radio.bandwidth_hz, (1e3, 1e12)),
        ("radio.noise_dbm".into(), s.radio.noise_dbm, (-250.0, 30.0)),
        ("radio.kappa_per_m".into(), s.radio.propagation.kappa_per_m, (0.0, 1.0)),
        ("power.p_a_max_w".into(), s.power.p_a_max_w, (1e-9, 1e4)),
        ("power.p_j_max_w".into(), s.power.p_j_max_w, (1e-9, 1e4)),
        ("power.p_total_w".into(), s.power.p_total_w, (1e-9, 1e7)),
        ("ap.position_m".into(), s.ap.abs().max(), (0.0, 1e5)),
    ];
    for craft in Craft::BOTH {
        let u = s.uav(craft);
        let n = craft.name();
        let p = &u.propulsion;
        r.extend([
            (format!("{n}.start_m"), u.start.abs().max(), (0.0, 1e5)),
            (format!("{n}.v_max_mps"), u.v_max_mps, (0.1, 200.0)),
            (format!("{n}.a_max_mps2"), u.a_max_mps2, (0.01, 100.0)),
            (format!("{n}.mass_kg"), u.mass_kg, (0.01, 1e4)),
            (format!("{n}.max_thrust_accel_mps2"), u.max_thrust_accel_mps2.unwrap_or(u.a_max_mps2), (0.01, 1e3)),
            (format!("{n}.propulsion.blade_profile_w"), p.blade_profile_w, (0.0, 1e6)),
            (format!("{n}.propulsion.induced_w"), p.induced_w, (0.0, 1e6)),
            (format!("{n}.propulsion.c0"), p.c0, (0.0, 1.0)),
            (format!("{n}.propulsion.c1"), p.c1, (0.0, 100.0)),
            (format!("{n}.propulsion.c2"), p.c2, (0.0, 100.0)),
        ]);
    }
    if let Some(a) = &s.radio.atmosphere {
        r.push(("radio.atmosphere.temperature_k".into(), a.temperature_k, (150.0, 350.0)));
        r.push(("radio.atmosphere.pressure_pa".into(), a.pressure_pa, (1e3, 2e5)));
    }
    if let Some(w) = &s.simulation.wind {
        r.push(("simulation.wind.mean_mps".into(), Vector3::from(w.mean_mps).norm(), (0.0, 60.0)));
        r.push(("simulation.wind.gust_std_mps".into(), w.gust_std_mps, (0.0, 30.0)));
        r.push(("simulation.wind.gust_time_constant_s".into(), w.gust_time_constant_s, (0.01, 1e4)));
        r.push(("simulation.wind.drag_per_s".into(), w.drag_per_s, (0.0, 10.0)));
    }
    for (b, building) in s.buildings.iter().enumerate() {
        let far = building.min_m.iter().chain(&building.max_m).fold(0.0f64, |m, x| m.max(x.abs()));
        r.push((format!("buildings[{b}]"), far, (0.0, 1e5)));
    }
    r
}

/// A number for a message: short, whatever its size (never 300 digits).
pub fn readable(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{}", (x * 1e6).round() / 1e6)
    } else {
        format!("{x:.4e}")
    }
}

/// Coordinates read strictly: an array of any other length is an error, where serde's fixed
/// arrays would drop the extra elements (a UE at `[x, y, 30]` once became `[x, y]`).
mod coords {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    fn fixed<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
        let len = v.len();
        v.try_into().map_err(|_| E::custom(format!("expected {N} numbers, got {len}")))
    }

    pub fn exact<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        fixed(Vec::<f64>::deserialize(d)?)
    }

    pub fn exact_list<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<Vec<[f64; N]>>, D::Error> {
        let list = Vec::<Vec<f64>>::deserialize(d)?;
        list.into_iter()
            .enumerate()
            .map(|(i, v)| fixed(v).map_err(|e: D::Error| D::Error::custom(format!("entry {i}: {e}"))))
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }
}

// ---------------------------------------------------------------------------------------------
// The validated scene.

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
    pub uirs: Uav,
    pub ucj: Uav,
    pub irs: Irs,
    pub radio: Radio,
    pub power: PowerBudget,
    /// Covertness requirement ε: every Willie's ζ* ≥ 1 − ε.
    pub epsilon: f64,
    pub solver: SolverSettings,
    pub simulation: SimulationSettings,
    pub buildings: Vec<Building>,
}

impl Scene {
    /// What a plan depends on, as dotted paths to values (`uirs.v_max_mps`, `ues[3]`, …):
    /// every validated field but the name, the source file, `[solver]` (how the plan was
    /// found, recorded in the plan itself) and `[simulation]` (so that one plan can be flown
    /// under other wind, trials or seeds).
    pub fn plan_inputs(&self) -> std::collections::BTreeMap<String, serde_json::Value> {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(map) = v.as_object_mut() {
            for key in ["name", "source", "solver", "simulation"] {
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
    /// `twin::flight::thrust_authority`).
    pub max_thrust_accel_mps2: Option<f64>,
    pub propulsion: Propulsion,
}

impl Uav {
    pub fn altitude_m(&self) -> f64 {
        self.start.z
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

impl Scene {
    pub fn uav(&self, craft: Craft) -> &Uav {
        match craft {
            Craft::Uirs => &self.uirs,
            Craft::Ucj => &self.ucj,
        }
    }
}

/// Radio parameters; κ resolved from the atmosphere where one was given.
#[derive(Debug, Clone, Serialize)]
pub struct Radio {
    pub carrier_hz: f64,
    pub bandwidth_hz: f64,
    pub noise_dbm: f64,
    /// σ² in watts, the same for every UE.
    pub noise_w: f64,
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

pub use crate::settings::SolverSettings;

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

/// Settings of the time-stepped twin.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SimulationSettings {
    /// Physics steps per slot.
    pub physics_substeps: usize,
    /// ℵ, the channel uses per slot a Willie's radiometer averages.
    pub channel_uses: ChannelUses,
    /// Monte-Carlo trials per hypothesis, per Willie, per slot.
    pub trials: usize,
    pub seed: u64,
    pub wind: Option<Wind>,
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

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = crate::io::read_limited(path, MAX_SCENE_BYTES)
            .map_err(|source| SceneError::Io { file: path.to_path_buf(), source })?;
        Scene::from_toml_str(&text, path)
    }

    /// Parses and validates scene text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Scene, SceneError> {
        let file = parse(text, origin)?;
        Validator { file: origin }.scene(file)
    }

    /// Horizontal distance of a point from the AP (the zone is a vertical cylinder about it).
    pub fn horizontal_distance_from_ap(&self, p: &Vector3<f64>) -> f64 {
        (p.xy() - self.ap.xy()).norm()
    }

    /// Slot instants t_n = n·δt, n = 0..N−1 (the paper's n = 1..N).
    pub fn slot_time(&self, n: usize) -> f64 {
        n as f64 * self.slot_s
    }
}

fn parse(text: &str, origin: &Path) -> Result<SceneFile, SceneError> {
    let parse_error = |field: String, err: &toml::de::Error| {
        let location = err
            .span()
            .map(|span| {
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                format!("line {line}: ")
            })
            .unwrap_or_default();
        SceneError::Parse {
            file: origin.to_path_buf(),
            location,
            field,
            problem: err.message().trim().replace('\n', " "),
        }
    };
    let de = toml::Deserializer::parse(text).map_err(|e| parse_error("(syntax)".into(), &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        parse_error(field, e.inner())
    })
}

// ---------------------------------------------------------------------------------------------
// Validation.

struct Validator<'a> {
    file: &'a Path,
}

impl Validator<'_> {
    fn err(&self, field: &str, problem: impl Into<String>) -> SceneError {
        SceneError::Invalid { file: self.file.to_path_buf(), field: field.to_string(), problem: problem.into() }
    }

    fn finite(&self, field: &str, x: f64) -> Result<f64, SceneError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be a finite number, got {x}")))
        }
    }

    fn positive(&self, field: &str, x: f64) -> Result<f64, SceneError> {
        self.finite(field, x)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be positive, got {x}")))
        }
    }

    fn non_negative(&self, field: &str, x: f64) -> Result<f64, SceneError> {
        self.finite(field, x)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must not be negative, got {x}")))
        }
    }

    fn point(&self, field: &str, p: [f64; 3]) -> Result<Vector3<f64>, SceneError> {
        for (i, x) in p.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(Vector3::from(p))
    }

    fn scene(&self, f: SceneFile) -> Result<Scene, SceneError> {
        let duration_s = self.positive("mission.duration_s", f.mission.duration_s)?;
        let slot_s = self.positive("mission.slot_s", f.mission.slot_s)?;
        let ratio = duration_s / slot_s;
        let slots = ratio.round();
        if (ratio - slots).abs() > 1e-9 * ratio.max(1.0) {
            return Err(self.err(
                "mission.duration_s",
                format!("T = {duration_s} s is not a whole number of slots of {slot_s} s (T/δt = {ratio})"),
            ));
        }
        if !(3.0..=MAX_SLOTS as f64).contains(&slots) {
            return Err(self.err("mission.slot_s", format!("gives {slots} slots; this tool plans between 3 and {MAX_SLOTS}")));
        }
        let slots = slots as usize;
        let safety_distance_m = self.non_negative("mission.safety_distance_m", f.mission.safety_distance_m)?;
        let zone_radius_m = self.positive("zone.radius_m", f.zone.radius_m)?;
        let ap = self.point("ap.position_m", f.ap.position_m)?;

        let buildings = self.buildings(&f.buildings)?;
        let ues = self.ues(&f.ues, &ap, zone_radius_m)?;
        let uirs = self.uav("uirs", &f.uirs, &ap, zone_radius_m)?;
        let ucj = self.uav("ucj", &f.ucj, &ap, zone_radius_m)?;
        let separation = (uirs.start - ucj.start).norm();
        if separation < safety_distance_m {
            return Err(self.err(
                "ucj.start_m",
                format!("starts {separation:.3} m from the UIRS, closer than mission.safety_distance_m = {safety_distance_m} m"),
            ));
        }
        let bodies = uirs.body_radius_m + ucj.body_radius_m;
        if safety_distance_m < bodies {
            return Err(self.err(
                "mission.safety_distance_m",
                format!("{safety_distance_m} m is less than the two body radii together ({bodies} m): bodies could touch"),
            ));
        }
        for (i, b) in buildings.iter().enumerate() {
            let field = format!("buildings[{i}]");
            for (who, uav) in [("uirs", &uirs), ("ucj", &ucj)] {
                if b.contains(&uav.start, uav.body_radius_m) {
                    return Err(self.err(&field, format!("contains the {who} start {:?}", uav.start.as_slice())));
                }
            }
            if b.contains(&ap, 0.0) {
                return Err(self.err(&field, "contains the AP"));
            }
            if let Some(k) = ues.iter().position(|q| b.contains(q, 0.0)) {
                return Err(self.err(&field, format!("contains UE {k}")));
            }
        }

        for (field, n) in [("irs.lx", f.irs.lx), ("irs.ly", f.irs.ly)] {
            if n > MAX_IRS_SIDE {
                return Err(self.err(field, format!("{n} elements per side is more than the {MAX_IRS_SIDE} this tool allows")));
            }
        }
        let elements = f.irs.lx * f.irs.ly;
        if elements > MAX_IRS_ELEMENTS {
            return Err(self.err("irs.ly", format!("an IRS of {} × {} = {elements} elements is more than the {MAX_IRS_ELEMENTS} this tool allows", f.irs.lx, f.irs.ly)));
        }
        if elements.saturating_mul(slots) > MAX_PLAN_PHASES {
            return Err(self.err("irs.ly", format!("{elements} elements × {slots} slots = {} IRS phases in a plan is more than the {MAX_PLAN_PHASES} this tool writes", elements * slots)));
        }
        let irs = Irs {
            lx: self.count("irs.lx", f.irs.lx)?,
            ly: self.count("irs.ly", f.irs.ly)?,
            spacing_x_m: self.positive("irs.spacing_x_m", f.irs.spacing_x_m)?,
            spacing_y_m: self.positive("irs.spacing_y_m", f.irs.spacing_y_m)?,
        };
        let radio = self.radio(&f.radio)?;
        let power = PowerBudget {
            p_a_max_w: self.positive("power.p_a_max_w", f.power.p_a_max_w)?,
            p_j_max_w: self.positive("power.p_j_max_w", f.power.p_j_max_w)?,
            p_total_w: self.positive("power.p_total_w", f.power.p_total_w)?,
        };
        let epsilon = self.finite("covertness.epsilon", f.covertness.epsilon)?;
        if !(epsilon > 0.0 && epsilon < 1.0) {
            return Err(self.err("covertness.epsilon", format!("must lie in (0, 1), got {epsilon}")));
        }
        let solver = self.solver(f.solver)?;
        let simulation = self.simulation(&f.simulation)?;
        // The twin's controller (PD at ω rad/s on a semi-implicit Euler step) tracks only with
        // ω·h small; a coarser step once flew 160 m off the plan with "0 violations".
        let step_s = slot_s / simulation.physics_substeps as f64;
        let max_step_s = MAX_PHYSICS_STEP_S;
        if step_s > max_step_s * (1.0 + 1e-12) {
            let need = (slot_s / max_step_s).ceil();
            return Err(self.err(
                "simulation.physics_substeps",
                format!("a physics step of slot_s/physics_substeps = {step_s} s is too coarse for the twin's controller (at most {max_step_s} s): use at least {need} physics_substeps"),
            ));
        }
        let name = f.name.unwrap_or_else(|| {
            self.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
        });
        let scene = Scene {
            name,
            source: self.file.to_path_buf(),
            duration_s,
            slot_s,
            slots,
            safety_distance_m,
            zone_radius_m,
            ap,
            ues,
            uirs,
            ucj,
            irs,
            radio,
            power,
            epsilon,
            solver,
            simulation,
            buildings,
        };
        for (field, value, (lo, hi)) in physical_ranges(&scene) {
            if !(value >= lo && value <= hi) {
                return Err(self.err(&field, format!("{} is outside the range this tool models, [{}, {}]", readable(value), readable(lo), readable(hi))));
            }
        }
        // Derived quantities the planner divides by or takes logs of.
        for craft in Craft::BOTH {
            let u = scene.uav(craft);
            let p_max = u.propulsion.power(u.v_max_mps);
            if !(p_max.is_finite() && p_max > 0.0) {
                return Err(self.err(&format!("{}.propulsion", craft.name()), format!("gives a propulsion power of {} at v_max", readable(p_max))));
            }
        }
        Ok(scene)
    }

    fn at_most(&self, field: &str, x: f64, max: f64) -> Result<f64, SceneError> {
        if x <= max {
            Ok(x)
        } else {
            Err(self.err(field, format!("{x} is more than the {max} this tool allows")))
        }
    }

    fn count(&self, field: &str, n: usize) -> Result<usize, SceneError> {
        if n == 0 {
            Err(self.err(field, "must be at least 1"))
        } else {
            Ok(n)
        }
    }

    fn ues(&self, u: &UesFile, ap: &Vector3<f64>, zone: f64) -> Result<Vec<Vector3<f64>>, SceneError> {
        let drawn = u.count.is_some() || u.inner_radius_m.is_some() || u.outer_radius_m.is_some() || u.seed.is_some();
        let ues: Vec<Vector3<f64>> = match (&u.positions_m, drawn) {
            (Some(_), true) => {
                return Err(self.err("ues", "give either `positions_m` or `count`/`inner_radius_m`/`outer_radius_m`/`seed`, not both"))
            }
            (None, false) => {
                return Err(self.err("ues", "missing: give `positions_m`, or `count`, `inner_radius_m`, `outer_radius_m` and `seed`"))
            }
            (Some(list), false) => {
                if list.len() > MAX_UES {
                    return Err(self.err("ues.positions_m", format!("{} UEs is more than the {MAX_UES} this tool plans for", list.len())));
                }
                let mut out = Vec::with_capacity(list.len());
                for (k, p) in list.iter().enumerate() {
                    let field = format!("ues.positions_m[{k}]");
                    let q = self.point(&field, [p[0], p[1], 0.0])?;
                    out.push(q);
                }
                out
            }
            (None, true) => {
                let need = |name: &str, x: Option<f64>| x.ok_or_else(|| self.err(&format!("ues.{name}"), "missing (needed with `count`)"));
                let count = u.count.ok_or_else(|| self.err("ues.count", "missing (needed with the annulus radii)"))?;
                let inner = self.non_negative("ues.inner_radius_m", need("inner_radius_m", u.inner_radius_m)?)?;
                let outer = self.positive("ues.outer_radius_m", need("outer_radius_m", u.outer_radius_m)?)?;
                let seed = u.seed.ok_or_else(|| self.err("ues.seed", "missing (needed with `count`)"))?;
                if inner >= outer {
                    return Err(self.err("ues.inner_radius_m", format!("{inner} m must be less than ues.outer_radius_m = {outer} m")));
                }
                if outer > zone {
                    return Err(self.err("ues.outer_radius_m", format!("{outer} m reaches outside zone.radius_m = {zone} m")));
                }
                if count > MAX_UES {
                    return Err(self.err("ues.count", format!("{count} UEs is more than the {MAX_UES} this tool plans for")));
                }
                draw_annulus(count, inner, outer, seed).into_iter().map(|p| Vector3::new(ap.x + p[0], ap.y + p[1], 0.0)).collect()
            }
        };
        if ues.is_empty() {
            return Err(self.err("ues", "needs at least one UE"));
        }
        for (k, q) in ues.iter().enumerate() {
            let r = (q.xy() - ap.xy()).norm();
            if r > zone {
                return Err(self.err(
                    &format!("ues.positions_m[{k}]"),
                    format!("UE {k} lies {r:.3} m from the AP, outside zone.radius_m = {zone} m"),
                ));
            }
        }
        Ok(ues)
    }

    fn uav(&self, who: &str, u: &UavFile, ap: &Vector3<f64>, zone: f64) -> Result<Uav, SceneError> {
        let f = |name: &str| format!("{who}.{name}");
        let start = self.point(&f("start_m"), u.start_m)?;
        if start.z <= ap.z {
            return Err(self.err(&f("start_m"), format!("altitude {} m must be above the AP ({} m)", start.z, ap.z)));
        }
        let r = (start.xy() - ap.xy()).norm();
        if r > zone {
            return Err(self.err(&f("start_m"), format!("starts {r:.3} m from the AP, outside zone.radius_m = {zone} m")));
        }
        let p = &u.propulsion;
        let propulsion = Propulsion {
            blade_profile_w: self.non_negative(&f("propulsion.blade_profile_w"), p.blade_profile_w)?,
            induced_w: self.non_negative(&f("propulsion.induced_w"), p.induced_w)?,
            c0: self.non_negative(&f("propulsion.c0"), p.c0)?,
            c1: self.non_negative(&f("propulsion.c1"), p.c1)?,
            c2: self.non_negative(&f("propulsion.c2"), p.c2)?,
        };
        if propulsion.hover_power() <= 0.0 {
            return Err(self.err(&f("propulsion"), "hover power P_o + P_i must be positive (mAEE divides by it)"));
        }
        Ok(Uav {
            start,
            v_max_mps: self.positive(&f("v_max_mps"), u.v_max_mps)?,
            a_max_mps2: self.positive(&f("a_max_mps2"), u.a_max_mps2)?,
            body_radius_m: self.at_most(&f("body_radius_m"), self.positive(&f("body_radius_m"), u.body_radius_m)?, MAX_BODY_M)?,
            body_height_m: self.at_most(&f("body_height_m"), self.positive(&f("body_height_m"), u.body_height_m)?, MAX_BODY_M)?,
            mass_kg: self.positive(&f("mass_kg"), u.mass_kg)?,
            max_thrust_accel_mps2: match u.max_thrust_accel_mps2 {
                None => None,
                Some(x) if x.is_finite() && x >= u.a_max_mps2 => Some(x),
                Some(x) => return Err(self.err(&f("max_thrust_accel_mps2"), format!("must be finite and at least a_max_mps2 = {}, got {x}", u.a_max_mps2))),
            },
            propulsion,
        })
    }

    fn radio(&self, r: &RadioFile) -> Result<Radio, SceneError> {
        let carrier_hz = self.positive("radio.carrier_hz", r.carrier_hz)?;
        let bandwidth_hz = self.positive("radio.bandwidth_hz", r.bandwidth_hz)?;
        let noise_dbm = self.finite("radio.noise_dbm", r.noise_dbm)?;
        let rho = self.finite("radio.path_loss_exponent", r.path_loss_exponent)?;
        if !(2.0..=4.0).contains(&rho) {
            return Err(self.err("radio.path_loss_exponent", format!("ρ = {rho} is outside the model's range [2, 4]")));
        }
        let kappa_per_m = match (r.kappa_per_m, &r.atmosphere) {
            (Some(_), Some(_)) => return Err(self.err("radio", "give either `kappa_per_m` or `[radio.atmosphere]`, not both")),
            (None, None) => return Err(self.err("radio", "missing: give `kappa_per_m` or a `[radio.atmosphere]` table")),
            (Some(k), None) => self.non_negative("radio.kappa_per_m", k)?,
            (None, Some(a)) => {
                let h = self.finite("radio.atmosphere.humidity_percent", a.humidity_percent)?;
                if !(0.0..=100.0).contains(&h) {
                    return Err(self.err("radio.atmosphere.humidity_percent", format!("must lie in [0, 100], got {h}")));
                }
                self.positive("radio.atmosphere.temperature_k", a.temperature_k)?;
                self.positive("radio.atmosphere.pressure_pa", a.pressure_pa)?;
                let valid = a.model.valid_hz();
                if !valid.contains(&carrier_hz) {
                    return Err(self.err(
                        "radio.carrier_hz",
                        format!(
                            "the absorption model `{}` of [radio.atmosphere] holds for {}–{} GHz; got {carrier_hz} Hz (choose model = \"itu-p676\" or give kappa_per_m)",
                            a.model.name(),
                            valid.start() / 1e9,
                            valid.end() / 1e9
                        ),
                    ));
                }
                let k = thz::kappa(carrier_hz, a);
                if !(k.is_finite() && k >= 0.0) {
                    return Err(self.err("radio.atmosphere", format!("gives an unusable absorption coefficient κ = {k}")));
                }
                k
            }
        };
        Ok(Radio {
            carrier_hz,
            bandwidth_hz,
            noise_dbm,
            noise_w: thz::dbm_to_w(noise_dbm),
            propagation: Propagation { wavelength_m: thz::wavelength(carrier_hz), path_loss_exponent: rho, kappa_per_m },
            atmosphere: r.atmosphere,
        })
    }

    fn solver(&self, s: SolverSettings) -> Result<SolverSettings, SceneError> {
        self.positive("solver.outer_tolerance", s.outer_tolerance)?;
        self.positive("solver.uirs_tolerance", s.uirs_tolerance)?;
        self.positive("solver.ucj_tolerance", s.ucj_tolerance)?;
        self.count("solver.max_outer_iterations", s.max_outer_iterations)?;
        self.count("solver.max_inner_iterations", s.max_inner_iterations)?;
        crate::settings::check_starts(s.starts).map_err(|e| self.err("solver.starts", e))?;
        self.positive("solver.trust_initial_m", s.trust_initial_m)?;
        self.positive("solver.trust_min_m", s.trust_min_m)?;
        if !(s.trust_max_m >= s.trust_initial_m && s.trust_initial_m >= s.trust_min_m) {
            return Err(self.err("solver.trust_max_m", format!("needs trust_min_m ≤ trust_initial_m ≤ trust_max_m, got {} ≤ {} ≤ {}", s.trust_min_m, s.trust_initial_m, s.trust_max_m)));
        }
        if !(s.trust_grow >= 1.0 && s.trust_grow.is_finite()) {
            return Err(self.err("solver.trust_grow", format!("must be at least 1, got {}", s.trust_grow)));
        }
        if !(s.trust_shrink > 0.0 && s.trust_shrink < 1.0) {
            return Err(self.err("solver.trust_shrink", format!("must lie in (0, 1), got {}", s.trust_shrink)));
        }
        self.positive("solver.trust_log_power", s.trust_log_power)?;
        for (field, v) in [("solver.covert_slack", s.covert_slack), ("solver.linear_margin", s.linear_margin), ] {
            if !(v > 0.0 && v < 0.1) {
                return Err(self.err(field, format!("must lie in (0, 0.1), got {v}")));
            }
        }
        if !(s.kinematic_margin > 0.0 && s.kinematic_margin < 0.5) {
            return Err(self.err("solver.kinematic_margin", format!("must lie in (0, 0.5), got {}", s.kinematic_margin)));
        }
        self.positive("solver.penalty_start", s.penalty_start)?;
        if !(s.penalty_growth > 1.0 && s.penalty_growth.is_finite()) {
            return Err(self.err("solver.penalty_growth", format!("must be more than 1, got {}", s.penalty_growth)));
        }
        self.positive("solver.binary_tolerance", s.binary_tolerance)?;
        self.count("solver.max_penalty_steps", s.max_penalty_steps)?;
        crate::settings::check_position_margin(s.position_margin_m).map_err(|e| self.err("solver.position_margin_m", e))?;
        self.count("solver.schedule_power_max_steps", s.schedule_power_max_steps)?;
        self.positive("solver.schedule_power_tolerance", s.schedule_power_tolerance)?;
        self.positive("solver.paper_power_tolerance", s.paper_power_tolerance)?;
        self.count("solver.clarabel_max_iter", s.clarabel_max_iter as usize)?;
        self.positive("solver.clarabel_tol_feas", s.clarabel_tol_feas)?;
        self.positive("solver.clarabel_tol_gap", s.clarabel_tol_gap)?;
        Ok(s)
    }

    fn simulation(&self, s: &SimulationFile) -> Result<SimulationSettings, SceneError> {
        let channel_uses = match &s.channel_uses {
            ChannelUsesFile::Word(w) if w == "infinite" => ChannelUses::Infinite,
            ChannelUsesFile::Word(w) => {
                return Err(self.err("simulation.channel_uses", format!("must be a positive integer or \"infinite\", got \"{w}\"")))
            }
            ChannelUsesFile::Count(n) if *n >= 1 => ChannelUses::Finite(*n as u64),
            ChannelUsesFile::Count(n) => {
                return Err(self.err("simulation.channel_uses", format!("must be at least 1, got {n}")))
            }
        };
        if s.trials < 2 {
            return Err(self.err("simulation.trials", format!("needs at least 2 trials per hypothesis, got {}", s.trials)));
        }
        let wind = match &s.wind {
            None => None,
            Some(w) => {
                self.point("simulation.wind.mean_mps", w.mean_mps)?;
                self.non_negative("simulation.wind.gust_std_mps", w.gust_std_mps)?;
                self.positive("simulation.wind.gust_time_constant_s", w.gust_time_constant_s)?;
                self.non_negative("simulation.wind.drag_per_s", w.drag_per_s)?;
                Some(*w)
            }
        };
        if s.trials > MAX_TRIALS {
            return Err(self.err("simulation.trials", format!("{} trials per hypothesis is more than the {} this tool allows", s.trials, MAX_TRIALS)));
        }
        if s.physics_substeps > 1000 {
            return Err(self.err("simulation.physics_substeps", format!("{} steps per slot is more than the 1000 this tool allows", s.physics_substeps)));
        }
        Ok(SimulationSettings {
            physics_substeps: self.count("simulation.physics_substeps", s.physics_substeps)?,
            channel_uses,
            trials: s.trials,
            seed: s.seed,
            wind,
        })
    }

    fn buildings(&self, list: &[Building]) -> Result<Vec<Building>, SceneError> {
        for (i, b) in list.iter().enumerate() {
            let field = format!("buildings[{i}]");
            self.point(&format!("{field}.min_m"), b.min_m)?;
            self.point(&format!("{field}.max_m"), b.max_m)?;
            if (0..3).any(|a| b.min_m[a] >= b.max_m[a]) {
                return Err(self.err(&field, "min_m must be below max_m on every axis"));
            }
        }
        Ok(list.to_vec())
    }
}

/// `count` points uniform in the annulus inner ≤ r ≤ outer about the origin.
fn draw_annulus(count: usize, inner: f64, outer: f64, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let r = (inner * inner + (outer * outer - inner * inner) * rng.random::<f64>()).sqrt();
            let a = 2.0 * std::f64::consts::PI * rng.random::<f64>();
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}
