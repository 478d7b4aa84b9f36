//! The IRS as a uniform planar array parallel to the ground (Section II-D): element offsets,
//! the AP→IRS and IRS→UE steering phases (θ_l, β_l^k), phase alignment toward Bob
//! (eq. `IRSbeamforming_opt`), the surface's reflection coefficient for a commanded phase, and
//! the exact array gain |e_kᴴ Φ e_a|² toward any UE (the one array factor every stage uses).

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

    /// Bob's array gain |e_kᴴΦe_a|² with the phases co-phased toward him: L² on this surface
    /// (unit amplitude, any phase). What a plan's rate and its surrogates take for Bob.
    pub fn aligned_gain(&self) -> f64 {
        (self.elements() * self.elements()) as f64
    }

    /// An upper bound on |e_mᴴΦe_a|² toward any Willie for any commanded phases: L² on this
    /// surface (|Σ_l r_l| ≤ Σ_l |r_l| = L). What covertness under the bound (C7~) takes, so
    /// that its rows stay restrictive. Equal to [`Irs::aligned_gain`] here, named apart
    /// because the two mean different things on a surface with phase-dependent amplitude.
    pub fn leakage_bound(&self) -> f64 {
        (self.elements() * self.elements()) as f64
    }

    /// The reflection coefficient r(φ) an element applies for a commanded phase φ: e^{jφ}
    /// on this surface. Every array factor of the planner, verify and the twin goes through it.
    pub fn reflection(&self, phase: f64) -> Complex<f64> {
        Complex::from_polar(1.0, phase)
    }

    /// The channel's coefficients c_l = (e_k)_l^* (e_a)_l = e^{j(β_l^k − θ_l)} from an AP at
    /// `q_a` via an IRS at `q_r` toward `q_k`: the array factor is |Σ_l c_l r(φ_l)|².
    pub fn coefficients(
        &self,
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_k: &Vector3<f64>,
        wavelength_m: f64,
    ) -> Vec<Complex<f64>> {
        let e_a = self.arrival_vector(q_a, q_r, wavelength_m);
        let e_k = self.departure_vector(q_r, q_k, wavelength_m);
        e_k.iter().zip(&e_a).map(|(k, a)| k.conj() * a).collect()
    }

    /// The coefficients' two factors on this planar array, c_l = row[l_x]·col[l_y] (up to
    /// rounding): the phase β_l^k − θ_l = (2π/λ)(u_k − u_a)ᵀΔr_l is linear in the element's
    /// indices, so L coefficients cost L_x + L_y phasors ([`Irs::reflected_gain`], for the
    /// many positions of a slot's mean).
    fn separable(
        &self,
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_k: &Vector3<f64>,
        wavelength_m: f64,
    ) -> (Vec<Complex<f64>>, Vec<Complex<f64>>) {
        let u_a = q_r - q_a;
        let u_k = q_k - q_r;
        let d = (u_k / u_k.norm() - u_a / u_a.norm()) * (2.0 * std::f64::consts::PI / wavelength_m);
        let phasors = |n: usize, step: f64| (0..n).map(|i| Complex::from_polar(1.0, step * i as f64)).collect();
        (phasors(self.lx, d.x * self.spacing_x_m), phasors(self.ly, d.y * self.spacing_y_m))
    }

    /// The array factor |Σ_l c_l r(φ_l)|² for channel coefficients `c` ([`Irs::coefficients`])
    /// and commanded phases; a wrong number of phases (a malformed plan) sums over the
    /// shorter list, and the verifier reports the length itself.
    pub fn array_factor(&self, c: &[Complex<f64>], phases: &[f64]) -> f64 {
        c.iter().zip(phases).map(|(c, &p)| c * self.reflection(p)).sum::<Complex<f64>>().norm_sqr()
    }

    /// Every element's reflection coefficient r(φ_l) for commanded phases (for
    /// [`Irs::reflected_gain`], where one slot's phases serve many positions or UEs).
    pub fn reflections(&self, phases: &[f64]) -> Vec<Complex<f64>> {
        phases.iter().map(|&p| self.reflection(p)).collect()
    }

    /// [`Irs::array_gain`] for reflection coefficients `r` ([`Irs::reflections`]), summed row
    /// by row on the separable coefficients: the same gain to rounding at a fraction of the
    /// cost, for the slot-mean rate's many instants (`links::mean_bob_rate`); a wrong number
    /// sums over the elements both have, as [`Irs::array_factor`] does.
    pub fn reflected_gain(
        &self,
        r: &[Complex<f64>],
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_k: &Vector3<f64>,
        wavelength_m: f64,
    ) -> f64 {
        let (row, col) = self.separable(q_a, q_r, q_k, wavelength_m);
        row.iter()
            .zip(r.chunks(self.ly))
            .map(|(a, r_row)| a * col.iter().zip(r_row).map(|(c, r)| c * r).sum::<Complex<f64>>())
            .sum::<Complex<f64>>()
            .norm_sqr()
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

    /// Exact array gain |e_kᴴ Φ e_a|² toward a UE at `q_k` for commanded phases `phases`
    /// (eq. `cascadedchannelgain`), through the surface's reflection coefficients.
    pub fn array_gain(
        &self,
        phases: &[f64],
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_k: &Vector3<f64>,
        wavelength_m: f64,
    ) -> f64 {
        self.array_factor(&self.coefficients(q_a, q_r, q_k, wavelength_m), phases)
    }
}

fn phasors(phases: &[f64]) -> Vec<Complex<f64>> {
    phases.iter().map(|p| Complex::from_polar(1.0, -p)).collect()
}
