//! The physical and analytical models against the paper's values, hand-worked values and
//! Monte Carlo.

use covert_twin::model::covert::{BobLink, WillieLink};
use covert_twin::model::irs::Irs;
use covert_twin::model::radiometer::{self, ChannelUses, Hypothesis, Sampling};
use covert_twin::model::thz::{self, Atmosphere, Propagation};
use covert_twin::model::Propulsion;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PAPER_ATMOSPHERE: Atmosphere = Atmosphere {
    model: covert_twin::model::thz::AtmosphereModel::Paper,
    humidity_percent: 0.6,
    temperature_k: 296.0,
    pressure_pa: 101325.0,
};

fn paper_propagation() -> Propagation {
    Propagation { wavelength_m: thz::wavelength(0.3e12), path_loss_exponent: 2.3, kappa_per_m: 3.2094e-4 }
}

fn paper_propulsion() -> Propulsion {
    Propulsion { blade_profile_w: 79.856, induced_w: 88.63, c0: 2.0833e-4, c1: 0.0092, c2: 0.0308 }
}

fn paper_irs() -> Irs {
    Irs { lx: 5, ly: 6, spacing_x_m: 1e-3, spacing_y_m: 1e-3, surface: Default::default() }
}

#[test]
fn kappa_matches_the_paper_value_at_erratum_e3_humidity() {
    let k = thz::kappa(0.3e12, &PAPER_ATMOSPHERE);
    assert!((k - 3.2094e-4).abs() < 1e-8, "κ = {k}");
}

#[test]
fn kappa_at_fifty_percent_humidity() {
    let humid = Atmosphere { humidity_percent: 50.0, ..PAPER_ATMOSPHERE };
    let k = thz::kappa(0.3e12, &humid);
    // Hand evaluation of eq. (kappa): μ = 0.01380, lines 1.345e-4 + 1.277e-4, continuum 3.179e-4.
    assert!((k - 5.7996e-4).abs() < 1e-7, "κ = {k}");
    // Absorption grows with humidity.
    assert!(k > thz::kappa(0.3e12, &PAPER_ATMOSPHERE));
}

#[test]
fn itu_p676_carries_the_recommendations_lines_and_its_values() {
    use covert_twin::model::{p676, thz::AtmosphereModel};
    assert_eq!(p676::line_counts(), (44, 35));
    let itu = |f_hz: f64, humidity_percent: f64| {
        thz::kappa(f_hz, &Atmosphere { model: AtmosphereModel::ItuP676, humidity_percent, ..PAPER_ATMOSPHERE })
    };
    // Values of the Python `itur` package (P.676-12), which CI compares at 1 086 points.
    for (f, h, want) in [(0.3e12, 0.6, 2.0769e-5), (0.3e12, 50.0, 1.5655e-3), (0.55e12, 50.0, 0.94132)] {
        let k = itu(f, h);
        assert!((k / want - 1.0).abs() < 1e-4, "κ({f} Hz, {h} %) = {k}, itur {want}");
    }
    // The paper's fit is 15× ITU at the paper's 0.6 %: its humidity-independent term dominates.
    assert!(thz::kappa(0.3e12, &PAPER_ATMOSPHERE) / itu(0.3e12, 0.6) > 10.0);
    // The 557 GHz water line: more absorption on it than at 500 GHz or at 600 GHz.
    assert!(itu(557e9, 50.0) > 10.0 * itu(500e9, 50.0) && itu(557e9, 50.0) > 10.0 * itu(600e9, 50.0));
    // P.453: saturation over water at 20 °C, 1013.25 hPa is 23.4 hPa (tables: 23.39 × EF 1.0045).
    let e = p676::vapour_pressure_hpa(100.0, 293.15, 1013.25);
    assert!((e - 23.49).abs() < 0.05, "e_s = {e}");
}

#[test]
fn wavelength_and_dbm() {
    assert!((thz::wavelength(0.3e12) - 1e-3).abs() < 1e-15);
    assert!((thz::dbm_to_w(-180.0) - 1e-21).abs() < 1e-33);
    assert!((thz::dbm_to_w(30.0) - 1.0).abs() < 1e-12);
}

