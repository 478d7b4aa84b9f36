//! Window tours: in a city, both UAVs fly from one UE's serving pair of places to the next
//! ([`crate::windows`]), around the buildings that reach their altitude, and dwell at each
//! pair for a share of the mission ∝ 1/R_k (so that the UEs' efficiencies come out even);
//! every slot then serves whichever UE the UAVs reach there ([`super::tours`] chooses).
//! Where the mission leaves no time to dwell, the UAVs pass the pairs without stopping, each
//! turned within the pair's rooms ([`crate::windows::Windows::rooms`]) and moved to the pair
//! that makes the tour quickest among those its neighbours reach with the least detour
//! ([`crate::windows::Windows::pairs_between`]). Beyond those, passing tours are searched
//! for over the windows themselves ([`quickest_pass`]): for a mission that the tours through
//! a UE's pairs do not fit once their turns are counted; once through every window, once
//! through those where the UCJ hides from Bob (he is then unjammed).
//!
//! The order of the pairs is the one with the shortest flying time (exact for up to
//! [`EXACT_ORDER_UES`] UEs, nearest neighbour and 2-opt beyond); the starts differ in the
//! pairs chosen (the nearest by insertion, the best, then the best elsewhere) and the
//! direction of the order.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;

use super::routes::{self, Obstacles};
use super::tours::Tour;
use crate::scene::{Craft, Scene};
use crate::settings::SolverSettings;
use crate::windows::{initial_p_j, pair_sinr, Pair, Windows};

/// Most UEs whose order is found exactly (Held–Karp, 2^K·K² steps).
pub const EXACT_ORDER_UES: usize = 9;

/// Most UEs a window tour is made for: the local search rates every UE at every candidate and
/// orders the stops at each of its steps, which grows as K³ and beyond; past this the city
/// plans from the circles and the classic tours alone.
pub const MAX_WINDOW_UES: usize = 24;

/// Candidate serving pairs per UE (fewer with many UEs, so that the legs between every two
/// stay few), and how far apart two candidates' places are at least, m.
const CANDIDATES_PER_UE: usize = 12;
const CANDIDATE_STOPS: usize = 120;
const PAIR_SPREAD_M: f64 = 20.0;

/// The legs' cruise speed, the speed a dwelling tour passes a pair at, and the
/// acceleration, as fractions of the limits: the tracking program cuts the routes' corners
/// with what is left.
const CRUISE_SPEED: f64 = 0.97;
const PASS_SPEED: f64 = 0.7;
const CRUISE_ACCEL: f64 = 0.9;

/// How much more the tracking weighs the slots at a pair than those between.
const STOP_WEIGHT: f64 = 5.0;

/// How much more the tracking weighs the slots about the instant a pair is passed (no dwell
/// there: a track that cuts the turn misses the window, one that lags elsewhere costs little).
const PASS_WEIGHT: f64 = 25.0;

/// The least fraction of its law's time a tour's legs may be flown in.
const COMPRESSION_MIN: f64 = 0.6;

/// Weight of the propulsion against the tracking distance: small, so that a UAV stays in
/// its window rather than circle about it to save power.
const ENERGY_WEIGHT: f64 = 0.05;

