//! The links of one slot for given UAV positions: the gains every stage evaluates with the
//! same formulas (planner, verifier, twin), line of sight included ([`crate::los`]): a link
//! a building blocks has gain 0, so Bob's rate needs AP→UIRS and UIRS→Bob clear, a Willie
//! whose UIRS path is blocked hears no leakage, and one whose UCJ path is blocked gets no
//! jamming (its ζ* is 0 if it hears the UIRS).

use nalgebra::Vector3;
use serde::Serialize;

use crate::los::{self, Link};
use crate::model::{BobLink, WillieLink};
use crate::scene::Scene;
use crate::settings::{Covertness, SolverSettings};

/// How covertness is judged, which the caller says (the planner its settings, the verifier
/// and the twin the plan's): the leakage a Willie is taken to hear, and the position margin
/// the worst-case gains cover.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Judging {
    pub covertness: Covertness,
    pub margin_m: f64,
}

impl Judging {
    /// The L² bound, no margin: for what does not depend on how covertness is judged (Bob's
    /// rate).
    pub const NOMINAL: Judging = Judging { covertness: Covertness::Bound, margin_m: 0.0 };

    /// As a plan's (or the planner's) settings say.
    pub fn of(solver: &SolverSettings) -> Judging {
        Judging { covertness: solver.covertness, margin_m: solver.position_margin_m }
    }
}

/// Power gains toward every UE in one slot.
#[derive(Debug, Clone, Serialize)]
pub struct SlotGains {
    /// |h̃_ark|²: the cascaded gain before the array factor.
    pub cascaded: Vec<f64>,
    /// |e_kᴴΦe_a|² with the slot's phases (L² at the UE they are aligned to).
    pub array: Vec<f64>,
    /// g_jk: UCJ → UE.
    pub jam: Vec<f64>,
    /// The links a building blocks (their gains above are 0), with the building's index.
    pub blocked: Vec<(Link, usize)>,
    /// How covertness is judged with these gains.
    pub judging: Judging,
    /// With `solver.position_margin_m` > 0: the worst case of each over that displacement of
    /// both UAVs, which the covertness constraint then takes.
    pub worst: Option<Worst>,
}

/// Gains toward every UE at their worst over displacements of the UIRS and the UCJ by up to
/// r from the slot's positions: the largest cascaded gain and array factor, the smallest
/// jamming gain. Rigorous bounds, not samples:
/// - the array factor: a displacement δ turns the unit directions AP→IRS and IRS→UE by at
///   most asin(r/d) each, so element l's phase (taken about the array's centre, as |S| does
///   not see a common phase) moves by Δ_l ≤ (2π/λ)|o_l − o_c|(asin(r/d_a) + asin(r/d_k)), and
///   |S'| ≤ |S| + Σ_l 2|sin(Δ_l/2)| (triangle inequality), capped at L;
/// - the path losses d^{−ρ}e^{−κd} fall with distance: the cascaded gain at d_a − r, d_k − r,
///   the jamming gain at d_jk + r;
/// - line of sight: a jamming path that some move within r could block has worst gain 0; a
///   cascaded path is taken as blocked only where every such move leaves it blocked.
///
/// The UAVs' attitude, and any error in the UEs' positions, are not covered.
#[derive(Debug, Clone, Serialize)]
pub struct Worst {
    pub cascaded: Vec<f64>,
    pub array: Vec<f64>,
    pub jam: Vec<f64>,
}