#[test]
fn gains_match_hand_worked_values() {
    let p = paper_propagation();
    // (λ/4π)² 100^-2.3 e^{-100κ}
    let g = p.direct_gain(100.0);
    assert!((g / 1.540430201822896e-13 - 1.0).abs() < 1e-9, "g = {g}");
    // (λ/(8π√π))² (120·90)^-2.3 e^{-210κ}
    let c = p.cascaded_gain(120.0, 90.0);
    assert!((c / 2.4901496718738287e-19 - 1.0).abs() < 1e-9, "c = {c}");
    // The positional forms agree with the distance forms.
    let (qa, qr, qk) = (Vector3::zeros(), Vector3::new(30.0, 40.0, 0.0), Vector3::new(30.0, 40.0, 120.0));
    assert!((p.cascaded_gain_via(&qa, &qr, &qk) / p.cascaded_gain(50.0, 120.0) - 1.0).abs() < 1e-12);
    assert!((p.direct_gain_between(&qa, &qr) / p.direct_gain(50.0) - 1.0).abs() < 1e-12);
}

#[test]
fn array_gain_is_l_squared_at_bob_and_at_most_l_squared_elsewhere() {
    let irs = paper_irs();
    let lambda = 1e-3;
    let l2 = (irs.elements() * irs.elements()) as f64;
    let qa = Vector3::zeros();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let qr = Vector3::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0), 50.0);
        let bob = Vector3::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0), 0.0);
        let phases = irs.aligned_phases(&qa, &qr, &bob, lambda);
        assert!(phases.iter().all(|p| (0.0..2.0 * std::f64::consts::PI).contains(p)));
        let at_bob = irs.array_gain(&phases, &qa, &qr, &bob, lambda);
        assert!((at_bob - l2).abs() < 1e-9 * l2, "gain at Bob {at_bob}");
        for _ in 0..20 {
            let ue = Vector3::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0), 0.0);
            let g = irs.array_gain(&phases, &qa, &qr, &ue, lambda);
            assert!(g <= l2 * (1.0 + 1e-12), "gain {g} exceeds L²");
            // The surface's form equals the paper's sum |Σ_l e^{j(φ_l + β_l^k − θ_l)}|² from
            // the steering phases themselves.
            let theta = irs.steering_phases(&(qr - qa), lambda);
            let beta = irs.steering_phases(&(ue - qr), lambda);
            let v = (0..irs.elements())
                .map(|l| nalgebra::Complex::from_polar(1.0, phases[l] + beta[l] - theta[l]))
                .sum::<nalgebra::Complex<f64>>()
                .norm_sqr();
            assert!((g - v).abs() < 1e-9 * l2);
            // And on the separable coefficients the slot-mean rate takes.
            let r = irs.reflected_gain(&irs.reflections(&phases), &qa, &qr, &ue, lambda);
            assert!((r - v).abs() < 1e-9 * l2, "{r} against {v}");
        }
    }
}

#[test]
fn array_offsets_follow_the_paper_order() {
    let irs = paper_irs();
    let off = irs.offsets();
    assert_eq!(off.len(), 30);
    // l = (l_x − 1)·L_y + l_y: the second element is one step along y.
    assert_eq!(off[1], Vector3::new(0.0, 1e-3, 0.0));
    assert_eq!(off[6], Vector3::new(1e-3, 0.0, 0.0));
    assert_eq!(off[29], Vector3::new(4e-3, 5e-3, 0.0));
}

#[test]
fn propulsion_hover_and_minimum() {
    let p = paper_propulsion();
    assert!((p.hover_power() - 168.486).abs() < 1e-9);
    let (v, pmin) = p.min_power_speed(25.0);
    assert!(v > 5.0 && v < 25.0, "v* = {v}");
    // DESIGN.md's hand check: near 10.2 m/s, ≈ 125.95 W.
    assert!((v - 10.2).abs() < 0.2, "v* = {v}");
    assert!((pmin - 125.95).abs() < 0.1, "P(v*) = {pmin}");
    for s in [0.0, 3.0, 7.0, 15.0, 25.0] {
        assert!(p.power(s) >= pmin - 1e-9);
    }
}

#[test]
fn induced_factor_satisfies_erratum_e4() {
    let p = paper_propulsion();
    for v in [0.0, 1.0, 5.0, 12.0, 25.0, 60.0] {
        let t = p.induced_factor(v);
        let lhs = t * t + 2.0 * p.c2 * v * v;
        assert!((lhs - 1.0 / (t * t)).abs() < 1e-9 * lhs, "v = {v}");
    }
}

fn link() -> WillieLink {
    WillieLink { signal_w: 2.0e-16, jam_peak_w: 3.0e-14, noise_w: 1e-21 }
}

