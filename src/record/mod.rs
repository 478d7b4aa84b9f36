//! The Rerun recording: the whole mission as a 3D scene with timelines, written headless.
//!
//! Timelines: `sim_time` (seconds, every physics step), `slot` (the plan's slots) and
//! `bsca_iteration` (the planner's outer iterations). Entities:
//! - `world/…` the 3D scene: ground, zone, buildings, AP, UEs (coloured per slot: Bob in
//!   green, Willies from green to red by their empirical detection error against 1 − ε), both
//!   UAVs as models with their poses, planned trajectories per BSCA iteration, flown trails,
//!   the AP→UIRS→Bob link and the jamming links (width and colour by received power), and a
//!   closed loop's re-planned paths (`world/replan/…` on `sim_time`);
//! - `plots/…` time series: p_a, p̂_j, each UE's ζ* and empirical detection error, speeds,
//!   propulsion power, Bob's rate, mAEE per BSCA iteration;
//! - `summary` a Markdown document with the scene, the scheme and the report's summary.

mod digest;
mod read;

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use rerun::archetypes::{
    Asset3D, Boxes3D, LineStrips3D, Points3D, Scalars, SeriesLines, TextDocument, Transform3D, ViewCoordinates,
};
use rerun::components::{Color, MediaType, Radius};
use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::plan::Plan;
use crate::scene::{Craft, Scene};
use crate::twin::flight::Flight;
use crate::twin::Report;

pub use read::{contents, inspect, Contents};

/// The application id the viewer groups recordings under.
pub const APPLICATION_ID: &str = "covert-twin";

/// The UAV models (made by `examples/make_assets.rs`), compiled in so that a recording never
/// depends on the working directory.
const UIRS_OBJ: &[u8] = include_bytes!("../../assets/uirs.obj");
const UCJ_OBJ: &[u8] = include_bytes!("../../assets/ucj.obj");

/// Why a recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("rerun: {0}")]
    Rerun(String),
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// The file is not a whole recording: empty, truncated, or with a damaged frame.
    #[error("{path}: not a whole recording: {problem}")]
    Damaged { path: PathBuf, problem: String },
    #[error("cannot stream to a viewer: {0} (install one with `pip install rerun-sdk==0.36.3`, the version in .ci/rerun-version)")]
    NoViewer(String),
}

fn rr<E: std::fmt::Display>(e: E) -> RecordError {
    RecordError::Rerun(e.to_string())
}

/// Where the recording goes.
pub enum Sink<'a> {
    /// A `.rrd` file, written whole (temporary file, then rename).
    File(&'a Path),
    /// A viewer spawned (or already running) on this machine.
    Spawn,
}

/// Records the mission to `sink`.
pub fn record(sink: Sink<'_>, scene: &Scene, plan: &Plan, flight: &Flight, report: &Report) -> Result<(), RecordError> {
    // The listeners and the surface as the twin judged them (a Willie that appears in flight
    // among the wardens): the report's indices are that scene's.
    let flown = crate::twin::flown_scene(scene);
    let scene = &flown;
    // A recording id from what was recorded and no wall-clock timeline, so that the same scene,
    // plan and seed give the same recorded data (`rerun rrd compare` agrees); the chunk and
    // row ids inside the file are rerun's own and differ between runs.
    let id = format!("{APPLICATION_ID}-{}-{}-seed{}", scene.name, plan.scheme.name(), report.seed);
    // The batcher flushes on size only, never on a clock, so chunks split the same way every run.
    // The layout is sent as active, not only as the default: a viewer that shows the
    // recording before the blueprint arrives (connected first, or faster than the file
    // loads) fills an active blueprint of its own with heuristics, and a default arriving
    // after that is never shown (docs/viewer/README.md has the screenshots of each path).
    let builder = RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id(id)
        .batcher_config(rerun::log::ChunkBatcherConfig::NEVER)
        .with_blueprint(layout());
    match sink {
        Sink::File(path) => {
            // Recorded to memory and encoded here, so that the file can end with its digest.
            let (rec, storage) = builder.memory().map_err(rr)?;
            fill(&rec, scene, plan, flight, report)?;
            let bytes = digest::seal(&storage.take()).map_err(RecordError::Rerun)?;
            let io = |source| RecordError::Io { path: path.to_path_buf(), source };
            crate::io::write_whole(path, |tmp| std::fs::write(tmp, &bytes).map_err(io), io)
        }
        Sink::Spawn => {
            let rec = builder.spawn().map_err(|e| {
                RecordError::NoViewer(e.to_string().lines().next().unwrap_or_default().trim().to_string())
            })?;
            fill(&rec, scene, plan, flight, report)
        }
    }
}