/// Up to `count` window tours of `scene`, and beyond them the quickest passing tours
/// ([`quickest_pass`], through every window and through those where the UCJ hides from Bob)
/// and their reverses (none where some UE has no serving pair, which the
/// diagnosis of a plan worth 0 names, or with more than [`MAX_WINDOW_UES`] UEs).
///
/// Each UE's candidate pairs are scored on the windows' grids, and every UE is rated at
/// every candidate (a pair found for one UE may serve others: one stop, time-shared). The
/// stops flown and the UEs each serves are chosen by local search for the largest worst-UE
/// share of the mission: with each UE dwelt at ∝ 1/R_k, every UE gets (T − flying
/// time)/Σ_k(1/R_k) per unit of its rate, so a pair that serves less but saves flying can
/// win. A second search, from each UE's second candidate, gives the later starts their stops
/// where it ends elsewhere. Before both come the stops found by insertion ([`inserted`]),
/// which a mission short against the zone needs: the searches' pairs serve best, and can lie
/// farther apart than the mission can fly.
pub fn tours(scene: &Scene, solver: &SolverSettings, count: usize) -> Vec<Tour> {
    let k = scene.ues.len();
    if k > MAX_WINDOW_UES {
        return Vec::new();
    }
    let windows = Windows::of(scene, solver);
    let per_ue = (CANDIDATE_STOPS / k).clamp(1, CANDIDATES_PER_UE);
    // Hubs that keep tours short: both UAVs' starts, and the AP with the UCJ's start.
    let hubs = [[scene.uirs.start.xy(), scene.ucj.start.xy()], [scene.ap.xy(), scene.ucj.start.xy()]];
    let candidates: Vec<Vec<Pair>> =
        (0..k).into_par_iter().map(|b| windows.pairs(scene, solver, b, per_ue, PAIR_SPREAD_M, &hubs)).collect();
    if candidates.iter().any(|p| p.is_empty()) {
        return Vec::new();
    }
    let pool: Vec<Pair> = candidates.iter().flatten().copied().collect();
    let p_j = initial_p_j(scene);
    // sinr[x][b]: UE b served at pool pair x, the IRS aligned to b.
    let sinr: Vec<Vec<f64>> = pool
        .par_iter()
        .map(|p| {
            (0..k).map(|b| if b == p.ue { p.sinr } else { pair_sinr(scene, solver, b, &p.q_r, &p.q_j, p_j) }).collect()
        })
        .collect();
    let obstacles = [Obstacles::of(scene, Craft::Uirs), Obstacles::of(scene, Craft::Ucj)];
    let legs = Legs::between(scene, &obstacles, &pool);
    let available = scene.slot_time(scene.slots - 1);
    // What an assignment is worth: the worst UE's share where its legs leave time to dwell;
    // where they do not, only the flying time counts (shorter is better, whatever the
    // rates: dividing a negative spare by Σ 1/R_k would favour the worthless pairs).
    let share = |assign: &[usize]| -> Worth {
        let (_, flying) = legs.order(&distinct(assign));
        let spare = available - flying;
        if spare <= 0.0 {
            return Worth { fits: false, value: spare };
        }
        let inverse: f64 = assign.iter().enumerate().map(|(b, &x)| 1.0 / rate(sinr[x][b])).sum();
        Worth { fits: true, value: spare / inverse }
    };
    let first_of: Vec<usize> = candidates.iter().scan(0, |at, c| Some(std::mem::replace(at, *at + c.len()))).collect();
    let mut assignments: Vec<Vec<usize>> = Vec::new();
    for first in 0..2 {
        let mut assign: Vec<usize> = (0..k).map(|b| first_of[b] + first.min(candidates[b].len() - 1)).collect();
        let mut value = share(&assign);
        for _ in 0..10 {
            let mut improved = false;
            for b in 0..k {
                for x in (0..pool.len()).filter(|&x| sinr[x][b] > 0.0) {
                    let old = assign[b];
                    assign[b] = x;
                    let v = share(&assign);
                    if v.beats(&value) {
                        value = v;
                        improved = true;
                    } else {
                        assign[b] = old;
                    }
                }
            }
            if !improved {
                break;
            }
        }
        // Kept where the legs fit the mission when flown fast enough (the tour says how fast).
        let (_, flying) = legs.order(&distinct(&assign));
        if flying * COMPRESSION_MIN <= available - k as f64 * scene.slot_s && !assignments.contains(&assign) {
            assignments.push(assign);
        }
    }
    // The stops of each assignment, a stop that serves one UE refined on the fine grid for
    // it; first of all, the stops found by insertion.
    #[allow(clippy::type_complexity)]
    let mut sets: Vec<(&str, Vec<Pair>, Vec<Vec<(usize, f64)>>)> = assignments
        .iter()
        .enumerate()
        .map(|(n, assign)| {
            let stops = distinct(assign);
            let served: Vec<Vec<(usize, f64)>> =
                stops.iter().map(|&x| (0..k).filter(|&b| assign[b] == x).map(|b| (b, sinr[x][b])).collect()).collect();
            let chosen: Vec<Pair> = stops
                .iter()
                .zip(&served)
                .map(|(&x, ues)| match ues.as_slice() {
                    [(b, _)] if *b == pool[x].ue => windows.refine(scene, solver, &pool[x]),
                    _ => pool[x],
                })
                .collect();
            let served = chosen
                .iter()
                .zip(served)
                .map(|(p, ues)| if ues.len() == 1 { vec![(ues[0].0, p.sinr)] } else { ues })
                .collect();
            (if n > 0 { ", other windows" } else { "" }, chosen, served)
        })
        .collect();
    if let Some(chosen) = inserted(scene, solver, &windows) {
        let served = chosen.iter().map(|p| vec![(p.ue, p.sinr)]).collect();
        sets.insert(0, (", nearest windows", chosen, served));
    }
    let mut out = Vec::new();
    'sets: for (label, chosen, served) in sets {
        let all: Vec<usize> = (0..chosen.len()).collect();
        let legs = Legs::between(scene, &obstacles, &chosen);
        let (order, _) = legs.order(&all);
        // Where the legs leave no time to dwell, the dwelling tour is flown compressed, and a
        // second flies through the pairs without stopping: then each stop that serves one
        // UE moves to the pair of that UE its neighbours reach with the least detour, while
        // the tour gets quicker.
        let fits = available - legs.flying(&order, Through::Dwell) >= k as f64 * scene.slot_s;
        let mut variants = vec![(Through::Dwell, "", chosen.clone(), served.clone(), legs.clone(), order.clone())];
        if !fits {
            // Dwelling at the UAVs' full limits, where that leaves every UE a slot.
            let flat = legs.clone().flat_out(scene);
            let (flat_order, _) = flat.order(&all);
            if available - flat.flying(&flat_order, Through::Dwell) >= k as f64 * scene.slot_s {
                variants.push((Through::Dwell, ", at the limits", chosen.clone(), served.clone(), flat, flat_order));
            }
            let (mut chosen, mut served, mut order) = (chosen, served, order);
            let mut legs = legs.flat_out(scene).with_rooms(scene, &windows, &chosen, &served);
            let mut flying = legs.flying(&order, Through::Pass);
            for _ in 0..3 {
                let mut quicker = false;
                for at in 0..order.len() {
                    let x = order[at];
                    let [(b, _)] = served[x][..] else { continue };
                    let near = |p: Option<&usize>| -> [Vector2<f64>; 2] {
                        let pair = p.map(|&y| chosen[y]);
                        [Craft::Uirs, Craft::Ucj].map(|c| pair.map_or(scene.uav(c).start.xy(), |q| q.position(c).xy()))
                    };
                    let (from, to) = (near(at.checked_sub(1).and_then(|a| order.get(a))), near(order.get(at + 1)));
                    // The few that pass best by distance, judged by the time with the turns.
                    let trials = windows
                        .pairs_between(scene, solver, b, from, to, true, PASS_CANDIDATES)
                        .into_par_iter()
                        .map(|pair| {
                            let mut trial = chosen.clone();
                            trial[x] = pair;
                            let trial_legs = Legs::between(scene, &obstacles, &trial)
                                .flat_out(scene)
                                .with_rooms(scene, &windows, &trial, &served);
                            let (trial_order, _) = trial_legs.order(&all);
                            let trial_flying = trial_legs.flying(&trial_order, Through::Pass);
                            (pair, trial, trial_legs, trial_order, trial_flying)
                        })
                        .collect::<Vec<_>>();
                    let Some((pair, trial, trial_legs, trial_order, trial_flying)) =
                        trials.into_iter().min_by(|a, b| a.4.total_cmp(&b.4))
                    else {
                        continue;
                    };
                    if trial_flying < flying - 1e-6 {
                        (chosen, legs, order, flying) = (trial, trial_legs, trial_order, trial_flying);
                        served[x] = vec![(b, pair.sinr)];
                        quicker = true;
                    }
                }
                if !quicker {
                    break;
                }
            }
            variants.push((Through::Pass, ", passing", chosen, served, legs, order));
        }
        for (through, how, chosen, served, legs, order) in variants {
            let mut reversed = order.clone();
            reversed.reverse();
            for (dir, o) in [("", order), (", reversed", reversed)] {
                if out.len() >= count {
                    break 'sets;
                }
                let ues: Vec<String> = o
                    .iter()
                    .map(|&x| served[x].iter().map(|(b, _)| b.to_string()).collect::<Vec<_>>().join("+"))
                    .collect();
                let name = format!("window tour {}{label}{how}{dir}", ues.join("-"));
                if let Some(t) = legs.tour(scene, &chosen, &served, &o, &name, through) {
                    out.push(t);
                }
            }
        }
    }
    // Beyond `count`, the quickest passing tour through the windows and its reverse; then
    // the quickest through the windows where the UCJ hides from each Bob.
    for (hide, how) in [(false, ""), (true, ", unjammed")] {
        let Some(chosen) = quickest_pass(scene, solver, &windows, &obstacles, hide) else { continue };
        let served: Vec<Vec<(usize, f64)>> = chosen.iter().map(|p| vec![(p.ue, p.sinr)]).collect();
        // At the cruise law where it fits the mission (the tracking program has room to
        // follow), at the UAVs' limits where not.
        let order: Vec<usize> = (0..chosen.len()).collect();
        let cruise = Legs::between(scene, &obstacles, &chosen).with_rooms(scene, &windows, &chosen, &served);
        let fits = cruise.flying(&order, Through::Pass) <= available;
        let legs = if fits { cruise } else { cruise.flat_out(scene) };
        let mut reversed = order.clone();
        reversed.reverse();
        for (dir, o) in [("", order), (", reversed", reversed)] {
            let ues: Vec<String> = o.iter().map(|&x| chosen[x].ue.to_string()).collect();
            if let Some(t) = legs.tour(
                scene,
                &chosen,
                &served,
                &o,
                &format!("window tour {}, quickest pass{how}{dir}", ues.join("-")),
                Through::Pass,
            ) {
                out.push(t);
            }
        }
    }
    out
}

