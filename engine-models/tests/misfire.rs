//! Tooth timing, speed orders, the genset in the time domain and the weak-cylinder detector
//! (issue 19 items 4-6).

use engine_models::misfire::Genset;
use engine_models::misfire::synth::{SynthCase, SynthSettings, ToothNoise};
use engine_models::misfire::teeth::{ToothError, ToothRecord, speed_orders};
use engine_models::orders::Phasor;
use engine_models::torsion::TorsionSpec;
use engine_models::torsion::time_domain::two_mass;
use std::f64::consts::PI;
use std::sync::OnceLock;

fn genset() -> &'static Genset {
    static G: OnceLock<Genset> = OnceLock::new();
    G.get_or_init(|| Genset::new(&TorsionSpec::genset()).unwrap())
}

/// Settings for the debug-built tests: 1.5 s to settle (the grid mode decays by e^−5.8) and
/// 0.5° RK4 steps (ω h = 0.62 for the highest crank mode, inside RK4's stability limit 2.8;
/// the orders read here, below 2, are resolved by hundreds of steps per period).
fn quick() -> SynthSettings {
    SynthSettings {
        settle: 1.5,
        step_deg: 0.5,
    }
}

/// Edge times of a wheel of `z` teeth on a shaft whose speed is `Ω (1 + Σ a_q cos(q α + ψ_q))`,
/// by integrating `dt = dα / ω` with Simpson's rule on 1000 points per tooth.
fn analytic_record(z: usize, cycles: usize, omega: f64, comps: &[(f64, f64, f64)]) -> ToothRecord {
    let w = |a: f64| {
        omega
            * (1.0
                + comps
                    .iter()
                    .map(|(q, amp, psi)| amp * (q * a + psi).cos())
                    .sum::<f64>())
    };
    let dphi = 2.0 * PI / z as f64;
    let mut t = vec![0.0];
    for j in 0..2 * z * cycles {
        let (a0, n) = (j as f64 * dphi, 1000);
        let h = dphi / n as f64;
        let mut s = 1.0 / w(a0) + 1.0 / w(a0 + dphi);
        for k in 1..n {
            s += if k % 2 == 1 { 4.0 } else { 2.0 } / w(a0 + k as f64 * h);
        }
        t.push(t[j] + s * h / 3.0);
    }
    ToothRecord { teeth: z, times: t }
}

/// Eq 4.4 and the order analysis on a shaft of known speed harmonics: the phasor of each
/// order is `Ω a e^(iψ)` (to 1e-3 relative: the speed from an interval is a harmonic mean, an
/// error of order `a` relative with `a = 1e-3`), and starting the record one revolution later
/// flips the half orders by 180° and leaves the whole orders (the reason the reference must
/// be the 720° cycle from cylinder 1's firing TDC).
#[test]
fn speed_orders_of_a_known_shaft() {
    let comps = [
        (0.5, 1e-3, 0.7),
        (1.0, 0.6e-3, -2.0),
        (1.5, 0.8e-3, 2.9),
        (3.0, 2e-3, 0.3),
    ];
    let omega = 157.0;
    let rec = analytic_record(36, 3, omega, &comps);
    let orders: Vec<f64> = comps.iter().map(|c| c.0).collect();
    let so = speed_orders(&rec, &orders);
    for ((q, a, psi), s) in comps.iter().zip(&so.phasors) {
        let want = Phasor::from_polar(omega * a, *psi);
        let err = (s.re - want.re).hypot(s.im - want.im);
        assert!(
            err < 1e-3 * want.amplitude() + 1e-6,
            "order {q}: {s:?} vs {want:?}"
        );
    }
    assert!((so.mean - omega).abs() < 1e-3 * omega);
    let shifted = ToothRecord {
        teeth: 36,
        times: rec.times[36..36 + 2 * 36 * 2 + 1].to_vec(),
    };
    let sh = speed_orders(&shifted, &orders);
    for (k, q) in orders.iter().enumerate() {
        let d = (sh.phasors[k].phase() - so.phasors[k].phase()).rem_euclid(2.0 * PI);
        let want = if (q * 2.0) as usize % 2 == 1 { PI } else { 0.0 };
        let miss = (d - want).abs().min(2.0 * PI - (d - want).abs());
        assert!(miss < 1e-2, "order {q}: phase moved by {d}");
    }
}

