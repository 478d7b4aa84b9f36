//! The flight constraints every trajectory program shares (the paper's (P4.2)/(P5.2), the
//! joint blocks and the tours' tracking programs): C1/C2 with E1, the zone, the trust region,
//! C3 linearised at the local point (E14), the propulsion epigraph with the induced-power slack
//! (E4), the max–min efficiency objective by Lemma 2's quadratic transform (E16: 2γ√f − γ²g,
//! γ = √f/g), and the first-order distance bounds. Positions are in units of 100 m and
//! velocities of 10 m/s so that the conic programs are well scaled; rates are in Mb/s and
//! powers in 100 W.

use nalgebra::Vector3;

use nalgebra::Vector2;

use super::beam;
use crate::conic::{Affine, Program, Solution, Var};
use crate::links::{taken_leakage, Judging, SlotGains, Worst};
use crate::los;
use crate::plan::Slot;
use crate::planner::covert_cap::{capped_p_a, judged_gains};
use crate::scene::{Craft, Scene};
use crate::settings::{ObjectiveOver, SolverSettings};

/// Program units: positions in 100 m, velocities in 10 m/s, powers in 100 W, rates in Mb/s.
pub const LENGTH_M: f64 = 100.0;
pub const SPEED_MPS: f64 = 10.0;

/// The other UAV's propulsion power in a slot (fixed in this block).
pub fn other_power(scene: &Scene, s: &Slot, craft: Craft) -> f64 {
    let other = craft.other();
    scene.propulsion_power(other, &s.velocity(other))
}

/// The moving UAV's variables in one trajectory program: positions p (100 m) and velocities
/// w (10 m/s) per slot, and its propulsion power g (100 W, both UAVs) per slot.
pub struct Flight {
    pub p: Vec<[Var; 2]>,
    pub w: Vec<[Var; 2]>,
    pub g: Vec<Affine>,
    /// Local point: positions and velocities of the moving UAV.
    pub q_lo: Vec<Vector3<f64>>,
    pub v_lo: Vec<Vector3<f64>>,
    pub altitude_m: f64,
}

impl Flight {
    /// Slot i's position as affine expressions in metres.
    pub fn q(&self, i: usize) -> [Affine; 3] {
        [self.p[i][0] * LENGTH_M, self.p[i][1] * LENGTH_M, Affine::constant(self.altitude_m)]
    }

    /// Slot i's position in a solution, m.
    pub fn solved_position(&self, sol: &Solution, i: usize) -> Vector3<f64> {
        Vector3::new(sol.get(self.p[i][0]) * LENGTH_M, sol.get(self.p[i][1]) * LENGTH_M, self.altitude_m)
    }

    /// Both UAVs' propulsion power at the local point, 100 W.
    pub fn g_lo(&self, scene: &Scene, slots: &[Slot], craft: Craft, i: usize) -> f64 {
        (scene.propulsion_power(craft, &self.v_lo[i]) + other_power(scene, &slots[i], craft)) / 100.0
    }
}

/// The flight constraints of (P4.2)/(P5.2): C1/C2 with E1, the zone, the trust region, C3
/// linearised at the local point (E14), and the propulsion epigraph with E4.
pub fn flight(
    prog: &mut Program,
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
) -> Flight {
    let q_lo: Vec<Vector3<f64>> = slots.iter().map(|s| s.position(craft)).collect();
    flight_with(prog, scene, solver, slots, craft, trust_m, true, Some(&q_lo))
}

