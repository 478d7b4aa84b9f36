//! The `covert-twin` binary as a user runs it.

use crate::common;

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

/// Regression (issue 35): a link blocked at the start positions printed `-inf` dB (`null` in
/// the JSON) and nothing said "blocked". Now the building is named, in both forms.
#[test]
fn issue_35_check_names_the_building_that_blocks_a_link() {
    let scene = root().join("tests/fixtures/cities/halls.toml");
    let out = bin().arg("check").arg(&scene).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("UIRS→UE 0 blocked by buildings[0]") && !text.contains("inf"), "{text}");
    let out = bin().args(["check", "--json"]).arg(&scene).output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ue0 = &v["links"][0];
    assert_eq!(ue0["cascade_blocked"], serde_json::json!({"link": "uirs_ue", "ue": 0, "building": 0}));
    assert!(ue0["cascaded_gain_db"].is_null() && ue0["sinr_db"].is_null());
    let ue4 = &v["links"][4];
    assert!(ue4["cascaded_gain_db"].as_f64().unwrap().is_finite() && ue4.get("cascade_blocked").is_none());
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
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_epsilon_one.toml");
    std::fs::write(&path, common::small_scene_text(0.01).replace("epsilon = 0.01", "epsilon = 1.0")).unwrap();
    let out = bin().arg("check").arg(&path).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("covertness.epsilon"));
    let missing = bin().args(["check", "/nonexistent/scene.toml"]).output().unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/scene.toml"));
}

fn small_scene_file(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("small.toml");
    std::fs::write(&path, common::small_scene_text(0.01)).unwrap();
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

    // p_a raised 50 % past the covert cap in one slot, and the plan's metrics made true again,
    // so that covertness alone can catch it.
    let (scene_value, _) = covert_twin::Scene::load(&scene).unwrap();
    let mut p = covert_twin::plan::Plan::from_json(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    // (The power moves from the jammer, so that the budget and the boxes still hold.)
    let extra = 0.5 * p.slots[3].p_a;
    p.slots[3].p_a += extra;
    p.slots[3].p_j_hat -= extra;
    p.metrics = p.evaluate(&scene_value);
    let tampered = dir.path().join("tampered.json");
    std::fs::write(&tampered, serde_json::to_vec(&p).unwrap()).unwrap();
    let bad = bin().arg("verify").arg(&scene).arg(&tampered).output().unwrap();
    assert!(!bad.status.success());
    let text = String::from_utf8_lossy(&bad.stdout);
    let violated: Vec<&str> = text.lines().filter(|l| l.contains("VIOLATED")).collect();
    assert!(violated.iter().any(|l| l.starts_with("C7~ covertness") && l.contains("    3  ")), "{text}");
    assert!(violated.iter().all(|l| l.starts_with("C7")), "only covertness may fail: {text}");

    // A plan for another scene is a clear error that names the fields that differ.
    let other = bin().arg("verify").arg(root().join("scenes/paper.toml")).arg(&plan).output().unwrap();
    assert!(!other.status.success());
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(err.contains("another scene") && err.contains("slots (plan: 40, scene: 300)"), "{err}");
    // Not a plan at all.
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"slots\": 3}").unwrap();
    let j = bin().arg("verify").arg(&scene).arg(&junk).output().unwrap();
    assert!(!j.status.success() && String::from_utf8_lossy(&j.stderr).contains("not a plan"));
}