/// Logs the mission to `rec` and waits until it has gone to the sink.
fn fill(
    rec: &RecordingStream,
    scene: &Scene,
    plan: &Plan,
    flight: &Flight,
    report: &Report,
) -> Result<(), RecordError> {
    rec.set_log_time_enabled(false);
    log_all(rec, scene, plan, flight, report)?;
    rec.flush_blocking().map_err(rr)
}

/// The viewer's default layout: the 3D mission beside the plots that explain it.
fn layout() -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, ContainerLike, Horizontal, Spatial3DView, Tabs, TextDocumentView, TimeSeriesView, Vertical,
    };
    let series = |name: &str, contents: &[&str]| -> ContainerLike {
        TimeSeriesView::new(name).with_contents(contents.iter().map(|c| c.to_string())).into()
    };
    let right: ContainerLike = Vertical::new([
        series("Powers (W)", &["/plots/p_a_w", "/plots/p_j_hat_w"]),
        series("Willies: ζ* and empirical FA + MD", &["/plots/zeta_star/**", "/plots/detection_error/**"]),
        Tabs::new([
            series("Bob's rate (bit/s)", &["/plots/rate_bps/**"]),
            series("Speed (m/s)", &["/plots/speed_mps/**"]),
            series("Propulsion (W)", &["/plots/propulsion_w/**"]),
            series("mAEE per BSCA iteration", &["/plots/maee_bits_per_j"]),
            TextDocumentView::new("Summary").with_origin("/summary").into(),
        ])
        .into(),
    ])
    .into();
    Blueprint::new(
        Horizontal::new([Spatial3DView::new("Mission").with_origin("/world").into(), right])
            .with_column_shares([0.6, 0.4]),
    )
}