/// [`flight`], with or without C3 (the tour starts impose it only where it is needed), and
/// with the buildings' half-planes chosen at `around` (the local point in the blocks; the
/// tours choose them at a first, unconstrained track) or none.
#[allow(clippy::too_many_arguments)]
pub fn flight_with(
    prog: &mut Program,
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    trust_m: f64,
    with_safety: bool,
    around: Option<&[Vector3<f64>]>,
) -> Flight {
    let n = slots.len();
    let uav = scene.uav(craft);
    let q_lo: Vec<Vector3<f64>> = slots.iter().map(|s| s.position(craft)).collect();
    let v_lo: Vec<Vector3<f64>> = slots.iter().map(|s| s.velocity(craft)).collect();
    let dt = scene.slot_s;
    let p: Vec<[Var; 2]> = (0..n).map(|_| [prog.var(), prog.var()]).collect();
    let w: Vec<[Var; 2]> = (0..n).map(|_| [prog.var(), prog.var()]).collect();
    // The ends: the start and where the mission ends (the start, but in a leg).
    for (i, at) in [(0, uav.start), (n - 1, scene.end_point(craft))] {
        prog.eq(p[i][0] - at.x / LENGTH_M);
        prog.eq(p[i][1] - at.y / LENGTH_M);
    }
    let step = SPEED_MPS * dt / LENGTH_M;
    let kinematic = solver.margins.kinematic;
    let dv_max = uav.plan_a_max_mps2() * dt / SPEED_MPS * (1.0 - kinematic);
    if scene.leg.is_some() {
        // A leg's UAVs fly into its first slot: E1 from the velocity they have.
        let before = scene.velocity_before(craft) / SPEED_MPS;
        prog.soc(dv_max, vec![w[0][0] - before.x, w[0][1] - before.y]);
    }
    for i in 0..n - 1 {
        for c in 0..2 {
            // C1: q[n+1] = q[n] + v[n] δt.
            prog.eq(p[i + 1][c] - p[i][c] - w[i][c] * step);
        }
        // C1 with E1: ‖v[n+1] − v[n]‖ ≤ a_max δt, with room for the solver's residuals,
        // which the velocities from C1 amplify by 1/δt.
        prog.soc(dv_max, vec![w[i + 1][0] - w[i][0], w[i + 1][1] - w[i][1]]);
    }
    for i in 1..n - 1 {
        // Zone: ‖q[n] − q_a‖ (horizontal) ≤ R_o.
        prog.soc(
            scene.zone_radius_m / LENGTH_M,
            vec![p[i][0] - scene.ap.x / LENGTH_M, p[i][1] - scene.ap.y / LENGTH_M],
        );
        for c in 0..2 {
            let centre = q_lo[i][c] / LENGTH_M;
            prog.le(p[i][c], centre + trust_m / LENGTH_M);
            prog.le(centre - trust_m / LENGTH_M, p[i][c]);
        }
    }
    // The zone where the last slot ends (q[N−1] + v[N−1]δt, which the twin flies to), where
    // it could bind: a start within v_max·δt of the zone's edge.
    if scene.horizontal_distance_from_ap(&scene.end_point(craft)) + uav.plan_v_max_mps() * dt > scene.zone_radius_m {
        let end = |c: usize| Affine::from(p[n - 1][c]) + w[n - 1][c] * step;
        prog.soc(scene.zone_radius_m / LENGTH_M, vec![end(0) - scene.ap.x / LENGTH_M, end(1) - scene.ap.y / LENGTH_M]);
    }
    if with_safety {
        safety(prog, scene, solver, slots, craft, (&p, &w), (&q_lo, &v_lo));
    }
    if let Some(around) = around {
        outside_buildings(prog, scene, craft, &p, around);
    }
    let g = propulsion(prog, scene, solver, slots, craft, &w, &v_lo);
    Flight { p, w, g, q_lo, v_lo, altitude_m: uav.start.z }
}

