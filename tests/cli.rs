//! The `covert-twin` binary as a user runs it.

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_covert-twin"))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn check_paper_scene_json() {
    let out = bin().args(["check", "--json"]).arg(root().join("scenes/paper.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["slots"], 300);
    assert!((v["kappa_per_m"].as_f64().unwrap() - 3.2094e-4).abs() < 1e-8);
    assert!((v["wavelength_m"].as_f64().unwrap() - 1e-3).abs() < 1e-15);
    assert_eq!(v["irs_elements"], 30);
    assert!((v["hover_power_w"].as_f64().unwrap() - 168.486).abs() < 1e-9);
    let v_star = v["uavs"][0]["min_power_speed_mps"].as_f64().unwrap();
    assert!(v_star > 5.0 && v_star < 25.0);
    assert_eq!(v["links"].as_array().unwrap().len(), 5);
}

#[test]
fn check_prints_text() {
    let out = bin().arg("check").arg(root().join("scenes/urban.toml")).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("N = 300 slots"), "{text}");
}

#[test]
fn bad_scene_gives_one_line_error_and_nonzero_exit() {
    let path = root().join("tests/scenes/bad_epsilon_one.toml");
    let out = bin().arg("check").arg(&path).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("covertness.epsilon"));
    let missing = bin().args(["check", "/nonexistent/scene.toml"]).output().unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/scene.toml"));
}

/// A 40-slot version of the paper scene that plans in well under a second.
fn small_scene_file(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/paper.toml")).unwrap()
        .replace("duration_s = 30.0", "duration_s = 10.0")
        .replace("slot_s = 0.1 ", "slot_s = 0.25 ")
        .replace("start_m = [100.0, 0.0, 50.0]", "start_m = [14.0, 0.0, 50.0]")
        .replace("start_m = [80.0, 0.0, 50.0]", "start_m = [3.0, 0.0, 50.0]")
        .replace("p_total_w = 40.0", "p_total_w = 5.0");
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn plan_then_verify_and_tampered_plan_fails() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let plan = dir.path().join("plan.json");
    let out = bin().arg("plan").arg(&scene).args(["--scheme", "jtcd", "--out"]).arg(&plan).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("verify: passed"));
    // Progress goes to stderr as plain lines when not on a terminal.
    assert!(String::from_utf8_lossy(&out.stderr).contains("iteration 1"));
    let ok = bin().arg("verify").arg(&scene).arg(&plan).output().unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stdout));
    assert!(String::from_utf8_lossy(&ok.stdout).contains("all constraints hold"));

    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&plan).unwrap()).unwrap();
    v["slots"][3]["p_a"] = serde_json::json!(0.9);
    let tampered = dir.path().join("tampered.json");
    std::fs::write(&tampered, serde_json::to_vec(&v).unwrap()).unwrap();
    let bad = bin().arg("verify").arg(&scene).arg(&tampered).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stdout).contains("VIOLATED"));

    // A plan for another scene (slot count differs) is a clear one-line error.
    let other = bin().arg("verify").arg(root().join("scenes/paper.toml")).arg(&plan).output().unwrap();
    assert!(!other.status.success());
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("40 slots") && err.contains("300"), "{err}");
    // Not a plan at all.
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"slots\": 3}").unwrap();
    let j = bin().arg("verify").arg(&scene).arg(&junk).output().unwrap();
    assert!(!j.status.success() && String::from_utf8_lossy(&j.stderr).contains("not a plan"));
}