/// The stops of a tour by cheapest insertion, for missions short against the zone: the UE
/// whose windows lie farthest from the starts first, at its pair nearest to them; then each
/// other UE, farthest first, at the pair that some leg of the tour reaches with the least
/// detour (straight-line distances of both UAVs), inserted there. None where some UE has no
/// confirmed pair.
fn inserted(scene: &Scene, solver: &SolverSettings, windows: &Windows) -> Option<Vec<Pair>> {
    let starts = [scene.uirs.start.xy(), scene.ucj.start.xy()];
    let nearest: Vec<Option<Pair>> = (0..scene.ues.len())
        .into_par_iter()
        .map(|b| windows.pair_between(scene, solver, b, starts, starts, false))
        .collect();
    let nearest: Vec<Pair> = nearest.into_iter().collect::<Option<_>>()?;
    let away = |p: &Pair| (p.q_r.xy() - starts[0]).norm() + (p.q_j.xy() - starts[1]).norm();
    let mut by_distance: Vec<usize> = (0..nearest.len()).collect();
    by_distance.sort_by(|&a, &b| away(&nearest[b]).total_cmp(&away(&nearest[a])));
    let mut stops = vec![nearest[by_distance[0]]];
    let xy = |p: &Pair| [p.q_r.xy(), p.q_j.xy()];
    for &b in &by_distance[1..] {
        let points: Vec<[Vector2<f64>; 2]> =
            std::iter::once(starts).chain(stops.iter().map(xy)).chain([starts]).collect();
        let best = (0..points.len() - 1)
            .into_par_iter()
            .filter_map(|i| {
                let (from, to) = (points[i], points[i + 1]);
                let p = windows.pair_between(scene, solver, b, from, to, false)?;
                let detour: f64 = (0..2)
                    .map(|c| (xy(&p)[c] - from[c]).norm() + (xy(&p)[c] - to[c]).norm() - (to[c] - from[c]).norm())
                    .sum();
                Some((detour, i, p))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        stops.insert(best.1, best.2);
    }
    Some(stops)
}

/// Most UEs whose every order a passing tour's search tries (K!/2 orders; beyond, the
/// order of the stops found by insertion).
const PASS_ORDER_UES: usize = 5;

/// Most places per UE and UAV that a passing tour's search tries at each step.
const PASS_PLACES: usize = 160;

/// The passing tour found by search over the windows themselves, its pairs in the order
/// flown: for each order of the UEs, the UIRS's window places ([`Windows::passing_places`]) by
/// coordinate descent on its least time through them at the UAVs' limits, each turned
/// within its room; then, for the best few orders, the UCJ's places
/// ([`Windows::jamming_places`]) the same way on the legs' time (the slower UAV's), each pair
/// confirmed with the ray casts. The time counts what the tours that dwell ignore: a stop at
/// the end of a spur must be all but stopped at, one passed on a straight line costs
/// nothing. With `hide`, each UE whose windows have a UCJ place hidden from him
/// ([`Windows::hides`]) is passed only where one serves. None where some UE has no place or
/// no confirmed pair, or with `hide` where no UE has a hidden place.
fn quickest_pass(
    scene: &Scene,
    solver: &SolverSettings,
    windows: &Windows,
    obstacles: &[Obstacles; 2],
    hide: bool,
) -> Option<Vec<Pair>> {
    let k = scene.ues.len();
    // Every n-th place where a UE has more than PASS_PLACES.
    let thin = |v: Vec<(usize, f64)>| -> Vec<(usize, f64)> {
        let every = v.len().div_ceil(PASS_PLACES).max(1);
        v.into_iter().step_by(every).collect()
    };
    // Where `hide`, each UE whose windows have a UCJ place hidden from him is passed there
    // only; the others as without.
    let hidden: Vec<Vec<(usize, f64)>> =
        (0..k).map(|b| if hide { thin(windows.passing_places(scene, b, true)) } else { Vec::new() }).collect();
    let hides: Vec<bool> = hidden.iter().map(|h| !h.is_empty()).collect();
    if hide && !hides.contains(&true) {
        return None;
    }
    let places: Vec<Vec<(usize, f64)>> = hidden
        .into_iter()
        .enumerate()
        .map(|(b, h)| if h.is_empty() { thin(windows.passing_places(scene, b, false)) } else { h })
        .collect();
    if places.iter().any(Vec::is_empty) {
        return None;
    }
    let law = routes::Law {
        v_in: 0.0,
        v_out: 0.0,
        v_max: scene.uirs.plan_v_max_mps().min(scene.ucj.plan_v_max_mps()),
        accel: scene.uirs.plan_a_max_mps2().min(scene.ucj.plan_a_max_mps2()),
    };
    let orders: Vec<Vec<usize>> = if k <= PASS_ORDER_UES {
        permutations(k).into_iter().filter(|o| o[0] <= o[k - 1]).collect()
    } else {
        vec![inserted(scene, solver, windows)?.iter().map(|p| p.ue).collect()]
    };
    let uirs_xy = |i: usize| windows.uirs.places[i];
    // The UIRS alone, per order: its time, the order, its places (indices into `places`) and
    // per-leg times.
    #[allow(clippy::type_complexity)]
    let mut uirs: Vec<(f64, Vec<usize>, Vec<usize>, Vec<f64>)> = orders
        .into_par_iter()
        .filter_map(|order| {
            let cands: Vec<Vec<(Vector2<f64>, f64)>> = order
                .iter()
                .map(|&b| places[b].iter().map(|&(i, r)| (uirs_xy(i), r.max(PASS_DEVIATION_M))).collect())
                .collect();
            let (pick, legs) = descend(&obstacles[0], law, scene.uirs.start.xy(), &cands, |legs| legs.iter().sum())?;
            Some((legs.iter().sum(), order, pick, legs))
        })
        .collect::<Vec<_>>();
    uirs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let p_j = initial_p_j(scene);
    uirs.into_iter()
        .take(3)
        .collect::<Vec<_>>()
        .into_par_iter()
        .filter_map(|(_, order, pick, uirs_legs)| {
            let at: Vec<(usize, usize, f64)> =
                order.iter().zip(&pick).map(|(&b, &c)| (b, places[b][c].0, places[b][c].1)).collect();
            let mut jam: Vec<Vec<(usize, f64)>> =
                at.iter().map(|&(b, i, r)| thin(windows.jamming_places(scene, b, i, r, hides[b]).collect())).collect();
            // Descend, confirm each pair, drop a UCJ place the ray casts refuse, again.
            for _ in 0..8 {
                if jam.iter().any(Vec::is_empty) {
                    return None;
                }
                let cands: Vec<Vec<(Vector2<f64>, f64)>> = jam
                    .iter()
                    .map(|c| c.iter().map(|&(j, r)| (windows.ucj.places[j], r.max(PASS_DEVIATION_M))).collect())
                    .collect();
                let slower = |legs: &[f64]| legs.iter().zip(&uirs_legs).map(|(a, b)| a.max(*b)).sum();
                let (jpick, legs) = descend(&obstacles[1], law, scene.ucj.start.xy(), &cands, slower)?;
                let mut refused = false;
                let mut pairs = Vec::with_capacity(k);
                for (s, &(b, i, _)) in at.iter().enumerate() {
                    let j = jam[s][jpick[s]].0;
                    let (q_r, q_j) = (windows.uirs.position(i), windows.ucj.position(j));
                    let sinr = pair_sinr(scene, solver, b, &q_r, &q_j, p_j);
                    if sinr > 0.0 {
                        pairs.push(windows.pair(b, (i, j), sinr));
                    } else {
                        jam[s].remove(jpick[s]);
                        refused = true;
                    }
                }
                if !refused {
                    return Some((slower(&legs), pairs));
                }
            }
            None
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, pairs)| pairs)
}

/// Coordinate descent on the places of a tour from `start` through one place of each
/// `cands[s]` in turn and back, at full speed at the ends (the flight pins the start's
/// position, not its velocity), each place turned within its room at
/// `law`'s limits: from the nearest place to the previous, each stop moved to its best place
/// while the cost of the legs' least times falls. The picks and the legs' times; None where
/// some leg has no route.
fn descend(
    obstacles: &Obstacles,
    law: routes::Law,
    start: Vector2<f64>,
    cands: &[Vec<(Vector2<f64>, f64)>],
    cost: impl Fn(&[f64]) -> f64,
) -> Option<(Vec<usize>, Vec<f64>)> {
    // Each leg's route once per pair of places (among many tall buildings a route is a
    // shortest-path search, and the descent tries each place against the same neighbours).
    #[allow(clippy::type_complexity)]
    let known: RefCell<HashMap<(usize, usize, usize), Option<Rc<[Vector2<f64>]>>>> = RefCell::new(HashMap::new());
    let legs_of = |pick: &[usize]| -> Option<Vec<f64>> {
        let points: Vec<(Vector2<f64>, f64)> = std::iter::once((start, 0.0))
            .chain(pick.iter().enumerate().map(|(s, &c)| cands[s][c]))
            .chain([(start, 0.0)])
            .collect();
        let place = |p: usize| if p == 0 || p > pick.len() { usize::MAX } else { pick[p - 1] };
        let routes: Vec<Rc<[Vector2<f64>]>> = (0..points.len() - 1)
            .map(|i| {
                known
                    .borrow_mut()
                    .entry((i, place(i), place(i + 1)))
                    .or_insert_with(|| obstacles.route(&points[i].0, &points[i + 1].0).map(Rc::from))
                    .clone()
            })
            .collect::<Option<_>>()?;
        let legs: Vec<&[Vector2<f64>]> = routes.iter().map(|r| &r[..]).collect();
        let rooms: Vec<f64> = points.iter().map(|p| p.1).collect();
        Some(routes::pass_profiles(&legs, &rooms, law).iter().map(routes::Profile::least_time).collect())
    };
    let mut pick = Vec::with_capacity(cands.len());
    let mut at = start;
    for c in cands {
        let (best, _) = c.iter().enumerate().map(|(x, p)| (x, (p.0 - at).norm())).fold((0, f64::INFINITY), |a, x| {
            if x.1 < a.1 {
                x
            } else {
                a
            }
        });
        pick.push(best);
        at = c[best].0;
    }
    let mut legs = legs_of(&pick)?;
    let mut value = cost(&legs);
    for _ in 0..6 {
        let mut improved = false;
        for s in 0..cands.len() {
            for x in 0..cands[s].len() {
                let old = pick[s];
                pick[s] = x;
                match legs_of(&pick) {
                    Some(l) if cost(&l) < value - 1e-9 => {
                        value = cost(&l);
                        legs = l;
                        improved = true;
                    }
                    _ => pick[s] = old,
                }
            }
        }
        if !improved {
            break;
        }
    }
    Some((pick, legs))
}

/// Every order of 0..k.
fn permutations(k: usize) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    for _ in 0..k {
        out = out
            .iter()
            .flat_map(|o: &Vec<usize>| (0..k).filter(|x| !o.contains(x)).map(|x| [o.as_slice(), &[x]].concat()))
            .collect();
    }
    out
}

/// An assignment's worth in the local search: one whose legs fit the mission beats one whose
/// legs do not; among those that fit, the larger worst-UE share wins, among the others the
/// shorter flight.
#[derive(Debug, Clone, Copy)]
struct Worth {
    fits: bool,
    /// The worst UE's share where it fits, the (negative) spare time where not.
    value: f64,
}

impl Worth {
    fn beats(&self, other: &Worth) -> bool {
        match (self.fits, other.fits) {
            (true, false) => true,
            (false, true) => false,
            _ => self.value > other.value + 1e-9 * other.value.abs(),
        }
    }
}

/// The distinct pool pairs of an assignment, in first-use order.
fn distinct(assign: &[usize]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for &x in assign {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// Bob's rate at an SINR, in nats per second per hertz (what the dwell shares weigh).
fn rate(sinr: f64) -> f64 {
    sinr.ln_1p().max(1e-12)
}

/// The routes between the stops (the UAVs' starts, then the pairs), per UAV.
#[derive(Clone)]
struct Legs {
    /// routes[c][a][b]: UAV c's route from stop a to stop b (None where there is none).
    #[allow(clippy::type_complexity)]
    routes: [Vec<Vec<Option<Vec<Vector2<f64>>>>>; 2],
    /// The flying time of each leg: the slower UAV's at the cruise law (∞ without a route).
    time: Vec<Vec<f64>>,
    /// The law of a leg between two pairs (passed at the pass speed); legs from and to the
    /// starts begin and end at rest.
    law: routes::Law,
    /// Per stop (the starts first), per UAV: how far from it a turn there may swing (a
    /// pair's [`Windows::rooms`] where the tour passes it, [`PASS_DEVIATION_M`] at least).
    rooms: Vec<[f64; 2]>,
}

impl Legs {
    fn between(scene: &Scene, obstacles: &[Obstacles; 2], pairs: &[Pair]) -> Legs {
        let v_max = CRUISE_SPEED * scene.uirs.plan_v_max_mps().min(scene.ucj.plan_v_max_mps());
        let accel = CRUISE_ACCEL * scene.uirs.plan_a_max_mps2().min(scene.ucj.plan_a_max_mps2());
        let pass = PASS_SPEED * v_max / CRUISE_SPEED;
        let law = routes::Law { v_in: pass, v_out: pass, v_max, accel };
        let stops = |c: Craft| -> Vec<Vector2<f64>> {
            std::iter::once(scene.uav(c).start.xy()).chain(pairs.iter().map(|p| p.position(c).xy())).collect()
        };
        let routes = [Craft::Uirs, Craft::Ucj].map(|c| {
            let s = stops(c);
            s.par_iter()
                .map(|a| s.iter().map(|b| obstacles[c as usize].route(a, b)).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        });
        let rooms = vec![[PASS_DEVIATION_M; 2]; pairs.len() + 1];
        Legs { routes, time: Vec::new(), law, rooms }.timed_at(law)
    }

    /// The same legs, each pair that serves one UE passed within its rooms.
    fn with_rooms(self, scene: &Scene, windows: &Windows, pairs: &[Pair], served: &[Vec<(usize, f64)>]) -> Legs {
        let room = |(p, ues): (&Pair, &Vec<(usize, f64)>)| {
            if ues.len() == 1 {
                windows.rooms(scene, p).map(|r| r.max(PASS_DEVIATION_M))
            } else {
                [PASS_DEVIATION_M; 2]
            }
        };
        let rooms = std::iter::once([PASS_DEVIATION_M; 2]).chain(pairs.iter().zip(served).map(room)).collect();
        Legs { rooms, ..self }
    }

    /// The same routes flown at `law` (their least times recomputed).
    fn timed_at(self, law: routes::Law) -> Legs {
        let n = self.routes[0].len();
        let leg = |c: usize, a: usize, b: usize| {
            self.routes[c][a][b]
                .as_ref()
                .map_or(f64::INFINITY, |r| Legs::law_of(law, a, b).least_time(routes::length(r)))
        };
        let time = (0..n).map(|a| (0..n).map(|b| leg(0, a, b).max(leg(1, a, b))).collect()).collect();
        Legs { time, law, ..self }
    }

    /// The same routes at the UAVs' full limits: what is left where the cruise law does not
    /// fit the mission (the tracking program then has no room to cut corners, only the stops
    /// it must reach).
    fn flat_out(self, scene: &Scene) -> Legs {
        let v_max = scene.uirs.plan_v_max_mps().min(scene.ucj.plan_v_max_mps());
        let accel = scene.uirs.plan_a_max_mps2().min(scene.ucj.plan_a_max_mps2());
        let pass = PASS_SPEED * v_max;
        self.timed_at(routes::Law { v_in: pass, v_out: pass, v_max, accel })
    }

    /// The law of the leg from stop a to stop b: at rest at the starts (stop 0).
    fn law_of(law: routes::Law, a: usize, b: usize) -> routes::Law {
        routes::Law { v_in: if a == 0 { 0.0 } else { law.v_in }, v_out: if b == 0 { 0.0 } else { law.v_out }, ..law }
    }

    /// The flying time of the tour through the pairs in `order`.
    fn flying(&self, order: &[usize], through: Through) -> f64 {
        let stops: Vec<usize> = std::iter::once(0).chain(order.iter().map(|x| x + 1)).chain([0]).collect();
        self.timed(&stops, through).iter().map(|l| l.0).sum()
    }

    /// The legs between consecutive `stops` (indices of stops, the starts first and last),
    /// each with its least time (the slower UAV's) and each UAV's law, at rest at the starts
    /// and through the pairs as `through` says.
    fn timed(&self, stops: &[usize], through: Through) -> Vec<(f64, [routes::Profile; 2])> {
        let route =
            |c: usize, i: usize| self.routes[c][stops[i]][stops[i + 1]].as_deref().expect("a tour's legs have routes");
        let [uirs, ucj]: [Vec<routes::Profile>; 2] = [0, 1].map(|c| match through {
            Through::Dwell => (0..stops.len() - 1)
                .map(|i| {
                    let end = |i: usize| if i == 0 || i + 1 == stops.len() { 0.0 } else { self.law.v_in };
                    routes::Profile::along(route(c, i), routes::Law { v_in: end(i), v_out: end(i + 1), ..self.law })
                })
                .collect(),
            Through::Pass => {
                let legs: Vec<&[Vector2<f64>]> = (0..stops.len() - 1).map(|i| route(c, i)).collect();
                let rooms: Vec<f64> = stops.iter().map(|&s| self.rooms[s][c]).collect();
                routes::pass_profiles(&legs, &rooms, self.law)
            }
        });
        // Each leg in the slower UAV's time.
        uirs.into_iter().zip(ucj).map(|(r, j)| (r.least_time().max(j.least_time()), [r, j])).collect()
    }

    /// The quickest order of the pairs `stops` from the starts back to them, and its flying
    /// time (∞ where some leg has no route).
    fn order(&self, stops: &[usize]) -> (Vec<usize>, f64) {
        let nodes: Vec<usize> = std::iter::once(0).chain(stops.iter().map(|x| x + 1)).collect();
        let sub: Vec<Vec<f64>> = nodes.iter().map(|&a| nodes.iter().map(|&b| self.time[a][b]).collect()).collect();
        let local =
            if stops.len() <= EXACT_ORDER_UES { held_karp(&sub) } else { two_opt(&sub, nearest_neighbour(&sub)) };
        let order: Vec<usize> = local.iter().map(|&i| nodes[i]).collect();
        let flying = std::iter::once(0)
            .chain(order.iter().copied())
            .zip(order.iter().copied().chain([0]))
            .map(|(a, b)| self.time[a][b])
            .sum();
        (order.into_iter().map(|s| s - 1).collect(), flying)
    }

    /// The tour flying the pairs in `order`, pair x serving the UEs `served[x]` (with their
    /// SINRs there). Where the legs leave time, each UE is dwelt at ∝ 1/R_k ([`Through::Dwell`]);
    /// where not, every pair is passed without a stop, at the speed that keeps the turn there
    /// within the pair's rooms ([`Legs::with_rooms`]), the ends at full speed, the legs
    /// stretched to fill the mission (or flown
    /// faster than their law, down to [`COMPRESSION_MIN`] of its time: the tracking program
    /// keeps the limits and falls behind), so that the track reaches the windows rather than
    /// cut the turns at them. None where it cannot fit.
    fn tour(
        &self,
        scene: &Scene,
        pairs: &[Pair],
        served: &[Vec<(usize, f64)>],
        order: &[usize],
        name: &str,
        through: Through,
    ) -> Option<Tour> {
        let stops: Vec<usize> = std::iter::once(0).chain(order.iter().map(|x| x + 1)).chain([0]).collect();
        let available = scene.slot_time(scene.slots - 1);
        let ues: usize = served.iter().map(Vec::len).sum();
        let least_dwell = ues as f64 * scene.slot_s;
        let legs = self.timed(&stops, through);
        let flying: f64 = legs.iter().map(|l| l.0).sum();
        // Dwelling, the legs are flown in their time where it leaves each UE a slot, faster
        // where not; passing, they are stretched or squeezed to fill the mission.
        let (scale, dwell_total) = match through {
            Through::Dwell => {
                let scale = ((available - least_dwell) / flying).min(1.0);
                (scale, available - scale * flying)
            }
            Through::Pass => (available / flying, 0.0),
        };
        if !(scale >= COMPRESSION_MIN) {
            return None;
        }
        let legs: Vec<(f64, [routes::Profile; 2])> =
            legs.into_iter().map(|(d, profiles)| (d * scale, profiles)).collect();
        let inverse: f64 = served.iter().flatten().map(|&(_, s)| 1.0 / rate(s)).sum();
        // Segments of the timeline: a leg (stops a → b, each UAV on its own law) or a dwell
        // at a UE's pair.
        enum Segment {
            Leg { a: usize, b: usize, duration: f64, profiles: [routes::Profile; 2] },
            Dwell { stop: usize, ue: usize, duration: f64 },
        }
        let mut timeline = Vec::new();
        for (i, (w, (duration, profiles))) in stops.windows(2).zip(legs).enumerate() {
            timeline.push(Segment::Leg { a: w[0], b: w[1], duration, profiles });
            if let (Some(&x), true) = (order.get(i), dwell_total > 0.0) {
                for &(ue, s) in &served[x] {
                    timeline.push(Segment::Dwell { stop: x, ue, duration: dwell_total / rate(s) / inverse });
                }
            }
        }
        let n = scene.slots;
        let mut ues = Vec::with_capacity(n);
        let mut weights = Vec::with_capacity(n);
        // Each pair is reached (where the program can keep that): passing, within its rooms in
        // the slot nearest to the instant it is passed; dwelling, within PASS_DEVIATION_M in
        // the slot nearest to the middle of each dwell there (a window can be narrow, and a
        // track that rounds the stop may miss it). Per UAV.
        let mut reach = [vec![f64::INFINITY; n], vec![f64::INFINITY; n]];
        let mut start = 0.0;
        for seg in &timeline {
            match seg {
                Segment::Leg { duration, .. } => start += duration,
                Segment::Dwell { duration, .. } => {
                    let i = ((start + duration / 2.0) / scene.slot_s).round() as usize;
                    for r in reach.iter_mut().filter_map(|r| r.get_mut(i)) {
                        *r = PASS_DEVIATION_M;
                    }
                    start += duration;
                }
            }
        }
        let mut targets: [Vec<Vector3<f64>>; 2] = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for i in 0..n {
            let mut t = i as f64 * scene.slot_s;
            let mut at = timeline.len() - 1;
            for (j, seg) in timeline.iter().enumerate() {
                let d = match seg {
                    Segment::Leg { duration, .. } | Segment::Dwell { duration, .. } => *duration,
                };
                if t <= d || j == timeline.len() - 1 {
                    at = j;
                    break;
                }
                t -= d;
            }
            for c in [Craft::Uirs, Craft::Ucj] {
                let z = scene.uav(c).start.z;
                let q = match &timeline[at] {
                    Segment::Leg { a, b, duration, profiles } => {
                        let route = self.routes[c as usize][*a][*b].as_ref().expect("a timed leg has a route");
                        routes::point_at(route, profiles[c as usize].arc_at(*duration, t))
                    }
                    Segment::Dwell { stop, .. } => pairs[*stop].position(c).xy(),
                };
                targets[c as usize].push(Vector3::new(q.x, q.y, z));
            }
            // Until the flight says who is served where, each slot's UE is the one dwelt at or
            // flown toward; the slots at a pair weigh more in the tracking (they must be
            // reached: a window can be narrow).
            let near = 2.0 * scene.slot_s;
            let (ue, weight) = match &timeline[at] {
                Segment::Dwell { ue, .. } => (*ue, STOP_WEIGHT),
                Segment::Leg { a, b, duration, .. } => {
                    let at_pair = (*b > 0 && duration - t <= near) || (*a > 0 && t <= near);
                    let passed = (*b > 0 && duration - t < 0.5 * scene.slot_s) || (*a > 0 && t <= 0.5 * scene.slot_s);
                    if passed && dwell_total == 0.0 {
                        let stop = if duration - t < 0.5 * scene.slot_s { *b } else { *a };
                        for c in 0..2 {
                            reach[c][i] = self.rooms[stop][c];
                        }
                    }
                    let weight = match (at_pair, dwell_total > 0.0) {
                        (false, _) => 1.0,
                        (true, true) => STOP_WEIGHT,
                        (true, false) => PASS_WEIGHT,
                    };
                    (served[if *b > 0 { b - 1 } else { order[order.len() - 1] }][0].0, weight)
                }
            };
            ues.push(ue);
            weights.push(weight);
        }
        // The ends are the starts (the reference reaches them; the program pins them).
        for c in [Craft::Uirs, Craft::Ucj] {
            targets[c as usize][0] = scene.uav(c).start;
            targets[c as usize][n - 1] = scene.uav(c).start;
        }
        let around = targets.clone();
        let tour = Tour::new(name.to_string(), ues, targets, ENERGY_WEIGHT)
            .around(around)
            .weighted(weights)
            .open(vec![true; n]);
        Some(if reach[0].iter().any(|r| r.is_finite()) { tour.reaching(reach) } else { tour })
    }
}

/// How a tour goes through its pairs.
#[derive(Debug, Clone, Copy)]
enum Through {
    /// Arriving and leaving at the law's pass speed, with a dwell between (the tracking
    /// program rounds the stop; what the starts have flown best where the time allows).
    Dwell,
    /// Without a stop, each at the speed its turn allows.
    Pass,
}

/// Pairs tried for each stop of a passing tour at each step of its search.
const PASS_CANDIDATES: usize = 8;

/// How far from a pair a UAV passing it may swing out on its turn at least (its rooms where
/// they are larger), and how near a dwelling track must come to it, m.
const PASS_DEVIATION_M: f64 = 3.0;

/// The quickest closed tour from stop 0 through every other stop (Held–Karp), as the stops
/// in order without 0.
fn held_karp(time: &[Vec<f64>]) -> Vec<usize> {
    let k = time.len() - 1;
    let full = 1usize << k;
    // cost[set][last]: quickest path from 0 through `set` ending at stop last + 1.
    let mut cost = vec![vec![f64::INFINITY; k]; full];
    let mut from = vec![vec![usize::MAX; k]; full];
    for j in 0..k {
        cost[1 << j][j] = time[0][j + 1];
    }
    for set in 1..full {
        for last in 0..k {
            let c = cost[set][last];
            if set & (1 << last) == 0 || !c.is_finite() {
                continue;
            }
            for next in 0..k {
                if set & (1 << next) != 0 {
                    continue;
                }
                let to = set | (1 << next);
                let v = c + time[last + 1][next + 1];
                if v < cost[to][next] {
                    cost[to][next] = v;
                    from[to][next] = last;
                }
            }
        }
    }
    let (mut last, _) =
        (0..k)
            .map(|j| (j, cost[full - 1][j] + time[j + 1][0]))
            .fold((0, f64::INFINITY), |a, x| if x.1 < a.1 { x } else { a });
    let mut set = full - 1;
    let mut order = Vec::with_capacity(k);
    while last != usize::MAX {
        order.push(last + 1);
        let prev = from[set][last];
        set &= !(1 << last);
        last = prev;
    }
    order.reverse();
    order
}

fn nearest_neighbour(time: &[Vec<f64>]) -> Vec<usize> {
    let k = time.len() - 1;
    let mut left: Vec<usize> = (1..=k).collect();
    let mut at = 0;
    let mut order = Vec::with_capacity(k);
    while !left.is_empty() {
        let (i, _) = left.iter().enumerate().map(|(i, &s)| (i, time[at][s])).fold((0, f64::INFINITY), |a, x| {
            if x.1 < a.1 {
                x
            } else {
                a
            }
        });
        at = left.swap_remove(i);
        order.push(at);
    }
    order
}

/// 2-opt on a closed tour through 0: reverse any run of the order that shortens it.
fn two_opt(time: &[Vec<f64>], mut order: Vec<usize>) -> Vec<usize> {
    let cost = |o: &[usize]| -> f64 {
        std::iter::once(0).chain(o.iter().copied()).zip(o.iter().copied().chain([0])).map(|(a, b)| time[a][b]).sum()
    };
    let mut best = cost(&order);
    let mut improved = true;
    while improved {
        improved = false;
        for i in 0..order.len() {
            for j in i + 1..order.len() {
                order[i..=j].reverse();
                let c = cost(&order);
                if c + 1e-9 < best {
                    best = c;
                    improved = true;
                } else {
                    order[i..=j].reverse();
                }
            }
        }
    }
    order
}
