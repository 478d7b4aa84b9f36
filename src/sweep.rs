//! Sweeps: one base scene, a product of values for any of its fields, a list of schemes, and
//! for every (point, scheme) a plan (and optionally the twin's flight of it) and one row of
//! `results.csv`.
//!
//! A sweep folder holds `sweep.json` (what was swept), `points/<id>/` (each point's scene,
//! plans, reports and `result.json`, the point's rows, written last) and `results.csv` /
//! `timings.csv` assembled from the points in order. `results.csv` depends on nothing but the
//! sweep file and the base scene: not on the number of jobs, the sharding or the wall time
//! (those go to `timings.csv`), so shards merged with [`merge`] give the one-machine file byte
//! for byte.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::WriteError;
use crate::pipeline::{Fly, Outputs, Pipeline, PipelineError};
use crate::plan::{Plan, Scheme};
use crate::scene::{Scene, SceneError, MAX_SCENE_BYTES};
use crate::settings::SolverSettings;
use crate::twin;
use crate::twin::Report;

/// The most points one sweep may have.
pub const MAX_POINTS: usize = 100_000;

/// What a sweep does at each point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Action {
    #[serde(rename = "plan")]
    Plan,
    #[serde(rename = "plan+simulate")]
    PlanSimulate,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    scene: PathBuf,
    schemes: Vec<Scheme>,
    #[serde(rename = "do", default = "default_action")]
    action: Action,
    #[serde(default)]
    axes: toml::Table,
    /// The axes `--quick` uses instead (fewer points); absent axes keep their full values.
    #[serde(default)]
    quick: Option<QuickFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct QuickFile {
    axes: toml::Table,
}

fn default_action() -> Action {
    Action::Plan
}

/// A sweep that could not be read or run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{file}: {problem}")]
    File { file: PathBuf, problem: String },
    #[error("{0}")]
    Output(String),
}

/// One swept field: its dotted TOML path in the scene and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub path: String,
    pub values: Vec<toml::Value>,
}

/// A loaded sweep: the base scene's text and the product of the axes.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub source: PathBuf,
    pub base: toml::Table,
    pub schemes: Vec<Scheme>,
    pub action: Action,
    /// In the order of their paths; the last varies fastest through the points.
    pub axes: Vec<Axis>,
}

/// One point of the product.
#[derive(Debug, Clone)]
pub struct Point {
    pub index: usize,
    /// One value per axis.
    pub values: Vec<toml::Value>,
}

impl Point {
    /// The point's folder name: its index, zero-padded so that folders sort in order.
    pub fn id(&self) -> String {
        format!("{:04}", self.index)
    }
}

/// One (point, scheme) row of `results.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub scheme: Scheme,
    pub error: Option<RowError>,
    pub maee: Option<f64>,
    pub mact_bps: Option<f64>,
    pub apc_w: Option<f64>,
    pub covert_slot_fraction: Option<f64>,
    pub verified: Option<bool>,
}

/// Why a row has no result, or one that cannot be trusted, by the stage that said so; the
/// messages are in the user's terms (a failed plan's solver status is in the point's
/// `SCHEME.error.txt`). `results.csv` has its text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case", tag = "stage", content = "message")]
pub enum RowError {
    /// The point's scene could not be written or is invalid (the file and field named).
    #[error("{0}")]
    Scene(String),
    #[error("plan: {0}")]
    Plan(String),
    /// The plan was made but fails the verifier: its numbers stand in the row, untrusted.
    #[error("the plan fails verify")]
    Unverified,
    #[error("simulate: {0}")]
    Simulate(String),
}

/// Wall times of one (point, scheme), for `timings.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    pub scheme: Scheme,
    pub plan_s: f64,
    pub simulate_s: Option<f64>,
}

