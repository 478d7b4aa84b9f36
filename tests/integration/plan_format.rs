//! The plan file's format: this build writes format 2, reads the previous release's plans
//! (format 1, kept in tests/fixtures/), judges a plan whose history it cannot read by its
//! slots, and refuses a newer format naming both versions.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_covert-twin"))
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

fn text(out: &std::process::Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// A plan written by the previous release (no `format` field) verifies and flies.
#[test]
fn plan_of_the_previous_release_verifies_and_flies() {
    let plan = fixture("plan_format1_small.json");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&plan).unwrap()).unwrap();
    assert!(v.get("format").is_none(), "the fixture is a format-1 plan");
    // Before format 5 a plan counted Bob's rate at its waypoints, and is judged so.
    let parsed = covert_twin::plan::Plan::from_json(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(parsed.solver.objective_over, covert_twin::settings::ObjectiveOver::Waypoint);
    let scene = fixture("small.toml");
    let verified = bin().arg("verify").arg(&scene).arg(&plan).output().unwrap();
    assert!(verified.status.success(), "{}", text(&verified));
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report.json");
    let flown =
        bin().arg("simulate").arg(&scene).arg(&plan).args(["--trials", "50", "--out"]).arg(&report).output().unwrap();
    assert!(flown.status.success(), "{}", text(&flown));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(r["format"], covert_twin::twin::REPORT_FORMAT);
}

/// Regression (issue 21.10, 19.7): a plan whose history has an earlier release's shape was
/// refused with "missing field `blocks` at line 1 column 290703". Its slots are judged; the
/// history is left out.
#[test]
fn issue_21_plan_with_an_older_history_is_judged_by_its_slots() {
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixture("plan_format1_small.json")).unwrap()).unwrap();
    for it in v["history"].as_array_mut().unwrap() {
        it.as_object_mut().unwrap().remove("blocks");
    }
    v["starts"] = serde_json::json!([{"index": 0}]);
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("old.json");
    std::fs::write(&plan, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = bin().arg("verify").arg(fixture("small.toml")).arg(&plan).output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let parsed = covert_twin::plan::Plan::from_json(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert!(parsed.history.is_empty() && parsed.starts.is_empty());
    assert_eq!(parsed.format, 1);
    // Without any history at all, likewise.
    for key in ["history", "starts", "start", "wall_s"] {
        v.as_object_mut().unwrap().remove(key);
    }
    std::fs::write(&plan, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = bin()
        .arg("simulate")
        .arg(fixture("small.toml"))
        .arg(&plan)
        .args(["--trials", "50", "--out"])
        .arg(dir.path().join("r.json"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
}

/// A plan of a newer format is refused, naming both versions; slots this build cannot read
/// are refused naming the format.
#[test]
fn newer_or_unreadable_plans_are_refused_naming_the_formats() {
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixture("plan_format1_small.json")).unwrap()).unwrap();
    v["format"] = serde_json::json!(99);
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("newer.json");
    std::fs::write(&plan, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = bin().arg("verify").arg(fixture("small.toml")).arg(&plan).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && err.contains("format 99")
            && err.contains(&format!("format {}", covert_twin::plan::PLAN_FORMAT)),
        "{err}"
    );
    v["format"] = serde_json::json!(2);
    v["slots"] = serde_json::json!("none");
    std::fs::write(&plan, serde_json::to_vec(&v).unwrap()).unwrap();
    let out = bin().arg("verify").arg(fixture("small.toml")).arg(&plan).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("not a plan of format 2"), "{err}");
}

/// What this build writes carries its format.
#[test]
fn written_plans_carry_the_format() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    let out =
        bin().arg("plan").arg(fixture("small.toml")).args(["--scheme", "iftr", "--out"]).arg(&plan).output().unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&plan).unwrap()).unwrap();
    assert_eq!(v["format"], covert_twin::plan::PLAN_FORMAT);
}