/// The CSV round trip (to the 0.1 µs the format keeps) and the located errors.
#[test]
fn tooth_files_round_trip_and_bad_files_are_located() {
    let rec = analytic_record(36, 1, 157.0, &[(0.5, 1e-3, 0.0)]);
    let csv = rec.to_csv();
    let back = ToothRecord::parse(&csv, "a.csv", 36).unwrap();
    assert_eq!(back.times.len(), 73);
    for (a, b) in rec.times.iter().zip(&back.times) {
        assert!((a - b).abs() <= 0.051e-6);
    }
    let line = |e: ToothError| match e {
        ToothError::Syntax {
            line,
            column,
            message,
            ..
        } => (line, column, message),
        ToothError::Record { message, .. } => (0, 0, message),
    };
    let cases: Vec<(String, usize, &str)> = vec![
        (csv.replacen("tooth,t_us", "edge,t", 1), 1, "header"),
        (csv.replacen("\n2,", "\n2,x", 1), 4, "not a number"),
        (csv.replacen("\n2,", "\n3,", 1), 4, "expected edge 2"),
        (
            {
                let mut l: Vec<String> = csv.lines().map(String::from).collect();
                l[5] = format!("4,{}", 0.0);
                l.join("\n")
            },
            6,
            "does not increase",
        ),
        (
            csv.lines().take(60).collect::<Vec<_>>().join("\n"),
            0,
            "whole number",
        ),
    ];
    for (src, want_line, said) in cases {
        let (l, c, msg) = line(ToothRecord::parse(&src, "a.csv", 36).unwrap_err());
        assert_eq!(l, want_line, "{msg}");
        assert!(msg.contains(said), "{msg}");
        if l > 0 {
            assert!(c >= 1);
        }
    }
    // 60 teeth asked of a 36-tooth file: 72 intervals is not a whole cycle of 120.
    assert!(ToothRecord::parse(&csv, "a.csv", 60).is_err());
}

/// The time-domain genset (exact slider crank, variable inertia) against the damped harmonic
/// solution that the detector's signatures come from: without noise, cylinder 3 at r = 0.3,
/// the measured speed orders less the healthy engine's agree with `r λ u_{3,q}` (λ the
/// order-3 load fit, `6/(6 − r)` for the weak cylinder's share in it) to 5 % of its
/// amplitude (measured 0.3-2.4 %: the variable inertia and the finite speed swing, about 1 %
/// of the mean, make the time domain slightly non-linear), and the healthy engine's own
/// content at these orders is predicted to 0.02 of one cylinder's signature.
#[test]
fn time_domain_against_the_harmonic_signatures() {
    let g = genset();
    let det = g.detector(ToothNoise::genset()).unwrap();
    let run = |weak| {
        let case = SynthCase {
            weak,
            teeth: 60,
            cycles: 6,
            seed: 1,
            noise: ToothNoise::none(),
        };
        det.detect(&g.synthesize(&case, &quick()))
    };
    let weak = run(Some((3, 0.3)));
    let healthy = run(None);
    let u = det.signatures(g.layout.speed);
    for (o, reading) in weak.orders.iter().enumerate() {
        let want = u[2][o] * (0.3 * weak.load_scale * 6.0 / (6.0 - 0.3));
        let got = Phasor::from_polar(
            reading.residual_amplitude_rad_s,
            reading.residual_phase_deg.to_radians(),
        );
        let err = (got.re - want.re).hypot(got.im - want.im);
        println!(
            "order {}: relative {:.4}",
            reading.order,
            err / want.amplitude()
        );
        assert!(
            err < 0.05 * want.amplitude(),
            "order {}: {got:?} vs {want:?}",
            reading.order
        );
        let h = healthy.orders[o].residual_amplitude_rad_s;
        println!(
            "healthy order {}: {:.4} of a signature",
            reading.order,
            h / u[2][o].amplitude()
        );
        assert!(
            h < 0.02 * u[2][o].amplitude(),
            "healthy order {}: {h}",
            reading.order
        );
    }
    assert_eq!(weak.weak_cylinder, Some(3));
}