/// A finished point, as `points/<id>/result.json` holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    pub index: usize,
    /// What the point's outputs were computed from (scene text, schemes, action): a point
    /// whose key differs from the sweep's is run again, not resumed.
    pub key: String,
    pub values: Vec<String>,
    pub rows: Vec<Row>,
    pub timings: Vec<Timing>,
}

impl PointResult {
    /// One line for the progress display: the point's values and each scheme's mAEE or error.
    pub fn to_line(&self) -> String {
        let cells: Vec<String> = self
            .rows
            .iter()
            .map(|row| match (&row.error, row.maee) {
                (None, Some(m)) => format!("{} {m:.2} bits/J", row.scheme.name()),
                (e, _) => {
                    format!("{} error: {}", row.scheme.name(), e.as_ref().map(ToString::to_string).unwrap_or_default())
                }
            })
            .collect();
        format!("point {:04} ({}): {}", self.index, self.values.join(", "), cells.join("; "))
    }
}

/// `sweep.json`: what a sweep folder holds, so that shards can be checked before a merge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub sweep: String,
    pub axes: Vec<String>,
    pub schemes: Vec<Scheme>,
    pub action: Action,
    /// Every point's key, in order (the whole sweep's, whatever the shard).
    pub keys: Vec<String>,
    /// `[I, N]`: this folder holds the points I, I+N, I+2N…; None for all of them.
    pub shard: Option<[usize; 2]>,
}

impl Sweep {
    /// Reads a sweep file and its base scene (relative to the sweep file); `quick` takes the
    /// file's `[quick.axes]` in place of the axes they name.
    pub fn load(path: &Path, quick: bool) -> Result<Sweep, SweepError> {
        let err = |problem: String| SweepError::File { file: path.to_path_buf(), problem };
        let text = crate::io::read_limited(path, MAX_SCENE_BYTES).map_err(|e| err(format!("cannot read: {e}")))?;
        let de = toml::Deserializer::parse(&text).map_err(|e| err(e.message().trim().replace('\n', " ")))?;
        let file: SweepFile = serde_path_to_error::deserialize(de)
            .map_err(|e| err(format!("field `{}`: {}", e.path(), e.inner().message().trim())))?;
        if file.schemes.is_empty() {
            return Err(err("field `schemes`: give at least one scheme".into()));
        }
        let mut table = file.axes;
        if quick {
            match file.quick {
                Some(q) => table.extend(q.axes),
                None => return Err(err("--quick: the file has no `[quick.axes]`".into())),
            }
        }
        let mut axes = Vec::new();
        for (axis, values) in table {
            let values = match values {
                toml::Value::Array(v) if !v.is_empty() => v,
                _ => return Err(err(format!("field `axes.\"{axis}\"`: give a non-empty array of values"))),
            };
            if axis.split('.').any(|k| k.is_empty()) {
                return Err(err(format!("field `axes.\"{axis}\"`: not a dotted path of scene fields")));
            }
            axes.push(Axis { path: axis, values });
        }
        let points: usize =
            axes.iter().map(|a| a.values.len()).try_fold(1usize, |n, k| n.checked_mul(k)).unwrap_or(usize::MAX);
        if points > MAX_POINTS {
            return Err(err(format!("the axes make {points} points, more than the {MAX_POINTS} a sweep may have")));
        }
        let scene_path = path.parent().unwrap_or(Path::new(".")).join(&file.scene);
        let scene_text = crate::io::read_limited(&scene_path, MAX_SCENE_BYTES)
            .map_err(|e| err(format!("field `scene`: {}: {e}", scene_path.display())))?;
        let base: toml::Table = toml::from_str(&scene_text)
            .map_err(|e| err(format!("field `scene`: {}: {}", scene_path.display(), e.message().trim())))?;
        // An axis must name fields of the scene: set alone at its first value, it may make the
        // scene invalid (an error row), but not unknown to the schema (every row an error).
        for axis in &axes {
            let mut table = base.clone();
            let unknown = match set(&mut table, &axis.path, &axis.values[0]) {
                Err(e) => Some(e),
                Ok(()) => match Scene::from_toml_str(&toml::to_string(&table).unwrap_or_default(), &scene_path) {
                    Err(SceneError::Parse { field, problem, .. }) if problem.starts_with("unknown field") => {
                        Some(format!("`{field}`: {problem}"))
                    }
                    _ => None,
                },
            };
            if let Some(problem) = unknown {
                return Err(err(format!("field `axes.\"{}\"` names no field of the scene: {problem}", axis.path)));
            }
        }
        Ok(Sweep { source: path.to_path_buf(), base, schemes: file.schemes, action: file.action, axes })
    }

