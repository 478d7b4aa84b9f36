//! The IRS as a uniform planar array parallel to the ground (Section II-D): element offsets,
//! the AP→IRS and IRS→UE steering phases (θ_l, β_l^k), phase alignment toward Bob
//! (eq. `IRSbeamforming_opt`), the surface's reflection coefficient for a commanded phase, and
//! the exact array gain |e_kᴴ Φ e_a|² toward any UE (the one array factor every stage uses).
//!
//! The surface ([`Surface`]) is the paper's (any phase, unit amplitude) unless the scene says
//! otherwise: phases on a grid of 2^b levels, an amplitude that depends on the phase
//! (Abeywickrama et al., IEEE TCOM 2020), and the hardware's random phase errors, which only
//! the twin flies (the planner cannot know them).

use nalgebra::{Complex, Vector3};
use rand::SeedableRng;
use rand_distr::Distribution;
use serde::{Deserialize, Serialize};

use std::f64::consts::PI;

/// Geometry of the reflecting surface, and what its elements do.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Irs {
    pub lx: usize,
    pub ly: usize,
    pub spacing_x_m: f64,
    pub spacing_y_m: f64,
    /// Absent from a scene's inputs for the paper's ideal surface (its fingerprint unchanged).
    #[serde(flatten, default)]
    pub surface: Surface,
}

/// What an element applies for a commanded phase.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Surface {
    /// Phase resolution b: the element takes the nearest of 2^b phases k·2π/2^b (None: any).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_bits: Option<u32>,
    #[serde(default, skip_serializing_if = "Amplitude::is_ideal")]
    pub amplitude: Amplitude,
    /// σ of each element's random phase error (the hardware's, drawn once per mission).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub phase_error_std_rad: f64,
    /// The draw of the phase errors the twin flies (None: the planner's surface, without
    /// them). Not a scene input: the twin sets it from its seed.
    #[serde(skip)]
    pub phase_error_seed: Option<u64>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Reflection amplitude against the phase an element is set to.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Amplitude {
    /// 1 at every phase (the paper's).
    #[default]
    Ideal,
    /// β(θ) = (1 − β_min)·((sin(θ − φ) + 1)/2)^α + β_min (Abeywickrama et al.).
    Practical { beta_min: f64, phase_offset_rad: f64, steepness: f64 },
}

impl Amplitude {
    pub fn is_ideal(&self) -> bool {
        *self == Amplitude::Ideal
    }

    /// β at phase θ.
    pub fn at(&self, theta: f64) -> f64 {
        match *self {
            Amplitude::Ideal => 1.0,
            Amplitude::Practical { beta_min, phase_offset_rad, steepness } => {
                let s = ((theta - phase_offset_rad).sin() + 1.0) / 2.0;
                (1.0 - beta_min) * s.max(0.0).powf(steepness) + beta_min
            }
        }
    }
}

/// In words: "2-bit phases, practical amplitude (β_min 0.2, φ 1.35 rad, α 1.6), phase
/// errors σ 0.1 rad".
impl std::fmt::Display for Surface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.phase_bits {
            Some(b) => write!(f, "{b}-bit phases")?,
            None => write!(f, "continuous phases")?,
        }
        match self.amplitude {
            Amplitude::Ideal => write!(f, ", unit amplitude")?,
            Amplitude::Practical { beta_min, phase_offset_rad, steepness } => {
                write!(f, ", practical amplitude (β_min {beta_min}, φ {phase_offset_rad} rad, α {steepness})")?
            }
        }
        if self.phase_error_std_rad > 0.0 {
            write!(f, ", phase errors σ {} rad", self.phase_error_std_rad)?;
        }
        Ok(())
    }
}

/// Offsets of a common phase tried when co-phasing a continuous surface whose amplitude
/// depends on the phase ([`Irs::aligned_phases`]).
pub const CONTINUOUS_OFFSETS: usize = 64;

impl Surface {
    pub fn is_ideal(&self) -> bool {
        self.phase_bits.is_none() && self.amplitude.is_ideal() && self.phase_error_std_rad == 0.0
    }

    /// The grid step 2π/2^b (None: continuous).
    pub fn step_rad(&self) -> Option<f64> {
        self.phase_bits.map(|b| 2.0 * PI / f64::from(1u32 << b))
    }

    /// The phase an element is set to for a commanded one: the nearest grid phase, in [0, 2π).
    pub fn quantised(&self, phase: f64) -> f64 {
        match self.step_rad() {
            None => phase,
            Some(d) => ((phase / d).round() * d).rem_euclid(2.0 * PI),
        }
    }