/// C3 linearised at the local point (E14): 2 d_loᵀ(q − o) − ‖d_lo‖² + Δz² ≥ D², at every
/// slot instant (and where the last slot ends) and, beyond the paper, at every slot's midpoint: the UAVs fly between the
/// instants, where two chords that are D_s apart at both ends come closer. D adds what the
/// flown path can lose: the chord's dip between a knot and the midpoint, and the twin's
/// velocity ramps, which leave the reference up to ‖Δv‖δt/8 from each knot.
fn safety(
    prog: &mut Program,
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    (p, w): (&[[Var; 2]], &[[Var; 2]]),
    (q_lo, v_lo): (&[Vector3<f64>], &[Vector3<f64>]),
) {
    let n = slots.len();
    let uav = scene.uav(craft);
    let alt = uav.start.z;
    let dt = scene.slot_s;
    let margin = solver.margins.linear;
    // Each flown UAV may leave its waypoint by its reference's ramp and, in the design wind,
    // by the error its autopilot holds it to.
    let peer = scene.uav(craft.other());
    let ramp = (uav.plan_a_max_mps2() + peer.plan_a_max_mps2()) * dt * dt / 8.0
        + uav.reserve.tracking_m()
        + peer.reserve.tracking_m();
    let d_s = scene.safety_distance_m;
    let constrain = |prog: &mut Program, here: [Affine; 2], here_lo: Vector3<f64>, other: Vector3<f64>, dip: f64| {
        let d_lo = here_lo.xy() - other.xy();
        let dz = alt - other.z;
        let need = (d_s + ramp + dip).powi(2) * (1.0 + margin);
        let [hx, hy] = here;
        let lhs = (hx * LENGTH_M - other.x) * (2.0 * d_lo.x)
            + (hy * LENGTH_M - other.y) * (2.0 * d_lo.y)
            + (dz * dz - d_lo.norm_squared());
        prog.le(need / LENGTH_M / LENGTH_M, lhs * (1.0 / LENGTH_M / LENGTH_M));
    };
    // Knots 0..n, where knot n = q[N−1] + v[N−1]δt is where the twin's last slot ends.
    let step = SPEED_MPS * dt / LENGTH_M;
    let here = |i: usize, k: usize| -> Affine {
        if i < n {
            p[i][k].into()
        } else {
            Affine::from(p[n - 1][k]) + w[n - 1][k] * step
        }
    };
    let here_lo = |i: usize| if i < n { q_lo[i] } else { q_lo[n - 1] + v_lo[n - 1] * dt };
    let other = |i: usize| {
        let o = craft.other();
        if i < n {
            slots[i].position(o)
        } else {
            slots[n - 1].position(o) + slots[n - 1].velocity(o) * dt
        }
    };
    let rel = |i: usize| here_lo(i) - other(i);
    for i in 0..n {
        // Relative displacement over the slot at the local point: the chord's dip is at most
        // D − √(D² − (ℓ/4)²) between a knot and the midpoint.
        let ell = (rel(i + 1) - rel(i)).xy().norm();
        let dip = d_s - (d_s * d_s - (ell / 4.0).powi(2)).max(0.0).sqrt();
        let mid = |k: usize| (here(i, k) + here(i + 1, k)) * 0.5;
        constrain(prog, [mid(0), mid(1)], (here_lo(i) + here_lo(i + 1)) * 0.5, (other(i) + other(i + 1)) * 0.5, dip);
        // Knot i + 1, unless it is pinned (the last slot's start is a constant).
        if i + 1 != n - 1 {
            constrain(prog, [here(i + 1, 0), here(i + 1, 1)], here_lo(i + 1), other(i + 1), dip);
        }
    }
}

/// Room the planner keeps from a building's footprint and from a shadow's edge, beyond the
/// body radius and the waypoint deviation: the twin's tracking error stays in millimetres.
pub const SIGHT_MARGIN_M: f64 = 0.05;

/// What line of sight leaves to one slot of a trajectory program, decided at the local point.
pub struct Sight {
    /// Whether Bob's rate is modelled (AP→UIRS→Bob clear); else the slot carries nothing.
    pub rate: bool,
    /// The Willies whose covertness rows the slot needs.
    pub willies: Vec<usize>,
}