    /// Every point of the product, the last axis varying fastest.
    pub fn points(&self) -> Vec<Point> {
        let total: usize = self.axes.iter().map(|a| a.values.len()).product();
        (0..total)
            .map(|index| {
                let mut rest = index;
                let mut values = vec![toml::Value::Boolean(false); self.axes.len()];
                for (i, axis) in self.axes.iter().enumerate().rev() {
                    values[i] = axis.values[rest % axis.values.len()].clone();
                    rest /= axis.values.len();
                }
                Point { index, values }
            })
            .collect()
    }

    /// The scene text of a point: the base with the point's values set (a table value is
    /// merged into a table field, key by key).
    pub fn scene_text(&self, point: &Point) -> Result<String, String> {
        let mut table = self.base.clone();
        for (axis, value) in self.axes.iter().zip(&point.values) {
            set(&mut table, &axis.path, value)?;
        }
        toml::to_string(&table).map_err(|e| format!("the point's scene cannot be written: {e}"))
    }

    /// A point's key: FNV-1a of its scene text, the schemes and the action.
    pub fn key(&self, point: &Point) -> String {
        let text = format!("{:?}|{:?}|{:?}", self.scene_text(point), self.schemes, self.action);
        crate::io::fnv1a_hex(&text)
    }

    pub fn manifest(&self, shard: Option<[usize; 2]>) -> Manifest {
        Manifest {
            sweep: self.source.display().to_string(),
            axes: self.axes.iter().map(|a| a.path.clone()).collect(),
            schemes: self.schemes.clone(),
            action: self.action,
            keys: self.points().iter().map(|p| self.key(p)).collect(),
            shard,
        }
    }