#[test]
fn detection_error_equals_zeta_star_on_the_optimal_interval_and_exceeds_it_outside() {
    let w = link();
    let zeta = w.zeta_star();
    assert!((zeta - (1.0 - 2.0e-16 / 3.0e-14)).abs() < 1e-15);
    let (chi1, chi2) = w.optimal_thresholds();
    assert!(chi1 < chi2);
    for i in 0..=20 {
        let t = chi1 + (chi2 - chi1) * i as f64 / 20.0;
        assert!((w.detection_error(t) - zeta).abs() < 1e-12, "inside at {t}");
    }
    let chi3 = w.signal_w + w.jam_peak_w + w.noise_w;
    for t in [w.noise_w, 0.5 * (w.noise_w + chi1), chi1 * 0.999, chi2 * 1.001, 0.5 * (chi2 + chi3), chi3, 2.0 * chi3] {
        assert!(w.detection_error(t) > zeta + 1e-9, "outside at {t}: {}", w.detection_error(t));
    }
    // Leakage above the jamming: Willie separates perfectly.
    let strong = WillieLink { signal_w: 5e-14, ..w };
    assert_eq!(strong.zeta_star(), 0.0);
    let (a, b) = strong.optimal_thresholds();
    assert!(strong.detection_error(0.5 * (a + b)).abs() < 1e-12);
}

#[test]
fn monte_carlo_radiometer_matches_zeta_star_within_a_binomial_bound() {
    let w = WillieLink { signal_w: 4.0e-15, jam_peak_w: 3.0e-14, noise_w: 1e-21 };
    let zeta = w.zeta_star();
    let trials = 200_000;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let draw = |h, rng: &mut ChaCha8Rng| -> Vec<f64> {
        (0..trials).map(|_| radiometer::sample_statistic(&w, h, ChannelUses::Infinite, Sampling::Gamma, rng)).collect()
    };
    let h0 = draw(Hypothesis::H0, &mut rng);
    let h1 = draw(Hypothesis::H1, &mut rng);
    // At a fixed optimal threshold the estimate is unbiased: FA + MD ~ ζ*, 4σ.
    let (chi1, chi2) = w.optimal_thresholds();
    let fixed = radiometer::evaluate_threshold(&h0, &h1, 0.5 * (chi1 + chi2));
    let fa = w.false_alarm(fixed.threshold);
    let md = w.missed_detection(fixed.threshold);
    let sigma = (fa * (1.0 - fa) / trials as f64 + md * (1.0 - md) / trials as f64).sqrt();
    assert!((fixed.error() - zeta).abs() < 4.0 * sigma, "fixed: {} vs ζ* {zeta} (σ {sigma})", fixed.error());
    // Willie's best threshold on the samples can only do a little better than ζ*.
    let best = radiometer::best_threshold(&h0, &h1);
    assert!(best.error() <= fixed.error() + 1e-12);
    let ci = best.error_ci95();
    assert!(zeta <= ci[1] + 6.0 * sigma, "best {} vs {zeta}", best.error());
    let re = radiometer::evaluate_threshold(&h0, &h1, best.threshold);
    assert!((re.error() - best.error()).abs() < 1e-12, "the sweep reports its own threshold's rates");
}

#[test]
fn finite_blocklength_paths_agree_and_only_help_the_covert_side() {
    let w = WillieLink { signal_w: 4.0e-15, jam_peak_w: 3.0e-14, noise_w: 1e-21 };
    let uses = ChannelUses::Finite(8);
    let trials = 40_000;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut draw =
        |h, s| -> Vec<f64> { (0..trials).map(|_| radiometer::sample_statistic(&w, h, uses, s, &mut rng)).collect() };
    let mut gamma = draw(Hypothesis::H1, Sampling::Gamma);
    let mut direct = draw(Hypothesis::H1, Sampling::PerChannelUse);
    // Same distribution: compare a few quantiles (KS-style, loose for 40k draws).
    gamma.sort_by(f64::total_cmp);
    direct.sort_by(f64::total_cmp);
    for q in [0.1, 0.25, 0.5, 0.75, 0.9] {
        let i = (q * trials as f64) as usize;
        let (a, b) = (gamma[i], direct[i]);
        assert!((a / b - 1.0).abs() < 0.03, "quantile {q}: {a} vs {b}");
    }
    // With ℵ = 8 Willie does worse than the ℵ → ∞ bound.
    let h0 = draw(Hypothesis::H0, Sampling::Gamma);
    let h1 = draw(Hypothesis::H1, Sampling::Gamma);
    let best = radiometer::best_threshold(&h0, &h1);
    assert!(best.error_ci95()[1] >= w.zeta_star(), "{} vs {}", best.error(), w.zeta_star());
}

