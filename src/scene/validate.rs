//! Validation: a parsed scene file into a [`Scene`], every error naming the file, the field
//! and what is wrong with it.

use std::path::Path;

use nalgebra::Vector3;
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::domain::*;
use super::file::*;
use super::limits::*;
use super::{Scene, SceneError};
use crate::model::irs::{Amplitude, Surface};
use crate::model::radiometer::ChannelUses;
use crate::model::thz::{self, Propagation};
use crate::model::{Irs, Propulsion, Reserve};
use crate::settings::SolverSettings;

pub(super) struct Validator<'a> {
    pub(super) file: &'a Path,
}

impl Validator<'_> {
    fn err(&self, field: &str, problem: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            problem: short_numbers(&problem.into()),
        }
    }

    /// A value inside its physical range (limits.rs).
    fn within(&self, field: &str, value: f64, (lo, hi): (f64, f64)) -> Result<(), SceneError> {
        if value >= lo && value <= hi {
            Ok(())
        } else {
            Err(self.err(
                field,
                format!(
                    "{} is outside the range this tool models, [{}, {}]",
                    readable(value),
                    readable(lo),
                    readable(hi)
                ),
            ))
        }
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

    /// A point, each coordinate finite and within ±MAX_COORD_M, named by its own index.
    fn point(&self, field: &str, p: [f64; 3]) -> Result<Vector3<f64>, SceneError> {
        for (i, x) in p.iter().enumerate() {
            let at = format!("{field}[{i}]");
            self.finite(&at, *x)?;
            self.within(&at, *x, (-MAX_COORD_M, MAX_COORD_M))?;
        }
        Ok(Vector3::from(p))
    }

    pub(super) fn scene(&self, f: SceneFile) -> Result<(Scene, SolverSettings), SceneError> {
        let duration_s = self.positive("mission.duration_s", f.mission.duration_s)?;
        let slot_s = self.positive("mission.slot_s", f.mission.slot_s)?;
        for (field, value, range) in mission_ranges(duration_s, slot_s, f.mission.safety_distance_m) {
            self.within(field, value, range)?;
        }
        let ratio = duration_s / slot_s;
        let slots = ratio.round();
        if (ratio - slots).abs() > 1e-9 * ratio.max(1.0) {
            return Err(self.err(
                "mission.duration_s",
                format!("T = {duration_s} s is not a whole number of slots of {slot_s} s (T/δt = {ratio})"),
            ));
        }
        if !(3.0..=MAX_SLOTS as f64).contains(&slots) {
            return Err(
                self.err("mission.slot_s", format!("gives {slots} slots; this tool plans between 3 and {MAX_SLOTS}"))
            );
        }
        let slots = slots as usize;
        let safety_distance_m = self.non_negative("mission.safety_distance_m", f.mission.safety_distance_m)?;
        let zone_radius_m = self.positive("zone.radius_m", f.zone.radius_m)?;
        // In range before the UEs and the starts are measured against it.
        let (field, value, range) = zone_range(zone_radius_m);
        self.within(field, value, range)?;
        let ap = self.point("ap.position_m", f.ap.position_m)?;

        let buildings = self.buildings(&f.buildings)?;
        let ues = self.ues(&f.ues, &ap, zone_radius_m)?;
        let wardens = match &f.wardens {
            None => Vec::new(),
            Some(w) => self.wardens(w.positions_m.as_deref().unwrap_or_default(), &ap, zone_radius_m, ues.len())?,
        };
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
                format!(
                    "{safety_distance_m} m is less than the two body radii together ({bodies} m): bodies could touch"
                ),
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
            if let Some(w) = wardens.iter().position(|q| b.contains(q, 0.0)) {
                return Err(self.err(&field, format!("contains warden {w}")));
            }
        }

        for (field, n) in [("irs.lx", f.irs.lx), ("irs.ly", f.irs.ly)] {
            if n > MAX_IRS_SIDE {
                return Err(
                    self.err(field, format!("{n} elements per side is more than the {MAX_IRS_SIDE} this tool allows"))
                );
            }
        }
        let elements = f.irs.lx * f.irs.ly;
        if elements > MAX_IRS_ELEMENTS {
            return Err(self.err(
                "irs.ly",
                format!(
                    "an IRS of {} × {} = {elements} elements is more than the {MAX_IRS_ELEMENTS} this tool allows",
                    f.irs.lx, f.irs.ly
                ),
            ));
        }
        if elements.saturating_mul(slots) > MAX_PLAN_PHASES {
            return Err(self.err("irs.ly", format!("{elements} elements × {slots} slots = {} IRS phases in a plan is more than the {MAX_PLAN_PHASES} this tool writes", elements * slots)));
        }
        let irs = Irs {
            lx: self.count("irs.lx", f.irs.lx)?,
            ly: self.count("irs.ly", f.irs.ly)?,
            spacing_x_m: self.positive("irs.spacing_x_m", f.irs.spacing_x_m)?,
            spacing_y_m: self.positive("irs.spacing_y_m", f.irs.spacing_y_m)?,
            surface: self.surface(
                "irs",
                &SurfaceFile {
                    phase_bits: f.irs.phase_bits,
                    amplitude: f.irs.amplitude,
                    phase_error_std_rad: f.irs.phase_error_std_rad,
                },
            )?,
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
        let design_wind = self.design_wind(f.mission.design_wind, simulation.wind)?;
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
        let name = f
            .name
            .unwrap_or_else(|| self.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
        let mut scene = Scene {
            name,
            source: self.file.to_path_buf(),
            duration_s,
            slot_s,
            slots,
            safety_distance_m,
            zone_radius_m,
            ap,
            ues,
            wardens,
            uirs,
            ucj,
            irs,
            radio,
            power,
            epsilon,
            design_wind,
            simulation,
            buildings,
            leg: None,
            events: Vec::new(),
        };
        scene.events = self.events(&f.events, &scene)?;
        for (field, value, range) in physical_ranges(&scene) {
            self.within(&field, value, range)?;
        }
        // Errors of the reserve name the table the design wind came from.
        let wind_table = if f.mission.design_wind.is_some() { "mission.design_wind" } else { "simulation.wind" };
        scene.uirs.reserve = self.reserve(&scene, Craft::Uirs, wind_table)?;
        scene.ucj.reserve = self.reserve(&scene, Craft::Ucj, wind_table)?;
        // What the twin flies must meet what the plan meets (one pass mark): the flown
        // reference leaves each waypoint by up to a_max·δt²/8 and tracks to within the
        // allowance, so the pinned starts need that room from D_s and from the ground.
        let allowance = scene.waypoint_deviation_m() + scene.tracking_allowance_m();
        let separation = (scene.uirs.start - scene.ucj.start).norm();
        let need = scene.safety_distance_m + 2.0 * allowance;
        if scene.safety_distance_m > 0.0 && separation < need {
            return Err(self.err(
                "ucj.start_m",
                format!("starts {separation:.3} m from the UIRS; with mission.safety_distance_m = {} m the flown UAVs need {need:.3} m there (each may leave its waypoint by a_max·δt²/8 + {:.4} m = {allowance:.4} m)", scene.safety_distance_m, scene.tracking_allowance_m()),
            ));
        }
        for craft in Craft::BOTH {
            let u = scene.uav(craft);
            let floor = 0.5 * u.body_height_m + scene.tracking_allowance_m();
            if u.start.z < floor {
                return Err(self.err(
                    &format!("{}.start_m", craft.name()),
                    format!(
                        "altitude {} m puts the body ({} m tall) on the ground: fly at least {floor} m up",
                        readable(u.start.z),
                        u.body_height_m
                    ),
                ));
            }
        }
        // Derived quantities the planner divides by or takes logs of.
        for craft in Craft::BOTH {
            let u = scene.uav(craft);
            let p_max = u.propulsion.power(u.v_max_mps);
            if !(p_max.is_finite() && p_max > 0.0) {
                return Err(self.err(
                    &format!("{}.propulsion", craft.name()),
                    format!("gives a propulsion power of {} at v_max", readable(p_max)),
                ));
            }
        }
        Ok((scene, solver))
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
                return Err(self.err(
                    "ues",
                    "give either `positions_m` or `count`/`inner_radius_m`/`outer_radius_m`/`seed`, not both",
                ))
            }
            (None, false) => {
                return Err(self.err(
                    "ues",
                    "missing: give `positions_m`, or `count`, `inner_radius_m`, `outer_radius_m` and `seed`",
                ))
            }
            (Some(list), false) => {
                if list.len() > MAX_UES {
                    return Err(self.err(
                        "ues.positions_m",
                        format!("{} UEs is more than the {MAX_UES} this tool plans for", list.len()),
                    ));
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
                let need = |name: &str, x: Option<f64>| {
                    x.ok_or_else(|| self.err(&format!("ues.{name}"), "missing (needed with `count`)"))
                };
                let count = u.count.ok_or_else(|| self.err("ues.count", "missing (needed with the annulus radii)"))?;
                let inner = self.non_negative("ues.inner_radius_m", need("inner_radius_m", u.inner_radius_m)?)?;
                let outer = self.positive("ues.outer_radius_m", need("outer_radius_m", u.outer_radius_m)?)?;
                let seed = u.seed.ok_or_else(|| self.err("ues.seed", "missing (needed with `count`)"))?;
                if inner >= outer {
                    return Err(self.err(
                        "ues.inner_radius_m",
                        format!("{inner} m must be less than ues.outer_radius_m = {outer} m"),
                    ));
                }
                if outer > zone {
                    return Err(
                        self.err("ues.outer_radius_m", format!("{outer} m reaches outside zone.radius_m = {zone} m"))
                    );
                }
                if count > MAX_UES {
                    return Err(
                        self.err("ues.count", format!("{count} UEs is more than the {MAX_UES} this tool plans for"))
                    );
                }
                draw_annulus(count, inner, outer, seed)
                    .into_iter()
                    .map(|p| Vector3::new(ap.x + p[0], ap.y + p[1], 0.0))
                    .collect()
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

    /// A surface's keys under `table` (`irs`, `simulation.surface`).
    pub(super) fn surface(&self, table: &str, f: &SurfaceFile) -> Result<Surface, SceneError> {
        let field = |name: &str| format!("{table}.{name}");
        let phase_bits = match f.phase_bits {
            None => None,
            Some(b) if (1..=MAX_PHASE_BITS as i64).contains(&b) => Some(b as u32),
            Some(b) => {
                return Err(self.err(
                    &field("phase_bits"),
                    format!("must be a whole number of bits in 1..={MAX_PHASE_BITS}, got {b}"),
                ))
            }
        };
        let amplitude = match &f.amplitude {
            None => Amplitude::Ideal,
            Some(a) => {
                let key = |name: &str| format!("{table}.amplitude.{name}");
                match a.model.as_str() {
                    "ideal" => {
                        for (name, x) in [
                            ("beta_min", a.beta_min),
                            ("phase_offset_rad", a.phase_offset_rad),
                            ("steepness", a.steepness),
                        ] {
                            if x.is_some() {
                                return Err(self.err(&key(name), "is not a field of the \"ideal\" model"));
                            }
                        }
                        Amplitude::Ideal
                    }
                    "practical" => {
                        let need = |name: &str, x: Option<f64>| {
                            x.ok_or_else(|| self.err(&key(name), "missing (the \"practical\" model needs it)"))
                        };
                        let beta_min = self.finite(&key("beta_min"), need("beta_min", a.beta_min)?)?;
                        self.within(&key("beta_min"), beta_min, (0.0, 1.0))?;
                        let phase_offset_rad =
                            self.finite(&key("phase_offset_rad"), need("phase_offset_rad", a.phase_offset_rad)?)?;
                        self.within(
                            &key("phase_offset_rad"),
                            phase_offset_rad,
                            (-2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI),
                        )?;
                        let steepness = self.finite(&key("steepness"), need("steepness", a.steepness)?)?;
                        self.within(&key("steepness"), steepness, (0.0, 100.0))?;
                        Amplitude::Practical { beta_min, phase_offset_rad, steepness }
                    }
                    other => {
                        return Err(
                            self.err(&key("model"), format!("must be \"ideal\" or \"practical\", got \"{other}\""))
                        )
                    }
                }
            }
        };
        let phase_error_std_rad = match f.phase_error_std_rad {
            None => 0.0,
            Some(x) => {
                let x = self.non_negative(&field("phase_error_std_rad"), x)?;
                self.within(&field("phase_error_std_rad"), x, (0.0, std::f64::consts::PI))?;
                x
            }
        };
        Ok(Surface { phase_bits, amplitude, phase_error_std_rad, phase_error_seed: None })
    }

    /// Ground positions in the zone, named `field[i]`.
    fn ground(
        &self,
        field: &str,
        what: &str,
        p: [f64; 2],
        ap: &Vector3<f64>,
        zone: f64,
    ) -> Result<Vector3<f64>, SceneError> {
        let q = self.point(field, [p[0], p[1], 0.0])?;
        let r = (q.xy() - ap.xy()).norm();
        if r > zone {
            return Err(self.err(field, format!("{what} lies {r:.3} m from the AP, outside zone.radius_m = {zone} m")));
        }
        Ok(q)
    }

    fn wardens(
        &self,
        list: &[[f64; 2]],
        ap: &Vector3<f64>,
        zone: f64,
        ues: usize,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        if ues + list.len() > MAX_UES {
            return Err(self.err(
                "wardens.positions_m",
                format!(
                    "{ues} UEs and {} wardens are more than the {MAX_UES} listeners this tool plans for",
                    list.len()
                ),
            ));
        }
        list.iter()
            .enumerate()
            .map(|(w, &p)| self.ground(&format!("wardens.positions_m[{w}]"), &format!("warden {w}"), p, ap, zone))
            .collect()
    }

    /// The events in time order, each inside the mission, a UE leaving at most once and one
    /// UE staying to the end.
    fn events(&self, list: &[EventFile], scene: &Scene) -> Result<Vec<Event>, SceneError> {
        let k = scene.ues.len();
        let mut events = Vec::with_capacity(list.len());
        let mut leaving = vec![false; k];
        let mut appearing = 0;
        for (i, e) in list.iter().enumerate() {
            let field = |name: &str| format!("events[{i}].{name}");
            let at_s = self.non_negative(&field("at_s"), e.at_s)?;
            if at_s >= scene.duration_s {
                return Err(self.err(
                    &field("at_s"),
                    format!("{at_s} s is not within the mission (mission.duration_s = {} s)", scene.duration_s),
                ));
            }
            let unused = |name: &str| self.err(&field(name), format!("is not a field of a \"{}\" event", e.kind));
            let what = match e.kind.as_str() {
                "willie_appears" => {
                    if e.ue.is_some() {
                        return Err(unused("ue"));
                    }
                    let p = e.position_m.ok_or_else(|| {
                        self.err(&field("position_m"), "missing (a \"willie_appears\" event needs it)")
                    })?;
                    let q = self.ground(&field("position_m"), "the Willie", p, &scene.ap, scene.zone_radius_m)?;
                    if let Some(b) = scene.buildings.iter().position(|b| b.contains(&q, 0.0)) {
                        return Err(self.err(&field("position_m"), format!("lies inside buildings[{b}]")));
                    }
                    appearing += 1;
                    Happening::WillieAppears { position_m: q }
                }
                "ue_leaves" => {
                    if e.position_m.is_some() {
                        return Err(unused("position_m"));
                    }
                    let ue = e.ue.ok_or_else(|| self.err(&field("ue"), "missing (a \"ue_leaves\" event needs it)"))?;
                    if !(0..k as i64).contains(&ue) {
                        return Err(
                            self.err(&field("ue"), format!("there is no UE {ue} (the scene has UEs 0..{})", k - 1))
                        );
                    }
                    let ue = ue as usize;
                    if std::mem::replace(&mut leaving[ue], true) {
                        return Err(self.err(&field("ue"), format!("UE {ue} leaves twice")));
                    }
                    Happening::UeLeaves { ue }
                }
                other => {
                    return Err(self
                        .err(&field("kind"), format!("must be \"willie_appears\" or \"ue_leaves\", got \"{other}\"")))
                }
            };
            events.push(Event { at_s, what });
        }
        if k > 0 && leaving.iter().all(|&l| l) {
            return Err(self.err("events", "every UE leaves: the mission would serve no one"));
        }
        if scene.listener_count() + appearing > MAX_UES {
            return Err(self.err(
                "events",
                format!("{appearing} Willies appearing make more than the {MAX_UES} listeners this tool plans for"),
            ));
        }
        events.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
        Ok(events)
    }

    fn uav(&self, who: &str, u: &UavFile, ap: &Vector3<f64>, zone: f64) -> Result<Uav, SceneError> {
        let f = |name: &str| format!("{who}.{name}");
        let start = self.point(&f("start_m"), u.start_m)?;
        if start.z <= ap.z {
            return Err(self.err(&f("start_m"), format!("altitude {} m must be above the AP ({} m)", start.z, ap.z)));
        }
        let r = (start.xy() - ap.xy()).norm();
        if r > zone {
            return Err(
                self.err(&f("start_m"), format!("starts {r:.3} m from the AP, outside zone.radius_m = {zone} m"))
            );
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
            body_radius_m: self.at_most(
                &f("body_radius_m"),
                self.positive(&f("body_radius_m"), u.body_radius_m)?,
                MAX_BODY_M,
            )?,
            body_height_m: self.at_most(
                &f("body_height_m"),
                self.positive(&f("body_height_m"), u.body_height_m)?,
                MAX_BODY_M,
            )?,
            mass_kg: self.positive(&f("mass_kg"), u.mass_kg)?,
            max_thrust_accel_mps2: match u.max_thrust_accel_mps2 {
                None => None,
                Some(x) if x.is_finite() && x >= u.a_max_mps2 => Some(x),
                Some(x) => {
                    return Err(self.err(
                        &f("max_thrust_accel_mps2"),
                        format!("must be finite and at least a_max_mps2 = {}, got {x}", u.a_max_mps2),
                    ))
                }
            },
            propulsion,
            reserve: Reserve::default(),
        })
    }

    /// σ² in dBm: `noise_dbm`, or `noise_dbm_per_hz` + 10·log10(W) + `noise_figure_db`
    /// (default 0 dB); with the density and the figure where the file gave them.
    fn noise(&self, r: &RadioFile, bandwidth_hz: f64) -> Result<(f64, Option<(f64, f64)>), SceneError> {
        match (r.noise_dbm, r.noise_dbm_per_hz) {
            (Some(_), Some(_)) => Err(self.err("radio", "give either `noise_dbm` (σ² as a total power) or `noise_dbm_per_hz` (a density over the bandwidth), not both")),
            (None, None) => Err(self.err("radio", "missing: give `noise_dbm` (σ² as a total power) or `noise_dbm_per_hz` (a density over the bandwidth, with `noise_figure_db`)")),
            (Some(n), None) => match r.noise_figure_db {
                Some(_) => Err(self.err("radio.noise_figure_db", "applies to `noise_dbm_per_hz` only: `noise_dbm` is σ² itself")),
                None => Ok((self.finite("radio.noise_dbm", n)?, None)),
            },
            (None, Some(d)) => {
                let d = self.finite("radio.noise_dbm_per_hz", d)?;
                let f = self.finite("radio.noise_figure_db", r.noise_figure_db.unwrap_or(0.0))?;
                Ok((d + 10.0 * bandwidth_hz.log10() + f, Some((d, f))))
            }
        }
    }

    fn radio(&self, r: &RadioFile) -> Result<Radio, SceneError> {
        let carrier_hz = self.positive("radio.carrier_hz", r.carrier_hz)?;
        let bandwidth_hz = self.positive("radio.bandwidth_hz", r.bandwidth_hz)?;
        let (noise_dbm, noise_density) = self.noise(r, bandwidth_hz)?;
        let rho = self.finite("radio.path_loss_exponent", r.path_loss_exponent)?;
        if !(2.0..=4.0).contains(&rho) {
            return Err(self.err("radio.path_loss_exponent", format!("ρ = {rho} is outside the model's range [2, 4]")));
        }
        let kappa_per_m = match (r.kappa_per_m, &r.atmosphere) {
            (Some(_), Some(_)) => {
                return Err(self.err("radio", "give either `kappa_per_m` or `[radio.atmosphere]`, not both"))
            }
            (None, None) => {
                return Err(self.err("radio", "missing: give `kappa_per_m` or a `[radio.atmosphere]` table"))
            }
            (Some(k), None) => self.non_negative("radio.kappa_per_m", k)?,
            (None, Some(a)) => {
                for (field, value, range) in atmosphere_ranges(a) {
                    self.finite(field, value)?;
                    self.within(field, value, range)?;
                }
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
                    return Err(
                        self.err("radio.atmosphere", format!("gives an unusable absorption coefficient κ = {k}"))
                    );
                }
                k
            }
        };
        Ok(Radio {
            carrier_hz,
            bandwidth_hz,
            noise_dbm,
            noise_w: thz::dbm_to_w(noise_dbm),
            noise_density,
            propagation: Propagation {
                wavelength_m: thz::wavelength(carrier_hz),
                path_loss_exponent: rho,
                kappa_per_m,
            },
            atmosphere: r.atmosphere,
        })
    }

    /// `[solver]`, by its own [`SolverSettings::validate`], the field named under `solver.`.
    fn solver(&self, s: SolverSettings) -> Result<SolverSettings, SceneError> {
        s.validate().map_err(|e| self.err(&format!("solver.{}", e.field), e.problem))?;
        Ok(s)
    }

    fn simulation(&self, s: &SimulationFile) -> Result<SimulationSettings, SceneError> {
        let channel_uses = match &s.channel_uses {
            ChannelUsesFile::Word(w) if w == "infinite" => ChannelUses::Infinite,
            ChannelUsesFile::Word(w) => {
                return Err(self.err(
                    "simulation.channel_uses",
                    format!("must be a positive integer or \"infinite\", got \"{w}\""),
                ))
            }
            ChannelUsesFile::Count(n) if *n >= 1 => ChannelUses::Finite(*n as u64),
            ChannelUsesFile::Count(n) => {
                return Err(self.err("simulation.channel_uses", format!("must be at least 1, got {n}")))
            }
        };
        if s.trials < 2 {
            return Err(
                self.err("simulation.trials", format!("needs at least 2 trials per hypothesis, got {}", s.trials))
            );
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
            return Err(self.err(
                "simulation.trials",
                format!("{} trials per hypothesis is more than the {} this tool allows", s.trials, MAX_TRIALS),
            ));
        }
        if s.physics_substeps > 1000 {
            return Err(self.err(
                "simulation.physics_substeps",
                format!("{} steps per slot is more than the 1000 this tool allows", s.physics_substeps),
            ));
        }
        let slot_samples = s.slot_samples.unwrap_or(DEFAULT_SLOT_SAMPLES);
        if !(3..=MAX_SLOT_SAMPLES).contains(&slot_samples) || slot_samples % 2 == 0 {
            return Err(self.err(
                "simulation.slot_samples",
                format!(
                    "must be odd and in 3..={MAX_SLOT_SAMPLES} (the waypoint is the middle one), got {slot_samples}"
                ),
            ));
        }
        Ok(SimulationSettings {
            physics_substeps: self.count("simulation.physics_substeps", s.physics_substeps)?,
            slot_samples,
            channel_uses,
            trials: s.trials,
            seed: s.seed,
            wind,
            replan_every_s: self.replan_every_s(s.replan_every_s, wind)?,
            surface: s.surface.as_ref().map(|f| self.surface("simulation.surface", f)).transpose()?,
            replan_tracking_m: self.positive(
                "simulation.replan_tracking_m",
                s.replan_tracking_m.unwrap_or(super::DEFAULT_REPLAN_TRACKING_M),
            )?,
        })
    }

    /// The closed loop's period: the scene's, none where it is 0 (open loop), and by default
    /// [`DEFAULT_GUSTY_REPLAN_S`] where the twin's wind has gusts that drag pushes with.
    fn replan_every_s(&self, given: Option<f64>, wind: Option<Wind>) -> Result<Option<f64>, SceneError> {
        match given {
            Some(0.0) => Ok(None),
            Some(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
            Some(x) => {
                Err(self.err("simulation.replan_every_s", format!("must be positive, or 0 for open loop, got {x}")))
            }
            None => Ok(wind.filter(|&w| DesignWind::from(w).has_gusts()).map(|_| super::DEFAULT_GUSTY_REPLAN_S)),
        }
    }

    /// The wind plans are made for: `[mission.design_wind]`, or the twin's `[simulation.wind]`;
    /// None where it changes nothing a plan counts (no mean, and no gust that drag pushes with).
    fn design_wind(&self, given: Option<DesignWind>, twin: Option<Wind>) -> Result<Option<DesignWind>, SceneError> {
        let w = match given {
            Some(w) => {
                self.point("mission.design_wind.mean_mps", w.mean_mps)?;
                self.non_negative("mission.design_wind.gust_std_mps", w.gust_std_mps)?;
                self.non_negative("mission.design_wind.drag_per_s", w.drag_per_s)?;
                w
            }
            None => match twin {
                Some(w) => DesignWind::from(w),
                None => return Ok(None),
            },
        };
        Ok((!w.is_still()).then_some(w))
    }

    /// What plans leave of a UAV's v_max and a_max in the design wind: the autopilot's
    /// reserve against its gusts ([`Reserve::for_gusts`]), and what the thrust needs beyond
    /// the acceleration, ‖a‖ + k·(‖v‖ + ‖w̄‖) within the authority less the gusts' share.
    fn reserve(&self, scene: &Scene, craft: Craft, wind_table: &str) -> Result<Reserve, SceneError> {
        let Some(w) = scene.design_wind else { return Ok(Reserve::default()) };
        let u = scene.uav(craft);
        let gusts = Reserve::for_gusts(w.gust_std_mps, w.drag_per_s);
        let v = u.v_max_mps - gusts.speed_mps;
        let authority = scene.thrust_authority_mps2(craft);
        let thrust = authority - gusts.accel_mps2 - w.drag_per_s * (v + Vector3::from(w.mean_mps).norm());
        let a = (u.a_max_mps2 - gusts.accel_mps2).min(thrust);
        // A plan needs room to turn and to stop; a tenth of the vehicle's limits at least.
        let (name, need) = (craft.name(), 0.1);
        if v < need * u.v_max_mps {
            return Err(self.err(&format!("{wind_table}.gust_std_mps"), format!("gusts of σ {} m/s through drag {}/s need a speed reserve of {} m/s, which leaves {name}'s plans less than {need} of v_max_mps = {} m/s", readable(w.gust_std_mps), readable(w.drag_per_s), readable(gusts.speed_mps), readable(u.v_max_mps))));
        }
        if a < need * u.a_max_mps2 {
            let (field, why) = if u.a_max_mps2 - gusts.accel_mps2 < need * u.a_max_mps2 {
                (
                    format!("{wind_table}.gust_std_mps"),
                    format!(
                        "a gust reserve of {} m/s² (gusts of σ {} m/s through drag {}/s)",
                        readable(gusts.accel_mps2),
                        readable(w.gust_std_mps),
                        readable(w.drag_per_s)
                    ),
                )
            } else {
                (format!("{name}.max_thrust_accel_mps2"), format!("the thrust authority of {} m/s² less the gust reserve ({} m/s²) and the drag at v_max in the design mean wind", readable(authority), readable(gusts.accel_mps2)))
            };
            return Err(self.err(
                &field,
                format!(
                    "{why} leaves {name}'s plans {} m/s², less than {need} of a_max_mps2 = {} m/s²",
                    readable(a.max(0.0)),
                    readable(u.a_max_mps2)
                ),
            ));
        }
        // The gusts' own reserve where the thrust does not bind (exactly, not a_max − a).
        let accel_mps2 =
            if thrust < u.a_max_mps2 - gusts.accel_mps2 { u.a_max_mps2 - thrust } else { gusts.accel_mps2 };
        Ok(Reserve { speed_mps: gusts.speed_mps, accel_mps2 })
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
