//! The IRS as a uniform planar array parallel to the ground (Section II-D): element offsets,
//! the AP→IRS and IRS→UE steering phases (θ_l, β_l^k), phase alignment toward Bob
//! (eq. `IRSbeamforming_opt`) and the exact array gain |e_kᴴ Φ e_a|² toward any UE.

use nalgebra::{Complex, Vector3};
use serde::{Deserialize, Serialize};

/// Geometry of the reflecting surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Irs {
    pub lx: usize,
    pub ly: usize,
    pub spacing_x_m: f64,
    pub spacing_y_m: f64,
}

impl Irs {
    /// Number of elements L = Lx·Ly.
    pub fn elements(&self) -> usize {
        self.lx * self.ly
    }

    /// L², the array factor's largest value |e_kᴴΦe_a|² (the phases co-phased toward k): the
    /// planner's bound on every Willie's leakage (C7~).
    pub fn max_array_gain(&self) -> f64 {
        (self.elements() * self.elements()) as f64
    }

    /// Offsets Δr_l of every element from the first one, in the paper's order
    /// l = (l_x−1)·L_y + l_y.
    pub fn offsets(&self) -> Vec<Vector3<f64>> {
        let mut out = Vec::with_capacity(self.elements());
        for ix in 0..self.lx {
            for iy in 0..self.ly {
                out.push(Vector3::new(ix as f64 * self.spacing_x_m, iy as f64 * self.spacing_y_m, 0.0));
            }
        }
        out
    }

    /// Phase differences 2π·uᵀΔr_l/λ along the unit direction of `direction` (θ_l for
    /// `q_r − q_a`, β_l^k for `q_k − q_r`).
    pub fn steering_phases(&self, direction: &Vector3<f64>, wavelength_m: f64) -> Vec<f64> {
        let u = direction / direction.norm();
        let k = 2.0 * std::f64::consts::PI / wavelength_m;
        self.offsets().iter().map(|d| k * u.dot(d)).collect()
    }

    /// Received array vector e_a = [e^{-jθ_l}] at an IRS at `q_r` from an AP at `q_a`.
    pub fn arrival_vector(&self, q_a: &Vector3<f64>, q_r: &Vector3<f64>, wavelength_m: f64) -> Vec<Complex<f64>> {
        phasors(&self.steering_phases(&(q_r - q_a), wavelength_m))
    }

    /// Transmit array vector e_k = [e^{-jβ_l^k}] from an IRS at `q_r` toward a UE at `q_k`.
    pub fn departure_vector(&self, q_r: &Vector3<f64>, q_k: &Vector3<f64>, wavelength_m: f64) -> Vec<Complex<f64>> {
        phasors(&self.steering_phases(&(q_k - q_r), wavelength_m))
    }

    /// Phases φ_l = θ_l − β_l^k (ω = 0, ρ_l = 1) that co-phase every path toward `q_bob`
    /// (eq. `IRSbeamforming_opt`), wrapped to [0, 2π).
    pub fn aligned_phases(
        &self,
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_bob: &Vector3<f64>,
        wavelength_m: f64,
    ) -> Vec<f64> {
        let theta = self.steering_phases(&(q_r - q_a), wavelength_m);
        let beta = self.steering_phases(&(q_bob - q_r), wavelength_m);
        theta.iter().zip(&beta).map(|(t, b)| (t - b).rem_euclid(2.0 * std::f64::consts::PI)).collect()
    }

    /// Exact array gain |e_kᴴ Φ e_a|² = |Σ_l ρ_l e^{j(φ_l + β_l^k − θ_l)}|² toward a UE at `q_k`
    /// for unit-amplitude phases `phases` (eq. `cascadedchannelgain`).
    pub fn array_gain(
        &self,
        phases: &[f64],
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_k: &Vector3<f64>,
        wavelength_m: f64,
    ) -> f64 {
        // A wrong number of phases (a malformed plan) sums over the shorter list; the
        // verifier reports the length itself.
        let theta = self.steering_phases(&(q_r - q_a), wavelength_m);
        let beta = self.steering_phases(&(q_k - q_r), wavelength_m);
        let sum: Complex<f64> =
            phases.iter().zip(theta.iter().zip(&beta)).map(|(phi, (t, b))| Complex::from_polar(1.0, phi + b - t)).sum();
        sum.norm_sqr()
    }
}

fn phasors(phases: &[f64]) -> Vec<Complex<f64>> {
    phases.iter().map(|p| Complex::from_polar(1.0, -p)).collect()
}

/// |e_kᴴ Φ e_a|² computed from the vectors themselves, Φ = diag(e^{jφ_l}); the independent
/// form of [`Irs::array_gain`] used to check it.
pub fn array_gain_from_vectors(e_k: &[Complex<f64>], phases: &[f64], e_a: &[Complex<f64>]) -> f64 {
    let sum: Complex<f64> = e_k
        .iter()
        .zip(phases.iter().zip(e_a))
        .map(|(ek, (phi, ea))| ek.conj() * Complex::from_polar(1.0, *phi) * ea)
        .sum();
    sum.norm_sqr()
}
