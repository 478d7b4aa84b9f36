//! The limits a scene is held to: what a 24 GiB machine plans and flies within, and each
//! numeric field's physical range.

use nalgebra::Vector3;

use super::{Craft, Scene};

/// Limits a 24 GiB machine plans and flies within: slots, IRS size (per side, in all, and
/// phases in one plan), UAV body size, and the size of a scene file.
pub const MAX_SLOTS: usize = 100_000;
pub const MAX_UES: usize = 1000;

/// The finest phase grid a surface may have (2^8 levels).
pub const MAX_PHASE_BITS: u32 = 8;
pub const MAX_IRS_SIDE: usize = 1024;
pub const MAX_IRS_ELEMENTS: usize = 10_000;
pub const MAX_PLAN_PHASES: usize = 20_000_000;
pub const MAX_BODY_M: f64 = 50.0;
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
/// The largest coordinate of any point of a scene, m: every point is refused at its own field
/// beyond it, before any distance is computed from it.
pub const MAX_COORD_M: f64 = 1e5;
/// Monte-Carlo trials per hypothesis the twin takes at most.
pub const MAX_TRIALS: usize = 10_000_000;
/// The coarsest physics step (slot_s / physics_substeps) the twin's controller tracks with
/// (it checks its own gains against it).
pub const MAX_PHYSICS_STEP_S: f64 = 0.1;

/// The tracking error that makes a closed-loop flight re-plan by default
/// (`simulation.replan_tracking_m`), m.
pub const DEFAULT_REPLAN_TRACKING_M: f64 = 1.0;
/// The closed loop's period where the twin's wind has gusts and the scene names none
/// (`simulation.replan_every_s`), s: a plan flown open loop through gusts keeps its path (the
/// reserve) but not its max–min, its UEs' shares each moved by the gusts they were served in;
/// re-planning every 3 s shares out again what the mission has delivered (docs/RESULTS.md,
/// "Closed loop": 0.984 of the plan against 0.952 open loop at mean 5 m/s and σ 2 m/s).
pub const DEFAULT_GUSTY_REPLAN_S: f64 = 3.0;
/// The tracking error, m, that a plan covert over its slots allows for beyond the reference's
/// own deviation: the twin's controller inverts its integrator, so in still air it tracks to
/// 10⁻⁹ m; in the design wind the allowance is what the autopilot's reserve holds it to
/// (`Scene::tracking_allowance_m`), and any other wind is the scene's to cover with
/// `solver.position_margin_m`.
pub const TRACKING_ALLOWANCE_M: f64 = 0.01;
/// Positions per slot at which `verify` averages covertness over the slot's motion
/// (`simulation.slot_samples`): odd, so that the waypoint is one; the default and the most.
pub const DEFAULT_SLOT_SAMPLES: usize = 21;
pub const MAX_SLOT_SAMPLES: usize = 1001;