    /// The phases the surface can take: its grid, or (continuous) that many points of the
    /// circle for the amplitude's averages.
    fn levels(&self) -> Vec<f64> {
        let n = self.phase_bits.map_or(4 * CONTINUOUS_OFFSETS, |b| 1usize << b);
        (0..n).map(|i| 2.0 * PI * i as f64 / n as f64).collect()
    }

    /// The mean amplitude over the surface's phases.
    fn amplitude_mean(&self) -> f64 {
        let levels = self.levels();
        levels.iter().map(|&t| self.amplitude.at(t)).sum::<f64>() / levels.len() as f64
    }

    /// The largest amplitude over the surface's phases: over its grid, or on a continuous
    /// surface the model's own supremum, 1 (at θ = φ + π/2), with no level to evaluate (every
    /// covert cap under the bound asks for it).
    fn amplitude_max(&self) -> f64 {
        match self.phase_bits {
            Some(_) => self.levels().iter().map(|&t| self.amplitude.at(t)).fold(0.0, f64::max),
            None => 1.0,
        }
    }

    /// sin(π/2^b)/(π/2^b): the mean of cos δ over the quantisation error δ (1 continuous).
    pub fn quantisation_factor(&self) -> f64 {
        match self.phase_bits {
            None => 1.0,
            Some(b) => {
                let x = PI / f64::from(1u32 << b);
                x.sin() / x
            }
        }
    }

    /// Element `l`'s random phase error (0 on the planner's surface).
    fn phase_error(&self, l: usize) -> f64 {
        match self.phase_error_seed {
            Some(seed) if self.phase_error_std_rad > 0.0 => {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(l as u64);
                let z: f64 = rand_distr::StandardNormal.sample(&mut rng);
                self.phase_error_std_rad * z
            }
            _ => 0.0,
        }
    }
}

impl Irs {
    /// Number of elements L = Lx·Ly.
    pub fn elements(&self) -> usize {
        self.lx * self.ly
    }

    /// Bob's array gain |e_kᴴΦe_a|² with the phases co-phased toward him, at least: L² on
    /// the paper's surface (unit amplitude, any phase). On another, (L·β̄·sinc(π/2^b))², β̄
    /// the mean amplitude over its phases: [`Irs::aligned_phases`] takes the best common
    /// offset of the quantised phases, and over the offsets each element's quantisation error
    /// is uniform on ±π/2^b and its level uniform over the grid, so the mean of Re(e^{−jψ}Σ)
    /// is L·β̄·sinc, and the best offset reaches it. What a plan's surrogates take for Bob.
    pub fn aligned_gain(&self) -> f64 {
        let l = self.elements() as f64;
        if self.surface.phase_bits.is_none() && self.surface.amplitude.is_ideal() {
            return l * l;
        }
        let g = l * self.surface.amplitude_mean() * self.surface.quantisation_factor();
        g * g
    }

    /// An upper bound on |e_mᴴΦe_a|² toward any Willie for any commanded phases:
    /// (L·β_max)², β_max the largest amplitude the surface gives (|Σ_l r_l| ≤ Σ_l |r_l|); L²
    /// on the paper's. What covertness under the bound (C7~) takes, so that its rows stay
    /// restrictive, whatever the phases and the hardware's phase errors.
    pub fn leakage_bound(&self) -> f64 {
        let l = self.elements() as f64;
        if self.surface.amplitude.is_ideal() {
            return l * l;
        }
        let g = l * self.surface.amplitude_max();
        g * g
    }

    /// The reflection coefficient r_l(φ) element `l` applies for a commanded phase φ: e^{jφ}
    /// on the paper's surface; β(q)·e^{j(q + e_l)} on another, q the nearest grid phase and
    /// e_l the element's phase error (the twin's). Every array factor of the planner, verify
    /// and the twin goes through it.
    pub fn reflection(&self, l: usize, phase: f64) -> Complex<f64> {
        if self.surface.is_ideal() {
            return Complex::from_polar(1.0, phase);
        }
        let q = self.surface.quantised(phase);
        Complex::from_polar(self.surface.amplitude.at(q), q + self.surface.phase_error(l))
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
        if self.surface.is_ideal() {
            return c
                .iter()
                .zip(phases)
                .map(|(c, &p)| c * Complex::from_polar(1.0, p))
                .sum::<Complex<f64>>()
                .norm_sqr();
        }
        c.iter().zip(self.reflections(phases)).map(|(c, r)| c * r).sum::<Complex<f64>>().norm_sqr()
    }

