//! The twin: limits and tracking when flying a plan, radiometers against ζ*, blocked links,
//! planted collisions, plans that do not fit, and determinism across thread counts.

use crate::common;

use std::path::Path;

use common::{root, small_scene, small_scene_text};
use covert_twin::links::SlotGains;
use covert_twin::model::radiometer::{ChannelUses, Sampling};
use covert_twin::plan::{Plan, Scheme};
use covert_twin::planner;
use covert_twin::settings::SolverSettings;
use covert_twin::twin::collide::ViolationKind;
use covert_twin::twin::{self, Options};
use covert_twin::Scene;

fn jtcd(scene: &Scene, solver: &SolverSettings) -> Plan {
    planner::plan(scene, solver, Scheme::Jtcd, &mut []).unwrap()
}

/// The mAEE of the flown rates at the slot instants (not averaged over each slot).
fn instant_maee(scene: &Scene, report: &twin::Report) -> f64 {
    covert_twin::plan::Metrics::of_slots(
        scene.ues.len(),
        report.slots.iter().map(|r| (r.ue, r.rate_flown_instant_bps, r.power_flown_w)),
    )
    .maee
}

#[test]
fn flying_a_plan_respects_the_limits_and_tracks_it() {
    let (scene, solver) = small_scene(0.01);
    let p = jtcd(&scene, &solver);
    let (report, flight) = twin::simulate(&scene, &p, Options::default()).unwrap();
    let s = &report.summary;
    assert!(s.max_accel_mps2 <= scene.uirs.a_max_mps2.max(scene.ucj.a_max_mps2) + 1e-6, "{}", s.max_accel_mps2);
    assert!(s.max_speed_mps <= scene.uirs.v_max_mps.max(scene.ucj.v_max_mps) + 1e-6, "{}", s.max_speed_mps);
    // The feed-forward inverts the integrator: the flown path is the reference to rounding.
    assert!(s.max_tracking_error_m < 1e-6, "tracking error {}", s.max_tracking_error_m);
    assert!(s.violations.is_empty(), "{:?}", s.violations);
    assert!(s.min_uav_separation_m >= scene.safety_distance_m);
    // The plan counts each slot's rate over its planned path, where Bob's beam drifts as the
    // UIRS moves with the phases held; at the slot instants alone the rates are within that
    // drift of it.
    assert!(
        (instant_maee(&scene, &report) / s.maee_planned - 1.0).abs() < 0.02,
        "{} vs {}",
        instant_maee(&scene, &report),
        s.maee_planned
    );
    assert_eq!(flight.time_s.len(), scene.slots * scene.simulation.physics_substeps + 1);
    assert_eq!(report.slots.len(), scene.slots);
}

/// Issue 34: the plan counted Bob's rate at the waypoint while the twin averages it over the
/// slot with the phases held, so flown fell 1–3 % below planned. Planned as the slot's mean
/// over the plan's path (and the power over the same window), each slot's rate and power
/// equal the twin's over the flown path up to the reference's ramp (within a_max·δt²/8 of the
/// path) and the quadrature, and so do mAEE and APC.
#[test]
fn issue_34_planned_slot_means_equal_the_twins_rate_and_power() {
    let (scene, mut solver) = small_scene(0.01);
    solver.objective_over = covert_twin::settings::ObjectiveOver::SlotMean;
    let p = jtcd(&scene, &solver);
    let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(100), ..Options::default() }).unwrap();
    let mut served = 0;
    for (n, row) in report.slots.iter().enumerate() {
        let power = covert_twin::plan::slot_power_on(&scene, solver.objective_over, &p.slots, n);
        // The reference's velocity ramps from v[n−1] to v[n] over the window, the plan takes
        // the mean of the ends' powers: 0.34 % at most on this scene's δt = 0.25 s.
        assert!(
            (row.power_flown_w / power - 1.0).abs() < 5e-3,
            "slot {n}: power {} flown, {power} planned",
            row.power_flown_w
        );
        if row.rate_planned_bps > 0.0 {
            served += 1;
            let ratio = row.rate_flown_bps / row.rate_planned_bps;
            assert!((ratio - 1.0).abs() < 2e-3, "slot {n}: rate flown ÷ planned {ratio}");
        }
    }
    assert!(served > scene.slots / 2, "{served} slots carry rate");
    let s = &report.summary;
    assert!((s.maee_flown / s.maee_planned - 1.0).abs() < 5e-3, "{} vs {}", s.maee_flown, s.maee_planned);
    assert!((s.apc_flown_w / s.apc_planned_w - 1.0).abs() < 1e-3, "{} vs {}", s.apc_flown_w, s.apc_planned_w);
    // The same plan counted at its waypoints (a plan of format 4) is above what it flies.
    let mut old = p.clone();
    old.solver.objective_over = covert_twin::settings::ObjectiveOver::Waypoint;
    assert!(old.evaluate(&scene).maee > s.maee_flown * 1.005);
}

