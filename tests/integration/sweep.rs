//! The sweep engine: results.csv independent of jobs and sharding, error rows, resume.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use covert_twin::sweep::{self, Shard, Sweep};

/// A folder with the small scene and a sweep over it: 3 ε values (one invalid) × 2 IRS sizes.
fn sweep_folder(action: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("small.toml"), common::small_scene_text(0.01)).unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        format!(
            r#"scene = "small.toml"
schemes = ["cd", "jtcd"]
do = "{action}"
[axes]
"covertness.epsilon" = [0.01, 1.5, 0.03]
"irs" = [{{lx = 5, ly = 6}}, {{lx = 3, ly = 3}}]
"solver.starts" = [1]
"simulation.trials" = [400]
[quick.axes]
"covertness.epsilon" = [0.02]
"#
        ),
    )
    .unwrap();
    (dir, file)
}

fn quiet(_: sweep::Progress<'_>) {}

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("results.csv")).unwrap()
}

#[test]
fn results_csv_is_the_same_with_one_or_two_jobs_and_as_merged_shards() {
    let (dir, file) = sweep_folder("plan");
    let s = Sweep::load(&file, false).unwrap();
    assert_eq!(s.points().len(), 6);
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let results = sweep::run(&s, &one, None, 1, &quiet).unwrap();
    sweep::run(&s, &two, None, 2, &quiet).unwrap();
    assert_eq!(csv(&one), csv(&two));
    let shards: Vec<PathBuf> = (0..2).map(|i| dir.path().join(format!("shard{i}"))).collect();
    for (i, d) in shards.iter().enumerate() {
        let r = sweep::run(&s, d, Some(Shard { index: i, count: 2 }), 1, &quiet).unwrap();
        assert!(r.iter().all(|p| p.index % 2 == i));
    }
    let merged = dir.path().join("merged");
    sweep::merge(&shards, &merged).unwrap();
    assert_eq!(csv(&one), csv(&merged));
    // The merged folder is complete: every point's plans were copied.
    assert!(merged.join("points/0001/jtcd.plan.json").is_file());

    // 12 rows plus the header; the ε = 1.5 points are error rows naming the field.
    let text = csv(&one);
    assert_eq!(text.lines().count(), 13);
    assert!(
        text.starts_with("point,scheme,covertness.epsilon,irs,simulation.trials,solver.starts,status,error,maee,"),
        "{text}"
    );
    let errors: Vec<&str> = text.lines().skip(1).filter(|l| l.contains(",error,")).collect();
    assert_eq!(errors.len(), 4, "{text}");
    assert!(errors.iter().all(|l| l.contains("1.5") && l.contains("covertness.epsilon")), "{errors:?}");
    // The rows say which stage refused them (issue 37: the error was a bare string).
    let stages: Vec<&sweep::RowError> = results.iter().flat_map(|p| &p.rows).filter_map(|r| r.error.as_ref()).collect();
    assert_eq!(stages.len(), 4);
    assert!(
        stages.iter().all(|e| matches!(e, sweep::RowError::Scene(m) if m.contains("covertness.epsilon"))),
        "{stages:?}"
    );
    let refused = results.iter().find(|p| p.rows.iter().any(|r| r.error.is_some())).expect("an error point");
    let json = std::fs::read_to_string(one.join(format!("points/{:04}/result.json", refused.index))).unwrap();
    assert!(json.contains("\"stage\"") && json.contains("\"scene\""), "{json}");
    // Every other row is a verified plan; JTCD is never worse than CD at a point.
    for point in ["0000", "0001", "0004", "0005"] {
        let maee = |scheme: &str| -> f64 {
            let line = text.lines().find(|l| l.starts_with(&format!("{point},{scheme},"))).unwrap();
            assert!(line.ends_with(",true"), "{line}");
            line.split(',').rev().nth(4).unwrap().parse().unwrap()
        };
        assert!(maee("jtcd") >= maee("cd") * (1.0 - 1e-9), "point {point}");
    }
}