    /// Plans (and flies) every scheme at one point. Nothing here fails the sweep: an invalid
    /// scene, a failed plan or a refused flight is an error row.
    pub fn run_point(&self, point: &Point, folder: &Path) -> Result<PointResult, SweepError> {
        std::fs::create_dir_all(folder).map_err(|e| output(e, folder))?;
        let values = point.values.iter().map(value_text).collect();
        let key = self.key(point);
        // Errors name the point's scene relative to the sweep folder, so that the rows do
        // not depend on where the folder is.
        let origin = PathBuf::from(format!("points/{}/scene.toml", point.id()));
        let scene = self
            .scene_text(point)
            .and_then(|text| {
                let path = folder.join("scene.toml");
                crate::io::write_atomic(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
                Scene::from_toml_str(&text, &origin).map_err(|e| e.to_string())
            })
            .map_err(RowError::Scene);
        let mut rows = Vec::new();
        let mut timings = Vec::new();
        for &scheme in &self.schemes {
            let (row, timing) = match &scene {
                Err(e) => (Row::error(scheme, e.clone()), Timing { scheme, plan_s: 0.0, simulate_s: None }),
                Ok((scene, solver)) => self.run_scheme(scene, solver, scheme, folder)?,
            };
            rows.push(row);
            timings.push(timing);
        }
        let result = PointResult { index: point.index, key, values, rows, timings };
        let path = folder.join("result.json");
        crate::io::write_json(&path, &result).map_err(|e| output(e, &path))?;
        Ok(result)
    }

    fn run_scheme(
        &self,
        scene: &Scene,
        solver: &SolverSettings,
        scheme: Scheme,
        folder: &Path,
    ) -> Result<(Row, Timing), SweepError> {
        let fly = match self.action {
            Action::PlanSimulate => Fly::Verified(twin::Options::default()),
            _ => Fly::No,
        };
        let mut files = PointFiles { folder, scheme, start: std::time::Instant::now(), planned_at: None };
        let run = Pipeline { scene, solver, scheme, fly }.run(&mut [], &|_, _| {}, &mut files);
        let done = files.start.elapsed().as_secs_f64();
        let plan_s = files.planned_at.unwrap_or(done);
        let mut timing = Timing { scheme, plan_s, simulate_s: None };
        let run = match run {
            Ok(run) => run,
            Err(PipelineError::Output(e)) => return Err(SweepError::Output(e.to_string())),
            Err(PipelineError::Plan(e)) => {
                // The row and the progress line in the user's terms; the solver's status
                // beside the point's other outputs.
                let path = folder.join(format!("{}.error.txt", scheme.name()));
                crate::io::write_atomic(&path, format!("{e}\n").as_bytes()).map_err(|x| output(x, &path))?;
                return Ok((Row::error(scheme, RowError::Plan(e.plain())), timing));
            }
        };
        let verified = run.verification.passed;
        let mut row = Row {
            scheme,
            error: (!verified).then_some(RowError::Unverified),
            maee: Some(run.plan.metrics.maee),
            mact_bps: Some(run.plan.metrics.mact_bps),
            apc_w: Some(run.plan.metrics.apc_w),
            covert_slot_fraction: None,
            verified: Some(verified),
        };
        if let Some(flown) = run.flown {
            timing.simulate_s = Some(done - plan_s);
            match flown {
                Ok((report, _)) => row.covert_slot_fraction = Some(report.summary.covert_slot_fraction),
                Err(e) => row.error = Some(RowError::Simulate(e.to_string())),
            }
        }
        Ok((row, timing))
    }
}

/// A point's files for one scheme: `SCHEME.plan.json` and `SCHEME.report.json`, and when the
/// plan was done (for timings.csv).
struct PointFiles<'a> {
    folder: &'a Path,
    scheme: Scheme,
    start: std::time::Instant,
    planned_at: Option<f64>,
}

impl Outputs for PointFiles<'_> {
    fn plan(&mut self, plan: &Plan) -> Result<(), WriteError> {
        self.planned_at = Some(self.start.elapsed().as_secs_f64());
        crate::io::save_json(&self.folder.join(format!("{}.plan.json", self.scheme.name())), plan)
    }
    fn report(&mut self, report: &Report) -> Result<(), WriteError> {
        crate::io::save_json(&self.folder.join(format!("{}.report.json", self.scheme.name())), report)
    }
}

impl Row {
    fn error(scheme: Scheme, error: RowError) -> Row {
        Row {
            scheme,
            error: Some(error),
            maee: None,
            mact_bps: None,
            apc_w: None,
            covert_slot_fraction: None,
            verified: None,
        }
    }
}

/// An output that could not be written, named by its path.
fn output(e: std::io::Error, path: &Path) -> SweepError {
    SweepError::Output(WriteError { path: path.to_path_buf(), source: e }.to_string())
}

/// Which points a run covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Whether a run of this shard (or of the whole sweep, `None`) covers point `index`.
    pub fn covers(shard: Option<Shard>, index: usize) -> bool {
        shard.is_none_or(|s| index % s.count == s.index)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: give I/N, e.g. 0/2"))?;
        let index: usize = i.trim().parse().map_err(|_| format!("`{s}`: I is not a count"))?;
        let count: usize = n.trim().parse().map_err(|_| format!("`{s}`: N is not a count"))?;
        if count == 0 || index >= count {
            return Err(format!("`{s}`: need 0 ≤ I < N"));
        }
        Ok(Shard { index, count })
    }
}

