//! Sub-problem I, user scheduling: (P1.1), the penalty SCA on relaxed binaries.
//!
//! maximise ψ − μη  s.t.  (1/N) Σ_n A_{k,n} α_k[n] ≥ ψ ∀k,  Σ_k α_k[n] = 1 ∀n (E7),
//! 0 ≤ α ≤ 1,  Σ [(1 − 2α^lo)α + (α^lo)²] ≤ η  (eq. `39b`, the first-order upper bound of
//! Σ(α − α²)). Pairs (k, n) that would break covertness at the slot's powers (B_{k,n} < 1 − ε)
//! are fixed at 0, so every relaxed point, and the binary end, satisfies (P1_cond1).
//! μ grows each step until the relaxed α is binary; the result is rounded per slot.

use super::{beam, Block};
use crate::conic::{Affine, Program, Var};
use crate::plan::{slot_power_on, BlockKind, Slot, Termination};
use crate::planner::covert_cap::toward_every_ue;
use crate::planner::error::{BlockProblem, PlanError};
use crate::planner::penalty::{self, Flow, Penalty};
use crate::planner::sca::Outcome;
use crate::scene::Scene;
use crate::settings::SolverSettings;

/// The scheduling block.
pub struct Schedule;

impl Block for Schedule {
    fn kind(&self) -> BlockKind {
        BlockKind::Schedule
    }

    fn propose(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        slots: &[Slot],
    ) -> Result<(Vec<Slot>, Outcome), PlanError> {
        optimise(scene, solver, slots)
    }
}

/// Proposes a new schedule with powers and trajectories fixed; phases follow the new Bob.
pub fn optimise(scene: &Scene, solver: &SolverSettings, slots: &[Slot]) -> Result<(Vec<Slot>, Outcome), PlanError> {
    let n = slots.len();
    let k = scene.ues.len();
    let bandwidth = scene.radio.bandwidth_hz;
    // A_{k,n} = R^lb_k[n] / (P_r[n] + P_j[n]) with the IRS aligned to k; None where k is not covert.
    let mut a: Vec<Vec<Option<f64>>> = Vec::with_capacity(n);
    let mut a_max: f64 = 0.0;
    for (i, s) in slots.iter().enumerate() {
        let p = slot_power_on(scene, solver.objective_over, slots, i);
        let row: Vec<Option<f64>> = toward_every_ue(scene, solver, slots, i)
            .iter()
            .enumerate()
            .map(|(b, t)| {
                // With buildings the slot's own Bob stays a choice whatever his cap reads (a
                // proposal that breaks covertness is refused by the acceptance rule).
                let covert = (b == s.ue && !scene.buildings.is_empty()) || s.p_a <= t.cap * s.p_j_hat;
                covert.then(|| t.bob(scene, s.p_a, s.p_j_hat).rate_lower_bound(bandwidth) / p)
            })
            .collect();
        for x in row.iter().flatten() {
            a_max = a_max.max(*x);
        }
        a.push(row);
    }
    if !(a_max > 0.0) {
        return Ok((slots.to_vec(), Outcome::default()));
    }

    let (before, n_obj) = (scene.maee_before(), scene.objective_slots() as f64);
    let mut alpha: Vec<Vec<f64>> =
        slots.iter().map(|s| (0..k).map(|b| if b == s.ue { 1.0 } else { 0.0 }).collect()).collect();
    let mut outcome = Outcome::default();
    outcome.termination = penalty::run(
        Penalty::from_zero(solver.penalty.start, solver.penalty.growth),
        solver.penalty.max_steps + 1,
        |step, mu| {
            let mut prog = Program::new();
            let psi = prog.var();
            let eta = prog.var();
            // A leg's slots before it, as constants.
            let mut per_ue: Vec<Affine> = before.iter().map(|c| Affine::constant(c / a_max)).collect();
            let mut penalty = Affine::constant(0.0);
            let mut vars: Vec<Vec<Option<Var>>> = Vec::with_capacity(n);
            for (i, row) in a.iter().enumerate() {
                let mut one = Affine::constant(-1.0);
                let mut vrow = Vec::with_capacity(k);
                for (b, coef) in row.iter().enumerate() {
                    match coef {
                        Some(c) => {
                            let v = prog.var();
                            prog.nonneg(v.into());
                            prog.le(v, 1.0);
                            one = one + v;
                            per_ue[b] = per_ue[b].clone() + v * (c / a_max / n_obj);
                            let lo = alpha[i][b];
                            penalty = penalty + v * (1.0 - 2.0 * lo) + lo * lo;
                            vrow.push(Some(v));
                        }
                        None => vrow.push(None),
                    }
                }
                if vrow.iter().all(Option::is_none) {
                    return Err(PlanError::Block {
                        block: BlockKind::Schedule,
                        slot: Some(i),
                        problem: BlockProblem::Data("no UE is covert at this slot's powers".into()),
                    });
                }
                prog.eq(one);
                vars.push(vrow);
            }
            for b in 0..k {
                prog.le(psi, per_ue[b].clone());
            }
            prog.le(penalty, eta);
            prog.nonneg(eta.into());
            prog.maximize(psi - eta * mu);
            let sol = prog.solve(&solver.limits()).map_err(|e| PlanError::Block {
                block: BlockKind::Schedule,
                slot: None,
                problem: e.into(),
            })?;
            outcome.count(&sol.stats());
            let mut fractional = 0.0;
            for (i, vrow) in vars.iter().enumerate() {
                for (b, v) in vrow.iter().enumerate() {
                    let x = v.map_or(0.0, |v| sol.get(v).clamp(0.0, 1.0));
                    alpha[i][b] = x;
                    fractional += x - x * x;
                }
            }
            Ok(if fractional < solver.penalty.binary_tolerance && step > 0 {
                Flow::Stop(Termination::Converged)
            } else {
                Flow::Relaxed
            })
        },
    )?;

    let mut out = slots.to_vec();
    for (i, s) in out.iter_mut().enumerate() {
        let ue =
            (0..k).filter(|&b| a[i][b].is_some()).max_by(|&x, &y| alpha[i][x].total_cmp(&alpha[i][y])).unwrap_or(s.ue);
        // A slot whose Bob changes is aligned to the new one; the others keep their phases.
        if ue != s.ue {
            s.ue = ue;
            beam::align(scene, std::slice::from_mut(s));
        }
    }
    Ok((out, outcome))
}
