//! Windows: where, at the UAVs' altitudes, a city lets the UIRS serve each UE covertly.
//!
//! A *window* of UE k is a place at the UIRS's altitude, inside the zone and outside every
//! building's footprint grown by the body radius, from which the UIRS sees both the AP and
//! k. For a UIRS place p and Bob k, the UCJ must see every Willie that hears the UIRS there
//! (a Willie heard unjammed caps p_a at 0), and is better hidden from Bob. Both come from
//! the shadow polygons of [`crate::los`], sampled once per scene on a square grid, with the
//! signed depth of each place outside each ground point's shadows, so that "clear by the
//! planner's margin" is a comparison: a place clear by more than r stays clear for every
//! horizontal move within r, one inside a shadow by more than r stays hidden.
//!
//! The grid is the search space, never the last word: the pair a start flies to is checked
//! with the ray casts every stage uses ([`crate::links`]).

use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;
use serde::Serialize;

use crate::links::{self, Judging, SlotGains};
use crate::los;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;

/// Grid places per zone radius (a 200 m zone is sampled every 4 m).
const PLACES_PER_RADIUS: f64 = 50.0;

/// One altitude's grid: the places a UAV's body may occupy, and how far each lies outside
/// the shadows seen from each ground point.
#[derive(Debug, Clone, Serialize)]
pub struct Layer {
    pub altitude_m: f64,
    pub places: Vec<Vector2<f64>>,
    /// Per ground point (0: the AP, 1 + m: listener m), the buildings' shadows at this altitude.
    #[serde(skip)]
    shadows: Vec<Vec<los::Region>>,
    /// Per place, per ground point: [`Layer::depth_at`] of the place.
    #[serde(skip)]
    clearance: Vec<f32>,
}

impl Layer {
    fn new(scene: &Scene, craft: Craft, step_m: f64) -> Layer {
        let uav = scene.uav(craft);
        let z = uav.start.z;
        let shadows: Vec<Vec<los::Region>> = std::iter::once(&scene.ap)
            .chain(scene.listeners())
            .map(|g| scene.buildings.iter().filter_map(|b| los::shadow(b, g, z)).map(|s| s.region).collect())
            .collect();
        let grow = uav.body_radius_m + scene.waypoint_deviation_m() + CLEARANCE_M;
        let footprints: Vec<los::Region> =
            scene.buildings.iter().filter_map(|b| los::footprint(b, z, 0.5 * uav.body_height_m, grow)).collect();
        let places: Vec<Vector2<f64>> =
            zone_grid(scene, step_m).into_iter().filter(|p| footprints.iter().all(|f| !f.contains(p))).collect();
        let mut layer = Layer { altitude_m: z, places, shadows, clearance: Vec::new() };
        layer.clearance = layer
            .places
            .iter()
            .flat_map(|p| (0..layer.shadows.len()).map(|g| layer.depth_at(p, g) as f32).collect::<Vec<_>>())
            .collect();
        layer
    }

    /// The signed depth of the point `p` of this altitude outside the buildings' shadows from
    /// ground point `g` (0: the AP, 1 + k: UE k): positive where every building leaves it in
    /// sight (at least that far from each shadow), negative where one hides it (that deep
    /// inside), +∞ where no building shadows that ground point here.
    pub fn depth_at(&self, p: &Vector2<f64>, g: usize) -> f64 {
        self.shadows[g].iter().map(|r| r.signed_depth(p)).fold(f64::INFINITY, f64::min)
    }

    /// Place `i`'s [`Layer::depth_at`].
    pub fn depth(&self, i: usize, g: usize) -> f64 {
        self.clearance[i * self.shadows.len() + g] as f64
    }

    pub fn position(&self, i: usize) -> Vector3<f64> {
        Vector3::new(self.places[i].x, self.places[i].y, self.altitude_m)
    }
}

/// The most room [`Windows::rooms`] gives a pair's places, m.
pub const ROOM_MAX_M: f64 = 12.0;

/// Room kept from a footprint beyond the body radius and the waypoint deviation: more than
/// the routes between places keep (`planner::starts::routes`), so that every place can be
/// flown to.
pub const CLEARANCE_M: f64 = 2.5;