#[test]
fn run_writes_plan_and_report_and_simulate_refuses_foreign_plans() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let out = dir.path().join("out");
    let r =
        bin().arg("run").arg(&scene).args(["--scheme", "cd", "--trials", "500", "--out"]).arg(&out).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(stdout.contains("mAEE (bits/J)") && stdout.contains("covert slots"), "{stdout}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    for key in [
        "maee_planned",
        "maee_flown",
        "covert_slot_fraction",
        "max_accel_mps2",
        "max_speed_mps",
        "min_uav_separation_m",
        "violations",
    ] {
        assert!(report["summary"].get(key).is_some(), "summary lacks {key}");
    }
    assert!(report["summary"]["violations"].is_array());
    assert_eq!(report["trials"], 500);
    assert!(out.join("plan.json").exists());
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());

    let s = bin()
        .arg("simulate")
        .arg(&scene)
        .arg(out.join("plan.json"))
        .args(["--trials", "200", "--seed", "5", "--out"])
        .arg(dir.path().join("r2.json"))
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
    let foreign =
        bin().arg("simulate").arg(root().join("scenes/paper.toml")).arg(out.join("plan.json")).output().unwrap();
    assert!(!foreign.status.success());
    let err = String::from_utf8_lossy(&foreign.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("does not belong to the scene"), "{err}");
}