#[test]
fn infinite_blocklength_radiometers_match_zeta_star() {
    let (scene, solver) = small_scene(0.01);
    let p = jtcd(&scene, &solver);
    let (report, _) =
        twin::simulate(&scene, &p, Options { channel_uses: Some(ChannelUses::Infinite), ..Options::default() })
            .unwrap();
    assert!(report.summary.zeta_match_fraction >= 0.95, "{}", report.summary.zeta_match_fraction);
    // The planned covertness holds empirically.
    assert!(report.summary.covert_slot_fraction >= 0.95, "{}", report.summary.covert_slot_fraction);
}

#[test]
fn finite_blocklength_only_makes_willie_worse() {
    // A loud plan (p̂_j where the strongest Willie's exact ζ* is 0.7) and a small ℵ so that
    // the radiometer's own noise shows.
    let (scene, solver) = small_scene(0.01);
    let mut p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    for s in &mut p.slots {
        let g =
            SlotGains::with_phases(&scene, &s.q_r(), &s.q_j(), &s.irs_phases, covert_twin::links::Judging::of(&solver));
        let ratio = (0..scene.ues.len())
            .filter(|&m| m != s.ue)
            .map(|m| g.cascaded[m] * g.array[m] / g.jam[m])
            .fold(0.0, f64::max);
        // The jamming lowered until 1 − ζ* = 0.3 (raising p_a instead would leave its box,
        // where a slot is not evaluated).
        s.p_j_hat = s.p_a * ratio / 0.3;
    }
    let run = |uses| {
        twin::simulate(
            &scene,
            &p,
            Options { channel_uses: Some(uses), trials: Some(3000), allow_violations: true, ..Options::default() },
        )
        .unwrap()
        .0
    };
    let (finite, infinite) = (run(ChannelUses::Finite(2)), run(ChannelUses::Infinite));
    assert!(finite.summary.zeta_at_least_fraction >= 0.95, "{}", finite.summary.zeta_at_least_fraction);
    let loud: Vec<(f64, f64, f64)> = finite
        .slots
        .iter()
        .zip(&infinite.slots)
        .flat_map(|(f, i)| {
            f.willies.iter().zip(&i.willies).map(|(a, b)| (a.zeta_exact, a.detection_error, b.detection_error))
        })
        .filter(|x| x.0 < 0.9)
        .collect();
    assert!(!loud.is_empty(), "the loud plan should leave some Willie below ζ* = 0.9");
    let mean = |f: fn(&(f64, f64, f64)) -> f64| loud.iter().map(f).sum::<f64>() / loud.len() as f64;
    let (zeta, finite_err, infinite_err) = (mean(|x| x.0), mean(|x| x.1), mean(|x| x.2));
    assert!((infinite_err - zeta).abs() < 0.01, "ℵ → ∞ should give ζ*: {infinite_err} vs {zeta}");
    assert!(finite_err > zeta + 0.05, "ℵ = 2 should hide more: {finite_err} vs ζ* {zeta}");
}

#[test]
fn gamma_and_per_channel_use_paths_agree() {
    let (scene, solver) = small_scene(0.2);
    let p = jtcd(&scene, &solver);
    let run = |sampling| {
        let opts = Options {
            channel_uses: Some(ChannelUses::Finite(16)),
            sampling: Some(sampling),
            trials: Some(3000),
            ..Options::default()
        };
        twin::simulate(&scene, &p, opts).unwrap().0
    };
    let (a, b) = (run(Sampling::Gamma), run(Sampling::PerChannelUse));
    let mut within = 0;
    let mut total = 0;
    for (ra, rb) in a.slots.iter().zip(&b.slots) {
        for (wa, wb) in ra.willies.iter().zip(&rb.willies) {
            total += 1;
            // Two independent estimates of the same quantity: their intervals overlap.
            if wa.error_ci[0] <= wb.error_ci[1] && wb.error_ci[0] <= wa.error_ci[1] {
                within += 1;
            }
        }
    }
    assert!(within as f64 >= 0.95 * total as f64, "{within}/{total}");
}