/// Points of the zone on a square grid of `step_m` about the AP (every grid search over the
/// zone uses these, in this order).
pub fn zone_grid(scene: &Scene, step_m: f64) -> Vec<Vector2<f64>> {
    let r = scene.zone_radius_m;
    let count = (r / step_m).floor() as i64;
    let mut out = Vec::new();
    for i in -count..=count {
        for j in -count..=count {
            let p = Vector2::new(i as f64 * step_m, j as f64 * step_m);
            if p.norm() <= r * (1.0 - 1e-9) {
                out.push(scene.ap.xy() + p);
            }
        }
    }
    out
}

/// A serving pair: where the UIRS and the UCJ serve Bob `ue`, with his SINR at the covert cap
/// there (p̂_j at IFTR's value, p_a at the cap within its limit), judged as the planner judges.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pair {
    pub ue: usize,
    pub q_r: Vector3<f64>,
    pub q_j: Vector3<f64>,
    pub sinr: f64,
    /// The pair's indices into the UIRS's and the UCJ's grid places.
    pub places: (usize, usize),
}

impl Pair {
    pub fn position(&self, craft: Craft) -> Vector3<f64> {
        match craft {
            Craft::Uirs => self.q_r,
            Craft::Ucj => self.q_j,
        }
    }
}

/// What the windows say of one UE.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "verdict")]
pub enum Reach {
    /// No place of the UIRS's altitude sees both the AP and the UE.
    NoWindow,
    /// Windows, but at none of them can the UCJ see every Willie the UIRS is heard by.
    NoJammerPlace { windows: usize },
    /// Windows with serving pairs, the nearest to the starts a round trip of at least
    /// `round_trip_s` ([`least_round_trip_s`]) within the mission.
    Served { windows: usize, pairs: usize, round_trip_s: f64 },
    /// Windows with serving pairs, every one farther from the starts than the UAVs can fly
    /// out to and back within the mission.
    OutOfReach { windows: usize, pairs: usize, round_trip_s: f64 },
}

/// A lower bound on the time a UAV at rest at its start needs to be at a point `distance_m`
/// away and back at rest, at speed ≤ `v_max` and acceleration ≤ `a_max`: twice the least
/// time to cover the distance from rest at any final speed, less a slot each way (the plan
/// samples the flight at the slots' instants).
pub fn least_round_trip_s(distance_m: f64, v_max: f64, a_max: f64, slot_s: f64) -> f64 {
    let d = distance_m.max(0.0);
    let one_way =
        if d <= v_max * v_max / (2.0 * a_max) { (2.0 * d / a_max).sqrt() } else { d / v_max + v_max / (2.0 * a_max) };
    (2.0 * (one_way - slot_s)).max(0.0)
}

/// Every UE's windows on one scene, and the UCJ's view of the UEs.
#[derive(Debug, Clone, Serialize)]
pub struct Windows {
    pub step_m: f64,
    /// The planner's margin: a window is clear by more than this, a UCJ place sees its
    /// Willies by more than this.
    pub margin_m: f64,
    pub uirs: Layer,
    pub ucj: Layer,
    /// Per UE: the indices of `uirs.places` that are its windows.
    pub of_ue: Vec<Vec<usize>>,
}

impl Windows {
    /// The windows of `scene` at the margin the planner judges covertness with.
    pub fn of(scene: &Scene, solver: &SolverSettings) -> Windows {
        let step_m = (scene.zone_radius_m / PLACES_PER_RADIUS).max(0.5);
        let margin_m = Judging::planned(scene, solver).margin_m;
        let uirs = Layer::new(scene, Craft::Uirs, step_m);
        let ucj = Layer::new(scene, Craft::Ucj, step_m);
        let of_ue = (0..scene.ues.len())
            .map(|k| {
                (0..uirs.places.len())
                    .filter(|&i| uirs.depth(i, 0) > margin_m && uirs.depth(i, 1 + k) > margin_m)
                    .collect()
            })
            .collect();
        Windows { step_m, margin_m, uirs, ucj, of_ue }
    }