/// `simulate` refuses a plan that fails verify, listing the violations one per line, and
/// with --allow-violations flies it and says so before anything else.
#[test]
fn simulate_refuses_violating_plans_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let plan = dir.path().join("plan.json");
    let out = bin().arg("plan").arg(&scene).args(["--scheme", "iftr", "--out"]).arg(&plan).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&plan).unwrap()).unwrap();
    v["slots"][3]["p_j_hat"] = serde_json::json!(-0.5);
    std::fs::write(&plan, serde_json::to_vec(&v).unwrap()).unwrap();
    let report = dir.path().join("report.json");
    let out = bin()
        .arg("simulate")
        .arg(&scene)
        .arg(&plan)
        .arg("--out")
        .arg(&report)
        .args(["--trials", "50"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("C6 p̂_j range") && err.contains("--allow-violations"), "{err}");
    assert!(!report.exists(), "a refused plan leaves no report");
    let out = bin()
        .arg("simulate")
        .arg(&scene)
        .arg(&plan)
        .arg("--out")
        .arg(&report)
        .args(["--trials", "50", "--allow-violations"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("WARNING: this plan FAILS verify"), "{text}");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert!(!r["plan_violations"].as_array().unwrap().is_empty());
}

/// Regression (issue 11): `check /dev/zero` read until memory ran out.
#[test]
fn issue_11_check_refuses_endless_input() {
    let out = bin().args(["check", "/dev/zero"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/dev/zero") && err.contains("not a regular file"), "{err}");
}

/// The exit of a child given `limit` to end (killed after it, and then None).
fn wait_at_most(child: &mut std::process::Child, limit: std::time::Duration) -> Option<std::process::ExitStatus> {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < limit {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// Regression (issue 35): every command blocked forever in `open()` on a FIFO without a
/// writer given as a scene, plan, sweep or recording. Now each refuses it (and a folder) at
/// once, naming the path.
#[cfg(unix)]
#[test]
fn issue_35_fifos_and_folders_are_refused_without_blocking() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let fifo = dir.path().join("a_fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let out = dir.path().join("out.json");
    let (run, sweep) = (dir.path().join("run"), dir.path().join("sweep"));
    let (f, s, o) = (fifo.as_os_str(), scene.as_os_str(), out.as_os_str());
    let mut cases: Vec<Vec<&std::ffi::OsStr>> = vec![
        vec!["check".as_ref(), f],
        vec!["plan".as_ref(), f, "--out".as_ref(), o],
        vec!["verify".as_ref(), f, s],
        vec!["verify".as_ref(), s, f],
        vec!["simulate".as_ref(), s, f, "--out".as_ref(), o],
        vec!["run".as_ref(), f, "--out".as_ref(), run.as_os_str()],
        vec!["sweep".as_ref(), f, "--out".as_ref(), sweep.as_os_str()],
        vec!["check".as_ref(), dir.path().as_os_str()],
    ];
    if cfg!(feature = "record") {
        cases.push(vec!["inspect".as_ref(), f]);
    }
    for args in cases {
        let mut child = bin().args(&args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        let status = wait_at_most(&mut child, std::time::Duration::from_secs(20));
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.and_then(|s| s.code()), Some(1), "{args:?} blocked or ended otherwise: {err}");
        assert!(err.contains("not a regular file") && !err.contains("panicked"), "{args:?}: {err}");
    }
}

/// Regression (issue 35): `covert-twin check SCENE | head -1` on a large scene ended with
/// "failed printing to stdout: Broken pipe" and exit 101. Now a closed stdout ends it as it
/// ends a shell tool: by SIGPIPE, nothing on stderr.
#[cfg(unix)]
#[test]
fn issue_35_a_closed_stdout_ends_the_program_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("scenes/paper_drawn_ues.toml")).unwrap();
    let scene = dir.path().join("many.toml");
    std::fs::write(&scene, base.replace("count = 5", "count = 1000")).unwrap();
    // More than a pipe's buffer (64 KiB), so that some write meets the closed end.
    let whole = bin().arg("check").arg(&scene).output().unwrap();
    assert!(whole.status.success() && whole.stdout.len() > 1 << 16, "{}", whole.stdout.len());
    let mut child = bin().arg("check").arg(&scene).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let mut first = [0u8; 16];
    std::io::Read::read_exact(child.stdout.as_mut().unwrap(), &mut first).unwrap();
    drop(child.stdout.take());
    let status = wait_at_most(&mut child, std::time::Duration::from_secs(20)).expect("ends");
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.signal(), Some(libc::SIGPIPE), "{status:?}: {err}");
    assert!(err.is_empty(), "{err}");
}

/// `run` publishes plan, report and recording together: a run that fails after planning
/// leaves the previous set untouched, and no staging folder (not even one a crashed run left
/// behind) stays beside it.
#[test]
fn run_publishes_plan_report_and_recording_together() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let out = dir.path().join("out");
    let stale = dir.path().join(".out.staging-999999999");
    std::fs::create_dir(&stale).unwrap();
    let run = |extra: &[&str]| {
        bin()
            .arg("run")
            .arg(&scene)
            .arg("--out")
            .arg(&out)
            .args(["--starts", "1", "--trials", "50"])
            .args(extra)
            .output()
            .unwrap()
    };
    let first = run(&[]);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let names = ["plan.json", "report.json", "recording.rrd"];
    let before: Vec<Vec<u8>> = names.iter().map(|n| std::fs::read(out.join(n)).unwrap()).collect();
    assert!(!stale.exists(), "a crashed run's staging folder is removed");
    // Fails in the twin, after planning: one trial per hypothesis is refused.
    let failed =
        bin().arg("run").arg(&scene).arg("--out").arg(&out).args(["--starts", "1", "--trials", "1"]).output().unwrap();
    assert!(!failed.status.success());
    let after: Vec<Vec<u8>> = names.iter().map(|n| std::fs::read(out.join(n)).unwrap()).collect();
    assert_eq!(before, after, "the old set must stay whole");
    let leftovers: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// `--out` never replaces a directory or a FIFO, and says so before planning.
#[test]
fn out_never_replaces_a_directory_or_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let folder = dir.path().join("a_folder");
    std::fs::create_dir(&folder).unwrap();
    let fifo = dir.path().join("a_fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    for target in [&folder, &fifo] {
        let t0 = std::time::Instant::now();
        let out = bin().arg("plan").arg(&scene).arg("--out").arg(target).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("not a regular file"), "{err}");
        assert!(t0.elapsed().as_secs_f64() < 5.0, "refused only after planning");
    }
    assert!(folder.is_dir());
    let plan_in_file = dir.path().join("run_target_file");
    std::fs::write(&plan_in_file, "keep").unwrap();
    let out = bin().arg("run").arg(&scene).arg("--out").arg(&plan_in_file).output().unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("not a folder"));
    assert_eq!(std::fs::read_to_string(&plan_in_file).unwrap(), "keep");
}

