//! The covert cap as every block takes it: p_a at the cap less the covert slack, and the gains a
//! scheduling block judges a UE by.

use crate::settings::SolverSettings;
use crate::links::{Judging, SlotGains};
use crate::plan::Slot;
use crate::scene::Scene;

/// p_a at the covert cap `cap`·p̂_j, less the scene's covert slack.
pub fn capped_p_a(solver: &SolverSettings, cap: f64, p_j_hat: f64) -> f64 {
    cap * p_j_hat * (1.0 - solver.covert_slack)
}

/// The gains a scheduling block judges UE `ue` by in slot `s`: the slot's own phases for
/// its Bob (those of the beam block, where it ran), the phases aligned to any other UE (as
/// they will be if it is scheduled).
pub fn gains_toward(scene: &Scene, solver: &SolverSettings, s: &Slot, ue: usize) -> SlotGains {
    if ue == s.ue {
        SlotGains::with_phases(scene, &s.q_r(), &s.q_j(), &s.irs_phases, Judging::planned(scene, solver))
    } else {
        SlotGains::aligned(scene, &s.q_r(), &s.q_j(), ue, Judging::planned(scene, solver))
    }
}

/// Budgets below this (W) are written to clarabel divided by themselves: a row of 10⁻⁹ W sits
/// under its absolute tolerance. Above it the row stays as it always was (plans bit for bit).
pub const BUDGET_SCALE_BELOW_W: f64 = 1e-3;

/// The power budget Σ(p_a + p̂_j) ≤ p_tot as a row, `spend` in W.
pub fn budget_row(prog: &mut crate::conic::Program, scene: &Scene, spend: crate::conic::Affine) {
    let p_tot = scene.power.p_total_w;
    if p_tot < BUDGET_SCALE_BELOW_W {
        prog.le(spend * (1.0 / p_tot), 1.0);
    } else {
        prog.le(spend, p_tot);
    }
}

/// What a block that failed on its first program adds for the user where the budget is the
/// likely cause: below [`BUDGET_SCALE_BELOW_W`] the per-slot powers leave Bob's SINR so small
/// that the paper-form programs, whose rates are not log-scaled, sit under clarabel's
/// tolerances (the default one-solve power block is scaled for it).
pub fn budget_hint(scene: &Scene) -> String {
    let p_tot = scene.power.p_total_w;
    if p_tot < BUDGET_SCALE_BELOW_W {
        format!(
            "; power.p_total_w = {} W is {:.1e} W per slot, too small a scale for this program: use solver.power_form = \"exact\" and schedule_power = \"separate\" (the defaults), which solve it, or a larger budget",
            crate::scene::readable(p_tot),
            p_tot / scene.slots as f64
        )
    } else {
        String::new()
    }
}