fn p3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn a3(v: &[f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// Green at `good` and above, red at `bad` and below.
fn traffic_light(x: f64, bad: f64, good: f64) -> Color {
    let t = ((x - bad) / (good - bad)).clamp(0.0, 1.0);
    Color::from_rgb((230.0 * (1.0 - t)) as u8 + 25, (200.0 * t) as u8 + 25, 40)
}

const UIRS_COLOUR: [u8; 3] = [60, 140, 255];
const UCJ_COLOUR: [u8; 3] = [255, 140, 40];

fn log_all(
    rec: &RecordingStream,
    scene: &Scene,
    plan: &Plan,
    flight: &Flight,
    report: &Report,
) -> Result<(), RecordError> {
    log_static_scene(rec, scene, plan)?;
    log_iterations(rec, plan)?;
    log_flight(rec, flight)?;
    log_slots(rec, scene, plan, report)?;
    log_replans(rec, report)?;
    rec.log_static("summary", &TextDocument::from_markdown(summary_markdown(scene, plan, report))).map_err(rr)?;
    Ok(())
}

/// At each UAV's altitude, the regions the planner keeps it out of: every building's no-fly
/// footprint (grown by the body radius) for both UAVs. (The jammer shadows are drawn slot by
/// slot, for that slot's Willies alone: all at once they overlap into a web.)
fn log_shadows(rec: &RecordingStream, scene: &Scene) -> Result<(), RecordError> {
    let centre = scene.ap.xy();
    let extent = 1.05 * scene.zone_radius_m;
    let closed = |outline: Vec<nalgebra::Vector2<f64>>, z: f64| -> Vec<[f32; 3]> {
        let mut strip: Vec<[f32; 3]> = outline.iter().map(|p| [p.x as f32, p.y as f32, z as f32]).collect();
        if let Some(first) = strip.first().copied() {
            strip.push(first);
        }
        strip
    };
    for craft in Craft::BOTH {
        let uav = scene.uav(craft);
        let z = uav.start.z;
        let strips: Vec<Vec<[f32; 3]>> = scene
            .buildings
            .iter()
            .filter_map(|b| crate::los::footprint(b, z, 0.5 * uav.body_height_m, uav.body_radius_m))
            .map(|f| closed(f.outline(&centre, extent), z))
            .filter(|s| s.len() > 2)
            .collect();
        if !strips.is_empty() {
            rec.log_static(
                format!("world/no_fly/{}", craft.name()),
                &LineStrips3D::new(strips)
                    .with_colors([Color::from_rgb(255, 90, 60)])
                    .with_radii([Radius::new_ui_points(1.5)]),
            )
            .map_err(rr)?;
        }
    }
    Ok(())
}

/// Each UE's windows at the UIRS's altitude (the places from which the UIRS sees the AP and
/// that UE, [`crate::windows`]) as translucent points in a colour of its own, and each UE's
/// best serving pair: the UIRS and UCJ places joined by a line.
fn log_windows(
    rec: &RecordingStream,
    scene: &Scene,
    solver: &crate::settings::SolverSettings,
) -> Result<(), RecordError> {
    let windows = crate::windows::Windows::of(scene, solver);
    let hubs = [[scene.uirs.start.xy(), scene.ucj.start.xy()]];
    let mut pairs = Vec::new();
    let mut labels = Vec::new();
    for (k, places) in windows.of_ue.iter().enumerate() {
        let [r, g, b] = ue_colour(k);
        let points: Vec<[f32; 3]> = places.iter().map(|&i| p3(&windows.uirs.position(i))).collect();
        if !points.is_empty() {
            rec.log_static(
                format!("world/windows/ue{k}"),
                &Points3D::new(points)
                    .with_colors([Color::from_unmultiplied_rgba(r, g, b, 90)])
                    .with_radii([Radius::new_ui_points(2.0)]),
            )
            .map_err(rr)?;
        }
        if let Some(p) = windows.pairs(scene, solver, k, 1, 20.0, &hubs).first() {
            pairs.push(vec![p3(&p.q_r), p3(&p.q_j)]);
            labels.push(format!("UE {k}: serving pair"));
        }
    }
    if !pairs.is_empty() {
        rec.log_static(
            "world/windows/pairs",
            &LineStrips3D::new(pairs)
                .with_labels(labels)
                .with_colors([Color::from_rgb(250, 250, 250)])
                .with_radii([Radius::new_ui_points(1.5)]),
        )
        .map_err(rr)?;
    }
    Ok(())
}

/// A colour per UE for its windows (a fixed palette, repeated past eight).
fn ue_colour(k: usize) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 8] = [
        [230, 25, 75],
        [60, 180, 75],
        [255, 225, 25],
        [0, 130, 200],
        [245, 130, 48],
        [145, 30, 180],
        [70, 240, 240],
        [240, 50, 230],
    ];
    PALETTE[k % PALETTE.len()]
}

/// The jammer shadows that matter in one slot: at the UCJ's altitude, where a building hides
/// each Willie that hears the UIRS there (translucent outlines; an empty drawing where none).
fn slot_jammer_shadows(scene: &Scene, slot: &crate::plan::Slot) -> Vec<Vec<[f32; 3]>> {
    let centre = scene.ap.xy();
    let extent = 1.05 * scene.zone_radius_m;
    let z = scene.ucj.start.z;
    let heard = crate::links::cascaded_gains(scene, &slot.q_r());
    let mut strips = Vec::new();
    for (_, q_m) in scene.listeners().enumerate().filter(|&(m, _)| m != slot.ue && heard[m] > 0.0) {
        for sh in scene.buildings.iter().filter_map(|b| crate::los::shadow(b, q_m, z)) {
            let mut strip: Vec<[f32; 3]> =
                sh.region.outline(&centre, extent).iter().map(|p| [p.x as f32, p.y as f32, z as f32]).collect();
            if let Some(first) = strip.first().copied() {
                strip.push(first);
            }
            if strip.len() > 3 {
                strips.push(strip);
            }
        }
    }
    strips
}