/// SIGINT or SIGTERM during `run` removes the staging folder being filled: temporary outputs
/// never pile up.
#[test]
fn interrupted_run_leaves_no_partial_outputs() {
    for signal in ["-INT", "-TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut child = bin()
            .arg("run")
            .arg(root().join("scenes/paper.toml"))
            .arg("--out")
            .arg(&out)
            .stderr(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Planning the paper scene takes tens of seconds: the staging folder exists by now.
        let staging = dir.path().join(format!(".out.staging-{}", child.id()));
        let t0 = std::time::Instant::now();
        while !staging.exists() && t0.elapsed().as_secs() < 20 {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        assert!(staging.exists(), "no staging folder appeared");
        std::thread::sleep(std::time::Duration::from_millis(300));
        assert!(Command::new("kill").arg(signal).arg(child.id().to_string()).status().unwrap().success());
        let status = child.wait().unwrap();
        assert!(!status.success());
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert!(left.is_empty(), "{signal}: left {left:?}");
    }
}

/// Runs `run` on the small scene with `--out OUT` from `cwd`, with HOME set to `home`, through
/// the shell (so `~` expands as a user's shell expands it).
fn run_from(cwd: &Path, home: &Path, scene: &Path, out: &str) -> std::process::Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("exec \"$BIN\" run \"$SCENE\" --starts 1 --trials 50 --out {out}"))
        .env("BIN", env!("CARGO_BIN_EXE_covert-twin"))
        .env("SCENE", scene)
        .env("HOME", home)
        .current_dir(cwd)
        .output()
        .unwrap()
}

/// Every file under `dir`, with its bytes.
fn tree(dir: &Path) -> std::collections::BTreeMap<std::path::PathBuf, Vec<u8>> {
    let mut files = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.file_type().unwrap().is_dir() {
                stack.push(e.path());
            } else {
                files.insert(e.path(), std::fs::read(e.path()).unwrap());
            }
        }
    }
    files
}

/// Regression (issue 21.1): `run --out DIR` deleted what the user had in DIR, and `--out`
/// naming the current folder or one above it wiped the tree. A folder holding files this tool
/// did not write is refused before any planning, and nothing in it changes.
#[test]
fn issue_21_run_out_never_deletes_a_users_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let home = dir.path().join("home");
    let work = home.join("work");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::write(home.join(".bashrc"), "keep").unwrap();
    let user = work.join("u");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("thesis.tex"), "x").unwrap();
    // A user's own plan.json, in a folder without the marker, is the user's file too.
    let lookalike = work.join("lookalike");
    std::fs::create_dir(&lookalike).unwrap();
    std::fs::write(lookalike.join("plan.json"), "mine").unwrap();
    let before = tree(dir.path());
    for out in ["u", "lookalike", ".", "..", "~", "~/work"] {
        let t0 = std::time::Instant::now();
        let r = run_from(&work, &home, &scene, out);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "--out {out} was taken: {err}");
        let expected =
            if out == "u" || out == "lookalike" { "did not write" } else { "current folder or one above it" };
        assert!(err.contains(expected) && err.contains("--out"), "--out {out}: {err}");
        assert!(t0.elapsed().as_secs_f64() < 5.0, "--out {out} refused only after planning");
        assert_eq!(tree(dir.path()), before, "--out {out} changed the user's files");
    }
    // `~` elsewhere than above the current folder: refused for its files all the same.
    let r = run_from(dir.path(), &home, &scene, "~");
    assert!(
        !r.status.success() && String::from_utf8_lossy(&r.stderr).contains("did not write (.bashrc, work)"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert_eq!(tree(dir.path()), before);
}

/// An earlier `run`'s folder (marked) is replaced in place; an empty folder is taken; a file
/// the user adds to a run folder makes the next run refuse it rather than remove the file.
#[test]
fn issue_21_run_out_replaces_only_its_own_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let out = dir.path().join("empty");
    std::fs::create_dir(&out).unwrap();
    let first = run_from(dir.path(), dir.path(), &scene, "empty");
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let mut names: Vec<String> =
        std::fs::read_dir(&out).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    let mut expected: Vec<String> = covert_twin::io::RUN_FILES.iter().map(|s| s.to_string()).collect();
    if !cfg!(feature = "record") {
        expected.retain(|n| n != "recording.rrd");
    }
    expected.sort();
    assert_eq!(names, expected);
    let again = run_from(dir.path(), dir.path(), &scene, "empty");
    assert!(again.status.success(), "an earlier run's folder is replaced: {}", String::from_utf8_lossy(&again.stderr));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let refused = run_from(dir.path(), dir.path(), &scene, "empty");
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && err.contains("notes.txt"), "{err}");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert!(out.join("plan.json").exists());
}

