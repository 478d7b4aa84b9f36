//! The covert cap as every block takes it: p_a at the cap less the covert slack, and the gains a
//! scheduling block judges a UE by.

use std::borrow::Cow;

use crate::links::{Judging, SlotGains};
use crate::model::covert::BobLink;
use crate::plan::{slot_gains, Slot};
use crate::planner::drift;
use crate::planner::error::PlanError;
use crate::scene::Scene;
use crate::settings::{Covertness, SolverSettings};

/// p_a at the covert cap `cap`·p̂_j, less the scene's covert slack.
pub fn capped_p_a(solver: &SolverSettings, cap: f64, p_j_hat: f64) -> f64 {
    cap * p_j_hat * (1.0 - solver.margins.covert_slack)
}

/// Slot `n` of `slots` as the planner judges it ([`Judging::planned`]) with `phases`: over the
/// slot's mean, the worst cases from its planned path ([`slot_gains`]).
pub fn judged_gains(scene: &Scene, solver: &SolverSettings, slots: &[Slot], n: usize, phases: &[f64]) -> SlotGains {
    slot_gains(scene, slots, n, phases, Judging::planned(scene, solver))
}

/// The gains a scheduling block judges UE `ue` by in slot `n`: the slot's own phases for
/// its Bob (those of the beam block, where it ran), the phases aligned to any other UE (as
/// they will be if it is scheduled).
pub fn gains_toward(scene: &Scene, solver: &SolverSettings, slots: &[Slot], n: usize, ue: usize) -> SlotGains {
    judged_gains(scene, solver, slots, n, &phases_toward(scene, &slots[n], ue))
}

/// The phases slot `s` would have with `ue` its Bob: its own for its Bob, aligned to any other.
fn phases_toward<'s>(scene: &Scene, s: &'s Slot, ue: usize) -> Cow<'s, [f64]> {
    if ue == s.ue {
        Cow::Borrowed(&s.irs_phases)
    } else {
        Cow::Owned(scene.irs.aligned_phases(&scene.ap, &s.q_r(), &scene.ues[ue], scene.radio.propagation.wavelength_m))
    }
}

/// What a scheduling block judges a UE by as a slot's Bob: his covert cap, and the gains of
/// his link with the phases he would have ([`gains_toward`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Toward {
    pub cap: f64,
    /// |h̃_ark|², |e_kᴴΦe_a|² (times his drift factor where the objective counts the slot's
    /// mean, [`drift::factor`]) and g_jk.
    pub cascaded: f64,
    pub array: f64,
    pub jam: f64,
}

impl Toward {
    fn of(g: &SlotGains, b: usize, cap: f64) -> Toward {
        Toward { cap, cascaded: g.cascaded[b], array: g.array[b], jam: g.jam[b] }
    }

    /// His link at powers p_a, p̂_j.
    pub fn bob(&self, scene: &Scene, p_a: f64, p_j_hat: f64) -> BobLink {
        BobLink {
            signal_w: p_a * self.cascaded * self.array,
            jam_peak_w: p_j_hat * self.jam,
            noise_w: scene.radio.noise_w,
        }
    }
}

/// [`Toward`] every UE in slot `n`, as [`gains_toward`] and [`SlotGains::covert_cap`] give
/// them one UE at a time. Under the L² bound neither a Willie's gains nor the leakage depend
/// on the phases, so the slot's one set of gains gives every UE's cap
/// ([`SlotGains::bound_caps`]) and link, all but his own array gain: O(K·L) a slot, not
/// O(K²·L). With the exact leakage, each UE's own gains.
pub fn toward_every_ue(scene: &Scene, solver: &SolverSettings, slots: &[Slot], n: usize) -> Vec<Toward> {
    let k = scene.ues.len();
    let s = &slots[n];
    // Each UE's gain as the objective counts his rate over the slot ([`drift`]).
    let eta = |b: usize, phases: &[f64]| drift::factor(scene, solver, slots, n, b, phases);
    if solver.covertness == Covertness::Exact {
        return (0..k)
            .map(|b| {
                let phases = phases_toward(scene, s, b);
                let g = judged_gains(scene, solver, slots, n, &phases);
                let mut t = Toward::of(&g, b, g.covert_cap(scene, b));
                t.array *= eta(b, &phases);
                t
            })
            .collect();
    }
    let own = gains_toward(scene, solver, slots, n, s.ue);
    let caps = own.bound_caps(scene);
    let lambda = scene.radio.propagation.wavelength_m;
    let q_r = s.q_r();
    (0..k)
        .map(|b| {
            let mut t = Toward::of(&own, b, caps.of_bob(b));
            let phases = phases_toward(scene, s, b);
            if b != s.ue {
                t.array = scene.irs.array_gain(&phases, &scene.ap, &q_r, &scene.ues[b], lambda);
            }
            t.array *= eta(b, &phases);
            t
        })
        .collect()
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

/// A block's failure on its first program with [`budget_hint`], where it has one.
pub fn with_budget_hint(scene: &Scene, error: PlanError) -> PlanError {
    let hint = budget_hint(scene);
    if hint.is_empty() || !matches!(error, PlanError::Block { .. }) {
        return error;
    }
    PlanError::Hinted { error: Box::new(error), hint }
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
