//! The links of one slot for given UAV positions: the gains every stage evaluates with the
//! same formulas (planner, verifier, twin), line of sight included ([`crate::los`]): a link
//! a building blocks has gain 0, so Bob's rate needs AP→UIRS and UIRS→Bob clear, a Willie
//! whose UIRS path is blocked hears no leakage, and one whose UCJ path is blocked gets no
//! jamming (its ζ* is 0 if it hears the UIRS).

use nalgebra::Vector3;
use serde::Serialize;

use crate::los::{self, Link};
use crate::model::thz::PathExponent;
use crate::model::{BobLink, WillieLink};
use crate::scene::{Craft, Scene};
use crate::settings::{CovertOver, Covertness, SolverSettings};

/// How covertness is judged, which the caller says (the planner its settings, the verifier
/// and the twin the plan's): the leakage a Willie is taken to hear, the radius about the
/// waypoint the worst-case gains cover, and, where covertness is over the slot's mean
/// (`covert_over = "slot_mean"`), how the slot's positions spread within that radius.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Judging {
    pub covertness: Covertness,
    pub margin_m: f64,
    /// With it, the path losses are taken as bounds on their slot means ([`SlotSpread`]);
    /// line of sight and the array factor stay at their worst over `margin_m`.
    pub spread: Option<SlotSpread>,
}

/// How a slot's positions spread about its waypoint, for bounds on the slot's mean gains:
/// every position of the slot lies within the judging's `margin_m` of the waypoint, their
/// mean within `offset_m` of it, and their root-mean-square distance from it is at most
/// `rms_m`. A path gain's mean then differs from its value at the waypoint by its gradient
/// times `offset_m` and half its curvature times `rms_m`²: second order in the slot's
/// travel, where the worst over the ball is first order ([`Worst::over_slot`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SlotSpread {
    pub offset_m: f64,
    pub rms_m: f64,
    /// How far a flown position is from the plan's path at the same instant at most (the
    /// reference's ramp, the tracking allowance and the position margin): what bounds from
    /// the path itself ([`Piece`]) must still cover.
    pub off_path_m: f64,
}

/// One piece of a slot's planned path, for bounds on the slot's mean gains from the path
/// itself ([`Worst::over_slot`]): its share of the slot, both UAVs' positions at its centre and
/// each one's half-length (the piece runs straight and at constant speed through its centre).
#[derive(Debug, Clone, Copy)]
pub struct Piece {
    pub weight: f64,
    pub q_r: Vector3<f64>,
    pub q_j: Vector3<f64>,
    pub half_r: f64,
    pub half_j: f64,
}

impl Judging {
    /// The L² bound, no margin: for what does not depend on how covertness is judged (Bob's
    /// rate).
    pub const NOMINAL: Judging = Judging { covertness: Covertness::Bound, margin_m: 0.0, spread: None };

    /// As a plan's settings say: its covertness form and its own position margin, at the
    /// waypoint.
    pub fn of(solver: &SolverSettings) -> Judging {
        Judging { covertness: solver.covertness, margin_m: solver.position_margin_m, spread: None }
    }

    /// As the planner judges a slot: the scene's covertness form, at the position margin
    /// plus, where covertness is over the slot, the slot's reach ([`Scene::slot_reach_m`]).
    /// Every position either UAV takes in the slot, planned or flown, lies in that ball, so
    /// with `"slot"` every instant of the slot, and hence its average, is covert; with
    /// `"slot_mean"` the slot's mean gains are bounded from how the positions spread in the
    /// ball. On the plan's path (half-segments to the neighbouring midpoints, [`crate::plan::
    /// slot_path`]) the mean displacement from the waypoint is (v[n] − v[n−1])δt/8, the
    /// twin's ramp's (v[n] − v[n−1])δt/6, so within 2·a_max·δt²/8; each instant is within
    /// a_max·δt²/8 of the path plus the tracking allowance; and the path's own rms distance
    /// is at most (v_max·δt/2)/√3. The position margin adds to all three. Slot 0 is the
    /// exception ([`Worst::over_slot`]).
    pub fn planned(scene: &Scene, s: &SolverSettings) -> Judging {
        let pm = s.position_margin_m;
        let off_path = scene.waypoint_deviation_m() + scene.tracking_allowance_m() + pm;
        let (margin_m, spread) = match s.covert_over {
            CovertOver::Slot => (pm + scene.slot_reach_m(), None),
            CovertOver::SlotMean => (
                pm + scene.slot_reach_m(),
                Some(SlotSpread {
                    offset_m: scene.waypoint_deviation_m() + off_path,
                    rms_m: scene.slot_travel_m() / 3f64.sqrt() + off_path,
                    off_path_m: off_path,
                }),
            ),
            CovertOver::Waypoint => (pm, None),
        };
        Judging { covertness: s.covertness, margin_m, spread }
    }