/// A file the user puts into the folder while `run` plans is kept: publishing moves it into
/// the new set instead of removing it with the old one.
#[test]
fn issue_21_publish_keeps_a_file_added_while_planning() {
    use covert_twin::io::Staged;
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("out");
    let first = Staged::begin(&target).unwrap();
    std::fs::write(first.path("plan.json"), "old").unwrap();
    first.publish().unwrap();
    let second = Staged::begin(&target).unwrap();
    std::fs::write(second.path("plan.json"), "new").unwrap();
    std::fs::write(target.join("added.txt"), "mine").unwrap();
    second.publish().unwrap();
    assert_eq!(std::fs::read_to_string(target.join("plan.json")).unwrap(), "new");
    assert_eq!(std::fs::read_to_string(target.join("added.txt")).unwrap(), "mine");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
    assert_eq!(left.len(), 1, "{left:?}");
}

/// Regression (issue 21.4): 3 slots and 5 UEs gave "UE 57 cannot be given 1 slots" or ran for
/// minutes. It is refused at once, in the user's terms.
#[test]
fn issue_21_fewer_slots_than_ues_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("three_slots.toml");
    std::fs::write(&path, common::small_scene_text(0.01).replace("duration_s = 10.0", "duration_s = 0.75")).unwrap();
    for starts in ["1", "2"] {
        let t0 = std::time::Instant::now();
        let out = bin()
            .arg("plan")
            .arg(&path)
            .args(["--starts", starts, "--out"])
            .arg(dir.path().join("p.json"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("3 slots cannot serve 5 UEs: mAEE is 0 whatever the plan"),
            "{err}"
        );
        assert!(t0.elapsed().as_secs_f64() < 5.0);
    }
}

/// Regression (issue 21.8): `--jobs` started that many threads whatever the points
/// (`--jobs 100000` on 6 points hung); it is capped at the points and the cores.
#[test]
fn issue_21_sweep_jobs_are_capped_at_the_points() {
    let dir = tempfile::tempdir().unwrap();
    let t0 = std::time::Instant::now();
    let out = bin()
        .args(["sweep"])
        .arg(root().join("scenes/sweeps/ci.toml"))
        .args(["--jobs", "100000", "--out"])
        .arg(dir.path().join("s"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(t0.elapsed().as_secs_f64() < 120.0, "{:?}", t0.elapsed());
}

/// Issue 21.4: on a scene that takes long to plan (500 UEs over 500 slots, the most
/// (slot, UE) pairs the planner takes) `plan` says what it is doing within a second, before
/// the initial points.
#[test]
fn issue_21_a_large_plan_shows_progress_within_a_second() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("scenes/paper_drawn_ues.toml")).unwrap();
    let text = base.replace("count = 5", "count = 500").replace("duration_s = 30.0", "duration_s = 50.0");
    assert!(text.contains("count = 500") && text.contains("duration_s = 50.0"), "the edits did not apply");
    let scene = dir.path().join("big.toml");
    std::fs::write(&scene, text).unwrap();
    let mut child = bin()
        .arg("plan")
        .arg(&scene)
        .args(["--out"])
        .arg(dir.path().join("p.json"))
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut first = String::new();
        let _ = BufReader::new(stderr).read_line(&mut first);
        let _ = tx.send(first);
    });
    let first = rx.recv_timeout(std::time::Duration::from_secs(3));
    let _ = child.kill();
    let _ = child.wait();
    let first = first.expect("nothing on stderr within 3 s");
    assert!(first.contains("planning: 500 UEs over 500 slots"), "{first}");
}