#[test]
fn same_seed_gives_byte_identical_reports_with_one_and_two_threads() {
    let (scene, solver) = small_scene(0.01);
    let p = jtcd(&scene, &solver);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| serde_json::to_string(&twin::simulate(&scene, &p, Options::default()).unwrap().0).unwrap())
    };
    assert_eq!(run(1), run(2));
    let other =
        serde_json::to_string(&twin::simulate(&scene, &p, Options { seed: Some(99), ..Options::default() }).unwrap().0)
            .unwrap();
    assert_ne!(run(1), other, "the seed must matter");
}

#[test]
fn urban_buildings_block_links_and_the_report_lists_them() {
    let (scene, solver) = Scene::load(&root().join("scenes/urban.toml")).unwrap();
    // Planned as if in free space, flown in the city: its Bobs fall into shadows.
    let p = common::free_space_plan(&scene, &solver, Scheme::Iftr);
    let (report, _) =
        twin::simulate(&scene, &p, Options { trials: Some(200), allow_violations: true, ..Options::default() })
            .unwrap();
    let blocked = &report.summary.blocked_links;
    assert!(!blocked.is_empty());
    assert!(blocked.iter().all(|b| b.building < scene.buildings.len() && b.start_slot <= b.end_slot));
    // A slot whose Bob is shadowed from the UIRS over its whole window carries no rate, in
    // the plan as in flight (one line-of-sight model for both), and the twin does not call
    // that a loss against the plan.
    let shadowed: Vec<&twin::SlotRow> = report.slots.iter().filter(|s| s.rate_flown_bps == 0.0 && s.flags.iter().any(|f| matches!(f, twin::SlotFlag::Blocked { link: covert_twin::los::Link::UirsUe { ue }, .. } if *ue == s.ue))).collect();
    assert!(!shadowed.is_empty(), "some Bob is shadowed");
    for s in shadowed {
        assert_eq!(s.rate_flown_instant_bps, 0.0);
        assert_eq!(s.rate_planned_bps, 0.0, "slot {}", s.slot);
        assert!(!s.flags.contains(&twin::SlotFlag::RateLoss));
    }
}

#[test]
fn a_plan_flown_into_a_building_is_a_violation() {
    // A 60 m tower on the UIRS circle's far side.
    let text = small_scene_text(0.01) + "\n[[buildings]]\nmin_m = [-16.0, -2.0, 0.0]\nmax_m = [-12.0, 2.0, 60.0]\n";
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("tower.toml")).unwrap();
    // The planner knows the tower: its initial point hovers rather than fly the lap into it.
    let planned = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    assert_eq!(planned.starts[0].label, "hover");
    // The lap of the scene without the tower, flown where the tower stands: verify names the
    // building, and the twin reports the contact.
    let mut p = planner::plan(&small_scene(0.01).0, &solver, Scheme::Iftr, &mut []).unwrap();
    let v = covert_twin::verify::check_slots(&scene, &solver, &p.slots);
    let los = v.checks.iter().find(|c| c.name == "LOS bodies outside buildings").unwrap();
    assert!(los.worst_relative > 0.0 && los.detail.as_deref() == Some("the UIRS in buildings[0]"), "{los:?}");
    p.scene_fingerprint = scene.fingerprint();
    p.scene_inputs = scene.plan_inputs();
    let (report, _) =
        twin::simulate(&scene, &p, Options { trials: Some(100), allow_violations: true, ..Options::default() })
            .unwrap();
    let hit = report
        .summary
        .violations
        .iter()
        .find(|v| v.kind == ViolationKind::BuildingContact)
        .expect("building contact reported");
    assert_eq!(hit.uav, covert_twin::twin::collide::Uavs::Uirs);
    assert!(hit.detail.contains("buildings[0]"));
    // The lap reaches the far side (x < 0) about halfway through the 10 s mission.
    assert!(hit.start_s > 2.0 && hit.start_s < 8.0, "{}", hit.start_s);
}