    /// Whether UIRS place `i` may be heard by UE `m` (not hidden from it, or the AP hidden
    /// from the UIRS, by more than the margin).
    fn heard(&self, i: usize, m: usize) -> bool {
        self.uirs.depth(i, 0) > -self.margin_m && self.uirs.depth(i, 1 + m) > -self.margin_m
    }

    /// Whether UCJ place `j` jams UE `m` wherever it moves within the margin.
    fn jams(&self, j: usize, m: usize) -> bool {
        self.ucj.depth(j, 1 + m) > self.margin_m
    }

    /// Whether the UCJ at place `j` covers every Willie the UIRS at window `i` of Bob `bob`
    /// is heard by.
    pub fn covers(&self, scene: &Scene, i: usize, j: usize, bob: usize) -> bool {
        scene.willies(bob).all(|m| !self.heard(i, m) || self.jams(j, m))
    }

    /// What the windows say of each UE: no window, windows without a UCJ place, or how many
    /// windows have serving pairs (on the UCJ grid) and whether the nearest can be flown to
    /// and back within the mission: both UAVs' least round trips ([`least_round_trip_s`]) to
    /// a serving pair's places, each distance less half a grid cell's diagonal (a window
    /// reaches that far between its places), the larger of the two against the mission.
    pub fn reach(&self, scene: &Scene) -> Vec<Reach> {
        let slack = self.step_m * std::f64::consts::FRAC_1_SQRT_2;
        let trip = |craft: Craft, p: &Vector2<f64>| {
            let uav = scene.uav(craft);
            least_round_trip_s(
                (p - uav.start.xy()).norm() - slack,
                uav.plan_v_max_mps(),
                uav.plan_a_max_mps2(),
                scene.slot_s,
            )
        };
        // The UCJ's places, nearest in time first: each window's first covering one is its
        // quickest.
        let mut by_trip: Vec<(f64, usize)> =
            self.ucj.places.iter().enumerate().map(|(j, p)| (trip(Craft::Ucj, p), j)).collect();
        by_trip.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mission = scene.slot_time(scene.slots - 1);
        (0..scene.ues.len())
            .into_par_iter()
            .map(|k| {
                let w = &self.of_ue[k];
                if w.is_empty() {
                    return Reach::NoWindow;
                }
                let quickest: Vec<f64> = w
                    .iter()
                    .filter_map(|&i| {
                        by_trip
                            .iter()
                            .find(|&&(_, j)| self.covers(scene, i, j, k))
                            .map(|&(t, _)| t.max(trip(Craft::Uirs, &self.uirs.places[i])))
                    })
                    .collect();
                let pairs = quickest.len();
                let round_trip_s = quickest.iter().copied().fold(f64::INFINITY, f64::min);
                if pairs == 0 {
                    Reach::NoJammerPlace { windows: w.len() }
                } else if round_trip_s > mission {
                    Reach::OutOfReach { windows: w.len(), pairs, round_trip_s }
                } else {
                    Reach::Served { windows: w.len(), pairs, round_trip_s }
                }
            })
            .collect()
    }