fn log_static_scene(rec: &RecordingStream, scene: &Scene, plan: &Plan) -> Result<(), RecordError> {
    rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(rr)?;
    let r = scene.zone_radius_m as f32;
    rec.log_static(
        "world/ground",
        &Boxes3D::from_centers_and_half_sizes(
            [[scene.ap.x as f32, scene.ap.y as f32, -0.05]],
            [[r * 1.1, r * 1.1, 0.05]],
        )
        .with_colors([Color::from_unmultiplied_rgba(90, 110, 90, 80)]),
    )
    .map_err(rr)?;
    let circle: Vec<[f32; 3]> = (0..=128)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / 128.0;
            [
                (scene.ap.x + scene.zone_radius_m * a.cos()) as f32,
                (scene.ap.y + scene.zone_radius_m * a.sin()) as f32,
                0.0,
            ]
        })
        .collect();
    rec.log_static(
        "world/zone",
        &LineStrips3D::new([circle])
            .with_colors([Color::from_rgb(200, 200, 60)])
            .with_radii([Radius::new_ui_points(1.5)]),
    )
    .map_err(rr)?;
    if !scene.buildings.is_empty() {
        let boxes: Vec<_> = scene.buildings.iter().map(|b| b.centre_and_half()).collect();
        let centres: Vec<[f32; 3]> = boxes.iter().map(|(c, _)| p3(c)).collect();
        let halves: Vec<[f32; 3]> = boxes.iter().map(|(_, h)| p3(h)).collect();
        let labels: Vec<String> = (0..scene.buildings.len()).map(|i| format!("buildings[{i}]")).collect();
        rec.log_static(
            "world/buildings",
            &Boxes3D::from_centers_and_half_sizes(centres, halves)
                .with_labels(labels)
                .with_colors([Color::from_unmultiplied_rgba(170, 170, 180, 200)]),
        )
        .map_err(rr)?;
        log_shadows(rec, scene)?;
        log_windows(rec, scene, &plan.solver)?;
    }
    rec.log_static(
        "world/ap",
        &Points3D::new([p3(&scene.ap)])
            .with_labels(["AP"])
            .with_colors([Color::from_rgb(255, 255, 255)])
            .with_radii([Radius::new_ui_points(8.0)]),
    )
    .map_err(rr)?;
    let labels: Vec<String> = (0..scene.ues.len()).map(|k| format!("UE {k}")).collect();
    rec.log_static(
        "world/ues",
        &Points3D::new(scene.ues.iter().map(p3)).with_labels(labels).with_radii([Radius::new_ui_points(7.0)]),
    )
    .map_err(rr)?;
    if !scene.wardens.is_empty() {
        let labels: Vec<String> = (0..scene.wardens.len()).map(|w| format!("warden {w}")).collect();
        rec.log_static(
            "world/wardens",
            &Points3D::new(scene.wardens.iter().map(p3)).with_labels(labels).with_radii([Radius::new_ui_points(7.0)]),
        )
        .map_err(rr)?;
    }
    for (name, obj, colour) in [("uirs", UIRS_OBJ, UIRS_COLOUR), ("ucj", UCJ_OBJ, UCJ_COLOUR)] {
        rec.log_static(
            format!("world/{name}/model"),
            &Asset3D::from_file_contents(obj.to_vec(), Some(MediaType::obj()))
                .with_albedo_factor(rerun::datatypes::Rgba32::from_rgb(colour[0], colour[1], colour[2])),
        )
        .map_err(rr)?;
        // The models are a metre across in a 400 m scene: a marker keeps them findable.
        rec.log_static(
            format!("world/{name}/marker"),
            &Points3D::new([[0.0f32, 0.0, 0.0]])
                .with_labels([name.to_uppercase()])
                .with_colors([Color::from_rgb(colour[0], colour[1], colour[2])])
                .with_radii([Radius::new_ui_points(5.0)]),
        )
        .map_err(rr)?;
    }
    for (path, name, colour) in [
        ("plots/speed_mps/uirs", "UIRS speed", UIRS_COLOUR),
        ("plots/speed_mps/ucj", "UCJ speed", UCJ_COLOUR),
        ("plots/propulsion_w/uirs", "UIRS propulsion", UIRS_COLOUR),
        ("plots/propulsion_w/ucj", "UCJ propulsion", UCJ_COLOUR),
    ] {
        rec.log_static(
            path,
            &SeriesLines::new().with_names([name]).with_colors([Color::from_rgb(colour[0], colour[1], colour[2])]),
        )
        .map_err(rr)?;
    }
    Ok(())
}

