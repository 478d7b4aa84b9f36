//! City plans against the same scene without its buildings (the windows issue's table): each
//! scene planned with the defaults as it is and with its `[[buildings]]` removed (same UEs,
//! same UAVs), the city plan verified and flown in the twin.
//!
//!     cargo run --release --example windows -- scenes/urban.toml scenes/campus.toml … [--trials N] [--scheme S] [--out DIR]
//!
//! With `--out DIR`, each city plan goes to DIR/NAME.plan.json and each UE's windows to
//! DIR/NAME.windows.csv (ue,x_m,y_m), for `docs/plot_plan.py … --windows`.

use std::path::PathBuf;

use covert_twin::pipeline::{Discard, Fly, Pipeline};
use covert_twin::plan::Scheme;
use covert_twin::twin::Options;
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut paths = Vec::new();
    let mut trials = 2000usize;
    let mut scheme = Scheme::Jtcd;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(args.next().ok_or("--out needs a folder")?)),
            "--trials" => trials = args.next().ok_or("--trials needs a value")?.parse()?,
            "--scheme" => {
                let name = args.next().ok_or("--scheme needs a value")?;
                scheme = <Scheme as clap::ValueEnum>::from_str(&name, true)?;
            }
            _ => paths.push(PathBuf::from(a)),
        }
    }
    println!("| scene | city mAEE (bits/J) | free space | city ÷ free | city plan s | free plan s | time ratio | verify | covert slots flown | flown ÷ planned |");
    println!("|---|---:|---:|---:|---:|---:|---:|---|---:|---:|");
    let mut log_ratio = 0.0;
    let mut count = 0usize;
    for path in &paths {
        let (scene, solver) = Scene::load(path)?;
        let fly = Fly::Verified(Options { trials: Some(trials), ..Options::default() });
        let city = Pipeline { scene: &scene, solver: &solver, scheme, fly }.run(&mut [], &|_, _| {}, &mut Discard)?;
        let mut open = scene.clone();
        open.buildings.clear();
        let free =
            Pipeline { scene: &open, solver: &solver, scheme, fly: Fly::No }.run(&mut [], &|_, _| {}, &mut Discard)?;
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir)?;
            covert_twin::io::write_json(&dir.join(format!("{}.plan.json", scene.name)), &city.plan)?;
            let windows = covert_twin::windows::Windows::of(&scene, &solver);
            let mut csv = String::from("ue,x_m,y_m\n");
            for (k, places) in windows.of_ue.iter().enumerate() {
                for &i in places {
                    let p = windows.uirs.places[i];
                    csv += &format!("{k},{:.2},{:.2}\n", p.x, p.y);
                }
            }
            std::fs::write(dir.join(format!("{}.windows.csv", scene.name)), csv)?;
        }
        let (c, f) = (city.plan.metrics.maee, free.plan.metrics.maee);
        let ratio = if f > 0.0 { c / f } else { f64::NAN };
        log_ratio += ratio.max(1e-12).ln();
        count += 1;
        let (covert, flown) = match &city.flown {
            Some(Ok((r, _))) => (
                format!("{:.1} %", 100.0 * r.summary.exact_covert_slot_fraction),
                format!("{:.4}", r.summary.maee_flown / c.max(1e-300)),
            ),
            Some(Err(e)) => (format!("refused: {e}"), "-".into()),
            None => ("not flown".into(), "-".into()),
        };
        println!(
            "| {} | {:.0} | {:.0} | {:.2} | {:.1} | {:.1} | {:.2} | {} | {covert} | {flown} |",
            scene.name,
            c,
            f,
            ratio,
            city.plan.wall_s,
            free.plan.wall_s,
            city.plan.wall_s / free.plan.wall_s,
            if city.verification.passed { "passes" } else { "FAILS" }
        );
    }
    if count > 0 {
        println!("\ngeometric mean of city ÷ free space over {count} scenes: {:.3}", (log_ratio / count as f64).exp());
    }
    Ok(())
}