/// What happened to one point in a run (for progress).
pub struct Progress<'a> {
    pub done: usize,
    pub total: usize,
    pub result: &'a PointResult,
    /// Whether it was resumed from a complete earlier output rather than run.
    pub resumed: bool,
}

/// Runs a sweep (or its shard) into `out`, `jobs` points at a time, skipping the points whose
/// `result.json` is complete and belongs to this sweep; writes `sweep.json`, `results.csv`
/// and `timings.csv` of the points covered.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    shard: Option<Shard>,
    jobs: usize,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Vec<PointResult>, SweepError> {
    use rayon::prelude::*;
    check_out(out)?;
    std::fs::create_dir_all(out.join("points")).map_err(|e| output(e, out))?;
    let manifest = sweep.manifest(shard.map(|s| [s.index, s.count]));
    let path = out.join("sweep.json");
    crate::io::write_json(&path, &manifest).map_err(|e| output(e, &path))?;
    let points: Vec<Point> = sweep.points().into_iter().filter(|p| Shard::covers(shard, p.index)).collect();
    let total = points.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| SweepError::Output(format!("cannot start {jobs} jobs: {e}")))?;
    let results: Result<Vec<PointResult>, SweepError> = pool.install(|| {
        points
            .par_iter()
            .with_max_len(1)
            .map(|point| {
                let folder = out.join("points").join(point.id());
                let key = &manifest.keys[point.index];
                let (result, resumed) = match read_result(&folder) {
                    Some(r) if &r.key == key && r.index == point.index => (r, true),
                    _ => (sweep.run_point(point, &folder)?, false),
                };
                let done = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                progress(Progress { done, total, result: &result, resumed });
                Ok(result)
            })
            .collect()
    });
    let results = results?;
    write_tables(out, &manifest.axes, &results)?;
    Ok(results)
}

/// Where a sweep may write: a new folder, an empty one, or an earlier sweep's output (it holds
/// `sweep.json`), never through a symbolic link (which could lead out of the tree) and never
/// into a folder of the user's files.
pub fn check_out(out: &Path) -> Result<(), SweepError> {
    let refuse = |problem: String| Err(SweepError::Output(format!("--out {}: {problem}", out.display())));
    for path in [out.to_path_buf(), out.join("points")] {
        if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_symlink()) {
            return refuse(format!("{} is a symbolic link: give a real folder", path.display()));
        }
    }
    let entries = match std::fs::read_dir(out) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return refuse(format!("cannot be read as a folder: {e}")),
    };
    let mut names: Vec<String> =
        entries.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    if names.is_empty() || names.iter().any(|n| n == "sweep.json") {
        return Ok(());
    }
    names.sort();
    let more = if names.len() > 5 { format!(" and {} more", names.len() - 5) } else { String::new() };
    names.truncate(5);
    refuse(format!("holds files that are not a sweep's output ({}{more}): give a new or empty folder, or an earlier sweep's output", names.join(", ")))
}

/// A point's `result.json`, where the point is complete: every plan and report its rows
/// speak of is still there (a deleted plan makes the point one to run again, and one a merge
/// counts as missing).
fn read_result(folder: &Path) -> Option<PointResult> {
    let text = std::fs::read_to_string(folder.join("result.json")).ok()?;
    let result: PointResult = serde_json::from_str(&text).ok()?;
    let present = |scheme: Scheme, what: &str| folder.join(format!("{}.{what}.json", scheme.name())).is_file();
    let whole = result.rows.iter().all(|r| {
        (r.maee.is_none() || present(r.scheme, "plan"))
            && (r.covert_slot_fraction.is_none() || present(r.scheme, "report"))
    });
    whole.then_some(result)
}