#[test]
fn merge_refuses_missing_points_and_other_sweeps() {
    let (dir, file) = sweep_folder("plan");
    let mut s = Sweep::load(&file, false).unwrap();
    let a = dir.path().join("a");
    sweep::run(&s, &a, Some(Shard { index: 0, count: 2 }), 1, &quiet).unwrap();
    let e = sweep::merge(std::slice::from_ref(&a), &dir.path().join("m")).unwrap_err().to_string();
    assert!(e.contains("3 of 6 points") && e.contains("0001"), "{e}");
    // A shard of a sweep with other schemes is not merged in.
    s.schemes.pop();
    let b = dir.path().join("b");
    sweep::run(&s, &b, Some(Shard { index: 1, count: 2 }), 1, &quiet).unwrap();
    let e = sweep::merge(&[a, b], &dir.path().join("m")).unwrap_err().to_string();
    assert!(e.contains("another sweep"), "{e}");
}

/// Issue 21.8: a merge counts a point whose plan file was deleted as missing (and a rerun
/// plans it again), and refuses an output that is one of its inputs.
#[test]
fn issue_21_merge_refuses_a_deleted_plan_and_its_own_input_as_output() {
    let (dir, file) = sweep_folder("plan");
    let s = Sweep::load(&file, false).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    sweep::run(&s, &a, Some(Shard { index: 0, count: 2 }), 1, &quiet).unwrap();
    sweep::run(&s, &b, Some(Shard { index: 1, count: 2 }), 1, &quiet).unwrap();
    let e = sweep::merge(&[a.clone(), b.clone()], &a).unwrap_err().to_string();
    assert!(e.contains("merge's output"), "{e}");
    assert!(sweep::merge(&[a.clone(), b.clone()], &dir.path().join("m")).is_ok());
    let plan = std::fs::read_dir(a.join("points/0000"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.to_string_lossy().ends_with(".plan.json"))
        .expect("a plan in point 0");
    std::fs::remove_file(&plan).unwrap();
    let e = sweep::merge(&[a.clone(), b.clone()], &dir.path().join("m2")).unwrap_err().to_string();
    assert!(e.contains("1 of 6 points") && e.contains("0000"), "{e}");
    let rerun = Mutex::new(Vec::new());
    sweep::run(&s, &a, Some(Shard { index: 0, count: 2 }), 1, &|p: sweep::Progress<'_>| {
        rerun.lock().unwrap().push((p.result.index, p.resumed))
    })
    .unwrap();
    assert!(rerun.into_inner().unwrap().contains(&(0, false)), "point 0 was not planned again");
    assert!(plan.is_file());
}

#[test]
fn a_rerun_resumes_complete_points_and_redoes_broken_ones() {
    let (dir, file) = sweep_folder("plan+simulate");
    let s = Sweep::load(&file, true).unwrap();
    // --quick: ε from [quick.axes], the other axes as in the file.
    assert_eq!(s.points().len(), 2);
    let out = dir.path().join("out");
    sweep::run(&s, &out, None, 2, &quiet).unwrap();
    let first = csv(&out);
    assert!(
        first.lines().skip(1).all(|l| l.contains(",ok,,") && l.ends_with(",1,true")),
        "simulated and covert: {first}"
    );
    // A crash mid-write of point 1 (a truncated result.json): only that point runs again.
    std::fs::write(out.join("points/0001/result.json"), "{\"index\": 1, ").unwrap();
    let resumed = Mutex::new(Vec::new());
    sweep::run(&s, &out, None, 1, &|p: sweep::Progress<'_>| resumed.lock().unwrap().push((p.result.index, p.resumed)))
        .unwrap();
    let mut seen = resumed.into_inner().unwrap();
    seen.sort();
    assert_eq!(seen, vec![(0, true), (1, false)]);
    assert_eq!(csv(&out), first);
}

#[test]
fn bad_sweep_files_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("small.toml"), common::small_scene_text(0.01)).unwrap();
    let cases = [
        ("scene = \"small.toml\"\nschemes = []\n", "schemes"),
        ("scene = \"small.toml\"\nschemes = [\"cd\"]\n[axes]\n\"irs.lx\" = 5\n", "axes.\"irs.lx\""),
        ("scene = \"small.toml\"\nschemes = [\"xd\"]\n", "schemes"),
        ("scene = \"none.toml\"\nschemes = [\"cd\"]\n", "scene"),
        ("scene = \"small.toml\"\nschemes = [\"cd\"]\ndo = \"fly\"\n", "do"),
    ];
    for (text, field) in cases {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, text).unwrap();
        let e = Sweep::load(&file, false).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains(field), "{text}: {e}");
    }
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "scene = \"small.toml\"\nschemes = [\"cd\"]\n").unwrap();
    assert!(Sweep::load(&file, true).unwrap_err().to_string().contains("quick"));
}