#[test]
fn a_plan_flown_too_close_to_the_other_uav_is_a_violation() {
    let (scene, solver) = small_scene(0.01);
    let mut p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    // The UCJ shadows the UIRS 2 m away from slot 10 to 20 (its start and end stay put).
    for n in 10..=20 {
        let (q, v) = (p.slots[n].q_r, p.slots[n].v_r);
        p.slots[n].q_j = [q[0] + 2.0, q[1], q[2]];
        p.slots[n].v_j = v;
    }
    let (report, _) =
        twin::simulate(&scene, &p, Options { trials: Some(100), allow_violations: true, ..Options::default() })
            .unwrap();
    let v =
        report.summary.violations.iter().find(|v| v.kind == ViolationKind::Separation).expect("separation reported");
    assert!(v.worst < scene.safety_distance_m && v.start_s > 0.5 && v.end_s < 7.0, "{v:?}");
    assert!(report.summary.min_uav_separation_m < scene.safety_distance_m);
}

#[test]
fn a_plan_for_another_scene_is_refused() {
    let (scene, solver) = small_scene(0.01);
    let p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    let (paper, _) = Scene::load(&root().join("scenes/paper.toml")).unwrap();
    let err = twin::simulate(&paper, &p, Options::default()).unwrap_err().to_string();
    assert!(err.contains("another scene") && err.contains("slots (plan: 40, scene: 300)"), "{err}");
    let err = twin::simulate(&scene, &p, Options { trials: Some(1), ..Options::default() }).unwrap_err().to_string();
    assert!(err.contains("trials"), "{err}");
    let mut bad = p.clone();
    bad.slots[7].ue = 12;
    let err = twin::simulate(&scene, &bad, Options::default()).unwrap_err().to_string();
    assert!(err.contains("slot 7") && err.contains("UE 12"), "{err}");
}

#[test]
fn wind_degrades_tracking_deterministically() {
    let text = small_scene_text(0.01) + "\n[simulation.wind]\nmean_mps = [4.0, 0.0, 0.0]\ngust_std_mps = 2.0\ngust_time_constant_s = 2.0\ndrag_per_s = 0.3\n";
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("windy.toml")).unwrap();
    assert!(scene.simulation.wind.is_some());
    let p = jtcd(&scene, &solver);
    let open = Options { trials: Some(100), open_loop: true, ..Options::default() };
    let a = twin::simulate(&scene, &p, open).unwrap().0;
    let b = twin::simulate(&scene, &p, open).unwrap().0;
    assert!(a.summary.max_tracking_error_m > 1e-3, "wind should push the UAVs off the reference");
    assert!(a.summary.max_tracking_error_m < 20.0);
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
}

fn refusal(scene: &Scene, p: &Plan) -> String {
    match twin::simulate(scene, p, Options { trials: Some(100), ..Options::default() }) {
        Ok(_) => panic!("the twin flew a plan that fails verify"),
        Err(e) => e.to_string(),
    }
}

/// Regression (issue 11): `simulate` once flew a plan with p̂_j < 0 and reported 100 % covert slots.
#[test]
fn issue_11_simulate_refuses_negative_p_j_hat() {
    let (scene, solver) = small_scene(0.01);
    let mut p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    p.slots[5].p_j_hat = -0.01;
    let err = refusal(&scene, &p);
    assert!(err.contains("C6 p̂_j range") && err.contains("--allow-violations"), "{err}");
}

