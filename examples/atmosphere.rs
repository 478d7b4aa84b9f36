//! κ by both absorption models over a grid of carrier frequencies and humidities, as CSV on
//! stdout: the data of the absorption figure and of the comparison with ITU-R P.676 in
//! `tests/python/check_p676.py`.
//!
//! `cargo run --release --example atmosphere [-- T_K P_PA]` (default 296 K, 101325 Pa).

use covert_twin::model::thz::{self, Atmosphere, AtmosphereModel};

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let temperature_k = args.first().copied().unwrap_or(296.0);
    let pressure_pa = args.get(1).copied().unwrap_or(101_325.0);
    println!("f_hz,humidity_percent,temperature_k,pressure_pa,kappa_paper_per_m,kappa_itu_p676_per_m");
    for humidity_percent in [0.6, 10.0, 25.0, 50.0, 75.0, 100.0] {
        // 100 GHz to 1 THz in 5 GHz steps; the paper's fit only inside 275–400 GHz.
        for i in 0..=180 {
            let f_hz = 100e9 + 5e9 * i as f64;
            let at = |model| thz::kappa(f_hz, &Atmosphere { model, humidity_percent, temperature_k, pressure_pa });
            let paper = if AtmosphereModel::Paper.valid_hz().contains(&f_hz) {
                format!("{:e}", at(AtmosphereModel::Paper))
            } else {
                String::new()
            };
            println!(
                "{f_hz:e},{humidity_percent},{temperature_k},{pressure_pa},{paper},{:e}",
                at(AtmosphereModel::ItuP676)
            );
        }
    }
}