    /// The distance shift a trajectory step's covertness rows take for this judging: the
    /// margin where the worst case is over the ball (a shift that holds wherever the step
    /// lands), 0 where it is over the slot's mean, whose factors ([`Worst::ln_excess`],
    /// [`Worst::ln_shortfall`]) the rows take at the local point instead (second order, and
    /// the cap clip after each step makes the landing point exact).
    pub fn step_shift_m(&self) -> f64 {
        if self.spread.is_some() {
            0.0
        } else {
            self.margin_m
        }
    }
}

/// Both UAVs at one instant of a slot, and the instant's weight in the slot's average.
#[derive(Debug, Clone, Copy)]
pub struct PathPoint {
    pub weight: f64,
    pub q_r: Vector3<f64>,
    pub q_j: Vector3<f64>,
}

/// Trapezoid weights for samples at `times` (increasing), summing to 1; one sample weighs 1.
pub fn trapezoid(times: &[f64]) -> Vec<f64> {
    let n = times.len();
    if n < 2 || times[n - 1] <= times[0] {
        return vec![1.0 / n.max(1) as f64; n];
    }
    let span = times[n - 1] - times[0];
    (0..n)
        .map(|i| {
            let left = if i > 0 { times[i] - times[i - 1] } else { 0.0 };
            let right = if i + 1 < n { times[i + 1] - times[i] } else { 0.0 };
            0.5 * (left + right) / span
        })
        .collect()
}

/// One slot as a Willie's radiometer integrates it: the slot's phases held while both UAVs
/// move along a path, every gain averaged over it. Since p_j is one draw per slot, the
/// received power averages to p_a·⟨|h̃|²A⟩ + p_j·⟨g⟩ + σ², so ζ* and the radiometer's
/// statistic follow from these means exactly. Blocked links count 0 at their instants.
#[derive(Debug, Clone, Serialize)]
pub struct SlotAverage {
    /// ⟨|h̃_arm|²·|e_mᴴΦe_a|²⟩: the leakage with the exact array factor.
    pub leak_exact: Vec<f64>,
    /// ⟨|h̃_arm|²⟩ (the leakage under the L² bound is L² times it).
    pub cascaded: Vec<f64>,
    /// ⟨g_jm⟩.
    pub jam: Vec<f64>,
    /// The worst instant's leakage-to-jamming ratio |h̃|²A/g, exact and under the bound
    /// (infinite where a Willie hears the UIRS unjammed).
    pub peak_exact: Vec<f64>,
    pub peak_bound: Vec<f64>,
    /// The links a building blocks at some instant of the slot, with the building's index.
    pub blocked: Vec<(Link, usize)>,
    /// Per instant: its weight, Bob's signal gain |h̃|²A and his jamming gain.
    rate_terms: Vec<(f64, f64, f64)>,
}