/// Issue 21.9: flown anyway (--allow-violations), a slot with a negative p̂_j is marked
/// invalid, not evaluated: no Willie called covert at ζ* = 0, no negative threshold, no rate.
#[test]
fn issue_21_allowed_violations_mark_nonsense_slots_invalid() {
    let (scene, solver) = small_scene(0.01);
    let report = flown_with_negative_p_j_hat(&scene, &solver, 50);
    let row = &report.slots[5];
    assert!(row.flags.contains(&twin::SlotFlag::Invalid), "{:?}", row.flags);
    assert!(row.willies.is_empty());
    assert_eq!(
        (row.rate_planned_bps, row.rate_flown_bps, row.rate_flown_instant_bps, row.mean_rate_flown_bps),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert!(row.jam_received_w.iter().all(|&x| x == 0.0));
    assert!(
        report.summary.covert_slot_fraction <= 1.0 - 1.0 / scene.slots as f64,
        "the invalid slot counted as covert"
    );
    assert!(report.slots.iter().enumerate().all(|(n, r)| n == 5 || !r.flags.contains(&twin::SlotFlag::Invalid)));
    assert!(
        report.to_text().contains("1 slots (the first: 5) have powers or phases out of their range"),
        "{}",
        report.to_text()
    );
}

/// Regression (issue 37, two pass marks for one rule): the twin judged C5/C6 with a 10⁻⁹
/// absolute tolerance where verify uses 10⁻⁶ relative, so a slot with p_a = −10⁻⁷·p_a^max
/// passed verify and was flown as invalid (no rate, not covert). One pass mark now: the slot
/// verify passes is flown as valid (its p_a sent as 0); one beyond the tolerance is refused
/// by both.
#[test]
fn issue_37_c6_within_verify_tolerance_is_valid_in_the_twin() {
    let (scene, solver) = small_scene(0.01);
    let mut p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    p.slots[5].p_a = -1e-7 * scene.power.p_a_max_w;
    p.metrics = p.evaluate(&scene);
    assert!(covert_twin::verify::verify(&scene, &p).passed);
    let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(50), ..Options::default() }).unwrap();
    let row = &report.slots[5];
    assert!(!row.flags.contains(&twin::SlotFlag::Invalid), "{:?}", row.flags);
    assert!(!row.willies.is_empty() && row.willies.iter().all(|w| w.covert));
    assert!(
        row.rate_flown_bps == 0.0 && row.mean_rate_flown_bps == 0.0,
        "p_a sent as 0: {} {}",
        row.rate_flown_bps,
        row.mean_rate_flown_bps
    );
    p.slots[5].p_a = -1e-5 * scene.power.p_a_max_w;
    p.metrics = p.evaluate(&scene);
    assert!(!covert_twin::verify::verify(&scene, &p).passed);
    assert!(refusal(&scene, &p).contains("C6 p_a range"));
    let report = twin::simulate(&scene, &p, Options { trials: Some(50), allow_violations: true, ..Options::default() })
        .unwrap()
        .0;
    assert!(report.slots[5].flags.contains(&twin::SlotFlag::Invalid));
}

/// Issue 21.3: a UAV starting on the zone's edge: the planner keeps the mission's end
/// q[N−1] + v[N−1]δt inside the zone, verify checks it, and the twin flies inside (it left
/// by 0.13 m, with verify passing).
#[test]
fn issue_21_a_start_on_the_zone_edge_flies_inside_the_zone() {
    let text = small_scene_text(0.01).replace("start_m = [14.0, 0.0, 50.0]", "start_m = [200.0, 0.0, 50.0]");
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("edge.toml")).unwrap();
    for scheme in [Scheme::Cd, Scheme::Jtcd] {
        let p = planner::plan(&scene, &solver, scheme, &mut []).unwrap();
        assert!(covert_twin::verify::verify(&scene, &p).passed);
        let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(20), ..Options::default() }).unwrap();
        assert!(report.summary.violations.is_empty(), "{scheme:?}: {:?}", report.summary.violations);
    }
    // A plan whose last slot flies out of the zone fails verify.
    let mut p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    let last = p.slots.len() - 1;
    p.slots[last].v_r = [20.0, 0.0, 0.0];
    let v = covert_twin::verify::verify(&scene, &p);
    assert!(
        v.failures().any(|c| c.name == "C1 UIRS zone" && c.slot == Some(last)),
        "{:?}",
        v.failures().map(|c| c.name).collect::<Vec<_>>()
    );
}

/// Regression (issue 11): a plan made for ε = 0.03 flown in the ε = 0.01 scene got 3× the mAEE and
/// "100 % covert".
#[test]
fn issue_11_simulate_refuses_a_plan_made_for_another_epsilon() {
    let (loose, solver) = small_scene(0.03);
    let p = planner::plan(&loose, &solver, Scheme::Cd, &mut []).unwrap();
    let err = refusal(&small_scene(0.01).0, &p);
    assert!(err.contains("another scene") && err.contains("epsilon (plan: 0.03, scene: 0.01)"), "{err}");
}