/// The two-mass model of eqs 4.1-4.3 (engine side: pulley to flywheel; the coupling; the
/// generator side on the grid) against the ten-station chain: its two natural frequencies are
/// the chain's two lowest within 2 % (measured 0.04 and 0.8 %), and the change that a weak
/// cylinder makes to the speed orders at the flywheel (weak less healthy: the chain's healthy
/// engine has some order 1½ of its own, from the crank's twist, the rigid crank none) agrees at
/// orders ½ and 1½ to 5 % (measured 0.3 and 2.5 %), order 1 to 10 % (measured 6.0 %: order 1,
/// 157 rad/s, lies close below the coupling mode, 186 rad/s, so the rigid crank's small shift
/// of that mode is magnified).
#[test]
fn two_mass_model_against_the_chain() {
    let g = genset();
    let (m2, l2) = two_mass(&g.model, &g.layout, 7);
    assert_eq!(m2.len(), 2);
    let f2 = m2.natural_modes().unwrap();
    let f10 = g.model.natural_modes().unwrap();
    for k in 0..2 {
        let rel = (f2[k].omega_rad_s - f10[k].omega_rad_s).abs() / f10[k].omega_rad_s;
        println!("mode {k}: relative {rel:.4}");
        assert!(
            rel < 0.02,
            "mode {k}: {} vs {}",
            f2[k].omega_rad_s,
            f10[k].omega_rad_s
        );
    }
    let two = Genset {
        model: m2,
        layout: l2,
        ..g.clone()
    };
    let case = SynthCase {
        weak: Some((2, 0.5)),
        teeth: 36,
        cycles: 6,
        seed: 3,
        noise: ToothNoise::none(),
    };
    let orders = [0.5, 1.0, 1.5];
    let healthy = SynthCase {
        weak: None,
        ..case.clone()
    };
    let change = |m: &Genset| {
        let w = speed_orders(&m.synthesize(&case, &quick()), &orders);
        let h = speed_orders(&m.synthesize(&healthy, &quick()), &orders);
        (0..3)
            .map(|k| w.phasors[k] + h.phasors[k] * -1.0)
            .collect::<Vec<_>>()
    };
    let (a, b) = (change(g), change(&two));
    for k in 0..3 {
        let (x, y) = (a[k], b[k]);
        let err = (x.re - y.re).hypot(x.im - y.im);
        let tol = if orders[k] == 1.0 { 0.10 } else { 0.05 };
        println!("order {}: relative {:.4}", orders[k], err / x.amplitude());
        assert!(
            err < tol * x.amplitude(),
            "order {}: chain {x:?} two-mass {y:?}",
            orders[k]
        );
    }
}

/// A small confusion matrix (debug-fast: 8 cycles, 1.5 s settling, 0.5° steps): every
/// cylinder weak by 20-100 % named, with noise of genset.md, and two healthy engines not
/// accused (0 or a refusal, never a cylinder).
#[test]
fn detector_small_confusion_matrix() {
    let g = genset();
    let det = g.detector(ToothNoise::genset()).unwrap();
    let cases = [
        (Some((1, 0.2)), 11),
        (Some((2, 1.0)), 12),
        (Some((3, 0.3)), 13),
        (Some((4, 0.5)), 14),
        (Some((5, 0.2)), 15),
        (Some((6, 0.3)), 16),
        (None, 17),
        (None, 18),
    ];
    for (weak, seed) in cases {
        let case = SynthCase {
            weak,
            teeth: 36,
            cycles: 8,
            seed,
            noise: ToothNoise::genset(),
        };
        let v = det.detect(&g.synthesize(&case, &quick()));
        match weak {
            Some((k, _)) => assert_eq!(v.weak_cylinder, Some(k), "{weak:?}: {v:?}"),
            None => assert!(matches!(v.weak_cylinder, Some(0) | None), "{v:?}"),
        }
        let sum: f64 = v.posterior.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12);
    }
}