/// Planned trajectories and mAEE per outer BSCA iteration.
fn log_iterations(rec: &RecordingStream, plan: &Plan) -> Result<(), RecordError> {
    rec.log_static("plots/maee_bits_per_j", &SeriesLines::new().with_names(["mAEE"])).map_err(rr)?;
    for it in &plan.history {
        rec.set_time_sequence("bsca_iteration", it.iteration as i64);
        rec.log("plots/maee_bits_per_j", &Scalars::new([it.maee])).map_err(rr)?;
        rec.log(
            "world/plan/uirs",
            &LineStrips3D::new([it.q_r.iter().map(a3).collect::<Vec<_>>()])
                .with_colors([Color::from_rgb(UIRS_COLOUR[0], UIRS_COLOUR[1], UIRS_COLOUR[2])])
                .with_radii([Radius::new_ui_points(1.0)]),
        )
        .map_err(rr)?;
        rec.log(
            "world/plan/ucj",
            &LineStrips3D::new([it.q_j.iter().map(a3).collect::<Vec<_>>()])
                .with_colors([Color::from_rgb(UCJ_COLOUR[0], UCJ_COLOUR[1], UCJ_COLOUR[2])])
                .with_radii([Radius::new_ui_points(1.0)]),
        )
        .map_err(rr)?;
    }
    rec.reset_time();
    Ok(())
}

/// A closed loop's re-plans on `sim_time`: from each, its path from its first slot, fainter
/// than the plan's (`world/plan`, which stays the original), until the next replaces it.
fn log_replans(rec: &RecordingStream, report: &Report) -> Result<(), RecordError> {
    let Some(c) = &report.closed_loop else { return Ok(()) };
    for r in c.replans.iter().filter(|r| r.refused.is_none()) {
        rec.set_duration_secs("sim_time", r.at_s);
        for (name, path, [red, green, blue]) in [("uirs", &r.path[0], UIRS_COLOUR), ("ucj", &r.path[1], UCJ_COLOUR)] {
            rec.log(
                format!("world/replan/{name}"),
                &LineStrips3D::new([path.iter().map(a3).collect::<Vec<_>>()])
                    .with_colors([Color::from_unmultiplied_rgba(red, green, blue, 150)])
                    .with_radii([Radius::new_ui_points(2.0)])
                    .with_labels([format!("re-plan at {:.2} s from slot {}", r.at_s, r.first_slot)]),
            )
            .map_err(rr)?;
        }
    }
    rec.reset_time();
    Ok(())
}

/// Poses, speeds and propulsion power at every physics step; trails once per slot.
fn log_flight(rec: &RecordingStream, flight: &Flight) -> Result<(), RecordError> {
    let mut trails: [Vec<[f32; 3]>; 2] = [Vec::new(), Vec::new()];
    for (k, &t) in flight.time_s.iter().enumerate() {
        rec.set_duration_secs("sim_time", t);
        for (i, (name, states)) in [("uirs", &flight.uirs), ("ucj", &flight.ucj)].into_iter().enumerate() {
            let s = &states[k];
            rec.log(format!("world/{name}"), &Transform3D::from_translation(a3(&s.q))).map_err(rr)?;
            rec.log(format!("plots/speed_mps/{name}"), &Scalars::new([Vector3::from(s.v).norm()])).map_err(rr)?;
            rec.log(format!("plots/propulsion_w/{name}"), &Scalars::new([s.power_w])).map_err(rr)?;
            if k % flight.substeps == 0 {
                trails[i].push(a3(&s.q));
                let colour = if i == 0 { UIRS_COLOUR } else { UCJ_COLOUR };
                rec.log(
                    format!("world/trail/{name}"),
                    &LineStrips3D::new([trails[i].clone()])
                        .with_colors([Color::from_unmultiplied_rgba(colour[0], colour[1], colour[2], 160)])
                        .with_radii([Radius::new_ui_points(2.0)]),
                )
                .map_err(rr)?;
            }
        }
    }
    rec.reset_time();
    Ok(())
}