/// A plan knows its scene: its fingerprint leaves out `[simulation]` but the design wind, so
/// the same plan flies under other wind, trials or seeds where the scene says what wind it
/// was made for (`[mission.design_wind]`), and `[solver]`, which only says how it was found.
#[test]
fn a_plan_flies_under_other_simulation_settings_but_not_another_scene() {
    let (scene, solver) = small_scene(0.01);
    let p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    let wind = "\n[simulation.wind]\nmean_mps = [1.0, 0.0, 0.0]\ngust_std_mps = 0.5\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n";
    let still = "[mission]\ndesign_wind = { mean_mps = [0.0, 0.0, 0.0], gust_std_mps = 0.0, drag_per_s = 0.1 }\n";
    let text = small_scene_text(0.01).replace("trials = 4000", "trials = 300").replace("[mission]\n", still) + wind;
    let (windy, windy_solver) =
        Scene::from_toml_str(&text.replace("[solver]\n", "[solver]\nstarts = 2\n"), Path::new("windy.toml")).unwrap();
    assert_eq!(windy_solver.starts, 2);
    assert_eq!(scene.fingerprint(), windy.fingerprint());
    assert!(twin::simulate(&windy, &p, Options { open_loop: true, ..Options::default() }).is_ok());
    // Without it the twin's wind is the design wind: another scene for a plan.
    let (designed, _) = Scene::from_toml_str(&(small_scene_text(0.01) + wind), Path::new("windy.toml")).unwrap();
    let err = twin::simulate(&designed, &p, Options::default()).unwrap_err().to_string();
    assert!(err.contains("design_wind"), "{err}");
    let (moved, _) = Scene::from_toml_str(
        &small_scene_text(0.01).replace("[-150.7, 56.8]", "[-150.0, 56.8]"),
        Path::new("moved.toml"),
    )
    .unwrap();
    let err = twin::simulate(&moved, &p, Options::default()).unwrap_err().to_string();
    assert!(err.contains("ues[0] (plan: [-150.7,56.8,0.0], scene: [-150.0,56.8,0.0])"), "{err}");
}

/// Regression (issue 36): a design wind given without `[simulation.wind]` took the still-air
/// thrust authority (a_max), so the drag at v_max ate the plans' acceleration (paper scene:
/// 6 → 3.45 m/s² for gusts of 0.25 m/s). The default authority covers either wind's drag.
#[test]
fn issue_36_a_design_wind_without_the_twins_wind_keeps_only_the_gust_reserve() {
    let design = "[mission]\ndesign_wind = { mean_mps = [0.0, 0.0, 0.0], gust_std_mps = 0.25, drag_per_s = 0.1 }\n";
    let (scene, _) =
        Scene::from_toml_str(&small_scene_text(0.01).replace("[mission]\n", design), Path::new("design.toml")).unwrap();
    assert!(scene.simulation.wind.is_none());
    let gusts = covert_twin::model::Reserve::for_gusts(0.25, 0.1);
    assert_eq!(scene.uirs.reserve, gusts);
    assert_eq!(scene.ucj.plan_a_max_mps2(), scene.ucj.a_max_mps2 - gusts.accel_mps2);
}