/// Decides, and constrains, what line of sight asks of the moving UAV in slot `i`:
/// - the UIRS keeps AP→UIRS and UIRS→Bob clear where they are (outside each building's
///   shadow, a half-plane chosen at the local point); a Willie it cannot see unjammed keeps
///   it hidden: the UIRS is held at its local point in that slot; every other Willie keeps
///   its covertness row, which the distances make restrictive whether or not a building
///   hides it;
/// - the UCJ keeps every Willie that hears the UIRS in line of sight (the half-planes of each
///   building's shadow from that Willie); a Willie that hears nothing needs no row; where a
///   building shields Bob from it, it stays inside that building's shadow from Bob.
///
/// Where a half-plane or a shadow cannot be had (the local point at a shadow's edge) the UAV
/// is held in that slot. A slot with p_a = 0 needs no covertness row. Without buildings:
/// every row, as before.
pub fn sight(
    prog: &mut Program,
    scene: &Scene,
    s: &Slot,
    gains: &SlotGains,
    flight: &Flight,
    i: usize,
    craft: Craft,
) -> Sight {
    let others = scene.willies(s.ue);
    if scene.buildings.is_empty() {
        return Sight { rate: true, willies: others.collect() };
    }
    let rate = gains.cascaded[s.ue] > 0.0;
    let margin = gains.judging.margin_m;
    let mut hold = false;
    let mut willies = Vec::new();
    match craft {
        Craft::Uirs => {
            if rate {
                hold |= !keep_clear(prog, scene, flight, i, &scene.ap, margin)
                    || !keep_clear(prog, scene, flight, i, &scene.ues[s.ue], margin);
            }
            for m in others.filter(|_| s.p_a > 0.0) {
                if gains.willie_gains(m).1 > 0.0 {
                    willies.push(m);
                } else {
                    hold = true;
                }
            }
        }
        Craft::Ucj => {
            // A Bob a building shields from the jammer is worth keeping so: his rate row
            // takes no jamming, which would let the UCJ wander into his sight. It stays in
            // the shadow that hides it, or where none holds it with room, in place.
            if rate && s.p_a > 0.0 && gains.jam[s.ue] == 0.0 {
                hold |= !keep_hidden(prog, scene, flight, i, &scene.ues[s.ue], margin);
            }
            for m in others.filter(|&m| s.p_a > 0.0 && gains.willie_gains(m).0 > 0.0) {
                hold |= !keep_clear(prog, scene, flight, i, scene.listener(m), margin);
                willies.push(m);
            }
        }
    }
    if hold {
        prog.eq(flight.p[i][0] - flight.q_lo[i].x / LENGTH_M);
        prog.eq(flight.p[i][1] - flight.q_lo[i].y / LENGTH_M);
    }
    Sight { rate, willies }
}

/// The moving UAV in slot `i` stays out of every building's shadow seen from ground point
/// `g`: for each shadow, the outside of the side its local point lies deepest beyond (every
/// point of which is in line of sight of g past that building). False where the local point
/// is within [`SIGHT_MARGIN_M`] plus the judging's `margin_m` of a shadow or inside one (the
/// margin keeps the worst case over it in sight).
fn keep_clear(prog: &mut Program, scene: &Scene, flight: &Flight, i: usize, g: &Vector3<f64>, margin_m: f64) -> bool {
    let here = flight.q_lo[i].xy();
    let room = SIGHT_MARGIN_M + margin_m;
    for b in &scene.buildings {
        let Some(shadow) = los::shadow(b, g, flight.altitude_m) else { continue };
        match shadow.region.outside_at(&here) {
            Some(((n, c), depth)) if depth > room => {
                prog.le((c + room * n.norm()) / LENGTH_M, flight.p[i][0] * n.x + flight.p[i][1] * n.y);
            }
            _ => return false,
        }
    }
    true
}