    /// Every element's reflection coefficient r_l(φ_l) for commanded phases (for
    /// [`Irs::reflected_gain`], where one slot's phases serve many positions or UEs).
    pub fn reflections(&self, phases: &[f64]) -> Vec<Complex<f64>> {
        phases.iter().enumerate().map(|(l, &p)| self.reflection(l, p)).collect()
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
    /// (eq. `IRSbeamforming_opt`), wrapped to [0, 2π); on another surface, the phases it can
    /// take that reach the most gain toward him of those co-phased up to a common offset
    /// ([`co_phased`]).
    pub fn aligned_phases(
        &self,
        q_a: &Vector3<f64>,
        q_r: &Vector3<f64>,
        q_bob: &Vector3<f64>,
        wavelength_m: f64,
    ) -> Vec<f64> {
        let theta = self.steering_phases(&(q_r - q_a), wavelength_m);
        let beta = self.steering_phases(&(q_bob - q_r), wavelength_m);
        let ideal: Vec<f64> = theta.iter().zip(&beta).map(|(t, b)| (t - b).rem_euclid(2.0 * PI)).collect();
        if self.surface.phase_bits.is_none() && self.surface.amplitude.is_ideal() {
            return ideal;
        }
        co_phased(&self.surface, &ideal)
    }

    /// Commanded phases snapped to the surface's grid (what its elements apply; unchanged on
    /// a continuous surface).
    pub fn on_grid(&self, phases: &[f64]) -> Vec<f64> {
        phases.iter().map(|&p| self.surface.quantised(p)).collect()
    }

    /// Whether every phase lies on the surface's grid (to 1e-9 of a step).
    pub fn is_on_grid(&self, phases: &[f64]) -> bool {
        match self.surface.step_rad() {
            None => true,
            Some(d) => phases.iter().all(|&p| ((p / d) - (p / d).round()).abs() <= 1e-9),
        }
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

/// The surface's phases toward a Bob whose ideal co-phasing is `ideal` (φ_l): of φ_l + ψ for
/// every common offset ψ, each element set as the surface sets it, the one whose gain
/// |Σ_l β(q_l)e^{j(q_l − φ_l)}|² is largest. On a grid of step Δ the set changes at one ψ per
/// element in each step of ψ (where that element's nearest level moves up), so the sets are
/// all of them and the search is exact: over ψ ∈ [0, Δ) with unit amplitude (a step more
/// turns every element alike), over the whole circle where the amplitude depends on the
/// level; O(2^b·L + L log L). A continuous surface tries [`CONTINUOUS_OFFSETS`] offsets.
pub fn co_phased(surface: &Surface, ideal: &[f64]) -> Vec<f64> {
    let term = |q: f64, phi: f64| Complex::from_polar(surface.amplitude.at(q), q - phi);
    let Some(step) = surface.step_rad() else {
        let best = (0..CONTINUOUS_OFFSETS)
            .map(|i| 2.0 * PI * i as f64 / CONTINUOUS_OFFSETS as f64)
            .map(|psi| (psi, ideal.iter().map(|&phi| term(phi + psi, phi)).sum::<Complex<f64>>().norm_sqr()))
            .fold((0.0, f64::NEG_INFINITY), |a, x| if x.1 > a.1 { x } else { a });
        return ideal.iter().map(|&phi| (phi + best.0).rem_euclid(2.0 * PI)).collect();
    };
    let periods = if surface.amplitude.is_ideal() { 1 } else { surface.phase_bits.map_or(1, |b| 1usize << b) };
    // At ψ = 0 each element's nearest level; element l moves up a step at ψ_l, and again a
    // step of ψ later.
    let start: Vec<f64> = ideal.iter().map(|&phi| (phi / step).round() * step).collect();
    let mut order: Vec<(f64, usize)> =
        ideal.iter().enumerate().map(|(l, &phi)| ((start[l] + 0.5 * step - phi).rem_euclid(step), l)).collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut levels = start.clone();
    let mut sum: Complex<f64> = levels.iter().zip(ideal).map(|(&q, &phi)| term(q, phi)).sum();
    let (mut best, mut best_at) = (sum.norm_sqr(), (0, 0));
    for period in 0..periods {
        for (i, &(_, l)) in order.iter().enumerate() {
            sum -= term(levels[l], ideal[l]);
            levels[l] += step;
            sum += term(levels[l], ideal[l]);
            if sum.norm_sqr() > best {
                (best, best_at) = (sum.norm_sqr(), (period, i + 1));
            }
        }
    }
    // Rebuild the best set: every element up `period` steps, the first `moves` of the order
    // one more.
    let (period, moves) = best_at;
    let mut out: Vec<f64> = start.iter().map(|q| q + period as f64 * step).collect();
    for &(_, l) in &order[..moves] {
        out[l] += step;
    }
    out.iter().map(|&q| surface.quantised(q)).collect()
}

fn phasors(phases: &[f64]) -> Vec<Complex<f64>> {
    phases.iter().map(|p| Complex::from_polar(1.0, -p)).collect()
}