/// Issue 36: a plan made for the scene's wind keeps a reserve of acceleration and speed, and
/// the autopilot holds both UAVs on it through the design gusts; the same mission planned for
/// still air and flown in that wind has no authority left and leaves its path.
#[test]
fn issue_36_a_plan_for_the_wind_keeps_the_authority_to_fly_it() {
    let wind = "\n[simulation.wind]\nmean_mps = [3.0, 0.0, 0.0]\ngust_std_mps = 1.5\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n";
    let (scene, solver) = Scene::from_toml_str(&(small_scene_text(0.01) + wind), Path::new("windy.toml")).unwrap();
    let reserve = covert_twin::model::Reserve::for_gusts(1.5, 0.1);
    assert_eq!(scene.uirs.reserve, reserve);
    assert!(reserve.accel_mps2 > 0.0 && reserve.speed_mps > 0.0);
    let p = jtcd(&scene, &solver);
    for s in &p.slots {
        assert!(s.v_r().norm() <= scene.uirs.plan_v_max_mps() * (1.0 + 1e-6));
    }
    let open_loop = Options { trials: Some(100), open_loop: true, ..Options::default() };
    let (report, _) = twin::simulate(&scene, &p, open_loop).unwrap();
    let r = &report.summary;
    assert!(r.violations.is_empty(), "{:?}", r.violations);
    assert!(r.max_tracking_error_m < 0.5, "{}", r.max_tracking_error_m);
    // The plan counts the propulsion at the airspeed, the gusts' mean in: the flown energy
    // agrees with it to within a gust draw's spread.
    assert!((r.apc_flown_w / r.apc_planned_w - 1.0).abs() < 0.05, "{} against {}", r.apc_flown_w, r.apc_planned_w);
    let still = "[mission]\ndesign_wind = { mean_mps = [0.0, 0.0, 0.0], gust_std_mps = 0.0, drag_per_s = 0.1 }\n";
    let (open, open_solver) =
        Scene::from_toml_str(&(small_scene_text(0.01).replace("[mission]\n", still) + wind), Path::new("open.toml"))
            .unwrap();
    assert!(open.design_wind.is_none() && open.uirs.reserve.is_none());
    let q = jtcd(&open, &open_solver);
    let (report, _) = twin::simulate(&open, &q, open_loop).unwrap();
    assert!(
        report.summary.violations.iter().any(|v| v.kind == ViolationKind::Tracking),
        "{:?}",
        report.summary.violations
    );
    // The report says which wind it flew in and that the plan was not made for it.
    assert!(report.design_wind.is_none() && report.wind.is_some());
    assert!(report.to_text().starts_with("WARNING: flown in a wind the plan was not made for"), "{}", report.to_text());
}

/// Regression (issue 11): powers ×1000 passed.
#[test]
fn issue_11_simulate_refuses_powers_times_1000() {
    let (scene, solver) = small_scene(0.01);
    let mut p = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    for s in &mut p.slots {
        s.p_a *= 1000.0;
        s.p_j_hat *= 1000.0;
    }
    let err = refusal(&scene, &p);
    assert!(err.contains("C6 total power"), "{err}");
}

/// The small scene's IFTR plan with p̂_j < 0 in slot 5, flown anyway (--allow-violations).
fn flown_with_negative_p_j_hat(scene: &Scene, solver: &SolverSettings, trials: usize) -> twin::Report {
    let mut p = planner::plan(scene, solver, Scheme::Iftr, &mut []).unwrap();
    p.slots[5].p_j_hat = -0.01;
    twin::simulate(scene, &p, Options { trials: Some(trials), allow_violations: true, ..Options::default() }).unwrap().0
}

#[test]
fn allowed_violations_fly_and_are_in_the_report() {
    let (scene, solver) = small_scene(0.01);
    let report = flown_with_negative_p_j_hat(&scene, &solver, 100);
    assert!(report.plan_violations.iter().any(|v| v.starts_with("C6 p̂_j range")), "{:?}", report.plan_violations);
    let good = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
    let (report, _) = twin::simulate(&scene, &good, Options { trials: Some(100), ..Options::default() }).unwrap();
    assert!(report.plan_violations.is_empty());
}

/// Regression (issue 11): drag acted on the airspeed but the controller clipped its whole command, drag
/// compensation included, at the plan's a_max, which optimised plans use fully; in still air
/// with drag 0.05/s the paper plan flew 8.4 m off with 18 violations.
#[test]
fn issue_11_still_air_drag_is_compensated() {
    for drag in [0.05, 0.5] {
        let text = small_scene_text(0.01) + &format!("\n[simulation.wind]\nmean_mps = [0.0, 0.0, 0.0]\ngust_std_mps = 0.0\ngust_time_constant_s = 2.0\ndrag_per_s = {drag}\n");
        let (scene, solver) = Scene::from_toml_str(&text, Path::new("still.toml")).unwrap();
        let p = jtcd(&scene, &solver);
        let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(100), ..Options::default() }).unwrap();
        let s = &report.summary;
        assert!(s.max_tracking_error_m < 1e-6, "drag {drag}: tracking error {}", s.max_tracking_error_m);
        assert!(s.violations.is_empty(), "drag {drag}: {:?}", s.violations);
        assert!((instant_maee(&scene, &report) / s.maee_planned - 1.0).abs() < 0.02);
    }
}