/// Regression (issue 21): `inspect` on a damaged recording panicked inside arrow-ipc (exit 101)
/// and read `/dev/zero` until memory ran out. Now a one-line refusal naming the byte, exit 1,
/// and no panic report on stderr, also where rerun's decoder panics inside.
#[cfg(feature = "record")]
#[test]
fn issue_21_inspect_refuses_damaged_files_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene_file(dir.path());
    let out = dir.path().join("out");
    let run =
        bin().arg("run").arg(&scene).arg("--out").arg(&out).args(["--starts", "1", "--trials", "20"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let whole = std::fs::read(out.join("recording.rrd")).unwrap();
    // A flip that gets past the checks of lengths and makes rerun's decoder panic, caught.
    let panicking = (200..whole.len())
        .map(|i| {
            let mut b = whole.clone();
            b[i] ^= 0x10;
            b
        })
        .find(|b| covert_twin::record::contents(b).is_err_and(|e| e.contains("the decoder failed")))
        .expect("some flip reaches a decoder panic");
    let zero = Path::new("/dev/zero");
    let damaged = dir.path().join("damaged.rrd");
    std::fs::write(&damaged, &panicking).unwrap();
    for (file, want) in [(damaged.as_path(), "the decoder failed"), (zero, "not a regular file")] {
        if !file.exists() {
            continue;
        }
        let o = bin().arg("inspect").arg(file).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{}: {err}", file.display());
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(want) && err.contains(&file.display().to_string()) && !err.contains("panicked"), "{err}");
    }
}

/// Regression (issue 21.7): `simulate --rrd PATH` with PATH refused wrote report.json and then
/// exited 1; every output is now checked before the twin flies, so nothing is written.
#[test]
fn issue_21_simulate_checks_every_output_before_flying() {
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("tests/fixtures/small.toml");
    let plan = dir.path().join("plan.json");
    let out = bin().arg("plan").arg(&scene).args(["--scheme", "iftr", "--out"]).arg(&plan).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // A folder is not a file the recording may replace.
    let folder = dir.path().join("a_folder");
    std::fs::create_dir(&folder).unwrap();
    let report = dir.path().join("report.json");
    let t0 = std::time::Instant::now();
    let out = bin()
        .arg("simulate")
        .arg(&scene)
        .arg(&plan)
        .arg("--out")
        .arg(&report)
        .arg("--rrd")
        .arg(&folder)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("a_folder"), "{err}");
    assert!(!report.exists(), "report.json was written before the refusal");
    assert!(folder.is_dir() && std::fs::read_dir(&folder).unwrap().next().is_none());
    assert!(t0.elapsed().as_secs_f64() < 5.0, "refused only after flying");
}

/// Regression (issue 35): a failed plan's last line said "all 4 starts failed; the first:
/// scheduling and power (P̃3.1, Appendix A) block: clarabel ended with status
/// InsufficientProgress (primal residual 9.0e-2); …". It says what failed and what to change
/// in the user's terms; `--verbose` gives the solver's words.
#[test]
fn issue_35_a_failed_plans_last_line_carries_no_solver_words() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("tests/fixtures/small.toml"))
        .unwrap()
        .replace("\np_total_w = 5.0\n", "\np_total_w = 1e-9\n");
    assert!(text.contains("p_total_w = 1e-9"));
    let scene = dir.path().join("tiny_budget.toml");
    std::fs::write(&scene, text).unwrap();
    let plan = |verbose: bool| {
        let mut c = bin();
        c.args(["plan", "--power-form", "paper", "--schedule-power", "joint", "--starts", "2", "--out"])
            .arg(dir.path().join("plan.json"))
            .arg(&scene);
        if verbose {
            c.arg("--verbose");
        }
        let out = c.output().unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let quiet = plan(false);
    let last = quiet.lines().last().unwrap();
    assert!(
        last.starts_with("error: ")
            && last.contains("all 2 starts failed")
            && last.contains("found no usable solution"),
        "{last}"
    );
    assert!(last.contains("power.p_total_w"), "the hint went with the solver's words: {last}");
    for line in quiet.lines() {
        assert!(!line.contains("clarabel") && !line.contains("residual"), "{line}");
    }
    assert!(plan(true).lines().last().unwrap().contains("clarabel ended with status"));
}