/// Joins shard folders into `out`: checks they are shards of one sweep that together cover
/// every point once, copies the points and writes the tables as the one-machine run does.
pub fn merge(shards: &[PathBuf], out: &Path) -> Result<Vec<PointResult>, SweepError> {
    check_out(out)?;
    let fail = |dir: &Path, problem: String| SweepError::File { file: dir.to_path_buf(), problem };
    let mut manifests = Vec::new();
    for dir in shards {
        let path = dir.join("sweep.json");
        let text =
            std::fs::read_to_string(&path).map_err(|e| fail(dir, format!("not a sweep folder (sweep.json: {e})")))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| fail(dir, format!("sweep.json: {e}")))?;
        manifests.push(m);
    }
    let Some(first) = manifests.first().cloned() else {
        return Err(SweepError::Output("sweep merge: name at least one shard folder".into()));
    };
    // The output may not be one of the inputs (or hold or lie in one): its tables would be
    // rewritten from under the merge.
    let canonical = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let target = canonical(out);
    for dir in shards {
        let d = canonical(dir);
        if target.starts_with(&d) || d.starts_with(&target) {
            return Err(fail(
                dir,
                format!("is, holds or lies in the merge's output {}: merge into a new folder", out.display()),
            ));
        }
    }
    for (dir, m) in shards.iter().zip(&manifests) {
        if (&m.axes, &m.schemes, m.action, &m.keys) != (&first.axes, &first.schemes, first.action, &first.keys) {
            return Err(fail(
                dir,
                format!(
                    "is a shard of another sweep than {} (axes, schemes, action or points differ)",
                    shards[0].display()
                ),
            ));
        }
    }
    let mut owner: BTreeMap<usize, (&PathBuf, PointResult)> = BTreeMap::new();
    for dir in shards {
        let Ok(entries) = std::fs::read_dir(dir.join("points")) else { continue };
        let mut names: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        names.sort();
        for folder in names {
            let Some(r) = read_result(&folder) else { continue };
            if first.keys.get(r.index) != Some(&r.key) {
                continue;
            }
            if let Some((other, _)) = owner.get(&r.index) {
                return Err(fail(dir, format!("point {:04} is also in {}", r.index, other.display())));
            }
            owner.insert(r.index, (dir, r));
        }
    }
    let missing: Vec<String> =
        (0..first.keys.len()).filter(|i| !owner.contains_key(i)).map(|i| format!("{i:04}")).collect();
    if !missing.is_empty() {
        let shown = missing.iter().take(10).cloned().collect::<Vec<_>>().join(", ");
        return Err(SweepError::Output(format!(
            "sweep merge: {} of {} points have no complete output in the shards given: {shown}{}",
            missing.len(),
            first.keys.len(),
            if missing.len() > 10 { ", …" } else { "" }
        )));
    }
    for (index, (dir, _)) in &owner {
        let from = dir.join("points").join(format!("{index:04}"));
        let to = out.join("points").join(format!("{index:04}"));
        if from != to {
            copy_folder(&from, &to).map_err(|e| output(e, &to))?;
        }
    }
    let manifest = Manifest { shard: None, ..first };
    let path = out.join("sweep.json");
    crate::io::write_json(&path, &manifest).map_err(|e| output(e, &path))?;
    let results: Vec<PointResult> = owner.into_values().map(|(_, r)| r).collect();
    write_tables(out, &manifest.axes, &results)?;
    Ok(results)
}

fn copy_folder(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    let mut names: Vec<_> = std::fs::read_dir(from)?.filter_map(|e| e.ok()).collect();
    names.sort_by_key(|e| e.file_name());
    for e in names {
        if e.file_type()?.is_file() {
            let bytes = std::fs::read(e.path())?;
            crate::io::write_atomic(&to.join(e.file_name()), &bytes)?;
        }
    }
    Ok(())
}

