//! Derived quantities of a scene, printed by `covert-twin check`.

use serde::Serialize;

use crate::links::{Judging, SlotGains};
use crate::los::Link;
use crate::planner::starts::circles::initial_powers;
use crate::scene::{Scene, Uav};
use crate::settings::SolverSettings;

/// What `check` reports about a valid scene.
#[derive(Debug, Clone, Serialize)]
pub struct SceneSummary {
    pub name: String,
    pub slots: usize,
    pub slot_s: f64,
    pub wavelength_m: f64,
    pub kappa_per_m: f64,
    pub irs_elements: usize,
    pub noise_w: f64,
    pub noise_dbm: f64,
    /// How σ² was given: a density (dBm/Hz) and a noise figure (dB), or None for a total.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_dbm_per_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_figure_db: Option<f64>,
    /// P(0) of the UIRS, W.
    pub hover_power_w: f64,
    /// The wind plans are made for (None: still air).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub design_wind: Option<crate::scene::DesignWind>,
    /// The surface where it is not the paper's ideal one: what it is, and the aligned gain and
    /// leakage bound the planner takes, in dB below L².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceSummary>,
    /// Willies that are no UE (`[wardens]`), and what happens in flight (`[[events]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wardens: Vec<[f64; 3]>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<crate::scene::Event>,
    pub uavs: Vec<UavSummary>,
    /// Per-slot powers of the initial point (E2): p_a = p_tot/(4N), p̂_j = p_tot/(2N), capped.
    pub initial_p_a_w: f64,
    pub initial_p_j_hat_w: f64,
    /// Each UE as Bob at the start positions, with the initial powers.
    pub links: Vec<LinkBudget>,
}

#[derive(Debug, Clone, Serialize)]
pub struct UavSummary {
    pub name: String,
    pub altitude_m: f64,
    pub hover_power_w: f64,
    pub min_power_speed_mps: f64,
    pub min_power_w: f64,
    pub power_at_v_max_w: f64,
    /// The speed and acceleration plans may use: v_max and a_max less the design wind's
    /// reserve.
    pub plan_v_max_mps: f64,
    pub plan_a_max_mps2: f64,
}

/// One UE served from the start positions.
#[derive(Debug, Clone, Serialize)]
pub struct LinkBudget {
    pub ue: usize,
    pub position_m: [f64; 3],
    pub distance_uirs_m: f64,
    pub distance_ucj_m: f64,
    /// |h̃_ark|²·L² in dB (phases aligned to this UE); None where a building blocks the
    /// cascade (`cascade_blocked`).
    pub cascaded_gain_db: Option<f64>,
    /// g_jk in dB; None where a building blocks it (`jam_blocked`).
    pub jam_gain_db: Option<f64>,
    /// Received signal over the mean jamming plus noise; None where the cascade is blocked.
    pub sinr_db: Option<f64>,
    /// The link of the cascade (AP→UIRS or UIRS→UE) a building blocks, and the building.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cascade_blocked: Option<Blocked>,
    /// The building that blocks UCJ→UE.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jam_blocked: Option<Blocked>,
    pub rate_lower_bound_bps: f64,
    pub mean_rate_bps: f64,
    /// Least ζ* over the Willies with the planner's L² bound, and with the exact array factor.
    pub worst_zeta_bound: Option<f64>,
    pub worst_zeta_exact: Option<f64>,
    /// The Willie that attains `worst_zeta_bound`.
    pub strongest_willie: Option<usize>,
}

/// A link a building blocks at the start positions.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Blocked {
    #[serde(flatten)]
    pub link: Link,
    /// Index into the scene's `[[buildings]]`.
    pub building: usize,
}

impl std::fmt::Display for Blocked {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} blocked by buildings[{}]", self.link, self.building)
    }
}