impl SlotAverage {
    /// The slot's means over `path` with the slot's `phases`, and Bob `bob`'s gains at each
    /// instant.
    pub fn over(scene: &Scene, phases: &[f64], bob: usize, path: &[PathPoint]) -> SlotAverage {
        let k = scene.listener_count();
        let l2 = scene.irs.leakage_bound();
        let mut a = SlotAverage {
            leak_exact: vec![0.0; k],
            cascaded: vec![0.0; k],
            jam: vec![0.0; k],
            peak_exact: vec![0.0; k],
            peak_bound: vec![0.0; k],
            blocked: Vec::new(),
            rate_terms: Vec::with_capacity(path.len()),
        };
        let ratio = |leak: f64, jam: f64| {
            if leak <= 0.0 {
                0.0
            } else if jam <= 0.0 {
                f64::INFINITY
            } else {
                leak / jam
            }
        };
        for p in path {
            let g = SlotGains::with_phases(scene, &p.q_r, &p.q_j, phases, Judging::NOMINAL);
            for b in &g.blocked {
                if !a.blocked.contains(b) {
                    a.blocked.push(*b);
                }
            }
            for m in 0..k {
                let exact = g.cascaded[m] * g.array[m];
                a.leak_exact[m] += p.weight * exact;
                a.cascaded[m] += p.weight * g.cascaded[m];
                a.jam[m] += p.weight * g.jam[m];
                a.peak_exact[m] = a.peak_exact[m].max(ratio(exact, g.jam[m]));
                a.peak_bound[m] = a.peak_bound[m].max(ratio(l2 * g.cascaded[m], g.jam[m]));
            }
            if bob < scene.ues.len() {
                a.rate_terms.push((p.weight, g.cascaded[bob] * g.array[bob], g.jam[bob]));
            }
        }
        a
    }

    /// Willie m's link from the slot's mean powers: the exact array factor, or the L² bound.
    pub fn willie(&self, scene: &Scene, m: usize, p_a: f64, p_j_hat: f64, covertness: Covertness) -> WillieLink {
        let leak = match covertness {
            Covertness::Exact => self.leak_exact[m],
            Covertness::Bound => scene.irs.leakage_bound() * self.cascaded[m],
        };
        WillieLink { signal_w: p_a * leak, jam_peak_w: p_j_hat * self.jam[m], noise_w: scene.radio.noise_w }
    }

    /// Willie m's ζ* at the slot's worst instant.
    pub fn worst_instant_zeta(&self, m: usize, p_a: f64, p_j_hat: f64, covertness: Covertness) -> f64 {
        let peak = match covertness {
            Covertness::Exact => self.peak_exact[m],
            Covertness::Bound => self.peak_bound[m],
        };
        if p_a <= 0.0 || peak == 0.0 {
            1.0
        } else if p_j_hat <= 0.0 {
            0.0
        } else {
            (1.0 - p_a * peak / p_j_hat).max(0.0)
        }
    }

    /// Bob's R^lb averaged over the slot's instants.
    pub fn mean_rate_lower_bound(&self, scene: &Scene, p_a: f64, p_j_hat: f64) -> f64 {
        let w = scene.radio.bandwidth_hz;
        self.rate_terms
            .iter()
            .map(|&(weight, signal, jam)| {
                weight
                    * BobLink { signal_w: p_a * signal, jam_peak_w: p_j_hat * jam, noise_w: scene.radio.noise_w }
                        .rate_lower_bound(w)
            })
            .sum()
    }
}

/// Bob `bob`'s R^lb averaged over `path` with the slot's `phases` held, from his gains alone:
/// the plan's objective under `objective_over = "slot_mean"`, which every SCA step evaluates
/// (the twin's [`SlotAverage::mean_rate_lower_bound`] over the flown path is the same mean).
pub fn mean_bob_rate(scene: &Scene, phases: &[f64], bob: usize, path: &[PathPoint], p_a: f64, p_j_hat: f64) -> f64 {
    let prop = &scene.radio.propagation;
    let b = &scene.buildings;
    let q_k = &scene.ues[bob];
    let r = scene.irs.reflections(phases);
    path.iter()
        .map(|p| {
            let clear = los::blocker(b, &scene.ap, &p.q_r).is_none() && los::blocker(b, &p.q_r, q_k).is_none();
            let signal = if clear {
                prop.cascaded_gain_via(&scene.ap, &p.q_r, q_k)
                    * scene.irs.reflected_gain(&r, &scene.ap, &p.q_r, q_k, prop.wavelength_m)
            } else {
                0.0
            };
            let jam = if los::blocker(b, &p.q_j, q_k).is_none() { prop.direct_gain_between(&p.q_j, q_k) } else { 0.0 };
            let link = BobLink { signal_w: p_a * signal, jam_peak_w: p_j_hat * jam, noise_w: scene.radio.noise_w };
            p.weight * link.rate_lower_bound(scene.radio.bandwidth_hz)
        })
        .sum()
}

/// Power gains toward every listener (UEs, then wardens) in one slot.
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

