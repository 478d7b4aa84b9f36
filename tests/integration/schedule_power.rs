//! Appendix A: Lemma xy's bilinear bounds, and the joint scheduling–power block (P̃3.1) in the
//! planner.

use crate::common;

use common::small_scene;
use covert_twin::conic::{Affine, Program, Var};
use covert_twin::plan::{self, metrics, BlockKind, Scheme};
use covert_twin::planner;
use covert_twin::planner::blocks::{bilinear, schedule_power};
use covert_twin::planner::starts::circles;
use covert_twin::settings::{Covertness, SchedulePower};
use covert_twin::verify;
use rand::{Rng, SeedableRng};

/// f_lb ≤ xy ≤ f_ub at random points, each bound's gap is the square of Lemma xy's proof,
/// both touch xy at the local point with xy's gradient there.
#[test]
fn lemma_xy_bounds_hold_at_random_points() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    for _ in 0..20_000 {
        let scale = 10f64.powf(rng.random_range(-3.0..3.0));
        let mut draw = || scale * rng.random_range(-1.0..1.0);
        let (x, y, x0, y0) = (draw(), draw(), draw(), draw());
        let xy = x * y;
        let tol = 1e-12 * scale * scale;
        let (lb, ub) = (bilinear::lower(x, y, x0, y0), bilinear::upper(x, y, x0, y0));
        assert!(lb <= xy + tol, "f_lb({x}, {y}; {x0}, {y0}) = {lb} > xy = {xy}");
        assert!(ub >= xy - tol, "f_ub({x}, {y}; {x0}, {y0}) = {ub} < xy = {xy}");
        let (dx, dy) = (x - x0, y - y0);
        assert!((xy - lb - 0.25 * (dx + dy).powi(2)).abs() <= 8.0 * tol);
        assert!((ub - xy - 0.25 * (dx - dy).powi(2)).abs() <= 8.0 * tol);
        // Tight at the local point, with the gradient (y⁰, x⁰) of xy.
        assert!((bilinear::lower(x0, y0, x0, y0) - x0 * y0).abs() <= tol);
        assert!((bilinear::upper(x0, y0, x0, y0) - x0 * y0).abs() <= tol);
        let h = 1e-6 * scale;
        for bound in [bilinear::lower, bilinear::upper] {
            let gx = (bound(x0 + h, y0, x0, y0) - bound(x0 - h, y0, x0, y0)) / (2.0 * h);
            let gy = (bound(x0, y0 + h, x0, y0) - bound(x0, y0 - h, x0, y0)) / (2.0 * h);
            assert!(
                (gx - y0).abs() <= 1e-6 * scale && (gy - x0).abs() <= 1e-6 * scale,
                "gradient ({gx}, {gy}) vs ({y0}, {x0})"
            );
        }
    }
}

/// At 50 random points, the best t the conic form `add` allows with x, y fixed (the
/// largest if `largest`, else the smallest), against the closed form `bound`.
fn check_conic_form(
    seed: u64,
    add: fn(&mut Program, Var, Var, Var, f64, f64),
    largest: bool,
    bound: fn(f64, f64, f64, f64) -> f64,
) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    for _ in 0..50 {
        let (x, y, x0, y0): (f64, f64, f64, f64) = (
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        );
        let mut prog = Program::new();
        let (vx, vy, t) = (prog.var(), prog.var(), prog.var());
        prog.eq(vx - x);
        prog.eq(vy - y);
        add(&mut prog, t, vx, vy, x0, y0);
        prog.maximize(if largest { Affine::from(t) } else { -Affine::from(t) });
        let limits = covert_twin::conic::Limits { max_iter: 200, tol_feas: 1e-9, tol_gap: 1e-9, tol_gap_rel: 1e-9 };
        let sol = prog.solve(&limits).unwrap();
        let want = bound(x, y, x0, y0);
        assert!((sol.get(t) - want).abs() <= 1e-6 * (1.0 + want.abs()), "t = {} vs the bound {want}", sol.get(t));
    }
}

