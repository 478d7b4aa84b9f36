//! Gaseous absorption by ITU-R P.676-12 Annex 1 (line-by-line: 44 oxygen lines, 35
//! water-vapour lines and the dry continuum; 1–1000 GHz), with the water-vapour pressure of
//! ITU-R P.453-14 from relative humidity. The line tables are the Recommendation's, carried
//! as data in `assets/itu-r/`.

use std::sync::OnceLock;

/// One spectral line: its frequency in GHz and its six coefficients (a1…a6 or b1…b6).
#[derive(Debug, Clone, Copy)]
struct Line {
    f0: f64,
    c: [f64; 6],
}

const OXYGEN: &str = include_str!("../../assets/itu-r/p676-12_oxygen.csv");
const WATER_VAPOUR: &str = include_str!("../../assets/itu-r/p676-12_water_vapour.csv");

/// The range of frequencies Annex 1 covers, in Hz.
pub const VALID_HZ: std::ops::RangeInclusive<f64> = 1e9..=1000e9;

fn table(text: &str) -> Vec<Line> {
    text.lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| {
            // The tables are compiled in; a malformed row is a build defect caught by the tests.
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap_or(f64::NAN)).collect();
            Line { f0: v[0], c: [v[1], v[2], v[3], v[4], v[5], v[6]] }
        })
        .collect()
}

fn oxygen() -> &'static [Line] {
    static T: OnceLock<Vec<Line>> = OnceLock::new();
    T.get_or_init(|| table(OXYGEN))
}

fn water_vapour() -> &'static [Line] {
    static T: OnceLock<Vec<Line>> = OnceLock::new();
    T.get_or_init(|| table(WATER_VAPOUR))
}

/// The number of oxygen and water-vapour lines carried (44 and 35 in P.676-12).
pub fn line_counts() -> (usize, usize) {
    (oxygen().len(), water_vapour().len())
}

/// Water-vapour partial pressure e in hPa at relative humidity `humidity_percent`,
/// temperature `t_k` and total pressure `p_hpa` (P.453-14 eqs. 8–10, over water).
pub fn vapour_pressure_hpa(humidity_percent: f64, t_k: f64, p_hpa: f64) -> f64 {
    let t = t_k - 273.15;
    let ef = 1.0 + 1e-4 * (7.2 + p_hpa * (0.0320 + 5.9e-6 * t * t));
    let e_s = ef * 6.1121 * ((18.678 - t / 234.5) * t / (t + 257.14)).exp();
    humidity_percent / 100.0 * e_s
}

/// The line shape F_i of Annex 1 eq. (5).
fn shape(f: f64, f0: f64, width: f64, delta: f64) -> f64 {
    f / f0
        * ((width - delta * (f0 - f)) / ((f0 - f).powi(2) + width * width)
            + (width - delta * (f0 + f)) / ((f0 + f).powi(2) + width * width))
}

/// Specific attenuation of oxygen (lines and dry continuum) in dB/km at `f_ghz`, dry-air
/// pressure `p_hpa`, water-vapour pressure `e_hpa` and temperature `t_k`.
pub fn oxygen_db_per_km(f_ghz: f64, p_hpa: f64, e_hpa: f64, t_k: f64) -> f64 {
    let (f, p, e) = (f_ghz, p_hpa, e_hpa);
    let theta = 300.0 / t_k;
    let lines: f64 = oxygen()
        .iter()
        .map(|l| {
            let [a1, a2, a3, a4, a5, a6] = l.c;
            let strength = a1 * 1e-7 * p * theta.powi(3) * (a2 * (1.0 - theta)).exp();
            let width = a3 * 1e-4 * (p * theta.powf(0.8 - a4) + 1.1 * e * theta);
            // Zeeman splitting of the oxygen lines (eq. 6b).
            let width = (width * width + 2.25e-6).sqrt();
            let delta = (a5 + a6 * theta) * 1e-4 * (p + e) * theta.powf(0.8);
            strength * shape(f, l.f0, width, delta)
        })
        .sum();
    let d = 5.6e-4 * (p + e) * theta.powf(0.8);
    let continuum = f
        * p
        * theta
        * theta
        * (6.14e-5 / (d * (1.0 + (f / d).powi(2))) + 1.4e-12 * p * theta.powf(1.5) / (1.0 + 1.9e-5 * f.powf(1.5)));
    0.1820 * f * (lines + continuum)
}

/// Specific attenuation of water vapour in dB/km (arguments as [`oxygen_db_per_km`]).
pub fn water_vapour_db_per_km(f_ghz: f64, p_hpa: f64, e_hpa: f64, t_k: f64) -> f64 {
    let (f, p, e) = (f_ghz, p_hpa, e_hpa);
    let theta = 300.0 / t_k;
    let lines: f64 = water_vapour()
        .iter()
        .map(|l| {
            let [b1, b2, b3, b4, b5, b6] = l.c;
            let strength = b1 * 1e-1 * e * theta.powf(3.5) * (b2 * (1.0 - theta)).exp();
            let width = b3 * 1e-4 * (p * theta.powf(b4) + b5 * e * theta.powf(b6));
            // Doppler broadening (eq. 6b for water vapour).
            let width = 0.535 * width + (0.217 * width * width + 2.1316e-12 * l.f0 * l.f0 / theta).sqrt();
            strength * shape(f, l.f0, width, 0.0)
        })
        .sum();
    0.1820 * f * lines
}

/// Absorption coefficient κ in m⁻¹ at carrier `f_hz` for relative humidity, temperature and
/// total barometric pressure: the specific attenuation γ in dB/km × ln 10/10/1000. Annex 1
/// takes e itself (the water-vapour density ρ = 216.7·e/T of other Recommendations is not
/// needed) and the dry pressure p = total − e.
pub fn kappa(f_hz: f64, humidity_percent: f64, t_k: f64, pressure_pa: f64) -> f64 {
    let total_hpa = pressure_pa / 100.0;
    let e = vapour_pressure_hpa(humidity_percent, t_k, total_hpa);
    let dry = total_hpa - e;
    let f = f_hz / 1e9;
    let gamma_db_per_km = oxygen_db_per_km(f, dry, e, t_k) + water_vapour_db_per_km(f, dry, e, t_k);
    gamma_db_per_km * std::f64::consts::LN_10 / 10.0 / 1000.0
}