/// Gains toward every listener at their worst over displacements of the UIRS and the UCJ by up to
/// r from the slot's positions: the largest cascaded gain and array factor, the smallest
/// jamming gain. Rigorous bounds, not samples:
/// - the array factor: a displacement δ turns the unit directions AP→IRS and IRS→UE by at
///   most asin(r/d) each, so element l's phase (taken about the array's centre, as |S| does
///   not see a common phase) moves by Δ_l ≤ (2π/λ)|o_l − o_c|(asin(r/d_a) + asin(r/d_k)), and
///   |S'| ≤ |S| + Σ_l 2|sin(Δ_l/2)| (triangle inequality), capped at L;
/// - the path losses d^{−ρ}e^{−κd} fall with distance: the cascaded gain at d_a − r, d_k − r,
///   the jamming gain at d_jk + r; over a slot's mean ([`Worst::over_slot`]) the least of
///   that and the mean's bound;
/// - line of sight: a jamming path that some move within r could block has worst gain 0; a
///   cascaded path is taken as blocked only where every such move leaves it blocked.
///
/// The UAVs' attitude, and any error in the UEs' positions, are not covered.
#[derive(Debug, Clone, Serialize)]
pub struct Worst {
    pub cascaded: Vec<f64>,
    pub array: Vec<f64>,
    pub jam: Vec<f64>,
    /// ln of the path-loss bounds against the gains at the waypoint, line of sight aside,
    /// that hold for any path of the slot (not only the one of its `pieces`): the cascaded
    /// gain's excess and the jamming gain's shortfall (both ≥ 0). A trajectory step, which
    /// changes the moving UAV's path, takes them at the local point
    /// ([`Judging::step_shift_m`]).
    pub ln_excess: Vec<f64>,
    pub ln_shortfall: Vec<f64>,
}

impl Worst {
    /// From the slot's positions and its nominal array factors |e_kᴴΦe_a|² toward every listener
    /// (`SlotGains::array` for the same phases): every gain at its worst over the ball of
    /// radius r.
    pub fn new(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, array: &[f64], r: f64) -> Worst {
        Worst::judged(scene, q_r, q_j, array, r, None, None)
    }

    /// As [`Worst::new`], but the path losses as bounds on their means over a slot whose
    /// positions spread as `spread` says within the ball: for a gain f = c·e^{−Σφ(d_i)}
    /// (one leg for jamming, two for the cascaded gain), Taylor's theorem about the
    /// waypoint gives |mean f − f| ≤ |∇f|·offset + ½·sup‖∇²f‖·rms², with |∇f| ≤ f·Σφ'(d_i)
    /// and, over the ball, ‖∇²f‖ ≤ sup f·((Σφ'(d_i − r))² + Σφ'(d_i − r)/(d_i − r)). Each gain
    /// takes the better of this and the ball's bound; the array factor and line of sight stay
    /// at their worst over the ball (the mean of c·A is at most max A times the mean of c).
    ///
    /// Slot 0's path is one-sided (the UAVs hover at their starts until the mission begins),
    /// so its mean displacement is first order in its travel: a UAV within [`AT_START_M`] of
    /// its start is judged over the ball (slot 0, and restrictively the last slot and a
    /// start that hovers).
    ///
    /// Where the slot's planned path is known, in `pieces`, each piece's mean is also bounded
    /// so, about its own centre (where its planned mean displacement is 0, and its spread its
    /// half-length/√3 plus how far the flight leaves the path), and the slot's mean as their
    /// weighted sum: finer than the slot's own bound by the square of the pieces' count, and
    /// exact about slot 0. The waypoint's own gains bound it (C7 and C7~ hold there too).
    pub fn over_slot(
        scene: &Scene,
        q_r: &Vector3<f64>,
        q_j: &Vector3<f64>,
        array: &[f64],
        r: f64,
        spread: SlotSpread,
        pieces: Option<&[Piece]>,
    ) -> Worst {
        Worst::judged(scene, q_r, q_j, array, r, Some(spread), pieces)
    }