impl Worst {
    /// From the slot's positions and its nominal array factors |e_kᴴΦe_a|² toward every UE
    /// (`SlotGains::array` for the same phases).
    pub fn new(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, array: &[f64], r: f64) -> Worst {
        let prop = &scene.radio.propagation;
        let lambda = prop.wavelength_m;
        let irs = &scene.irs;
        let offsets = irs.offsets();
        let centre = offsets.iter().fold(Vector3::zeros(), |a, o| a + o) / offsets.len().max(1) as f64;
        let turn = |d: f64| if r < d { (r / d).asin() } else { std::f64::consts::PI };
        let d_a = (q_r - scene.ap).norm();
        let l = irs.elements() as f64;
        let (mut cascaded, mut worst_array, mut jam) = (Vec::new(), Vec::new(), Vec::new());
        let b = &scene.buildings;
        let ap_hidden = los::blocker_robust(b, q_r, &scene.ap, r).is_some();
        for (q_k, nominal) in scene.ues.iter().zip(array) {
            let d_k = (q_r - q_k).norm();
            let k = 2.0 * std::f64::consts::PI / lambda * (turn(d_a) + turn(d_k));
            let spread: f64 = offsets.iter().map(|o| 2.0 * (0.5 * (k * (o - centre).norm()).min(std::f64::consts::PI)).sin()).sum();
            worst_array.push((nominal.sqrt() + spread).min(l).powi(2));
            let near = |d: f64| (d - r).max(1e-3);
            let hidden = ap_hidden || los::blocker_robust(b, q_r, q_k, r).is_some();
            cascaded.push(if hidden { 0.0 } else { prop.cascaded_gain(near(d_a), near(d_k)) });
            let shadowed = los::blocker_near(b, q_j, q_k, r).is_some();
            jam.push(if shadowed { 0.0 } else { prop.direct_gain((q_j - q_k).norm() + r) });
        }
        Worst { cascaded, array: worst_array, jam }
    }
}

impl SlotGains {
    /// Gains with the IRS co-phased toward `bob` (eq. `IRSbeamforming_opt`).
    pub fn aligned(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, bob: usize, judging: Judging) -> SlotGains {
        let lambda = scene.radio.propagation.wavelength_m;
        let phases = scene.irs.aligned_phases(&scene.ap, q_r, &scene.ues[bob], lambda);
        SlotGains::with_phases(scene, q_r, q_j, &phases, judging)
    }

    /// Gains for explicit IRS phases.
    pub fn with_phases(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, phases: &[f64], judging: Judging) -> SlotGains {
        let prop = &scene.radio.propagation;
        let lambda = prop.wavelength_m;
        let array: Vec<f64> = scene.ues.iter().map(|q_k| scene.irs.array_gain(phases, &scene.ap, q_r, q_k, lambda)).collect();
        let margin = judging.margin_m;
        let mut gains = SlotGains {
            cascaded: scene.ues.iter().map(|q_k| prop.cascaded_gain_via(&scene.ap, q_r, q_k)).collect(),
            worst: (margin > 0.0).then(|| Worst::new(scene, q_r, q_j, &array, margin)),
            array,
            jam: scene.ues.iter().map(|q_k| prop.direct_gain_between(q_j, q_k)).collect(),
            blocked: Vec::new(),
            judging,
        };
        gains.block(scene, q_r, q_j);
        gains
    }

    /// Zeroes the gains of the links a building blocks, and lists them.
    fn block(&mut self, scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>) {
        let b = &scene.buildings;
        if b.is_empty() {
            return;
        }
        if let Some(i) = los::blocker(b, &scene.ap, q_r) {
            self.blocked.push((Link::ApUirs, i));
            self.cascaded.iter_mut().for_each(|g| *g = 0.0);
        }
        for (k, q_k) in scene.ues.iter().enumerate() {
            if let Some(i) = los::blocker(b, q_r, q_k) {
                self.blocked.push((Link::UirsUe { ue: k }, i));
                self.cascaded[k] = 0.0;
            }
            if let Some(i) = los::blocker(b, q_j, q_k) {
                self.blocked.push((Link::UcjUe { ue: k }, i));
                self.jam[k] = 0.0;
            }
        }
    }

    /// Bob's link at powers (p_a, p̂_j).
    pub fn bob(&self, scene: &Scene, bob: usize, p_a: f64, p_j_hat: f64) -> BobLink {
        BobLink {
            signal_w: p_a * self.cascaded[bob] * self.array[bob],
            jam_peak_w: p_j_hat * self.jam[bob],
            noise_w: scene.radio.noise_w,
        }
    }

    /// Willie m's link with the exact array factor (what the twin evaluates).
    pub fn willie_exact(&self, scene: &Scene, m: usize, p_a: f64, p_j_hat: f64) -> WillieLink {
        WillieLink {
            signal_w: p_a * self.cascaded[m] * self.array[m],
            jam_peak_w: p_j_hat * self.jam[m],
            noise_w: scene.radio.noise_w,
        }
    }

