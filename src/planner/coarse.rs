//! Coarse to fine (`solver.coarse_slots`): a mission planned first on a coarser slot grid,
//! its plan lifted onto the next finer grid and polished there by the same blocks, up to the
//! mission's own grid.
//!
//! A trajectory block's SCA steps grow with N by themselves (each moves the path about as far
//! whatever N), and each step's solve grows as N^1.3, so the default plan's wall grew as
//! N^1.9. On a grid of half the slots the starts' work costs a third; the lifted plan is near
//! a local optimum of the finer grid, and its polish takes one or two outer iterations of one
//! start (docs/RESULTS.md, "Speed", measures both). A coarse grid keeps the dynamics, the
//! limits and covertness exact at its own slots, whose windows are twice as long (each
//! covertness row covers the motion of twice the time); its power budget is the mission's
//! per slot.

use crate::plan::{Scheme, Slot};
use crate::scene::Scene;
use crate::settings::{BlockForm, SolverSettings};

/// The grids a plan of `scene` goes through, coarsest first and the mission's own N last:
/// N halved (rounded up) while it keeps `coarse_slots`. It applies to the schemes with
/// trajectory blocks (JTCD, TD), and not where `coarse_slots = 0`; with the paper's blocks
/// (the paper's algorithm, as its figures trace it; TD takes them only inside the loop); to a
/// leg in flight, planned from the plan in force; or among buildings (`open_field` false),
/// where a window can be a few slots long and a grid of twice the slot misses it (campus:
/// 0.25 of its plan). CD plans its schedule and powers on the starts' own tracks, and IFTR
/// is a start.
pub fn grids(scene: &Scene, solver: &SolverSettings, scheme: Scheme, open_field: bool) -> Vec<usize> {
    let mut grids = vec![scene.slots];
    let applies = solver.coarse_slots > 0
        && solver.blocks == BlockForm::Joint
        && matches!(scheme, Scheme::Jtcd | Scheme::Td)
        && scene.leg.is_none()
        && open_field;
    while let Some(&n) = grids.last().filter(|_| applies) {
        let half = n.div_ceil(2);
        if half < solver.coarse_slots.max(scene.ues.len()) {
            break;
        }
        grids.push(half);
    }
    grids.reverse();
    grids
}

/// The mission on a grid of `slots` slots of T/slots, its power budget Σ(p_a + p̂_j) scaled
/// with the slot count so that a slot's share is the mission's.
pub fn on_grid(scene: &Scene, slots: usize) -> Scene {
    if slots == scene.slots {
        return scene.clone();
    }
    let mut s = scene.clone();
    s.slots = slots;
    s.slot_s = scene.duration_s / slots as f64;
    s.power.p_total_w = scene.power.p_total_w * slots as f64 / scene.slots as f64;
    s
}