/// The moving UAV in slot `i` stays hidden from ground point `g`: inside the exact shadow
/// (from g) that its local point lies deepest in, every side moved in by [`SIGHT_MARGIN_M`]
/// plus the judging's `margin_m` (a convex polygon, so the whole of it is hidden). False where
/// no shadow holds the local point with that room.
fn keep_hidden(prog: &mut Program, scene: &Scene, flight: &Flight, i: usize, g: &Vector3<f64>, margin_m: f64) -> bool {
    let here = flight.q_lo[i].xy();
    let room = SIGHT_MARGIN_M + margin_m;
    let deepest = scene
        .buildings
        .iter()
        .filter_map(|b| los::shadow(b, g, flight.altitude_m).filter(|s| s.exact))
        .map(|s| {
            let depth = -s.region.signed_depth(&here);
            (s.region, depth)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let Some((region, _)) = deepest.filter(|(_, depth)| *depth > room) else { return false };
    for (n, c) in region.planes {
        prog.le(flight.p[i][0] * n.x + flight.p[i][1] * n.y, (c - room * n.norm()) / LENGTH_M);
    }
    true
}

/// Both bodies outside every building that reaches their altitude (its footprint grown by
/// the body radius and the twin's waypoint deviation), on the whole chord of each slot: the
/// standard restriction of "outside a convex polygon" at the local point, one half-plane per
/// chord and building, chosen among the footprint's sides and the chord's own normal as the
/// one both local ends lie deepest in. Restrictive: every point of the half-plane is outside.
fn outside_buildings(prog: &mut Program, scene: &Scene, craft: Craft, p: &[[Var; 2]], q_lo: &[Vector3<f64>]) {
    let uav = scene.uav(craft);
    let z = uav.start.z;
    let grow = uav.body_radius_m + scene.waypoint_deviation_m() + SIGHT_MARGIN_M;
    let n = p.len();
    for b in &scene.buildings {
        let Some(fp) = los::footprint(b, z, 0.5 * uav.body_height_m, grow) else { continue };
        let corners = fp.outline(&q_lo[0].xy(), 1e6);
        for i in 0..n - 1 {
            let (a, c) = (q_lo[i].xy(), q_lo[i + 1].xy());
            let mut normals: Vec<Vector2<f64>> = fp.planes.iter().map(|(m, _)| *m).collect();
            let chord = c - a;
            if chord.norm() > 0.0 {
                normals.push(Vector2::new(chord.y, -chord.x));
                normals.push(Vector2::new(-chord.y, chord.x));
            }
            // n·q ≥ support of the footprint along n, at both ends.
            let best = normals
                .into_iter()
                .map(|m| {
                    let m = m / m.norm();
                    let support = corners.iter().map(|k| m.dot(k)).fold(f64::NEG_INFINITY, f64::max);
                    (m, support, m.dot(&a).min(m.dot(&c)) - support)
                })
                .max_by(|x, y| x.2.total_cmp(&y.2));
            let Some((m, support, depth)) = best else { continue };
            if depth <= 0.0 {
                continue; // the local chord itself cuts the footprint: the verifier refuses it
            }
            for j in [i, i + 1] {
                prog.le(support / LENGTH_M, p[j][0] * m.x + p[j][1] * m.y);
            }
        }
    }
}

/// The propulsion epigraph, per slot (in 100 W): g = [P_o(1 + c0‖u‖²) + c1‖u‖³ + P_i t + P_other]/100,
/// u = v − w̄ the airspeed in the design wind's mean (u = v in still air), with ‖v‖ ≤ v_max.
fn propulsion(
    prog: &mut Program,
    scene: &Scene,
    solver: &SolverSettings,
    slots: &[Slot],
    craft: Craft,
    w: &[[Var; 2]],
    v_lo: &[Vector3<f64>],
) -> Vec<Affine> {
    let uav = scene.uav(craft);
    let prop = &uav.propulsion;
    let speed_max = uav.plan_v_max_mps() / SPEED_MPS * (1.0 - solver.margins.kinematic);
    let wind = scene.design_mean_wind();
    let gusts = scene.design_wind.filter(|w| w.gust_std_mps > 0.0).map(|w| prop.gust_excess(w.gust_std_mps));
    let mut g: Vec<Affine> = Vec::with_capacity(slots.len());
    for (i, s) in slots.iter().enumerate() {
        let sigma = prog.var(); // ≥ ‖u‖ / 10
        let e = prog.var(); // ≥ σ²
        let h = prog.var(); // ≥ σ³
        let t = prog.var(); // ≥ induced factor t(u)
        let air = [w[i][0] - wind.x / SPEED_MPS, w[i][1] - wind.y / SPEED_MPS];
        if scene.design_wind.is_none() {
            // In still air one cone bounds both the speed and the propulsion's.
            prog.soc(sigma, vec![w[i][0].into(), w[i][1].into()]);
            prog.le(sigma, speed_max);
        } else {
            // The vertical wind blows through the rotor at any ground velocity.
            prog.soc(sigma, vec![air[0].clone(), air[1].clone(), Affine::constant(wind.z / SPEED_MPS)]);
            prog.soc(speed_max, vec![w[i][0].into(), w[i][1].into()]);
        }
        prog.rotated_soc(e, 1.0, vec![sigma.into()]);
        // h ≥ σ³ as two second-order cones rather than a power cone (clarabel needs fewer
        // iterations on them): σ² ≤ c and c² ≤ hσ.
        let c = prog.var();
        prog.rotated_soc(c, 1.0, vec![sigma.into()]);
        prog.rotated_soc(h, sigma, vec![c.into()]);
        // (p41_cst3_cvx)/(P52_cond2) with E4: 2t t_lo − t_lo² + 2c2(2u_loᵀu − ‖u_lo‖²) ≥ 1/t²
        // (the vertical wind a constant of both).
        let u = v_lo[i] - wind;
        let t_lo = prop.induced_factor(u.norm());
        let y = t * (2.0 * t_lo) - t_lo * t_lo
            + (air[0].clone() * (2.0 * u.x * SPEED_MPS) + air[1].clone() * (2.0 * u.y * SPEED_MPS) + 2.0 * u.z * u.z
                - u.norm_squared())
                * (2.0 * prop.c2);
        // y ≥ 1/t², likewise: 1 ≤ t·r and r² ≤ y.
        let r = prog.var();
        prog.rotated_soc(t, r, vec![Affine::constant(1.0)]);
        prog.rotated_soc(y, 1.0, vec![r.into()]);
        let other = other_power(scene, s, craft);
        let mut power = e * (prop.blade_profile_w * prop.c0 * SPEED_MPS * SPEED_MPS)
            + h * (prop.c1 * SPEED_MPS.powi(3))
            + t * prop.induced_w
            + (prop.blade_profile_w + other);
        if let Some((constant_w, per_mps)) = gusts {
            // The gusts' mean excess (Propulsion::mean_power_in_gusts), affine in σ.
            power = power + sigma * (per_mps * SPEED_MPS) + constant_w;
        }
        g.push(power * 0.01);
    }
    g
}

/// The objective of (P4.2)/(P5.2): max η with η ≤ each served UE's (1/N) Σ of Lemma 2's
/// (E16) bound f/g ≥ 2γ√f − γ²g, tight at γ = √f/g, on its slots. `rate[i]` is slot i's
/// concave lower bound on the rate (Mb/s) and its value at the local point. The objective is
/// η over its value at the local point, near 1 there, so that clarabel's relative gap (which
/// is absolute below 1) means the same on every scene.
pub fn max_min_efficiency(
    prog: &mut Program,
    scene: &Scene,
    slots: &[Slot],
    craft: Craft,
    flight: &Flight,
    rate: Vec<(Affine, f64)>,
    objective_over: ObjectiveOver,
) {
    // Slot i's power as the objective counts it, in the program and at the local point.
    let p_before = crate::plan::power_before(scene) / 100.0;
    let power = |i: usize| -> (Affine, f64) {
        let here = (flight.g[i].clone(), flight.g_lo(scene, slots, craft, i));
        match objective_over {
            ObjectiveOver::Waypoint => here,
            ObjectiveOver::SlotMean => {
                let before = if i > 0 {
                    (flight.g[i - 1].clone(), flight.g_lo(scene, slots, craft, i - 1))
                } else {
                    (Affine::constant(p_before), p_before)
                };
                ((here.0 + before.0) * 0.5, 0.5 * (here.1 + before.1))
            }
        }
    };
    let eta = prog.var();
    // A leg's slots flown before it count as constants (bits/J in the program's 10⁴ bits/J),
    // and 1/N is the whole mission's.
    let n = scene.objective_slots();
    let before: Vec<f64> = scene.maee_before().iter().map(|c| c / 1e4).collect();
    let mut per_ue: Vec<Affine> = before.iter().map(|&c| Affine::constant(c)).collect();
    // Each UE's bound at the local point, where it is tight: (1/N) Σ f/g.
    let mut per_ue_lo = before.clone();
    for (i, (f_lb, f_lo)) in rate.into_iter().enumerate() {
        let (g, g_lo) = power(i);
        let gamma = f_lo.max(0.0).sqrt() / g_lo;
        let root = prog.var();
        prog.rotated_soc(f_lb, 1.0, vec![root.into()]);
        let term = root * (2.0 * gamma) - g * (gamma * gamma);
        let ue = slots[i].ue;
        per_ue[ue] = per_ue[ue].clone() + term * (1.0 / n as f64);
        per_ue_lo[ue] += f_lo.max(0.0) / g_lo / n as f64;
    }
    let served = |b: usize| before[b] > 0.0 || slots.iter().any(|s| s.ue == b);
    for (b, e) in per_ue.into_iter().enumerate() {
        if served(b) {
            prog.le(eta, e);
        }
    }
    let eta_lo = (0..scene.ues.len()).filter(|&b| served(b)).map(|b| per_ue_lo[b]).fold(f64::INFINITY, f64::min);
    let scale = if eta_lo.is_finite() && eta_lo > 0.0 { 1.0 / eta_lo } else { 1.0 };
    prog.maximize_scaled(eta.into(), scale);
}

/// The solved trajectory into the slots: positions, velocities from C1 (the last slot's
/// from the program), and the phases re-aligned where the UIRS moved.
pub fn with_trajectory(scene: &Scene, slots: &[Slot], craft: Craft, flight: &Flight, sol: &Solution) -> Vec<Slot> {
    let n = slots.len();
    let uav = scene.uav(craft);
    let q: Vec<Vector3<f64>> = (0..n)
        .map(|i| {
            if i == 0 {
                uav.start
            } else if i == n - 1 {
                scene.end_point(craft)
            } else {
                Vector3::new(sol.get(flight.p[i][0]) * LENGTH_M, sol.get(flight.p[i][1]) * LENGTH_M, flight.altitude_m)
            }
        })
        .collect();
    let mut out = slots.to_vec();
    for i in 0..n {
        let v = if i + 1 < n {
            (q[i + 1] - q[i]) / scene.slot_s
        } else {
            Vector3::new(sol.get(flight.w[i][0]) * SPEED_MPS, sol.get(flight.w[i][1]) * SPEED_MPS, 0.0)
        };
        out[i].set_state(craft, q[i], v);
    }
    if craft == Craft::Uirs {
        beam::align(scene, &mut out);
    }
    out
}

/// The IRS leakage toward every UE that a UIRS trajectory step takes: under the L² bound L²;
/// with the exact array factor, its worst where the UIRS lands anywhere in the trust box
/// (up to √2·trust horizontally) and then moves by the judging's margin, the phases
/// re-aligned toward Bob where it lands, as [`with_trajectory`] leaves them
/// ([`Worst::realigned_array`]). So the step's covertness rows hold for its raw solution, and a
/// large trust region plans as the bound does.
pub fn uirs_step_leakage(scene: &Scene, s: &Slot, gains: &SlotGains, trust_m: f64) -> Vec<f64> {
    let reach = step_reach_m(trust_m) + gains.judging.margin_m;
    // From the phases aligned where the UIRS is (the slot's may be the SDR's).
    let aligned = SlotGains::aligned(scene, &s.q_r(), &s.q_j(), s.ue, Judging::NOMINAL);
    let array = Worst::realigned_array(scene, &s.q_r(), s.ue, &aligned.array, reach);
    array.into_iter().map(|a| taken_leakage(scene, gains.judging.covertness, a)).collect()
}

/// How far one step may carry the moving UAV from its local point in a slot: the trust box
/// bounds each horizontal coordinate by `trust_m`, so its half-diagonal bounds the move.
pub fn step_reach_m(trust_m: f64) -> f64 {
    std::f64::consts::SQRT_2 * trust_m
}

/// With more Willies a slot than this, the trajectory blocks screen their covertness rows:
/// those that cannot bind anywhere in the step's reach stay out, and the joint blocks take the rest as an
/// active set (the rows near binding at the local point, then any row a solution breaks,
/// solved again until none does: the optimum of the full program, a point of a larger
/// feasible set that satisfies every row). With fewer, every row goes in at once: they are
/// few, and the plans of such scenes stay as they were.
pub const ACTIVE_ROWS_ABOVE: usize = 16;

/// Whether a slot of `scene` has more Willies than [`ACTIVE_ROWS_ABOVE`].
pub fn screens_rows(scene: &Scene) -> bool {
    scene.listener_count() > ACTIVE_ROWS_ABOVE + 1
}

/// The slack (in nats, or relative for a distance) a covertness row must keep at its worst
/// over the step's reach to be left out of the program. A row that holds at every position
/// the trust box allows cannot bind, so leaving it out changes no feasible set; with hundreds
/// of UEs most Willies are far from both UAVs and their rows (and cones) are most of the
/// program.
pub const IDLE_ROW_SLACK: f64 = 1e-3;

/// Where solver tolerance left a covertness constraint short (by ~1e-8), p_a drops to the
/// cap (restrictive; the true mAEE check that follows sees the cost).
pub fn clip_to_covert_cap(scene: &Scene, solver: &SolverSettings, slots: &mut [Slot]) {
    for i in 0..slots.len() {
        let s = &slots[i];
        let cap = judged_gains(scene, solver, slots, i, &s.irs_phases).covert_cap(scene, s.ue);
        if s.p_a > cap * s.p_j_hat {
            slots[i].p_a = capped_p_a(solver, cap, s.p_j_hat);
        }
    }
}

/// A lower bound d ≤ ‖q − c‖ − shift (in 100 m; `shift_m` the judging's margin, so that d
/// bounds the distance from anywhere within it) and ln d, through the first-order bound of
/// the norm at the local point, ‖x‖ ≥ x_loᵀx/‖x_lo‖ (Cauchy–Schwarz, so restrictive).
pub fn lower_distance(
    prog: &mut Program,
    q: &[Affine; 3],
    q_lo: &Vector3<f64>,
    c: &Vector3<f64>,
    shift_m: f64,
) -> (Var, Var) {
    let lin = projected_distance(q, q_lo, c);
    let d = prog.var();
    let ln_d = prog.var();
    prog.le(Affine::from(d) * LENGTH_M + shift_m, lin);
    prog.log_le(ln_d, d);
    (d, ln_d)
}

/// The first-order lower bound of ‖q − c‖ at the local point, x_loᵀ(q − c)/‖x_lo‖ (m).
pub fn projected_distance(q: &[Affine; 3], q_lo: &Vector3<f64>, c: &Vector3<f64>) -> Affine {
    let dir = (q_lo - c) / (q_lo - c).norm();
    (0..3).fold(Affine::constant(0.0), |acc, i| acc + (q[i].clone() - c[i]) * dir[i])
}

/// (q − c)/100 m, coordinate by coordinate, for a norm constraint.
pub fn offset_scaled(q: &[Affine; 3], c: &Vector3<f64>) -> Vec<Affine> {
    (0..3).map(|i| (q[i].clone() - c[i]) * (1.0 / LENGTH_M)).collect()
}

/// The distance at which (λ/4π)² d^-ρ e^{-κd} equals `gain` (the gain falls with d).
pub fn distance_for_gain(c: f64, rho: f64, kappa: f64, gain: f64) -> f64 {
    let target = (c / gain).ln(); // ρ ln d + κ d = ln(c/gain)
    let f = |d: f64| rho * d.ln() + kappa * d - target;
    let (mut lo, mut hi) = (1e-6_f64, 1.0_f64);
    while f(hi) < 0.0 && hi < 1e12 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}