/// A vehicle whose thrust cannot cover its drag falls behind the plan, and the twin says so
/// (the tracking limit is D_s/4) instead of judging a plan it did not fly.
#[test]
fn low_thrust_authority_reports_tracking_violations() {
    let text = small_scene_text(0.01).replacen("mass_kg = 4.0", "mass_kg = 4.0\nmax_thrust_accel_mps2 = 6.0", 1)
        + "\n[simulation.wind]\nmean_mps = [0.0, 0.0, 0.0]\ngust_std_mps = 0.0\ngust_time_constant_s = 2.0\ndrag_per_s = 2.0\n";
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("weak.toml")).unwrap();
    let p = jtcd(&scene, &solver);
    let (report, _) = twin::simulate(&scene, &p, Options { trials: Some(100), ..Options::default() }).unwrap();
    let v = report.summary.violations.iter().find(|v| v.kind == ViolationKind::Tracking).expect("tracking violation");
    assert_eq!(v.uav, covert_twin::twin::collide::Uavs::Uirs);
    assert!(v.worst > twin::collide::tracking_limit_m(&scene));
}

/// The planner's C3 and the twin's separation check agree on the boundary: UAVs held just
/// inside and just outside the verifier's pass mark around D_s pass both or neither.
#[test]
fn c3_boundary_agrees_between_verifier_and_twin() {
    // The UCJ starts D_s + 0.2 m east of the UIRS (the scene needs the flight's allowance
    // there); both hover, the UCJ edging to D_s mid-mission.
    let text = small_scene_text(0.01).replace("start_m = [3.0, 0.0, 50.0]", "start_m = [24.2, 0.0, 50.0]");
    let (scene, solver) = Scene::from_toml_str(&text, Path::new("boundary.toml")).unwrap();
    let verifier = covert_twin::verify::TOLERANCE;
    let mut verdicts = Vec::new();
    for factor in [1.0 - 0.5 * verifier, 1.0 - 2.0 * verifier] {
        let mut q = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
        for (n, s) in q.slots.iter_mut().enumerate() {
            let (r, j) = (scene.uirs.start, scene.ucj.start);
            s.q_r = r.into();
            s.v_r = [0.0; 3];
            let x = if (10..30).contains(&n) { r.x + scene.safety_distance_m * factor } else { j.x };
            s.q_j = [x, j.y, j.z];
            s.v_j = [0.0; 3];
        }
        for n in 0..q.slots.len() - 1 {
            let dv = [0, 1, 2].map(|c| (q.slots[n + 1].q_j[c] - q.slots[n].q_j[c]) / scene.slot_s);
            q.slots[n].v_j = dv;
        }
        let c3 = covert_twin::verify::check_slots(&scene, &solver, &q.slots)
            .checks
            .into_iter()
            .find(|c| c.name == "C3 safety distance")
            .unwrap();
        let verified = c3.worst_relative <= verifier;
        let (report, _) =
            twin::simulate(&scene, &q, Options { trials: Some(20), allow_violations: true, ..Options::default() })
                .unwrap();
        let flown = !report.summary.violations.iter().any(|v| v.kind == ViolationKind::Separation);
        assert_eq!(
            verified, flown,
            "at {factor}·D_s the verifier says {verified}, the twin {flown}: {:?}",
            report.summary.violations
        );
        verdicts.push(verified);
    }
    assert_eq!(verdicts, [true, false], "one case inside the pass mark, one outside");
}

/// Regression (issue 36): `--seed` (Options::seed) seeded the radiometers but not the gusts,
/// which kept the scene's seed: three "draws" of a closed-loop flight were one gust history.
#[test]
fn issue_36_the_seed_option_seeds_the_gusts() {
    let wind = "\n[simulation.wind]\nmean_mps = [0.0, 0.0, 0.0]\ngust_std_mps = 1.0\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n";
    let (scene, solver) = Scene::from_toml_str(&(small_scene_text(0.01) + wind), Path::new("gusts.toml")).unwrap();
    let p = jtcd(&scene, &solver);
    let fly = |seed: Option<u64>| {
        twin::simulate(&scene, &p, Options { trials: Some(10), seed, open_loop: true, ..Options::default() }).unwrap().1
    };
    let (own, same, other) = (fly(None), fly(Some(scene.simulation.seed)), fly(Some(scene.simulation.seed + 1)));
    assert_eq!(own.uirs[200].q, same.uirs[200].q);
    assert_ne!(own.uirs[200].q, other.uirs[200].q);
}