/// The conic form the planner solves: max t s.t. t ≤ f_lb(x, y; x⁰, y⁰) at fixed x, y gives
/// f_lb itself.
#[test]
fn lemma_xy_lower_bound_as_a_cone_is_the_bound() {
    check_conic_form(12, bilinear::at_most_lower, true, bilinear::lower);
}

/// And the upper bound: min t s.t. t ≥ f_ub(x, y; x⁰, y⁰) gives f_ub.
#[test]
fn lemma_xy_upper_bound_as_a_cone_is_the_bound() {
    check_conic_form(13, bilinear::at_least_upper, false, bilinear::upper);
}

/// The joint block from the initial point: a feasible, binary, covert proposal that does not
/// lower mAEE, with p_a within every slot's covert cap for its (possibly new) Bob.
#[test]
fn joint_block_proposes_a_feasible_point_that_does_not_lower_the_objective() {
    for covertness in [Covertness::Bound, Covertness::Exact] {
        let (scene, mut solver) = small_scene(0.01);
        solver.covertness = covertness;
        let start = circles::initial_slots(&scene, &solver).unwrap();
        let base = metrics(&scene, solver.objective_over, &start).maee;
        let (joint, outcome) = schedule_power::optimise(&scene, &solver, &start).unwrap();
        let v = verify::check_slots(&scene, &solver, &joint);
        assert!(v.worst_relative() <= 1e-7, "{covertness:?}: {:?}", v.failures().map(|c| c.name).collect::<Vec<_>>());
        let after = metrics(&scene, solver.objective_over, &joint).maee;
        assert!(after > 1.5 * base, "{covertness:?}: {base} → {after}");
        assert!(outcome.solves > 1 && outcome.steps.iter().any(|s| s.accepted));
        // (Each slot's cap as the planner judges it: over its own path's mean.)
        for (n, s) in joint.iter().enumerate() {
            let cap = covert_twin::planner::covert_cap::judged_gains(&scene, &solver, &joint, n, &s.irs_phases)
                .covert_cap(&scene, s.ue);
            assert!(s.p_a <= cap * s.p_j_hat, "p_a above the cap");
        }
        for k in 0..scene.ues.len() {
            assert!(joint.iter().any(|s| s.ue == k), "{covertness:?}: UE {k} lost its slots");
        }
    }
}

/// `schedule_power = "joint"` swaps (P1.1, P2) for the one block; its plans verify, never
/// decrease along the history, are deterministic, and fly covert in the twin.
#[test]
fn joint_schedule_power_plans_verify_and_fly_covert() {
    let (scene, mut solver) = small_scene(0.01);
    solver.schedule_power = SchedulePower::Joint;
    let iftr = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap().metrics.maee;
    for scheme in [Scheme::Cd, Scheme::Jtcd] {
        let blocks = scheme.blocks(&solver, true);
        assert!(
            blocks.contains(&BlockKind::SchedulePower)
                && !blocks.contains(&BlockKind::Schedule)
                && !blocks.contains(&BlockKind::Power),
            "{blocks:?}"
        );
        let p = planner::plan(&scene, &solver, scheme, &mut []).unwrap();
        assert_eq!(p.solver.schedule_power, SchedulePower::Joint);
        let v = verify::verify(&scene, &p);
        assert!(v.passed, "{scheme:?}: {:?}", v.failures().collect::<Vec<_>>());
        assert!(p.history.iter().skip(1).all(|it| it.blocks.iter().any(|b| b.block == BlockKind::SchedulePower)));
        for w in p.history.windows(2) {
            assert!(w[1].maee >= w[0].maee, "{scheme:?}: history decreased");
        }
        assert!(p.metrics.maee > 1.5 * iftr, "{scheme:?}: {} vs IFTR {iftr}", p.metrics.maee);
        let again = planner::plan(&scene, &solver, scheme, &mut []).unwrap();
        assert_eq!(serde_json::to_string(&p.slots).unwrap(), serde_json::to_string(&again.slots).unwrap());
        let (report, _) = covert_twin::twin::simulate(
            &scene,
            &p,
            covert_twin::twin::Options { trials: Some(2000), ..Default::default() },
        )
        .unwrap();
        assert!(report.plan_violations.is_empty());
        assert!(report.summary.covert_slot_fraction >= 0.99, "{scheme:?}: {}", report.summary.covert_slot_fraction);
    }
}