/// `results.csv` and `timings.csv` of `results` (sorted by point), written whole.
fn write_tables(out: &Path, axes: &[String], results: &[PointResult]) -> Result<(), SweepError> {
    let mut sorted: Vec<&PointResult> = results.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let path = out.join("results.csv");
    crate::io::write_atomic(&path, results_csv(axes, &sorted).as_bytes())
        .map_err(|e| SweepError::Output(format!("{}: {e}", path.display())))?;
    let path = out.join("timings.csv");
    crate::io::write_atomic(&path, timings_csv(&sorted).as_bytes())
        .map_err(|e| SweepError::Output(format!("{}: {e}", path.display())))?;
    Ok(())
}

/// The columns of `results.csv` after `point`, `scheme` and the axes.
pub const RESULT_COLUMNS: [&str; 7] =
    ["status", "error", "maee", "mact_bps", "apc_w", "covert_slot_fraction", "verified"];

fn results_csv(axes: &[String], results: &[&PointResult]) -> String {
    let mut header: Vec<String> = vec!["point".into(), "scheme".into()];
    header.extend(axes.iter().cloned());
    header.extend(RESULT_COLUMNS.iter().map(|s| s.to_string()));
    let mut text = csv_line(&header);
    let num = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    for r in results {
        for row in &r.rows {
            let mut cells = vec![format!("{:04}", r.index), row.scheme.name().to_string()];
            cells.extend(r.values.iter().cloned());
            cells.push(if row.error.is_some() { "error" } else { "ok" }.into());
            cells.push(row.error.as_ref().map(ToString::to_string).unwrap_or_default());
            cells.extend([num(row.maee), num(row.mact_bps), num(row.apc_w), num(row.covert_slot_fraction)]);
            cells.push(row.verified.map_or(String::new(), |v| v.to_string()));
            text.push_str(&csv_line(&cells));
        }
    }
    text
}

fn timings_csv(results: &[&PointResult]) -> String {
    let mut text = csv_line(&["point".into(), "scheme".into(), "plan_s".into(), "simulate_s".into()]);
    for r in results {
        for t in &r.timings {
            text.push_str(&csv_line(&[
                format!("{:04}", r.index),
                t.scheme.name().into(),
                format!("{:.3}", t.plan_s),
                t.simulate_s.map_or(String::new(), |s| format!("{s:.3}")),
            ]));
        }
    }
    text
}

/// One CSV line (RFC 4180 quoting where a cell needs it).
fn csv_line(cells: &[String]) -> String {
    let quoted: Vec<String> = cells
        .iter()
        .map(|c| if c.contains([',', '"', '\n', '\r']) { format!("\"{}\"", c.replace('"', "\"\"")) } else { c.clone() })
        .collect();
    format!("{}\n", quoted.join(","))
}

/// An axis value as its `results.csv` cell: strings bare, everything else as TOML.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Table(t) => {
            let inner: Vec<String> = t.iter().map(|(k, v)| format!("{k} = {}", value_text(v))).collect();
            format!("{{{}}}", inner.join(", "))
        }
        other => other.to_string(),
    }
}

/// Sets the field at a dotted path, creating tables on the way; a table value is merged into
/// a table field key by key.
fn set(table: &mut toml::Table, path: &str, value: &toml::Value) -> Result<(), String> {
    let (head, rest) = match path.split_once('.') {
        Some((h, r)) => (h, Some(r)),
        None => (path, None),
    };
    match rest {
        Some(rest) => {
            let next = table.entry(head.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            match next {
                toml::Value::Table(t) => set(t, rest, value),
                _ => Err(format!("axis `{path}`: `{head}` is not a table in the scene")),
            }
        }
        None => {
            match (table.get_mut(head), value) {
                (Some(toml::Value::Table(old)), toml::Value::Table(new)) => {
                    for (k, v) in new {
                        set(old, k, v)?;
                    }
                }
                _ => {
                    table.insert(head.to_string(), value.clone());
                }
            }
            Ok(())
        }
    }
}