    /// Up to `count` serving pairs of Bob `bob`, no two within `spread_m` of each other in
    /// both places: first, for each of `hubs` (a UIRS and a UCJ point), the pair nearest to
    /// it (what keeps a tour short); then, for half the rest, pairs spread over the window
    /// (each the farthest from those taken); then the best. Every window (on a grid of twice the step)
    /// is tried against every UCJ place (of three times the step) that covers it, scored by
    /// Bob's SINR at the covert cap from the depths (paths shadowed by more than the margin
    /// carry nothing); each coarse window keeps its best few UCJ places, so that pairs differ
    /// in either UAV's place. Each pair is confirmed with the ray casts ([`pair_sinr`]); one
    /// whose confirmed SINR is 0 is dropped.
    pub fn pairs(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        bob: usize,
        count: usize,
        spread_m: f64,
        hubs: &[[Vector2<f64>; 2]],
    ) -> Vec<Pair> {
        const PER_WINDOW: usize = 3;
        let p_j = initial_p_j(scene);
        let apart = 2.0 * scene.safety_distance_m;
        let coarse_r: Vec<usize> = self.of_ue[bob]
            .iter()
            .copied()
            .filter(|&i| on_lattice(&self.uirs.places[i], &scene.ap, self.step_m, 2))
            .collect();
        let coarse_j: Vec<usize> = (0..self.ucj.places.len())
            .filter(|&j| on_lattice(&self.ucj.places[j], &scene.ap, self.step_m, 3))
            .collect();
        let jam: Vec<Vec<f64>> = coarse_j.iter().map(|&j| self.jam_gains(scene, j)).collect();
        let mut scored: Vec<(usize, usize, f64)> = Vec::new();
        let mut nearest: Vec<Option<(usize, usize, f64)>> = vec![None; hubs.len()];
        for &i in &coarse_r {
            let casc = self.cascaded_gains(scene, i);
            let q_r = self.uirs.position(i);
            let mut best: Vec<(usize, f64)> = coarse_j
                .iter()
                .zip(&jam)
                .filter(|(&j, _)| (self.ucj.position(j) - q_r).norm() >= apart && self.covers(scene, i, j, bob))
                .map(|(&j, g)| (j, sinr_at_cap(scene, bob, &casc, g, p_j)))
                .filter(|x| x.1 > 0.0)
                .collect();
            for (h, hub) in hubs.iter().enumerate() {
                for &(j, _) in &best {
                    let d = (self.uirs.places[i] - hub[0]).norm() + (self.ucj.places[j] - hub[1]).norm();
                    if nearest[h].is_none_or(|n| d < n.2) {
                        nearest[h] = Some((i, j, d));
                    }
                }
            }
            best.sort_by(|a, b| b.1.total_cmp(&a.1));
            let mut kept: Vec<usize> = Vec::new();
            for (j, s) in best {
                if kept.len() >= PER_WINDOW {
                    break;
                }
                if kept.iter().all(|&x| (self.ucj.places[x] - self.ucj.places[j]).norm() >= spread_m) {
                    kept.push(j);
                    scored.push((i, j, s));
                }
            }
        }
        scored.sort_by(|a, b| b.2.total_cmp(&a.2));
        // Then, for half the rest, the scored pair farthest from those taken (places spread
        // over the whole window, for tours that pass by), then the best.
        let mut spread: Vec<(usize, usize)> = nearest.iter().flatten().map(|&(i, j, _)| (i, j)).collect();
        let taken = spread.len();
        while spread.len() < taken + count / 2 && !scored.is_empty() {
            let far = |x: &(usize, usize, f64)| {
                spread
                    .iter()
                    .map(|&(i, j)| {
                        (self.uirs.places[i] - self.uirs.places[x.0]).norm()
                            + (self.ucj.places[j] - self.ucj.places[x.1]).norm()
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let Some(at) = (0..scored.len()).max_by(|&a, &b| far(&scored[a]).total_cmp(&far(&scored[b]))) else {
                break;
            };
            let (i, j, _) = scored.remove(at);
            spread.push((i, j));
        }
        let mut out: Vec<Pair> = Vec::new();
        let mut tried = 0;
        let first = spread.into_iter().map(|(i, j)| (i, j, true));
        for (i, j, hub) in first.chain(scored.into_iter().map(|(i, j, _)| (i, j, false))) {
            if out.len() >= count || tried >= 4 * count {
                break;
            }
            let (q_r, q_j) = (self.uirs.position(i), self.ucj.position(j));
            if out.iter().any(|p| (p.q_r - q_r).norm() < spread_m && (p.q_j - q_j).norm() < spread_m) {
                continue;
            }
            tried += usize::from(!hub);
            let sinr = pair_sinr(scene, solver, bob, &q_r, &q_j, p_j);
            if sinr > 0.0 {
                out.push(self.pair(bob, (i, j), sinr));
            }
        }
        out
    }

    /// The serving pair of Bob `bob` that a tour passing from `from` to `to` (each a UIRS and
    /// a UCJ point) reaches with the least detour, Σ over both UAVs of |p − from| + |p − to|:
    /// on the coarse grids as [`Windows::pairs`], SINR 0 dB or more where any pair reaches
    /// it, confirmed with the ray casts (the nearest few tried in turn). `roomy`: for a tour
    /// that passes within the pair's [`Windows::rooms`] rather than through its places, the
    /// detour less twice both rooms. None where no pair is confirmed.
    pub fn pair_between(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        bob: usize,
        from: [Vector2<f64>; 2],
        to: [Vector2<f64>; 2],
        roomy: bool,
    ) -> Option<Pair> {
        self.pairs_between(scene, solver, bob, from, to, roomy, 1).pop()
    }

    /// Up to `count` pairs as [`Windows::pair_between`] finds them, in its order, each at
    /// its own UIRS place.
    #[allow(clippy::too_many_arguments)]
    pub fn pairs_between(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        bob: usize,
        from: [Vector2<f64>; 2],
        to: [Vector2<f64>; 2],
        roomy: bool,
        count: usize,
    ) -> Vec<Pair> {
        const TRIED: usize = 32;
        const PER_WINDOW: usize = 3;
        let p_j = initial_p_j(scene);
        let apart = 2.0 * scene.safety_distance_m;
        let detour = |p: &Vector2<f64>, c: usize| (p - from[c]).norm() + (p - to[c]).norm();
        let coarse_j: Vec<usize> = (0..self.ucj.places.len())
            .filter(|&j| on_lattice(&self.ucj.places[j], &scene.ap, self.step_m, 3))
            .collect();
        let jam: Vec<Vec<f64>> = coarse_j.iter().map(|&j| self.jam_gains(scene, j)).collect();
        // (detour, whether 0 dB is reached, i, j)
        let mut found: Vec<(f64, bool, usize, usize)> = Vec::new();
        for &i in self.of_ue[bob].iter().filter(|&&i| on_lattice(&self.uirs.places[i], &scene.ap, self.step_m, 2)) {
            let casc = self.cascaded_gains(scene, i);
            let q_r = self.uirs.position(i);
            let d_r = detour(&self.uirs.places[i], 0);
            let room_r = if roomy { self.uirs_room(scene, bob, i) } else { 0.0 };
            let mut best: Vec<(f64, bool, usize, usize)> = coarse_j
                .iter()
                .zip(&jam)
                .filter(|(&j, _)| (self.ucj.position(j) - q_r).norm() >= apart && self.covers(scene, i, j, bob))
                .filter_map(|(&j, g)| {
                    let sinr = sinr_at_cap(scene, bob, &casc, g, p_j);
                    (sinr > 0.0).then(|| (d_r + detour(&self.ucj.places[j], 1), sinr >= 1.0, i, j))
                })
                .collect();
            // A few UCJ places per window: the least detour is often at the edge of the
            // UCJ's view, where the ray casts may not confirm it.
            best.sort_by(|a, b| (!a.1, a.0).partial_cmp(&(!b.1, b.0)).expect("finite detours"));
            if roomy {
                // A pass need only come within the rooms: the nearest few UCJ places again,
                // by the detour less twice the rooms.
                best.truncate(4 * PER_WINDOW);
                let willies = self.heard_within(scene, i, room_r, bob);
                for b in &mut best {
                    b.0 -= 2.0 * (room_r + self.ucj_room(scene, b.3, &willies, None));
                }
                best.sort_by(|a, b| (!a.1, a.0).partial_cmp(&(!b.1, b.0)).expect("finite detours"));
            }
            found.extend(best.into_iter().take(PER_WINDOW));
        }
        // Pairs reaching 0 dB first, each by its detour.
        found.sort_by(|a, b| (!a.1, a.0).partial_cmp(&(!b.1, b.0)).expect("finite detours"));
        let mut out: Vec<Pair> = Vec::new();
        for (_, _, i, j) in found.into_iter().take(TRIED * count) {
            if out.len() >= count {
                break;
            }
            if out.iter().any(|p| p.places.0 == i) {
                continue;
            }
            let (q_r, q_j) = (self.uirs.position(i), self.ucj.position(j));
            let sinr = pair_sinr(scene, solver, bob, &q_r, &q_j, p_j);
            if sinr > 0.0 {
                out.push(self.pair(bob, (i, j), sinr));
            }
        }
        out
    }

    /// Bob `bob`'s pair at grid places (i, j) with its confirmed SINR.
    pub fn pair(&self, bob: usize, (i, j): (usize, usize), sinr: f64) -> Pair {
        Pair { ue: bob, q_r: self.uirs.position(i), q_j: self.ucj.position(j), sinr, places: (i, j) }
    }

    /// How far each UAV may swing from a pair's place and the pair still serve (at most
    /// [`ROOM_MAX_M`]): the UIRS within Bob's windows, the UCJ where it jams every Willie that
    /// may hear the UIRS anywhere within the UIRS's room and, where its place hides from Bob
    /// ([`Windows::hides`]), stays hidden: the pair's SINR is then Bob's unjammed one, and a
    /// pass that swings into his view would serve him jammed, 10³–10⁵ times worse.
    pub fn rooms(&self, scene: &Scene, pair: &Pair) -> [f64; 2] {
        let (i, j) = pair.places;
        let room = self.uirs_room(scene, pair.ue, i);
        let hide = self.hides(j, pair.ue).then_some(pair.ue);
        [room, self.ucj_room(scene, j, &self.heard_within(scene, i, room, pair.ue), hide)]
    }

    /// Whether UCJ place `j` is hidden from UE `bob` wherever it moves within the margin (Bob
    /// unjammed: in a city his SINR at the covert cap is then 10⁴–10⁶ against below 1 jammed).
    pub fn hides(&self, j: usize, bob: usize) -> bool {
        self.ucj.depth(j, 1 + bob) < -self.margin_m
    }

    /// The places a tour passing Bob `bob`'s windows may turn at, each with its room: the
    /// UIRS's coarse windows (twice the step) where some coarse UCJ place
    /// ([`Windows::jamming_places`], hidden from Bob where `hide`) serves.
    pub fn passing_places(&self, scene: &Scene, bob: usize, hide: bool) -> Vec<(usize, f64)> {
        let coarse: Vec<usize> = self.of_ue[bob]
            .iter()
            .copied()
            .filter(|&i| on_lattice(&self.uirs.places[i], &scene.ap, self.step_m, 2))
            .collect();
        coarse
            .into_par_iter()
            .filter_map(|i| {
                let room = self.uirs_room(scene, bob, i);
                self.jamming_places(scene, bob, i, room, hide).next().map(|_| (i, room))
            })
            .collect()
    }

    /// The coarse UCJ places (three times the step) that serve Bob `bob` with the UIRS
    /// anywhere within `room_m` of window `i`: at least 2·D_s from it, jamming every Willie
    /// that may hear the UIRS there, Bob's SINR estimate from the depths positive, and where
    /// `hide`, hidden from Bob ([`Windows::hides`]); each with its room (which then keeps it
    /// hidden). Lazily, in the order of the places (a caller that asks whether there
    /// is one stops at the first).
    pub fn jamming_places<'a>(
        &'a self,
        scene: &'a Scene,
        bob: usize,
        i: usize,
        room_m: f64,
        hide: bool,
    ) -> impl Iterator<Item = (usize, f64)> + 'a {
        let p_j = initial_p_j(scene);
        let apart = 2.0 * scene.safety_distance_m;
        let q_r = self.uirs.position(i);
        let willies = self.heard_within(scene, i, room_m, bob);
        let casc = self.cascaded_gains(scene, i);
        (0..self.ucj.places.len()).filter_map(move |j| {
            let serves = on_lattice(&self.ucj.places[j], &scene.ap, self.step_m, 3)
                && (!hide || self.hides(j, bob))
                && (self.ucj.position(j) - q_r).norm() >= apart
                && willies.iter().all(|&m| self.jams(j, m))
                && sinr_at_cap(scene, bob, &casc, &self.jam_gains(scene, j), p_j) > 0.0;
            serves.then(|| (j, self.ucj_room(scene, j, &willies, hide.then_some(bob))))
        })
    }

    /// How far the UIRS may move from window `i` of Bob `bob` and still see the AP and Bob by
    /// the margin, inside the zone: the depths are lower bounds on the distance to a shadow
    /// (so that a move shrinks them by at most its length), less the margin.
    fn uirs_room(&self, scene: &Scene, bob: usize, i: usize) -> f64 {
        let depth = self.uirs.depth(i, 0).min(self.uirs.depth(i, 1 + bob));
        let edge = scene.zone_radius_m - scene.horizontal_distance_from_ap(&self.uirs.position(i));
        (depth - self.margin_m).min(edge).clamp(0.0, ROOM_MAX_M)
    }

    /// The Willies (listeners other than `bob`) that may hear the UIRS somewhere within `radius_m`
    /// of place `i`: those whose path and the AP's are not both hidden from it by more than
    /// the margin and the radius.
    fn heard_within(&self, scene: &Scene, i: usize, radius_m: f64, bob: usize) -> Vec<usize> {
        let hidden = -self.margin_m - radius_m;
        scene.willies(bob).filter(|&m| self.uirs.depth(i, 0) > hidden && self.uirs.depth(i, 1 + m) > hidden).collect()
    }

    /// How far the UCJ may move from place `j` and still jam every one of `willies` by the
    /// margin, inside the zone, and stay hidden from `hidden_from` by the margin.
    fn ucj_room(&self, scene: &Scene, j: usize, willies: &[usize], hidden_from: Option<usize>) -> f64 {
        let edge = scene.zone_radius_m - scene.horizontal_distance_from_ap(&self.ucj.position(j));
        let hidden = hidden_from.map_or(f64::INFINITY, |b| -self.ucj.depth(j, 1 + b) - self.margin_m);
        willies
            .iter()
            .map(|&m| self.ucj.depth(j, 1 + m) - self.margin_m)
            .fold(edge.min(hidden), f64::min)
            .clamp(0.0, ROOM_MAX_M)
    }

    /// The pair refined on the fine grids about it, one UAV at a time (twice), each move
    /// confirmed with the ray casts.
    pub fn refine(&self, scene: &Scene, solver: &SolverSettings, pair: &Pair) -> Pair {
        let (i, j) = pair.places;
        self.refine_at(scene, solver, pair.ue, i, j, initial_p_j(scene))
            .filter(|p| p.sinr >= pair.sinr)
            .unwrap_or(*pair)
    }

    /// The best pair on the fine grids within three steps of places (i, j), one UAV at a time,
    /// confirmed with the ray casts; None where the confirmed SINR is 0.
    fn refine_at(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        bob: usize,
        i: usize,
        j: usize,
        p_j: f64,
    ) -> Option<Pair> {
        let apart = 2.0 * scene.safety_distance_m;
        let near = |layer: &Layer, c: &Vector2<f64>, reach: f64| -> Vec<usize> {
            (0..layer.places.len()).filter(|&x| (layer.places[x] - c).norm() <= reach).collect()
        };
        let reach = 3.0 * self.step_m;
        let (mut i, mut j) = (i, j);
        let mut best = pair_sinr(scene, solver, bob, &self.uirs.position(i), &self.ucj.position(j), p_j);
        for _ in 0..2 {
            let windows: Vec<usize> = near(&self.uirs, &self.uirs.places[i], reach)
                .into_iter()
                .filter(|x| self.of_ue[bob].binary_search(x).is_ok())
                .collect();
            for x in windows {
                let q_r = self.uirs.position(x);
                if (q_r - self.ucj.position(j)).norm() < apart || !self.covers(scene, x, j, bob) {
                    continue;
                }
                let s = pair_sinr(scene, solver, bob, &q_r, &self.ucj.position(j), p_j);
                if s > best {
                    (i, best) = (x, s);
                }
            }
            for y in near(&self.ucj, &self.ucj.places[j], reach) {
                let q_j = self.ucj.position(y);
                if (self.uirs.position(i) - q_j).norm() < apart || !self.covers(scene, i, y, bob) {
                    continue;
                }
                let s = pair_sinr(scene, solver, bob, &self.uirs.position(i), &q_j, p_j);
                if s > best {
                    (j, best) = (y, s);
                }
            }
        }
        (best > 0.0).then(|| self.pair(bob, (i, j), best))
    }

    /// |h̃_arm|² toward every listener from UIRS place `i`, at their worst over the margin (the
    /// distances shortened by it), 0 where the depths hide the path by more than the margin.
    fn cascaded_gains(&self, scene: &Scene, i: usize) -> Vec<f64> {
        let prop = &scene.radio.propagation;
        let q = self.uirs.position(i);
        let r = self.margin_m;
        let d_a = ((q - scene.ap).norm() - r).max(1e-3);
        scene
            .listeners()
            .enumerate()
            .map(
                |(m, q_m)| {
                    if self.heard(i, m) {
                        prop.cascaded_gain(d_a, ((q - q_m).norm() - r).max(1e-3))
                    } else {
                        0.0
                    }
                },
            )
            .collect()
    }

    /// g_jm toward every listener from UCJ place `j` at its worst over the margin (0 where a move
    /// within it could block the path).
    fn jam_gains(&self, scene: &Scene, j: usize) -> Vec<f64> {
        let prop = &scene.radio.propagation;
        let q = self.ucj.position(j);
        scene
            .listeners()
            .enumerate()
            .map(|(m, q_m)| if self.jams(j, m) { prop.direct_gain((q - q_m).norm() + self.margin_m) } else { 0.0 })
            .collect()
    }
}

/// Whether `p` lies on the lattice of `stride` steps about the AP (a coarser grid).
fn on_lattice(p: &Vector2<f64>, ap: &Vector3<f64>, step_m: f64, stride: i64) -> bool {
    let on = |x: f64| ((x / step_m).round() as i64).rem_euclid(stride) == 0;
    on(p.x - ap.x) && on(p.y - ap.y)
}

/// IFTR's per-slot peak jamming power (erratum E2), the typical p̂_j a start flies with.
pub fn initial_p_j(scene: &Scene) -> f64 {
    (scene.power.p_total_w / (2.0 * scene.slots as f64)).min(scene.power.p_j_max_w)
}

/// Bob's SINR at the covert cap from the cascaded and jamming gains toward every UE (the
/// L² bound, Bob's jamming at p̂_j/2).
pub fn sinr_at_cap(scene: &Scene, bob: usize, cascaded: &[f64], jam: &[f64], p_j: f64) -> f64 {
    sinr_under(scene, bob, links::covert_cap(scene, bob, cascaded, jam), cascaded, jam, p_j)
}

/// [`sinr_at_cap`] with Bob's covert cap given ([`links::Caps`] gives every Bob's at once).
pub fn sinr_under(scene: &Scene, bob: usize, cap: f64, cascaded: &[f64], jam: &[f64], p_j: f64) -> f64 {
    let p_a = (cap * p_j).min(scene.power.p_a_max_w);
    p_a * scene.irs.aligned_gain() * cascaded[bob] / (0.5 * p_j * jam[bob] + scene.radio.noise_w)
}

/// Bob's SINR at the covert cap with the UAVs hovering at (q_r, q_j), the IRS aligned to him,
/// judged as the planner judges a slot (line of sight by ray casts, the margin's worst case).
pub fn pair_sinr(
    scene: &Scene,
    solver: &SolverSettings,
    bob: usize,
    q_r: &Vector3<f64>,
    q_j: &Vector3<f64>,
    p_j: f64,
) -> f64 {
    let g = SlotGains::aligned(scene, q_r, q_j, bob, Judging::planned(scene, solver));
    if g.cascaded[bob] <= 0.0 {
        return 0.0;
    }
    let p_a = (g.covert_cap(scene, bob) * p_j).min(scene.power.p_a_max_w);
    let link = g.bob(scene, bob, p_a, p_j);
    link.signal_w / (0.5 * link.jam_peak_w + link.noise_w)
}