/// A coarser grid's plan on `fine`'s grid: each fine instant t_n = nδt on the coarse path (the
/// coarse slot it falls in, carried on at that slot's velocity, which is where the coarse
/// flight is), with that slot's Bob, powers and phases. Where the path turns, the velocity
/// steps at every coarse instant, by up to the coarse grid's a_max·δt: the warm start
/// ([`super::starts::warm`]) brings the tracks within every flight constraint and caps p_a
/// where covertness at the new positions needs it.
pub fn lift(coarse_slot_s: f64, coarse: &[Slot], fine: &Scene) -> Vec<Slot> {
    (0..fine.slots)
        .map(|n| {
            let t = n as f64 * fine.slot_s;
            // The coarse slot t falls in (a rounding of t/δt' just below an integer kept).
            let i = (((t / coarse_slot_s) + 1e-9).floor() as usize).min(coarse.len() - 1);
            let since = t - i as f64 * coarse_slot_s;
            let c = &coarse[i];
            let mut s = c.clone();
            for a in 0..3 {
                s.q_r[a] = c.q_r[a] + c.v_r[a] * since;
                s.q_j[a] = c.q_j[a] + c.v_j[a] * since;
            }
            s
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::plan::{Scheme, Slot};
    use crate::planner::coarse::{grids, lift, on_grid};
    use crate::scene::Scene;
    use crate::settings::{BlockForm, SolverSettings};

    fn small() -> (Scene, SolverSettings) {
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/small.toml")).unwrap()
    }

    #[test]
    fn the_grids_halve_the_mission_while_they_keep_coarse_slots() {
        let (mut scene, solver) = small();
        assert_eq!(solver.coarse_slots, SolverSettings::DEFAULT_COARSE_SLOTS);
        let solver = SolverSettings { coarse_slots: 150, ..solver };
        let grids_of = |scene: &Scene, slots: usize, solver: &SolverSettings| {
            let s = on_grid(scene, slots);
            grids(&s, solver, Scheme::Jtcd, true)
        };
        scene.duration_s = 120.0;
        assert_eq!(grids_of(&scene, 1200, &solver), vec![150, 300, 600, 1200]);
        assert_eq!(grids_of(&scene, 300, &solver), vec![150, 300]);
        assert_eq!(grids_of(&scene, 299, &solver), vec![150, 299]);
        assert_eq!(grids_of(&scene, 298, &solver), vec![298]);
        assert_eq!(grids_of(&scene, 40, &solver), vec![40]);
        let off = |s: SolverSettings| grids(&on_grid(&scene, 1200), &s, Scheme::Jtcd, true);
        assert_eq!(off(SolverSettings { coarse_slots: 0, ..solver }), vec![1200]);
        assert_eq!(off(SolverSettings { blocks: BlockForm::Paper, ..solver }), vec![1200]);
        assert_eq!(grids(&on_grid(&scene, 1200), &solver, Scheme::Iftr, true), vec![1200]);
        assert_eq!(grids(&on_grid(&scene, 1200), &solver, Scheme::Cd, true), vec![1200]);
        assert_eq!(grids(&on_grid(&scene, 1200), &solver, Scheme::Td, true), vec![150, 300, 600, 1200]);
        assert_eq!(grids(&on_grid(&scene, 1200), &solver, Scheme::Jtcd, false), vec![1200]);
    }

    #[test]
    fn a_coarser_grid_keeps_the_mission_and_each_slots_share_of_the_budget() {
        let (scene, _) = small();
        let c = on_grid(&scene, scene.slots / 2);
        assert_eq!(c.slots * 2, scene.slots);
        assert!((c.slot_s * c.slots as f64 - scene.duration_s).abs() < 1e-12);
        assert!((c.power.p_total_w / c.slots as f64 - scene.power.p_total_w / scene.slots as f64).abs() < 1e-12);
    }

    /// The lifted positions lie on the coarse flight: at each coarse instant its waypoint, in
    /// between carried on at its velocity; each fine slot keeps its coarse slot's Bob.
    #[test]
    fn the_lift_puts_every_fine_instant_on_the_coarse_path() {
        let (scene, _) = small();
        let c = on_grid(&scene, 15);
        let coarse: Vec<Slot> = (0..c.slots)
            .map(|i| Slot {
                ue: i % scene.ues.len(),
                p_a: 0.1,
                p_j_hat: 0.2,
                q_r: [i as f64, 2.0 * i as f64, 50.0],
                v_r: [1.0 / c.slot_s, 2.0 / c.slot_s, 0.0],
                q_j: [-(i as f64), 0.0, 40.0],
                v_j: [-1.0 / c.slot_s, 0.0, 0.0],
                irs_phases: vec![i as f64; 2],
            })
            .collect();
        let fine = lift(c.slot_s, &coarse, &scene);
        assert_eq!(fine.len(), scene.slots);
        for (n, s) in fine.iter().enumerate() {
            let t = n as f64 * scene.slot_s;
            let x = t / c.slot_s;
            let i = (x + 1e-9).floor() as usize;
            assert_eq!(s.ue, coarse[i].ue);
            assert_eq!(s.irs_phases, coarse[i].irs_phases);
            assert!((s.q_r[0] - x).abs() < 1e-9 && (s.q_r[1] - 2.0 * x).abs() < 1e-9, "slot {n}: {:?}", s.q_r);
            assert!((s.q_j[0] + x).abs() < 1e-9, "slot {n}: {:?}", s.q_j);
        }
    }
}