#[test]
fn rate_lower_bound_is_below_the_exact_mean_rate() {
    let bw = 1e9;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..200 {
        let b = BobLink {
            signal_w: 10f64.powf(rng.random_range(-20.0..-12.0)),
            jam_peak_w: 10f64.powf(rng.random_range(-18.0..-12.0)),
            noise_w: 10f64.powf(rng.random_range(-22.0..-18.0)),
        };
        let lb = b.rate_lower_bound(bw);
        let mean = b.mean_rate(bw);
        assert!(lb <= mean * (1.0 + 1e-12), "{lb} > {mean} for {b:?}");
    }
}

#[test]
fn exact_mean_rate_matches_quadrature_and_monte_carlo() {
    let bw = 1e9;
    let cases = [
        BobLink { signal_w: 7e-18, jam_peak_w: 1e-14, noise_w: 1e-21 },
        BobLink { signal_w: 3e-15, jam_peak_w: 1e-15, noise_w: 1e-18 },
        BobLink { signal_w: 1e-16, jam_peak_w: 1e-22, noise_w: 1e-21 },
    ];
    for b in cases {
        // Composite Simpson on x = u², which resolves the steep end near p_j = 0.
        let n = 200_000;
        let f = |u: f64| 2.0 * u * b.rate_at(bw, u * u * b.jam_peak_w);
        let h = 1.0 / n as f64;
        let mut s = f(0.0) + f(1.0);
        for i in 1..n {
            s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let quad = s * h / 3.0;
        let exact = b.mean_rate(bw);
        assert!((exact / quad - 1.0).abs() < 1e-7, "{exact} vs quadrature {quad}");
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let m = 100_000;
        let mc: f64 = (0..m).map(|_| b.rate_at(bw, rng.random::<f64>() * b.jam_peak_w)).sum::<f64>() / m as f64;
        assert!((mc / exact - 1.0).abs() < 0.02, "{mc} vs {exact}");
    }
}

/// Regression (issue 11, found by the property tests): when declaring everything H1 was Willie's best
/// choice, his threshold was −∞ and the report carried `null`.
#[test]
fn issue_11_best_threshold_is_finite_when_everything_is_declared_h1() {
    // Every H1 sample below every H0 sample: the best rule declares everything H1.
    let h0 = [5.0, 6.0, 7.0];
    let h1 = [1.0, 2.0, 3.0];
    let d = covert_twin::model::radiometer::best_threshold(&h0, &h1);
    assert!(d.threshold.is_finite(), "{}", d.threshold);
    let again = covert_twin::model::radiometer::evaluate_threshold(&h0, &h1, d.threshold);
    assert_eq!((again.false_alarm, again.missed_detection), (d.false_alarm, d.missed_detection));
}

/// The propulsion's mean over gusts (issue 36) against a Monte Carlo of P at the gusted
/// airspeed: within 1 % at cruising airspeeds, and above the mean (so plans overcount the
/// energy) near hover, where the induced term's fall with any gust is not in the form.
#[test]
fn issue_36_mean_power_in_gusts_matches_monte_carlo() {
    let p = paper_propulsion();
    let mut rng = ChaCha8Rng::seed_from_u64(36);
    let normal = rand_distr::StandardNormal;
    for sigma in [1.0, 2.0, 3.0] {
        for u in [0.0, 5.0, 10.0, 20.0, 30.0] {
            let n = 50_000;
            let mean = (0..n)
                .map(|_| {
                    let g: [f64; 3] = [0, 1, 2].map(|i| {
                        let z: f64 = rand_distr::Distribution::sample(&normal, &mut rng);
                        z * if i == 2 { sigma / 3.0 } else { sigma }
                    });
                    p.power(Vector3::new(u - g[0], -g[1], -g[2]).norm())
                })
                .sum::<f64>()
                / n as f64;
            let form = p.mean_power_in_gusts(u, sigma);
            if u >= 10.0 {
                assert!((form / mean - 1.0).abs() < 0.01, "u {u}, σ {sigma}: {form} against {mean}");
            } else {
                assert!(form >= mean, "u {u}, σ {sigma}: {form} below {mean}");
            }
        }
    }
    assert_eq!(p.mean_power_in_gusts(12.0, 0.0), p.power(12.0));
}