/// The mission's ranges, checked before the slot count and the start separation are derived
/// from them (so that the field out of range is the one named).
pub fn mission_ranges(duration_s: f64, slot_s: f64, safety_distance_m: f64) -> [(&'static str, f64, (f64, f64)); 3] {
    [
        ("mission.duration_s", duration_s, (0.01, 1e5)),
        ("mission.slot_s", slot_s, (1e-3, 60.0)),
        ("mission.safety_distance_m", safety_distance_m, (0.0, 1e3)),
    ]
}

/// The zone's radius and its range.
pub fn zone_range(radius_m: f64) -> (&'static str, f64, (f64, f64)) {
    ("zone.radius_m", radius_m, (1.0, MAX_COORD_M))
}

/// The ranges of the atmosphere's inputs, checked before the κ they give (so that a pressure
/// of 10⁻³⁰⁰ Pa is named, not the NaN it makes of κ).
pub fn atmosphere_ranges(a: &crate::model::thz::Atmosphere) -> [(&'static str, f64, (f64, f64)); 3] {
    [
        ("radio.atmosphere.temperature_k", a.temperature_k, (150.0, 350.0)),
        ("radio.atmosphere.pressure_pa", a.pressure_pa, (1e3, 2e5)),
        ("radio.atmosphere.humidity_percent", a.humidity_percent, (0.0, 100.0)),
    ]
}

/// Each numeric field's physical range, as (field as the user wrote it, value, [min, max]):
/// docs/SCENES.md's table. Kept wide: what a THz UAV mission could be, not what the paper chose.
pub fn physical_ranges(s: &Scene) -> Vec<(String, f64, (f64, f64))> {
    let mut r: Vec<(String, f64, (f64, f64))> = mission_ranges(s.duration_s, s.slot_s, s.safety_distance_m)
        .into_iter()
        .map(|(f, v, range)| (f.to_string(), v, range))
        .collect();
    // The atmosphere before the κ it gives, so that a wrong temperature is named as such.
    if let Some(a) = &s.radio.atmosphere {
        r.extend(atmosphere_ranges(a).into_iter().map(|(f, v, range)| (f.to_string(), v, range)));
    }
    let (zone, radius, range) = zone_range(s.zone_radius_m);
    r.push((zone.into(), radius, range));
    let kappa = if s.radio.atmosphere.is_some() { "radio.atmosphere (the κ it gives)" } else { "radio.kappa_per_m" };
    r.extend([
        ("irs.spacing_x_m".into(), s.irs.spacing_x_m, (1e-6, 1.0)),
        ("irs.spacing_y_m".into(), s.irs.spacing_y_m, (1e-6, 1.0)),
        ("radio.carrier_hz".into(), s.radio.carrier_hz, (1e9, 1e13)),
        ("radio.bandwidth_hz".into(), s.radio.bandwidth_hz, (1e3, 1e12)),
    ]);
    if let Some((density, figure)) = s.radio.noise_density {
        r.push(("radio.noise_dbm_per_hz".into(), density, (-250.0, -100.0)));
        r.push(("radio.noise_figure_db".into(), figure, (0.0, 40.0)));
    }
    let noise = if s.radio.noise_density.is_some() {
        "radio.noise_dbm_per_hz (the σ² it gives over the bandwidth)"
    } else {
        "radio.noise_dbm"
    };
    r.extend([
        (noise.into(), s.radio.noise_dbm, (-250.0, 30.0)),
        (kappa.into(), s.radio.propagation.kappa_per_m, (0.0, 1.0)),
        ("power.p_a_max_w".into(), s.power.p_a_max_w, (1e-9, 1e4)),
        ("power.p_j_max_w".into(), s.power.p_j_max_w, (1e-9, 1e4)),
        ("power.p_total_w".into(), s.power.p_total_w, (1e-9, 1e7)),
        ("ap.position_m".into(), s.ap.abs().max(), (0.0, MAX_COORD_M)),
    ]);
    for craft in Craft::BOTH {
        let u = s.uav(craft);
        let n = craft.name();
        let p = &u.propulsion;
        r.extend([
            (format!("{n}.start_m"), u.start.abs().max(), (0.0, MAX_COORD_M)),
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
    if let Some(w) = &s.design_wind {
        r.push(("mission.design_wind.mean_mps".into(), Vector3::from(w.mean_mps).norm(), (0.0, 60.0)));
        r.push(("mission.design_wind.gust_std_mps".into(), w.gust_std_mps, (0.0, 30.0)));
        r.push(("mission.design_wind.drag_per_s".into(), w.drag_per_s, (0.0, 10.0)));
    }
    if let Some(w) = &s.simulation.wind {
        r.push(("simulation.wind.mean_mps".into(), Vector3::from(w.mean_mps).norm(), (0.0, 60.0)));
        r.push(("simulation.wind.gust_std_mps".into(), w.gust_std_mps, (0.0, 30.0)));
        r.push(("simulation.wind.gust_time_constant_s".into(), w.gust_time_constant_s, (0.01, 1e4)));
        r.push(("simulation.wind.drag_per_s".into(), w.drag_per_s, (0.0, 10.0)));
    }
    for (b, building) in s.buildings.iter().enumerate() {
        let far = building.min_m.iter().chain(&building.max_m).fold(0.0f64, |m, x| m.max(x.abs()));
        r.push((format!("buildings[{b}]"), far, (0.0, MAX_COORD_M)));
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

/// A message with every number of more than 12 characters written short ([`readable`]): a
/// value such as 1e300 printed with `{}` would be 300 digits.
pub fn short_numbers(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut token = String::new();
    let flush = |token: &mut String, out: &mut String| {
        match token.parse::<f64>() {
            Ok(x) if token.len() > 12 && x.is_finite() => out.push_str(&readable(x)),
            _ => out.push_str(token),
        }
        token.clear();
    };
    for c in message.chars() {
        let continues = c.is_ascii_digit()
            || c == '.'
            || (!token.is_empty() && matches!(c, 'e' | 'E'))
            || (matches!(c, '-' | '+') && (token.is_empty() || token.ends_with(['e', 'E'])));
        if continues {
            token.push(c);
        } else {
            flush(&mut token, &mut out);
            out.push(c);
        }
    }
    flush(&mut token, &mut out);
    out
}