    fn judged(
        scene: &Scene,
        q_r: &Vector3<f64>,
        q_j: &Vector3<f64>,
        array: &[f64],
        r: f64,
        spread: Option<SlotSpread>,
        pieces: Option<&[Piece]>,
    ) -> Worst {
        let prop = &scene.radio.propagation;
        let phi = PathLoss::of(scene);
        let spread_of_array = Spread::of(scene);
        let d_a = (q_r - scene.ap).norm();
        let k = scene.listener_count();
        let mut w = Worst {
            cascaded: Vec::with_capacity(k),
            array: Vec::with_capacity(k),
            jam: Vec::with_capacity(k),
            ln_excess: Vec::with_capacity(k),
            ln_shortfall: Vec::with_capacity(k),
        };
        let b = &scene.buildings;
        let ap_hidden = los::blocker_robust(b, q_r, &scene.ap, r).is_some();
        // The slot's own bound for any path, but not at a start (slot 0's path is
        // one-sided); then the pieces' where the path is known.
        let moving = |q: &Vector3<f64>, craft: Craft| {
            let ends = [scene.uav(craft).start, scene.end_point(craft)];
            spread.filter(|_| ends.iter().all(|e| (q - e).norm() > AT_START_M))
        };
        let (spread_r, spread_j) = (moving(q_r, Craft::Uirs), moving(q_j, Craft::Ucj));
        for (q_k, nominal) in scene.listeners().zip(array) {
            let d_k = (q_r - q_k).norm();
            w.array.push(spread_of_array.widen(*nominal, turn(r, d_a) + turn(r, d_k)));
            let d_jk = (q_j - q_k).norm();
            // The ball's bounds as they always were (so its plans stay bit for bit), then the
            // mean's where it is better.
            let near = |d: f64| (d - r).max(1e-3);
            let (mut cascaded, mut jam) = (prop.cascaded_gain(near(d_a), near(d_k)), prop.direct_gain(d_jk + r));
            let (mut excess, mut shortfall) = (phi.ball_excess(&[d_a, d_k], r), phi.value(d_jk + r) - phi.value(d_jk));
            // The gains at the waypoint, which the mean's bounds scale and are floored by.
            let (at_waypoint, jam_at_waypoint) = (prop.cascaded_gain(d_a, d_k), prop.direct_gain(d_jk));
            if let Some(sp) = spread_r {
                let t = phi.mean_term(&[d_a, d_k], r, sp);
                if t.ln_1p() < excess {
                    excess = t.ln_1p();
                    cascaded = at_waypoint * (1.0 + t);
                }
            }
            if let Some(sp) = spread_j {
                let t = phi.mean_term(&[d_jk], r, sp);
                if t < 1.0 && -(-t).ln_1p() < shortfall {
                    shortfall = -(-t).ln_1p();
                    jam = jam_at_waypoint * (1.0 - t);
                }
            }
            // The factors a trajectory step takes hold for any path of the slot (the step
            // changes the path); the gains themselves are this path's where it is known.
            w.ln_excess.push(excess);
            w.ln_shortfall.push(shortfall);
            // A path's mean may fall below the waypoint's gain (a UAV leaving a Willie): the
            // waypoint itself stays covert too (C7 and C7~ are the paper's).
            if let (Some(sp), Some(pieces)) = (spread, pieces) {
                let (c, g) = phi.mean_on_path(scene, q_k, pieces, sp.off_path_m);
                cascaded = cascaded.min(c.max(at_waypoint));
                jam = jam.max(g.min(jam_at_waypoint));
            }
            let hidden = ap_hidden || los::blocker_robust(b, q_r, q_k, r).is_some();
            w.cascaded.push(if hidden { 0.0 } else { cascaded });
            let shadowed = los::blocker_near(b, q_j, q_k, r).is_some();
            w.jam.push(if shadowed { 0.0 } else { jam });
        }
        w
    }

    /// The array factor toward every listener at its worst where the UIRS moves by up to r from
    /// `q_r` and the phases are re-aligned toward Bob `bob` where it lands (as a trajectory
    /// step leaves them): the aligned phases turn with the arrival and Bob's departure
    /// directions, so the turn adds asin(r/d_a) + asin(r/d_bob) to the array's own. `array`:
    /// the array factors of the phases aligned toward Bob at `q_r`.
    pub fn realigned_array(scene: &Scene, q_r: &Vector3<f64>, bob: usize, array: &[f64], r: f64) -> Vec<f64> {
        let spread = Spread::of(scene);
        let d_a = (q_r - scene.ap).norm();
        let realign = turn(r, d_a) + turn(r, (q_r - scene.ues[bob]).norm());
        scene
            .listeners()
            .zip(array)
            .map(|(q_k, nominal)| spread.widen(*nominal, realign + turn(r, d_a) + turn(r, (q_r - q_k).norm())))
            .collect()
    }
}

