//! Flies a plan and prints the flown state at every physics step as CSV (for plotting).
//!
//!     cargo run --release --example flight_csv -- scenes/paper.toml out/plan.json > flight.csv

use std::path::PathBuf;

use covert_twin::plan::Plan;
use covert_twin::twin::flight;
use covert_twin::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (scene, _) = Scene::load(&PathBuf::from(args.next().ok_or("usage: flight_csv SCENE PLAN")?))?;
    let plan = Plan::from_json(&std::fs::read_to_string(args.next().ok_or("usage: flight_csv SCENE PLAN")?)?)?;
    covert_twin::twin::check_plan_fits(&scene, &plan)?;
    let (f, _) = flight::fly(&scene, &plan);
    println!("t_s,uav,x,y,z,vx,vy,vz,speed,accel,accel_cmd,tracking_error_m,power_w");
    for (k, t) in f.time_s.iter().enumerate() {
        for (name, s) in [("uirs", &f.uirs[k]), ("ucj", &f.ucj[k])] {
            let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            println!(
                "{t:.4},{name},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.3}",
                s.q[0],
                s.q[1],
                s.q[2],
                s.v[0],
                s.v[1],
                s.v[2],
                norm(s.v),
                norm(s.a),
                norm(s.a_cmd),
                s.tracking_error_m,
                s.power_w
            );
        }
    }
    Ok(())
}
