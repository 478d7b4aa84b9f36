//! `covert-twin`: the command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use covert_twin::summary::SceneSummary;
use covert_twin::Scene;

#[derive(Parser)]
#[command(name = "covert-twin", version, about = "Covert THz communication via a UAV-mounted IRS: plan, fly, evaluate, record")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print its derived quantities.
    Check {
        scene: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Check { scene, json } => {
            let scene = Scene::load(&scene).map_err(|e| e.to_string())?;
            let summary = SceneSummary::of(&scene);
            if json {
                println!("{}", serde_json::to_string(&summary).map_err(|e| e.to_string())?);
            } else {
                print!("{}", summary.to_text());
            }
            Ok(())
        }
    }
}