/// Issue 35: a 1 000-UE scene ran for minutes before it said anything and never ended in
/// the time a user waits. A scene with more (slot, UE) pairs than the planner plans in
/// minutes is refused at once, naming the size, the limit and what to change.
#[test]
fn issue_35_a_scene_too_large_to_plan_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("scenes/paper_drawn_ues.toml"))
        .unwrap()
        .replace("\ncount = 5\n", "\ncount = 1000\n")
        .replace("\nduration_s = 30.0 ", "\nduration_s = 100.0 ");
    assert!(text.contains("\ncount = 1000\n") && text.contains("\nduration_s = 100.0 "));
    let scene = dir.path().join("thousand.toml");
    std::fs::write(&scene, text).unwrap();
    let t0 = std::time::Instant::now();
    let out = bin().args(["plan", "--out"]).arg(dir.path().join("plan.json")).arg(&scene).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    let last = stderr.lines().last().unwrap();
    assert!(
        last.contains("1000 UEs over 1000 slots are 1000000 (slot, UE) pairs")
            && last.contains(&covert_twin::planner::bsca::MAX_PAIRS.to_string())
            && last.contains("mission.slot_s"),
        "{last}"
    );
    assert!(t0.elapsed().as_secs_f64() < 20.0, "refused after {:.1} s", t0.elapsed().as_secs_f64());
    assert!(!dir.path().join("plan.json").exists());
}

/// Issue 36: in a scene whose wind has gusts `simulate` flies closed loop by default, and
/// `--open-loop` replays the plan as given; it cannot be asked together with `--replan`.
#[test]
fn issue_36_simulate_closes_the_loop_in_gusts_unless_told_open_loop() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("gusts.toml");
    let wind = "\n[simulation.wind]\nmean_mps = [0.0, 0.0, 0.0]\ngust_std_mps = 1.0\ngust_time_constant_s = 2.0\ndrag_per_s = 0.1\n";
    std::fs::write(&scene, common::small_scene_text(0.01) + wind).unwrap();
    let plan = dir.path().join("plan.json");
    let out = bin().arg("plan").arg(&scene).arg("--out").arg(&plan).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let fly = |extra: &[&str], name: &str| {
        let report = dir.path().join(name);
        let out = bin()
            .arg("simulate")
            .arg(&scene)
            .arg(&plan)
            .args(["--trials", "20"])
            .args(extra)
            .arg("--out")
            .arg(&report)
            .output()
            .unwrap();
        (out, report)
    };
    let (closed, report) = fly(&[], "closed.json");
    assert!(closed.status.success(), "{}", String::from_utf8_lossy(&closed.stderr));
    assert!(
        String::from_utf8_lossy(&closed.stdout).contains("closed loop: "),
        "{}",
        String::from_utf8_lossy(&closed.stdout)
    );
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["closed_loop"]["every_s"], 3.0);
    let (open, report) = fly(&["--open-loop"], "open.json");
    assert!(open.status.success(), "{}", String::from_utf8_lossy(&open.stderr));
    assert!(!String::from_utf8_lossy(&open.stdout).contains("closed loop: "));
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(json.get("closed_loop").is_none_or(|c| c.is_null()), "{}", json["closed_loop"]);
    let (both, _) = fly(&["--open-loop", "--replan", "3"], "both.json");
    assert!(!both.status.success());
    assert!(String::from_utf8_lossy(&both.stderr).contains("--open-loop"), "{}", String::from_utf8_lossy(&both.stderr));
}