    /// Willie m's link with the planner's conservative L² bound on the array factor
    /// (erratum E12, constraint C7~).
    pub fn willie_bound(&self, scene: &Scene, m: usize, p_a: f64, p_j_hat: f64) -> WillieLink {
        let l = scene.irs.elements() as f64;
        WillieLink {
            signal_w: p_a * self.cascaded[m] * l * l,
            jam_peak_w: p_j_hat * self.jam[m],
            noise_w: scene.radio.noise_w,
        }
    }

    /// The IRS leakage toward Willie m that the covertness constraint takes: L² (C7~) or,
    /// with `solver.covertness = "exact"`, the array factor of these phases (its worst case
    /// over `solver.position_margin_m`).
    pub fn leakage(&self, scene: &Scene, m: usize) -> f64 {
        taken_leakage(scene, self.judging.covertness, self.worst.as_ref().map_or(self.array[m], |w| w.array[m]))
    }

    /// |h̃_arm|² and g_jm as the covertness constraint takes them (their worst cases over
    /// `solver.position_margin_m`).
    fn willie_gains(&self, m: usize) -> (f64, f64) {
        self.worst.as_ref().map_or((self.cascaded[m], self.jam[m]), |w| (w.cascaded[m], w.jam[m]))
    }

    /// The largest p_a/p̂_j that keeps every Willie's ζ* ≥ 1 − ε with Bob `bob` (erratum
    /// E8): ε·min_m g_jm / (A_m |h̃_arm|²), A_m the [`SlotGains::leakage`] (L² under the
    /// planner's bound, C7~), every gain at its worst over `solver.position_margin_m`.
    /// Infinite with no Willie.
    pub fn covert_cap(&self, scene: &Scene, bob: usize) -> f64 {
        (0..self.cascaded.len())
            .filter(|&m| m != bob)
            .map(|m| {
                let (cascaded, jam) = self.willie_gains(m);
                cap_of(scene.epsilon * jam, self.leakage(scene, m) * cascaded)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// The IRS leakage toward a Willie that covertness `covertness` takes, given its exact array
/// factor: L² under the bound (C7~), the array factor itself when exact.
pub fn taken_leakage(scene: &Scene, covertness: Covertness, array: f64) -> f64 {
    match covertness {
        Covertness::Bound => scene.irs.max_array_gain(),
        Covertness::Exact => array,
    }
}

/// The covert cap under the L² bound from the cascaded gains |h̃_arm|² and jamming gains g_jm
/// alone (no phases needed), for searches over many positions; never above the exact cap.
pub fn covert_cap(scene: &Scene, bob: usize, cascaded: &[f64], jam: &[f64]) -> f64 {
    let l2 = scene.irs.max_array_gain();
    (0..cascaded.len())
        .filter(|&m| m != bob)
        .map(|m| cap_of(scene.epsilon * jam[m], l2 * cascaded[m]))
        .fold(f64::INFINITY, f64::min)
}

/// |h̃_ark|² toward every UE from a UIRS at `q_r`, 0 where a building blocks the path (for
/// searches over many positions, which need no phases).
pub fn cascaded_gains(scene: &Scene, q_r: &Vector3<f64>) -> Vec<f64> {
    let prop = &scene.radio.propagation;
    let b = &scene.buildings;
    let ap_clear = los::blocker(b, &scene.ap, q_r).is_none();
    scene.ues.iter().map(|q_k| if ap_clear && los::blocker(b, q_r, q_k).is_none() { prop.cascaded_gain_via(&scene.ap, q_r, q_k) } else { 0.0 }).collect()
}

/// g_jk toward every UE from a UCJ at `q_j`, 0 where a building blocks the path.
pub fn jam_gains(scene: &Scene, q_j: &Vector3<f64>) -> Vec<f64> {
    let prop = &scene.radio.propagation;
    scene.ues.iter().map(|q_k| if los::blocker(&scene.buildings, q_j, q_k).is_none() { prop.direct_gain_between(q_j, q_k) } else { 0.0 }).collect()
}

/// One Willie's cap ε·g_jm / leakage: no bound where it hears nothing (a blocked path or a
/// null), 0 where it hears the UIRS unjammed.
fn cap_of(jamming: f64, leakage: f64) -> f64 {
    if leakage > 0.0 {
        jamming / leakage
    } else {
        f64::INFINITY
    }
}