/// Issue 21.8: an axis that names no field of the scene (a misspelt key, a misspelt key in a
/// table value, a key below a number) is refused when the sweep is read, before any point
/// runs; an axis whose value only makes the scene invalid stays an error row.
#[test]
fn issue_21_an_axis_naming_no_field_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("small.toml"), common::small_scene_text(0.01)).unwrap();
    for (axis, named) in [
        ("\"radio.carier_hz\" = [3e11]", "carier_hz"),
        ("\"solver\" = [{ startz = 1 }]", "startz"),
        ("\"mission.duration_s.x\" = [1]", "duration_s"),
    ] {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, format!("scene = \"small.toml\"\nschemes = [\"cd\"]\n[axes]\n{axis}\n")).unwrap();
        let e = Sweep::load(&file, false).unwrap_err().to_string();
        assert!(e.contains("names no field of the scene") || e.contains("is not a table"), "{axis}: {e}");
        assert!(e.contains(named), "{axis}: {e}");
    }
    let file = dir.path().join("invalid.toml");
    std::fs::write(&file, "scene = \"small.toml\"\nschemes = [\"cd\"]\n[axes]\n\"covertness.epsilon\" = [1.5]\n")
        .unwrap();
    assert!(Sweep::load(&file, false).is_ok(), "an invalid value is a row's error, not the sweep's");
}

/// Issue 21.8: `sweep --out` writes into a new or empty folder or an earlier sweep's output,
/// never into a folder of the user's files and never through a symbolic link.
#[test]
fn issue_21_sweep_out_refuses_a_users_folder_and_a_symlink() {
    let (dir, file) = sweep_folder("plan");
    let s = Sweep::load(&file, true).unwrap();
    let user = dir.path().join("thesis");
    std::fs::create_dir(&user).unwrap();
    std::fs::write(user.join("thesis.tex"), "x").unwrap();
    let e = sweep::run(&s, &user, None, 1, &quiet).unwrap_err().to_string();
    assert!(e.contains("thesis.tex") && e.contains("not a sweep's output"), "{e}");
    assert_eq!(std::fs::read_dir(&user).unwrap().count(), 1, "something was written beside the user's file");
    #[cfg(unix)]
    {
        let elsewhere = tempfile::tempdir().unwrap();
        let link = dir.path().join("link");
        std::os::unix::fs::symlink(elsewhere.path(), &link).unwrap();
        let e = sweep::run(&s, &link, None, 1, &quiet).unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_dir(elsewhere.path()).unwrap().count(), 0);
    }
    // A new folder, then the same folder again (an earlier sweep's output): both fine.
    let out = dir.path().join("out");
    sweep::run(&s, &out, None, 1, &quiet).unwrap();
    sweep::run(&s, &out, None, 1, &quiet).unwrap();
}

/// A point whose plan fails says so in the user's terms, in its row and its progress line
/// (which block, which start), with the solver's status in the point's `SCHEME.error.txt`:
/// before, the row read "plan: all 4 starts failed; the first: scheduling (P1) block:
/// clarabel ended with status MaxIterations (primal residual 1.6e-1)".
#[test]
fn issue_35_a_failed_plan_row_carries_no_solver_words() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("small.toml"), common::small_scene_text(0.01)).unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        "scene = \"small.toml\"\nschemes = [\"jtcd\"]\ndo = \"plan\"\n[axes]\n\"solver.clarabel_max_iter\" = [1]\n",
    )
    .unwrap();
    let s = Sweep::load(&file, false).unwrap();
    let out = dir.path().join("out");
    let results = sweep::run(&s, &out, None, 1, &quiet).unwrap();
    let line = results[0].to_line();
    let table = csv(&out);
    let row = table.lines().nth(1).unwrap().to_string();
    for text in [&line, &row] {
        assert!(text.contains("starts failed") && text.contains("found no usable solution"), "{text}");
        assert!(!text.to_lowercase().contains("clarabel") && !text.contains("MaxIterations"), "{text}");
    }
    let detail = std::fs::read_to_string(out.join("points/0000/jtcd.error.txt")).unwrap();
    assert!(detail.contains("clarabel ended with status MaxIterations"), "{detail}");
    assert!(matches!(&results[0].rows[0].error, Some(sweep::RowError::Plan(_))), "{:?}", results[0].rows[0]);
}