/// Per slot: powers, Bob, the links, the Willies' detection.
fn log_slots(rec: &RecordingStream, scene: &Scene, plan: &Plan, report: &Report) -> Result<(), RecordError> {
    let k = scene.ues.len();
    for (path, name) in [
        ("plots/p_a_w", "p_a"),
        ("plots/p_j_hat_w", "p̂_j"),
        ("plots/rate_bps/planned", "R^lb planned"),
        ("plots/rate_bps/flown", "R^lb flown"),
    ] {
        rec.log_static(path, &SeriesLines::new().with_names([name])).map_err(rr)?;
    }
    // Per listener: UE m's plots under `ue{m}`, warden w's under `warden{w}`.
    let plot = |m: usize| if m < k { format!("ue{m}") } else { format!("warden{}", m - k) };
    for m in 0..scene.listener_count() {
        let who = scene.listener_name(m);
        rec.log_static(format!("plots/zeta_star/{}", plot(m)), &SeriesLines::new().with_names([format!("ζ* {who}")]))
            .map_err(rr)?;
        rec.log_static(
            format!("plots/detection_error/{}", plot(m)),
            &SeriesLines::new().with_names([format!("empirical FA+MD {who}")]),
        )
        .map_err(rr)?;
    }
    let floor = 1.0 - scene.epsilon;
    for (row, slot) in report.slots.iter().zip(&plan.slots) {
        rec.set_time_sequence("slot", row.slot as i64);
        rec.set_duration_secs("sim_time", row.time_s);
        rec.log("plots/p_a_w", &Scalars::new([slot.p_a])).map_err(rr)?;
        rec.log("plots/p_j_hat_w", &Scalars::new([slot.p_j_hat])).map_err(rr)?;
        rec.log("plots/rate_bps/planned", &Scalars::new([row.rate_planned_bps])).map_err(rr)?;
        rec.log("plots/rate_bps/flown", &Scalars::new([row.rate_flown_bps])).map_err(rr)?;
        // Listeners: Bob green and large; Willies by how far their detection error stays above
        // 1 − ε; a listener that is not there (a UE gone, a Willie yet to appear) grey.
        let all = scene.listener_count();
        let mut colours = vec![Color::from_rgb(110, 110, 110); all];
        colours[..k].fill(Color::from_rgb(40, 220, 80));
        let mut radii = vec![Radius::new_ui_points(6.0); all];
        radii[row.ue] = Radius::new_ui_points(11.0);
        for w in &row.willies {
            colours[w.ue] = traffic_light(w.error_ci[1], floor - scene.epsilon, floor + 0.5 * scene.epsilon);
            rec.log(format!("plots/zeta_star/{}", plot(w.ue)), &Scalars::new([w.zeta_exact])).map_err(rr)?;
            rec.log(format!("plots/detection_error/{}", plot(w.ue)), &Scalars::new([w.detection_error])).map_err(rr)?;
        }
        for &m in &row.absent {
            colours[m] = Color::from_rgb(110, 110, 110);
        }
        if !row.absent.contains(&row.ue) {
            colours[row.ue] = Color::from_rgb(40, 255, 255);
        }
        let (colours_w, radii_w) = (colours.split_off(k), radii.split_off(k));
        rec.log("world/ues", &Points3D::new(scene.ues.iter().map(p3)).with_colors(colours).with_radii(radii))
            .map_err(rr)?;
        if !scene.wardens.is_empty() {
            rec.log(
                "world/wardens",
                &Points3D::new(scene.wardens.iter().map(p3)).with_colors(colours_w).with_radii(radii_w),
            )
            .map_err(rr)?;
        }
        // The link AP → UIRS → Bob, and the jamming toward every UE (width by received power).
        let q_r = a3(&row.q_r_flown);
        let q_j = a3(&row.q_j_flown);
        rec.log(
            "world/links/signal",
            &LineStrips3D::new([vec![p3(&scene.ap), q_r, p3(&scene.ues[row.ue])]])
                .with_colors([Color::from_rgb(40, 255, 255)])
                .with_radii([Radius::new_ui_points(2.5)]),
        )
        .map_err(rr)?;
        // The twin's own flown jamming: a link a building blocks carries nothing.
        let jam = &row.jam_received_w;
        let top = jam.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
        let strips: Vec<Vec<[f32; 3]>> = scene.listeners().map(|q| vec![q_j, p3(q)]).collect();
        let widths: Vec<Radius> = jam.iter().map(|j| Radius::new_ui_points((0.5 + 3.5 * j / top) as f32)).collect();
        let shades: Vec<Color> =
            jam.iter().map(|j| Color::from_unmultiplied_rgba(255, 120, 20, (60.0 + 195.0 * j / top) as u8)).collect();
        rec.log("world/links/jamming", &LineStrips3D::new(strips).with_radii(widths).with_colors(shades))
            .map_err(rr)?;
        if !scene.buildings.is_empty() {
            let shadows = slot_jammer_shadows(scene, slot);
            rec.log(
                "world/jammer_shadows",
                &LineStrips3D::new(shadows)
                    .with_colors([Color::from_unmultiplied_rgba(150, 90, 255, 150)])
                    .with_radii([Radius::new_ui_points(1.0)]),
            )
            .map_err(rr)?;
        }
    }
    rec.reset_time();
    Ok(())
}