/// How far a unit direction from a point at distance d turns when the point moves by r.
fn turn(r: f64, d: f64) -> f64 {
    if r < d {
        (r / d).asin()
    } else {
        std::f64::consts::PI
    }
}

/// How near its start a UAV is taken to be at the mission's first slot ([`Worst::over_slot`]).
pub const AT_START_M: f64 = 0.01;

/// The worst-case bounds on path gains c·e^{−φ(d)} over a ball or a slot's path.
struct PathLoss {
    phi: PathExponent,
}

impl PathLoss {
    fn of(scene: &Scene) -> PathLoss {
        PathLoss { phi: scene.radio.propagation.path_exponent() }
    }

    /// φ(d), with d floored at 1 mm (a UAV on top of a UE).
    fn value(&self, d: f64) -> f64 {
        self.phi.value(d.max(1e-3))
    }

    fn slope(&self, d: f64) -> f64 {
        self.phi.slope(d)
    }

    /// ln of the largest gain over the ball of radius r against the gain at distances `d`:
    /// every leg at d − r.
    fn ball_excess(&self, d: &[f64], r: f64) -> f64 {
        d.iter().map(|&d| self.value(d) - self.value(d - r)).sum()
    }

    /// The relative bound |mean f − f|/f over a slot that spreads as `spread` within the
    /// ball of radius r ([`Worst::over_slot`]); ∞ where a leg's distance is not above r.
    fn mean_term(&self, d: &[f64], r: f64, spread: SlotSpread) -> f64 {
        if d.iter().any(|&d| !(d > r)) {
            return f64::INFINITY;
        }
        let gradient: f64 = d.iter().map(|&d| self.slope(d)).sum();
        let near_slope: f64 = d.iter().map(|&d| self.slope(d - r)).sum();
        let near_curve: f64 = d.iter().map(|&d| self.slope(d - r) / (d - r)).sum();
        let sup_ratio = self.ball_excess(d, r).exp();
        gradient * spread.offset_m + 0.5 * sup_ratio * (near_slope * near_slope + near_curve) * spread.rms_m.powi(2)
    }

    /// Bounds on the slot means of the cascaded gain toward `q_k` (above) and the jamming
    /// gain at it (below) from the slot's planned path: each piece's mean bounded about its
    /// centre (offset `off_path_m`, spread half/√3 + `off_path_m`, within half +
    /// `off_path_m`), weighted; ∞ above where a piece comes within its reach of the AP or
    /// the UE, and a piece whose bound falls below 0 counts 0 below.
    fn mean_on_path(&self, scene: &Scene, q_k: &Vector3<f64>, pieces: &[Piece], off_path_m: f64) -> (f64, f64) {
        let prop = &scene.radio.propagation;
        let spread =
            |half: f64| SlotSpread { offset_m: off_path_m, rms_m: half / 3f64.sqrt() + off_path_m, off_path_m };
        let (mut cascaded, mut jam) = (0.0, 0.0);
        for p in pieces {
            let (d_a, d_k) = ((p.q_r - scene.ap).norm(), (p.q_r - q_k).norm());
            let t = self.mean_term(&[d_a, d_k], p.half_r + off_path_m, spread(p.half_r));
            cascaded += p.weight * prop.cascaded_gain(d_a, d_k) * (1.0 + t);
            let d_j = (p.q_j - q_k).norm();
            let t = self.mean_term(&[d_j], p.half_j + off_path_m, spread(p.half_j));
            jam += p.weight * prop.direct_gain(d_j) * (1.0 - t).max(0.0);
        }
        (cascaded, jam)
    }
}

/// The IRS's element offsets about its centre, for widening an array factor by a turn of
/// its directions.
struct Spread {
    radii: Vec<f64>,
    wavenumber: f64,
    elements: f64,
}

impl Spread {
    fn of(scene: &Scene) -> Spread {
        let offsets = scene.irs.offsets();
        let centre = offsets.iter().fold(Vector3::zeros(), |a, o| a + o) / offsets.len().max(1) as f64;
        Spread {
            radii: offsets.iter().map(|o| (o - centre).norm()).collect(),
            wavenumber: 2.0 * std::f64::consts::PI / scene.radio.propagation.wavelength_m,
            elements: scene.irs.elements() as f64,
        }
    }

