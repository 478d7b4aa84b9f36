//! THz propagation: molecular absorption (eq. `kappa_eq`), the direct UCJ→UE gain `g_jk` and the
//! cascaded AP→UIRS→UE gain `|h̃_ark|²` before the array factor (Section II-D).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Speed of light, as the paper rounds it (C ≈ 3·10⁸ m/s).
pub const SPEED_OF_LIGHT_MPS: f64 = 3.0e8;

/// Which absorption model turns an [`Atmosphere`] into κ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum AtmosphereModel {
    /// The paper's eq. (kappa): a fit for 275–400 GHz.
    #[default]
    #[serde(rename = "paper")]
    Paper,
    /// ITU-R P.676-12 Annex 1, line by line (1–1000 GHz).
    #[serde(rename = "itu-p676")]
    ItuP676,
}

impl AtmosphereModel {
    fn is_paper(&self) -> bool {
        *self == AtmosphereModel::Paper
    }

    /// The carrier frequencies the model holds for, in Hz.
    pub fn valid_hz(self) -> std::ops::RangeInclusive<f64> {
        match self {
            AtmosphereModel::Paper => 275e9..=400e9,
            AtmosphereModel::ItuP676 => super::p676::VALID_HZ,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            AtmosphereModel::Paper => "paper",
            AtmosphereModel::ItuP676 => "itu-p676",
        }
    }
}

/// Atmospheric state from which the absorption coefficient is computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// The absorption model; the paper's unless told (and then left out of the plan's
    /// inputs, so that plans of scenes written before the choice existed still fit).
    #[serde(default, skip_serializing_if = "AtmosphereModel::is_paper")]
    pub model: AtmosphereModel,
    /// Relative humidity φ, in percent.
    pub humidity_percent: f64,
    /// Temperature in kelvin (the paper's formula takes °C; converted here).
    pub temperature_k: f64,
    /// Pressure in pascal.
    pub pressure_pa: f64,
}

impl Atmosphere {
    /// Volume mixing ratio of water vapour μ (the formula below eq. `kappa_eq`).
    pub fn mixing_ratio(&self) -> f64 {
        let t_c = self.temperature_k - 273.15;
        let p = self.pressure_pa;
        6.1121 * (3.46e-8 * p + 1.0007) * self.humidity_percent / p * (17.502 * t_c / (240.97 + t_c)).exp()
    }
}

/// Absorption coefficient κ in m⁻¹ at `carrier_hz` by the atmosphere's model.
pub fn kappa(carrier_hz: f64, atmosphere: &Atmosphere) -> f64 {
    match atmosphere.model {
        AtmosphereModel::Paper => paper_kappa(carrier_hz, atmosphere),
        AtmosphereModel::ItuP676 => super::p676::kappa(
            carrier_hz,
            atmosphere.humidity_percent,
            atmosphere.temperature_k,
            atmosphere.pressure_pa,
        ),
    }
}

/// Molecular absorption coefficient κ(f, μ) in m⁻¹, eq. `kappa_eq` (valid for 275–400 GHz).
///
/// Erratum E3: the paper's κ = 3.2094e-4 m⁻¹ at 0.3 THz comes out of this formula with
/// φ = 0.6 % at 296 K and 101325 Pa.
pub fn paper_kappa(carrier_hz: f64, atmosphere: &Atmosphere) -> f64 {
    let mu = atmosphere.mixing_ratio();
    let f = carrier_hz;
    // f/(100c) is the wavenumber in cm⁻¹ (10 at 0.3 THz).
    let nu = f / (100.0 * SPEED_OF_LIGHT_MPS);
    let line1 = 0.2205 * mu * (0.133 * mu + 0.0294) / ((0.4093 * mu + 0.0925).powi(2) + (nu - 10.835).powi(2));
    let line2 = 2.014 * mu * (0.1702 * mu + 0.0303) / ((0.537 * mu + 0.0956).powi(2) + (nu - 12.664).powi(2));
    let continuum = 5.54e-37 * f.powi(3) - 3.94e-25 * f.powi(2) + 9.06e-14 * f - 6.36e-3;
    line1 + line2 + continuum
}

/// Wavelength λ = c/f in metres.
pub fn wavelength(carrier_hz: f64) -> f64 {
    SPEED_OF_LIGHT_MPS / carrier_hz
}

/// The link parameters every gain needs: wavelength, path-loss exponent ρ and absorption κ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Propagation {
    pub wavelength_m: f64,
    pub path_loss_exponent: f64,
    pub kappa_per_m: f64,
}

/// φ(d) = ρ ln d + κd, the exponent of a path gain c·e^{−φ(d)} (the direct gain's, and each
/// leg's of the cascaded gain): concave in d, so its tangents bound it above (the trajectory
/// programs) and its values and slopes bound a gain over a ball ([`crate::links`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathExponent {
    pub rho: f64,
    pub kappa: f64,
}

impl PathExponent {
    pub fn value(&self, d_m: f64) -> f64 {
        self.rho * d_m.ln() + self.kappa * d_m
    }

    /// dφ/dd.
    pub fn slope(&self, d_m: f64) -> f64 {
        self.rho / d_m + self.kappa
    }
}

impl Propagation {
    /// φ of every path gain ([`PathExponent`]).
    pub fn path_exponent(&self) -> PathExponent {
        PathExponent { rho: self.path_loss_exponent, kappa: self.kappa_per_m }
    }

    /// Direct-link power gain g = (λ/4π)² d^-ρ e^{-κd} (UCJ→UE, the square of `h_jk`).
    pub fn direct_gain(&self, distance_m: f64) -> f64 {
        self.direct_constant() * distance_m.powf(-self.path_loss_exponent) * (-self.kappa_per_m * distance_m).exp()
    }

    /// (λ/4π)², the direct gain's constant.
    pub fn direct_constant(&self) -> f64 {
        let c = self.wavelength_m / (4.0 * std::f64::consts::PI);
        c * c
    }

    /// (λ/(8π√π))², the cascaded gain's constant.
    pub fn cascaded_constant(&self) -> f64 {
        let c = self.wavelength_m / (8.0 * std::f64::consts::PI.powf(1.5));
        c * c
    }

    /// Cascaded power gain before the array factor, |h̃_ark|² =
    /// (λ/(8π√π))² (d₁d₂)^-ρ e^{-κ(d₁+d₂)}; the total gain is this times |e_kᴴΦe_a|².
    pub fn cascaded_gain(&self, d_ap_irs_m: f64, d_irs_ue_m: f64) -> f64 {
        self.cascaded_constant()
            * (d_ap_irs_m * d_irs_ue_m).powf(-self.path_loss_exponent)
            * (-self.kappa_per_m * (d_ap_irs_m + d_irs_ue_m)).exp()
    }

    /// Direct gain between two points.
    pub fn direct_gain_between(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        self.direct_gain((a - b).norm())
    }

    /// Cascaded gain (without array factor) AP → IRS at `q_r` → UE.
    pub fn cascaded_gain_via(&self, q_a: &Vector3<f64>, q_r: &Vector3<f64>, q_k: &Vector3<f64>) -> f64 {
        self.cascaded_gain((q_r - q_a).norm(), (q_r - q_k).norm())
    }
}

/// dBm to watts.
pub fn dbm_to_w(dbm: f64) -> f64 {
    10f64.powf(dbm / 10.0) * 1e-3
}