fn summary_markdown(scene: &Scene, plan: &Plan, report: &Report) -> String {
    let s = &report.summary;
    let mut md = format!(
        "# {} — {}\n\nScene `{}`: N = {} slots of {} s, K = {} UEs, L = {} IRS elements, ε = {}, κ = {:.4e} 1/m, {} buildings.\n\n",
        scene.name,
        plan.scheme.name().to_uppercase(),
        scene.source.display(),
        scene.slots,
        scene.slot_s,
        scene.ues.len(),
        scene.irs.elements(),
        scene.epsilon,
        scene.radio.propagation.kappa_per_m,
        scene.buildings.len()
    );
    md += &match plan.history.len() {
        0 => "Plan: the plan file carries no history this build reads.\n\n".to_string(),
        n => format!("Plan: {} outer BSCA iterations.\n\n", n - 1),
    };
    md += "| | planned | flown |\n|---|---:|---:|\n";
    md += &format!(
        "| mAEE (bits/J) | {:.2} | {:.2} |\n| mACT (Mb/s) | {:.4} | {:.4} |\n| APC (W) | {:.2} | {:.2} |\n\n",
        s.maee_planned,
        s.maee_flown,
        s.mact_planned_bps / 1e6,
        s.mact_flown_bps / 1e6,
        s.apc_planned_w,
        s.apc_flown_w
    );
    md += &format!(
        "Covert slots: {:.1} %. ζ* inside the empirical interval in {:.1} % of (slot, Willie) pairs ({} trials, ℵ {:?}, seed {}).\n\n",
        100.0 * s.covert_slot_fraction,
        100.0 * s.zeta_match_fraction,
        report.trials,
        report.channel_uses,
        report.seed
    );
    md += &format!(
        "Exact ζ* of each slot's mean powers as flown ≥ 1 − ε in {:.1} % of slots (least {:.5}; least at any instant {:.5}; covert judged over the {:?}).\n\n",
        100.0 * s.exact_covert_slot_fraction,
        s.min_zeta_exact,
        s.min_zeta_exact_worst_instant,
        s.covert_over
    );
    md += &format!(
        "Max speed {:.4} m/s, max acceleration {:.4} m/s², max tracking error {:.2e} m, least separation {:.3} m.\n\n{} violations, {} blocked-link intervals.\n",
        s.max_speed_mps,
        s.max_accel_mps2,
        s.max_tracking_error_m,
        s.min_uav_separation_m,
        s.violations.len(),
        s.blocked_links.len()
    );
    for v in &s.violations {
        md += &format!("- {:?} ({}) {:.2}–{:.2} s: {}\n", v.kind, v.uav, v.start_s, v.end_s, v.detail);
    }
    if let Some(c) = &report.closed_loop {
        md += &format!("\n{}", c.to_text().replace('\n', "\n\n"));
    }
    md
}