fn uav_summary(name: &str, uav: &Uav) -> UavSummary {
    let (v, p) = uav.propulsion.min_power_speed(uav.v_max_mps);
    UavSummary {
        name: name.into(),
        altitude_m: uav.altitude_m(),
        hover_power_w: uav.propulsion.hover_power(),
        min_power_speed_mps: v,
        min_power_w: p,
        power_at_v_max_w: uav.propulsion.power(uav.v_max_mps),
        plan_v_max_mps: uav.plan_v_max_mps(),
        plan_a_max_mps2: uav.plan_a_max_mps2(),
    }
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

#[derive(Debug, Clone, Serialize)]
pub struct SurfaceSummary {
    pub surface: crate::model::irs::Surface,
    pub aligned_gain_db: f64,
    pub leakage_bound_db: f64,
}

impl SceneSummary {
    pub fn of(scene: &Scene, solver: &SolverSettings) -> SceneSummary {
        let (p_a, p_j) = initial_powers(scene);
        let (q_r, q_j) = (scene.uirs.start, scene.ucj.start);
        let bandwidth = scene.radio.bandwidth_hz;
        let links = (0..scene.ues.len())
            .map(|k| {
                let gains = SlotGains::aligned(scene, &q_r, &q_j, k, Judging::planned(scene, solver));
                let bob = gains.bob(scene, k, p_a, p_j);
                let willies = (0..scene.ues.len()).filter(|&m| m != k);
                let worst =
                    |f: &dyn Fn(usize) -> f64| willies.clone().map(|m| (f(m), m)).min_by(|a, b| a.0.total_cmp(&b.0));
                let bound = worst(&|m| gains.willie_bound(scene, m, p_a, p_j).zeta_star());
                let exact = worst(&|m| gains.willie_exact(scene, m, p_a, p_j).zeta_star());
                let blocked = |of: &dyn Fn(&Link) -> bool| {
                    gains.blocked.iter().find(|(l, _)| of(l)).map(|&(link, building)| Blocked { link, building })
                };
                let cascade_blocked = blocked(&|l| matches!(l, Link::ApUirs) || *l == Link::UirsUe { ue: k });
                let jam_blocked = blocked(&|l| *l == Link::UcjUe { ue: k });
                LinkBudget {
                    ue: k,
                    position_m: scene.ues[k].into(),
                    distance_uirs_m: (q_r - scene.ues[k]).norm(),
                    distance_ucj_m: (q_j - scene.ues[k]).norm(),
                    cascaded_gain_db: cascade_blocked.is_none().then(|| db(gains.cascaded[k] * gains.array[k])),
                    jam_gain_db: jam_blocked.is_none().then(|| db(gains.jam[k])),
                    sinr_db: cascade_blocked.is_none().then(|| db(bob.signal_w / (0.5 * bob.jam_peak_w + bob.noise_w))),
                    cascade_blocked,
                    jam_blocked,
                    rate_lower_bound_bps: bob.rate_lower_bound(bandwidth),
                    mean_rate_bps: bob.mean_rate(bandwidth),
                    worst_zeta_bound: bound.map(|b| b.0),
                    worst_zeta_exact: exact.map(|e| e.0),
                    strongest_willie: bound.map(|b| b.1),
                }
            })
            .collect();
        SceneSummary {
            name: scene.name.clone(),
            slots: scene.slots,
            slot_s: scene.slot_s,
            wavelength_m: scene.radio.propagation.wavelength_m,
            kappa_per_m: scene.radio.propagation.kappa_per_m,
            irs_elements: scene.irs.elements(),
            noise_w: scene.radio.noise_w,
            noise_dbm: scene.radio.noise_dbm,
            noise_dbm_per_hz: scene.radio.noise_density.map(|d| d.0),
            noise_figure_db: scene.radio.noise_density.map(|d| d.1),
            hover_power_w: scene.uirs.propulsion.hover_power(),
            design_wind: scene.design_wind,
            surface: (!scene.irs.surface.is_ideal()).then(|| {
                let l2 = (scene.irs.elements() * scene.irs.elements()) as f64;
                SurfaceSummary {
                    surface: scene.irs.surface,
                    aligned_gain_db: 10.0 * (scene.irs.aligned_gain() / l2).log10(),
                    leakage_bound_db: 10.0 * (scene.irs.leakage_bound() / l2).log10(),
                }
            }),
            wardens: scene.wardens.iter().map(|&q| q.into()).collect(),
            events: scene.events.clone(),
            uavs: vec![uav_summary("uirs", &scene.uirs), uav_summary("ucj", &scene.ucj)],
            initial_p_a_w: p_a,
            initial_p_j_hat_w: p_j,
            links,
        }
    }

    /// Human-readable form.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "scene {}: N = {} slots of {} s", self.name, self.slots, self.slot_s);
        let density = match (self.noise_dbm_per_hz, self.noise_figure_db) {
            (Some(d), Some(f)) => format!(": {d} dBm/Hz over the bandwidth, noise figure {f} dB"),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "λ = {:.6e} m, κ = {:.6e} 1/m, L = {} elements, σ² = {:.3e} W ({:.2} dBm{density})",
            self.wavelength_m, self.kappa_per_m, self.irs_elements, self.noise_w, self.noise_dbm
        );
        for u in &self.uavs {
            let _ = writeln!(
                s,
                "{}: altitude {} m, hover {:.3} W, least power {:.3} W at {:.2} m/s, {:.3} W at v_max",
                u.name, u.altitude_m, u.hover_power_w, u.min_power_w, u.min_power_speed_mps, u.power_at_v_max_w
            );
        }
        if let Some(x) = &self.surface {
            let _ = writeln!(
                s,
                "surface: {}{}; the planner takes Bob's aligned gain {:.2} dB and the leakage bound {:.2} dB against L²",
                x.surface,
                if x.surface.phase_error_std_rad > 0.0 { " (the errors the twin's alone)" } else { "" },
                x.aligned_gain_db,
                x.leakage_bound_db
            );
        }
        for (w, q) in self.wardens.iter().enumerate() {
            let _ = writeln!(s, "warden {w}: a Willie in every slot at ({:.1}, {:.1}) m", q[0], q[1]);
        }
        for e in &self.events {
            let what = match e.what {
                crate::scene::Happening::WillieAppears { position_m: q } => {
                    format!("a Willie appears at ({:.1}, {:.1}) m", q.x, q.y)
                }
                crate::scene::Happening::UeLeaves { ue } => format!("UE {ue} leaves"),
            };
            let _ = writeln!(s, "event at {} s: {what} (flown by the twin; plans do not see it)", e.at_s);
        }
        if let Some(w) = &self.design_wind {
            let _ = writeln!(
                s,
                "design wind: mean {:?} m/s, gusts σ {} m/s, drag {}/s (propulsion at the airspeed, the gusts' mean counted)",
                w.mean_mps, w.gust_std_mps, w.drag_per_s
            );
            for u in &self.uavs {
                let _ = writeln!(
                    s,
                    "{}: plans keep a reserve for the autopilot: v ≤ {:.3} m/s, ‖a‖ ≤ {:.3} m/s²",
                    u.name, u.plan_v_max_mps, u.plan_a_max_mps2
                );
            }
        }
        let _ = writeln!(
            s,
            "initial powers: p_a = {:.4e} W, p̂_j = {:.4e} W per slot",
            self.initial_p_a_w, self.initial_p_j_hat_w
        );
        let _ = writeln!(s, "UE  d_UIRS[m]  d_UCJ[m]  cascaded[dB]  jam[dB]  SINR[dB]  R_lb[Mb/s]  E[R][Mb/s]  min ζ* (L² / exact)  Willie");
        for l in &self.links {
            let z = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.4}"));
            let dbs = |x: Option<f64>| x.map_or("blocked".to_string(), |v| format!("{v:.2}"));
            let blocked: Vec<String> =
                [l.cascade_blocked, l.jam_blocked].iter().flatten().map(|b| b.to_string()).collect();
            let _ = writeln!(
                s,
                "{:<3} {:>9.2} {:>9.2} {:>13} {:>8} {:>9} {:>11.4} {:>11.4}  {:>8} / {:<8}  {}{}",
                l.ue,
                l.distance_uirs_m,
                l.distance_ucj_m,
                dbs(l.cascaded_gain_db),
                dbs(l.jam_gain_db),
                l.sinr_db.map_or("-".to_string(), |v| format!("{v:.2}")),
                l.rate_lower_bound_bps / 1e6,
                l.mean_rate_bps / 1e6,
                z(l.worst_zeta_bound),
                z(l.worst_zeta_exact),
                l.strongest_willie.map_or("-".into(), |m| m.to_string()),
                if blocked.is_empty() { String::new() } else { format!("  ({})", blocked.join("; ")) }
            );
        }
        s
    }
}