/// Regression (issue 10): after the SDR's phases under the exact leakage (small scene, CD, first outer
/// iteration), the joint block's first program ended in clarabel's InsufficientProgress and
/// the whole plan failed. The slots are that block's input, saved from the failing run, which
/// judged covertness at the waypoints.
#[test]
fn issue_10_joint_block_solves_after_the_sdr_phases() {
    let (scene, mut solver) = covert_twin::Scene::load(&common::root().join("scenes/small.toml")).unwrap();
    solver.covertness = Covertness::Exact;
    solver.covert_over = covert_twin::settings::CovertOver::Waypoint;
    let text = std::fs::read_to_string(common::root().join("tests/fixtures/small_exact_after_sdr.slots.json")).unwrap();
    let slots: Vec<plan::Slot> = serde_json::from_str(&text).unwrap();
    let base = metrics(&scene, solver.objective_over, &slots).maee;
    let (joint, outcome) = schedule_power::optimise(&scene, &solver, &slots).unwrap();
    assert!(verify::check_slots(&scene, &solver, &joint).worst_relative() <= 1e-7);
    // Not merely no error: the block solved its programs, kept steps and gained.
    assert!(outcome.solves >= 2 && outcome.steps.iter().any(|s| s.accepted), "{:?}", outcome.steps);
    let after = metrics(&scene, solver.objective_over, &joint).maee;
    assert!(after > base * 1.001, "{base} → {after}");
}

/// Regression (issue 32, the joint block among buildings): on a city scene every start of
/// `schedule_power = "joint"` failed: "degenerate gains" where a Bob is hidden from the UIRS
/// (B = 0) or a Willie hears it with no jamming (cap 0), and, where a start leaves slots
/// silent, clarabel's InsufficientProgress on the first program (a silent slot's free r and
/// repeated Σ α = 1 rows, p_a's scale at 0). From the circles start and the window tours of
/// the street canyon the block now solves, proposes a point that passes every check and is
/// worth at least its start, and leaves no power where nothing can be carried.
#[test]
fn issue_32_joint_block_plans_among_buildings() {
    use covert_twin::planner::starts::{self, Start};
    let (scene, solver) = covert_twin::Scene::load(&common::root().join("scenes/street_canyon.toml")).unwrap();
    let tours = starts::windows::tours(&scene, &solver, 1);
    let mut inputs: Vec<(String, Vec<plan::Slot>)> =
        vec![("circles".into(), circles::initial_slots(&scene, &solver).unwrap())];
    inputs.extend(tours.iter().filter_map(|t| starts::make(&scene, &solver, t).slots.ok().map(|s| (t.label(), s))));
    assert!(inputs.len() >= 3, "{} starts", inputs.len());
    let mut served = 0;
    for (label, start) in inputs {
        let base = metrics(&scene, solver.objective_over, &start).maee;
        let (joint, _) = schedule_power::optimise(&scene, &solver, &start).unwrap_or_else(|e| panic!("{label}: {e}"));
        let v = verify::check_slots(&scene, &solver, &joint);
        assert!(v.passed, "{label}: {:?}", v.failures().map(|c| c.name).collect::<Vec<_>>());
        let after = metrics(&scene, solver.objective_over, &joint).maee;
        assert!(after >= base, "{label}: {base} → {after}");
        served += usize::from(after > 0.0);
        for (n, s) in joint.iter().enumerate() {
            let g = covert_twin::planner::covert_cap::judged_gains(&scene, &solver, &joint, n, &s.irs_phases);
            if g.cascaded[s.ue] == 0.0 || g.covert_cap(&scene, s.ue) == 0.0 {
                assert_eq!(s.p_a, 0.0, "{label}: power in a slot whose UE cannot be served covertly");
            }
        }
    }
    assert!(served >= 2, "only {served} starts are worth more than 0");
}