    /// The largest |S'|² from a nominal |S|² when the phase of element l moves by at most
    /// k|o_l − o_c|·turn: |S'| ≤ |S| + Σ_l 2|sin(Δ_l/2)|, capped at L.
    fn widen(&self, nominal: f64, turn: f64) -> f64 {
        let k = self.wavenumber * turn;
        let spread: f64 = self.radii.iter().map(|rho| 2.0 * (0.5 * (k * rho).min(std::f64::consts::PI)).sin()).sum();
        (nominal.sqrt() + spread).min(self.elements).powi(2)
    }
}

impl SlotGains {
    /// Gains with the IRS co-phased toward `bob` (eq. `IRSbeamforming_opt`).
    pub fn aligned(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, bob: usize, judging: Judging) -> SlotGains {
        let lambda = scene.radio.propagation.wavelength_m;
        let phases = scene.irs.aligned_phases(&scene.ap, q_r, &scene.ues[bob], lambda);
        SlotGains::with_phases(scene, q_r, q_j, &phases, judging)
    }

    /// Every Bob's covert cap with the IRS aligned to him ([`SlotGains::covert_cap`] of
    /// [`SlotGains::aligned`] for each), 0 where a building blocks his own AP→UIRS→Bob path
    /// (no power serves him there): under the L² bound neither the leakage nor the blocking
    /// depends on the phases, so one set of gains and a Willie's least two caps give every
    /// Bob's in O(K); with the exact leakage each Bob's own alignment.
    pub fn serving_caps_aligned(scene: &Scene, q_r: &Vector3<f64>, q_j: &Vector3<f64>, judging: Judging) -> Vec<f64> {
        let k = scene.ues.len();
        let serving = |g: &SlotGains, b: usize, cap: f64| if g.cascaded[b] > 0.0 { cap } else { 0.0 };
        if judging.covertness == Covertness::Exact || k == 0 {
            return (0..k)
                .map(|b| {
                    let g = SlotGains::aligned(scene, q_r, q_j, b, judging);
                    serving(&g, b, g.covert_cap(scene, b))
                })
                .collect();
        }
        let g = SlotGains::aligned(scene, q_r, q_j, 0, judging);
        let caps = g.bound_caps(scene);
        (0..k).map(|b| serving(&g, b, caps.of_bob(b))).collect()
    }

    /// Every Bob's covert cap under the L² bound from these gains ([`Caps`]): the leakage
    /// and a Willie's gains do not depend on the phases there, so one set of gains serves
    /// whichever UE the IRS is aligned to.
    pub fn bound_caps(&self, scene: &Scene) -> Caps {
        let (cascaded, jam): (Vec<f64>, Vec<f64>) = (0..self.cascaded.len()).map(|m| self.willie_gains(m)).unzip();
        Caps::of(scene, &cascaded, &jam)
    }

    /// Gains for explicit IRS phases.
    pub fn with_phases(
        scene: &Scene,
        q_r: &Vector3<f64>,
        q_j: &Vector3<f64>,
        phases: &[f64],
        judging: Judging,
    ) -> SlotGains {
        SlotGains::judged(scene, q_r, q_j, phases, judging, None)
    }

