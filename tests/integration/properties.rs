//! Property tests: random mutations of valid scenes and plans never panic, never hang past a
//! bound, and never put a non-finite number into what they print or write.
//!
//! `PROPTEST_CASES` sets the number of cases (default below: CI-sized); a longer run:
//!     PROPTEST_CASES=2000 cargo test --release --test properties

use crate::common;

use std::path::Path;
use std::time::{Duration, Instant};

use proptest::prelude::*;

use covert_twin::plan::{metrics, Plan, Scheme};
use covert_twin::planner;
use covert_twin::planner::starts::circles;
use covert_twin::summary::SceneSummary;
use covert_twin::twin::{self, Options};
use covert_twin::verify;
use covert_twin::Scene;

/// Values a hostile user might write in place of a number.
fn hostile() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("1e-300".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("9223372036854775807".to_string()),
        (-6i32..7).prop_map(|e| format!("{:e}", 10f64.powi(e))),
        (-200.0f64..200.0).prop_map(|x| format!("{x:.3}")),
    ]
}

/// The lines of the small scene that hold `key = number`.
fn numeric_lines(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let Some((_, v)) = l.split_once('=') else { return false };
            let v = v.split('#').next().unwrap_or("").trim();
            !l.trim_start().starts_with('#') && v.parse::<f64>().is_ok()
        })
        .map(|(i, _)| i)
        .collect()
}

fn mutate(text: &str, edits: &[(usize, String)]) -> String {
    let lines = numeric_lines(text);
    let mut out: Vec<String> = text.lines().map(str::to_string).collect();
    for (pick, value) in edits {
        let i = lines[pick % lines.len()];
        let key = out[i].split_once('=').map(|(k, _)| k.to_string()).unwrap_or_default();
        out[i] = format!("{key}= {value}");
    }
    out.join("\n") + "\n"
}

fn all_finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(all_finite),
        serde_json::Value::Object(m) => {
            m.iter().all(|(k, x)| (k == "error" && x.is_null()) || (!x.is_null() && all_finite(x)))
        }
        _ => true,
    }
}

const BOUND: Duration = Duration::from_secs(60);

const WINDS: &str = "\n[simulation.wind]\nmean_mps = [3.0, 1.0, 0.0]\ngust_std_mps = 1.5\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n\n[mission.design_wind]\nmean_mps = [3.0, 1.0, 0.0]\ngust_std_mps = 2.0\ndrag_per_s = 0.12\n";

/// A scene text is refused with a message that names the file, or validates, and then its
/// summary, the circles' metrics and verify's checks are finite and within the bound.
fn validates_or_explains(text: &str) -> Result<(), TestCaseError> {
    let t0 = Instant::now();
    match Scene::from_toml_str(text, Path::new("mutated.toml")) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("mutated.toml"), "{msg}");
            prop_assert!(msg.len() < 600, "an unreadable message: {msg}");
        }
        Ok((scene, solver)) => {
            let summary = SceneSummary::of(&scene, &solver);
            let text = summary.to_text();
            prop_assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
            prop_assert!(all_finite(&serde_json::to_value(&summary).unwrap()));
            if let Ok(slots) = circles::initial_slots(&scene, &solver) {
                let m = metrics(&scene, solver.objective_over, &slots);
                prop_assert!(m.maee.is_finite() && m.apc_w.is_finite());
                let _ = verify::check_slots(&scene, &solver, &slots);
            }
        }
    }
    prop_assert!(t0.elapsed() < BOUND);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_scenes_validate_or_explain_and_never_print_non_finite(edits in prop::collection::vec((0usize..1000, hostile()), 1..4)) {
        validates_or_explains(&mutate(&common::small_scene_text(0.01), &edits))?;
    }

    /// The same with a twin's wind and a design wind, whose numbers the reserve is made of.
    #[test]
    fn mutated_windy_scenes_validate_or_explain_and_never_print_non_finite(edits in prop::collection::vec((0usize..1000, hostile()), 1..4)) {
        validates_or_explains(&mutate(&(common::small_scene_text(0.01) + WINDS), &edits))?;
    }

    #[test]
    fn mutated_plans_are_refused_or_flown_with_finite_reports(
        slot in 0usize..40,
        field in 0usize..8,
        value in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(0.0), Just(1e300), Just(-1e300), (-1e4f64..1e4)],
    ) {
        let (scene, solver) = common::small_scene(0.01);
        let mut p: Plan = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap();
        let s = &mut p.slots[slot];
        match field {
            0 => s.p_a = value,
            1 => s.p_j_hat = value,
            2 => s.q_r[0] = value,
            3 => s.q_j[1] = value,
            4 => s.v_r[0] = value,
            5 => s.v_j[2] = value,
            6 => s.irs_phases[0] = value,
            _ => s.ue = if value.is_finite() { value.abs().min(1e6) as usize } else { usize::MAX },
        }
        let original = planner::plan(&scene, &solver, Scheme::Iftr, &mut []).unwrap().slots[slot].clone();
        let t0 = Instant::now();
        // Round-trip through JSON as a user's file would (non-finite numbers become null).
        let text = serde_json::to_string(&p).unwrap();
        let parsed: Result<Plan, _> = serde_json::from_str(&text);
        if let Ok(p) = parsed {
            let v = verify::verify(&scene, &p);
            let _ = verify::fits(&scene, &p);
            // An oracle apart from `verify`: the mutated number within its own range (and, for
            // a position, unchanged: C1/C2 tie it to its neighbours) is necessary for a pass.
            let m = &p.slots[slot];
            let pw = &scene.power;
            let in_range = match field {
                0 => (0.0..=pw.p_a_max_w).contains(&m.p_a),
                1 => (0.0..=pw.p_j_max_w).contains(&m.p_j_hat),
                2 => m.q_r[0] == original.q_r[0],
                3 => m.q_j[1] == original.q_j[1],
                4 => m.v_r[0].abs() <= scene.uirs.v_max_mps,
                5 => m.v_j[2] == 0.0,
                6 => (0.0..=std::f64::consts::TAU).contains(&m.irs_phases[0]),
                _ => m.ue < scene.ues.len(),
            };
            prop_assert!(!v.passed || in_range, "verify passed field {field} = {value} in slot {slot}");
            if let Ok((report, _)) = twin::simulate(&scene, &p, Options { trials: Some(20), allow_violations: true, ..Options::default() }) {
                prop_assert!(all_finite(&serde_json::to_value(&report).unwrap()), "a non-finite number in the report");
            }
        }
        prop_assert!(t0.elapsed() < BOUND);
    }
}