    /// [`SlotGains::with_phases`] for a slot whose planned path is known: over the slot's
    /// mean, the worst cases from its `pieces` ([`Worst::over_slot`]).
    pub fn judged(
        scene: &Scene,
        q_r: &Vector3<f64>,
        q_j: &Vector3<f64>,
        phases: &[f64],
        judging: Judging,
        pieces: Option<&[Piece]>,
    ) -> SlotGains {
        let prop = &scene.radio.propagation;
        let lambda = prop.wavelength_m;
        let array: Vec<f64> =
            scene.listeners().map(|q_k| scene.irs.array_gain(phases, &scene.ap, q_r, q_k, lambda)).collect();
        let margin = judging.margin_m;
        let mut gains = SlotGains {
            cascaded: scene.listeners().map(|q_k| prop.cascaded_gain_via(&scene.ap, q_r, q_k)).collect(),
            worst: (margin > 0.0).then(|| match judging.spread {
                Some(spread) => Worst::over_slot(scene, q_r, q_j, &array, margin, spread, pieces),
                None => Worst::new(scene, q_r, q_j, &array, margin),
            }),
            array,
            jam: scene.listeners().map(|q_k| prop.direct_gain_between(q_j, q_k)).collect(),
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
        for (k, q_k) in scene.listeners().enumerate() {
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

    /// What a trajectory step adds, at the local point, to Willie m's covertness row in nats
    /// beyond its distances shifted by [`Judging::step_shift_m`]: the cascaded gain's excess
    /// and the jamming gain's shortfall of the slot-mean bounds, 0 over the ball (whose
    /// shift holds them).
    pub fn step_excess(&self, m: usize) -> (f64, f64) {
        match (&self.worst, self.judging.spread) {
            (Some(w), Some(_)) => (w.ln_excess[m], w.ln_shortfall[m]),
            _ => (0.0, 0.0),
        }
    }

    /// |h̃_arm|² and g_jm as the covertness constraint takes them (their worst cases over
    /// the judging's margin).
    pub fn willie_gains(&self, m: usize) -> (f64, f64) {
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
        Covertness::Bound => scene.irs.leakage_bound(),
        Covertness::Exact => array,
    }
}

/// The covert cap under the L² bound from the cascaded gains |h̃_arm|² and jamming gains g_jm
/// alone (no phases needed), for searches over many positions; never above the exact cap.
pub fn covert_cap(scene: &Scene, bob: usize, cascaded: &[f64], jam: &[f64]) -> f64 {
    let l2 = scene.irs.leakage_bound();
    (0..cascaded.len())
        .filter(|&m| m != bob)
        .map(|m| cap_of(scene.epsilon * jam[m], l2 * cascaded[m]))
        .fold(f64::INFINITY, f64::min)
}

/// [`covert_cap`] for every Bob at once, from one pass over the UEs: each Bob's cap is the
/// least Willie cap of the others, so the least and the second least (and where the least
/// is) give them all, in O(K) for K Bobs rather than O(K²).
#[derive(Debug, Clone, Copy)]
pub struct Caps {
    least: f64,
    at: usize,
    second: f64,
}

impl Caps {
    pub fn of(scene: &Scene, cascaded: &[f64], jam: &[f64]) -> Caps {
        let l2 = scene.irs.leakage_bound();
        let mut caps = Caps { least: f64::INFINITY, at: usize::MAX, second: f64::INFINITY };
        for (m, (c, g)) in cascaded.iter().zip(jam).enumerate() {
            let cap = cap_of(scene.epsilon * g, l2 * c);
            if cap < caps.least {
                (caps.second, caps.least, caps.at) = (caps.least, cap, m);
            } else if cap < caps.second {
                caps.second = cap;
            }
        }
        caps
    }

    /// Bob `bob`'s cap: [`covert_cap`]`(scene, bob, cascaded, jam)`.
    pub fn of_bob(&self, bob: usize) -> f64 {
        if bob == self.at {
            self.second
        } else {
            self.least
        }
    }
}

/// |h̃_ark|² toward every listener from a UIRS at `q_r`, 0 where a building blocks the path (for
/// searches over many positions, which need no phases).
pub fn cascaded_gains(scene: &Scene, q_r: &Vector3<f64>) -> Vec<f64> {
    let prop = &scene.radio.propagation;
    let b = &scene.buildings;
    let ap_clear = los::blocker(b, &scene.ap, q_r).is_none();
    scene
        .listeners()
        .map(|q_k| {
            if ap_clear && los::blocker(b, q_r, q_k).is_none() {
                prop.cascaded_gain_via(&scene.ap, q_r, q_k)
            } else {
                0.0
            }
        })
        .collect()
}

/// g_jk toward every listener from a UCJ at `q_j`, 0 where a building blocks the path.
pub fn jam_gains(scene: &Scene, q_j: &Vector3<f64>) -> Vec<f64> {
    let prop = &scene.radio.propagation;
    scene
        .listeners()
        .map(
            |q_k| {
                if los::blocker(&scene.buildings, q_j, q_k).is_none() {
                    prop.direct_gain_between(q_j, q_k)
                } else {
                    0.0
                }
            },
        )
        .collect()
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
