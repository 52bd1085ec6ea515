//! Critical speeds, phase-vector sums, forced response and the calibrated cylinder torque of
//! the genset (seed 001 §4.3 C-E, issue 19 item 3).

use engine_models::orders::Phasor;
use engine_models::torsion::excitation::{
    CylinderTorque, GensetRating, PressureTable, calibrate_genset, genset_slider_crank,
};
use engine_models::torsion::forced::{
    critical_speeds, damping_with_crank_modes, equilibrium_amplitude, harmonic_response,
    is_major_order, modal_damping_ratios, modal_response, order_forcing, relative_amplitudes,
    shaft_stresses, vector_sum,
};
use engine_models::torsion::{EngineLayout, Mode, TorsionModel, TorsionSpec};
use std::f64::consts::PI;
use std::sync::OnceLock;

fn genset() -> (TorsionModel, EngineLayout, Vec<Mode>) {
    let spec = TorsionSpec::genset();
    let m = spec.model();
    let modes = m.natural_modes().unwrap();
    (m, spec.engine_layout().unwrap(), modes)
}

/// The calibrated cylinder and its torque at 1500 rpm (computed once: about 0.1 s).
fn cylinder() -> &'static (
    engine_models::torsion::excitation::GensetCylinder,
    CylinderTorque,
) {
    static C: OnceLock<(
        engine_models::torsion::excitation::GensetCylinder,
        CylinderTorque,
    )> = OnceLock::new();
    C.get_or_init(|| {
        let r = GensetRating::genset();
        let c = calibrate_genset(&r).unwrap();
        let t = CylinderTorque::new(&genset_slider_crank(), &c.table, r.speed, 12.0);
        (c, t)
    })
}

/// A rigid crank (every cylinder's relative amplitude 1) with the firing order 1-5-3-6-2-4:
/// the six vectors line up at orders 3, 6, 9, 12 (sum 6) and cancel at every other half order
/// (the sum of the sixth roots of unity, or of the three cube roots twice). Exact up to the
/// rounding of six unit vectors: 1e-12.
#[test]
fn vector_sums_of_a_rigid_crank() {
    let (m, layout, _) = genset();
    let rigid = vec![1.0; m.len()];
    for k in 1..=24 {
        let q = f64::from(k) / 2.0;
        let s = vector_sum(&rigid, &layout, q).amplitude();
        let major = k % 6 == 0;
        assert_eq!(is_major_order(q, 6), major, "order {q}");
        let want = if major { 6.0 } else { 0.0 };
        assert!((s - want).abs() < 1e-12, "order {q}: {s}");
    }
}

/// The genset's critical speeds in 750-2200 rpm: every entry is `60 ω / (2π q)` of a mode,
/// the major ones at orders multiple of 3 with the mode's relative amplitudes summed in
/// phase (the vector sum equals `Σ θ` at the cylinders, 1e-12), and the one-node crank mode's
/// order-6 and order-9 criticals are in range (they lie near the rated speed's neighbours).
#[test]
fn genset_critical_speeds() {
    let (_, layout, modes) = genset();
    let cs = critical_speeds(&modes, &layout, 12.0, 750.0, 2200.0);
    assert!(!cs.is_empty());
    for c in &cs {
        let w = modes[c.mode].omega_rad_s;
        assert!((c.rpm - 60.0 * w / (2.0 * PI * c.order)).abs() < 1e-9 * c.rpm);
        assert!((750.0..=2200.0).contains(&c.rpm));
        if c.kind == "major" {
            let rel = relative_amplitudes(&modes[c.mode]);
            let sum: f64 = layout.cylinder_station.iter().map(|&s| rel[s]).sum();
            assert!((c.vector_sum - sum.abs()).abs() < 1e-12, "{c:?}");
        }
    }
    assert!(cs.windows(2).all(|w| w[0].rpm <= w[1].rpm));
    let has = |mode: usize, order: f64| cs.iter().any(|c| c.mode == mode && c.order == order);
    assert!(has(2, 6.0) && has(2, 9.0), "{cs:?}");
}

/// One disc on a spring to ground with a damper: `x = T / (k − Ω² J + i Ω c)` (closed form),
/// by the damped solver and by the modal superposition (a single mode, so exact): 1e-12.
#[test]
fn one_disc_matches_the_closed_form() {
    let src = "(name: \"one\", stations: [(name: \"a\", inertia: 0.8)], shafts: [],
        dampers: [(station: \"a\", damping: 35.0)], ground_springs: [(station: \"a\", stiffness: 4.0e4)])";
    let m = TorsionSpec::from_ron(src, "one.ron").unwrap().model();
    let modes = m.natural_modes().unwrap();
    let c = m.damping_matrix();
    let zeta = modal_damping_ratios(&modes, &c);
    let t = Phasor::new(120.0, -40.0);
    for omega in [10.0, 150.0, 223.6, 400.0] {
        let want = {
            let d = Phasor::new(4.0e4 - omega * omega * 0.8, omega * 35.0);
            let n = d.re * d.re + d.im * d.im;
            Phasor::new(
                (t.re * d.re + t.im * d.im) / n,
                (t.im * d.re - t.re * d.im) / n,
            )
        };
        for x in [
            harmonic_response(&m, &c, omega, &[t])[0],
            modal_response(&modes, &zeta, omega, &[t])[0],
        ] {
            let err = (x.re - want.re).hypot(x.im - want.im);
            assert!(
                err <= 1e-12 * want.amplitude(),
                "Ω {omega}: {x:?} vs {want:?}"
            );
        }
    }
}

/// With proportional damping only (the crank modes' modal damping and nothing else: the
/// model's dampers removed), the modal superposition is the exact solution: 1e-9 relative at
/// every station and speed. With the genset's real, non-proportional dampers the method
/// neglects the cross terms `φ_rᵀ C φ_s`, which change the response by a fraction of order
/// `Ω φ_rᵀ C φ_s / |ω_r² − Ω²|`: at forcing frequencies at least 20 % away from every natural
/// frequency it agrees to 5 % above twice the coupling mode (measured 2.5 %, near the
/// coupling hub's mode whose damper is the coupling's) and to 10 % below it (measured 6.5 %:
/// the grid and coupling modes, 15 % and 13 % of critical, are coupled by the same dampers).
#[test]
fn damped_solution_against_the_modal_magnifier_method() {
    let (m, layout, modes) = genset();
    let mut bare = m.clone();
    bare.shaft_damping.iter_mut().for_each(|c| *c = 0.0);
    bare.ground_damping.iter_mut().for_each(|c| *c = 0.0);
    let mut all_crank = layout.clone();
    all_crank.first_crank_mode = 0;
    let c_prop = damping_with_crank_modes(&bare, &modes, &all_crank);
    let zeta_prop = modal_damping_ratios(&modes, &c_prop);
    let c_real = damping_with_crank_modes(&m, &modes, &layout);
    let zeta_real = modal_damping_ratios(&modes, &c_real);
    let cq = Phasor::new(300.0, 150.0);
    let (mut worst_prop, mut worst_real, mut worst_low) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=24 {
        let q = f64::from(k) / 2.0;
        let f = order_forcing(&m, &layout, q, cq, &[1.0, 0.9, 1.0, 1.05, 1.0, 0.97]);
        for rpm in (750..=2200).step_by(25) {
            let omega = q * f64::from(rpm) * PI / 30.0;
            let rel = |a: &[Phasor], b: &[Phasor]| {
                let scale = b.iter().map(|v| v.amplitude()).fold(0.0, f64::max);
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x.re - y.re).hypot(x.im - y.im) / scale)
                    .fold(0.0, f64::max)
            };
            let exact = harmonic_response(&bare, &c_prop, omega, &f);
            let modal = modal_response(&modes, &zeta_prop, omega, &f);
            worst_prop = worst_prop.max(rel(&modal, &exact));
            let away = modes
                .iter()
                .all(|md| (omega - md.omega_rad_s).abs() > 0.2 * md.omega_rad_s);
            if away {
                let exact = harmonic_response(&m, &c_real, omega, &f);
                let modal = modal_response(&modes, &zeta_real, omega, &f);
                let r = rel(&modal, &exact);
                if omega > 2.0 * modes[1].omega_rad_s {
                    worst_real = worst_real.max(r);
                } else {
                    worst_low = worst_low.max(r);
                }
            }
        }
    }
    assert!(worst_prop < 1e-9, "proportional: {worst_prop:e}");
    assert!(
        worst_real < 0.05,
        "crank range, away from resonance: {worst_real}"
    );
    assert!(
        worst_low < 0.10,
        "below twice the coupling mode: {worst_low}"
    );
    println!(
        "modal vs damped: proportional {worst_prop:e}, crank range {worst_real:e}, low {worst_low:e}"
    );
}

/// The thesis's equilibrium-amplitude method at the genset's major crank-mode criticals
/// (orders 6 and 9 of the one-node crank mode) against the damped harmonic solution at the
/// same speed: the resonant free-end amplitude and the largest shaft stress agree to 3 %
/// (the other modes' off-resonant share, about 1 % here, and the coupling of the crank mode
/// to the others through the non-proportional dampers).
#[test]
fn equilibrium_amplitude_against_the_damped_solution_at_resonance() {
    let (m, layout, modes) = genset();
    let c = damping_with_crank_modes(&m, &modes, &layout);
    let zeta = modal_damping_ratios(&modes, &c);
    let (_, torque) = cylinder();
    for order in [6.0, 9.0] {
        let w = modes[2].omega_rad_s;
        let omega_e = w / order;
        let cq = torque.harmonic_at_speed(order, omega_e);
        let ea = equilibrium_amplitude(&m, &modes, 2, &layout, order, cq.amplitude(), zeta[2]);
        let x = harmonic_response(&m, &c, w, &order_forcing(&m, &layout, order, cq, &[1.0; 6]));
        let free = x[0].amplitude();
        assert!(
            (ea.resonant_rad - free).abs() < 0.03 * free,
            "order {order}: {} vs {free}",
            ea.resonant_rad
        );
        let max = |s: &[Option<f64>]| s.iter().flatten().fold(0.0f64, |a, b| a.max(*b));
        let (s_ea, s_full) = (max(&ea.stress_pa), max(&shaft_stresses(&m, &x)));
        assert!((s_ea - s_full).abs() < 0.03 * s_full, "{s_ea} vs {s_full}");
        assert!((ea.magnifier - 0.5 / zeta[2]).abs() < 1e-12);
        // The crank mode's magnifier: 30 from the modal damping, a little less with the
        // crank friction and coupling dampers (1/(2ζ) = 27.8 measured).
        assert!(
            ea.magnifier > 25.0 && ea.magnifier < 30.0,
            "{}",
            ea.magnifier
        );
    }
}

/// The calibration (genset.md): 130 kW brake at 1500 rpm with 1.5 bar FMEP (to 1e-6, the
/// bisection's tolerance on the fuel mass being far finer), the peak pressure in 100-165 bar;
/// the cycle mean of the cylinder torque is the mean indicated torque `W_i / 4π` (the
/// reciprocating inertia torque has zero mean: 1e-9 relative, trapezoidal rule on a periodic
/// integrand), and the six cylinders' phased harmonics `Σ_j c_k e^(−i k φ_j / 2)` equal the
/// harmonics of the summed torque signal (the phase convention, 1e-9 of the largest).
#[test]
fn calibrated_cylinder_torque() {
    let (cyl, torque) = cylinder();
    assert!(
        (cyl.brake_power - 130.0e3).abs() < 1e-6 * 130.0e3,
        "{}",
        cyl.brake_power
    );
    let peak_bar = cyl.peak_pressure / 1e5;
    assert!((100.0..=165.0).contains(&peak_bar), "{peak_bar} bar");
    assert!((cyl.table.peak() / 1e5 - peak_bar).abs() < 0.5);
    let crank = genset_slider_crank();
    let mean_indicated = cyl.table.indicated_work(&crank) / (4.0 * PI);
    assert!((torque.mean - mean_indicated).abs() < 1e-9 * mean_indicated);
    // Reciprocating inertia alone: zero mean.
    let flat = PressureTable {
        pa: vec![1.0e5; cyl.table.pa.len()],
        ambient: 1.0e5,
    };
    let inertia = CylinderTorque::new(&crank, &flat, torque.omega, 2.0);
    let scale = inertia.harmonic(2.0).amplitude();
    assert!(inertia.mean.abs() < 1e-9 * scale, "{}", inertia.mean);
    // Six cylinders summed in the time domain against the phased harmonics.
    let (_, layout, _) = genset();
    let n = torque.torque.len();
    let sum: Vec<f64> = (0..n)
        .map(|m| {
            layout
                .firing
                .iter()
                .map(|phi| {
                    let shift = (phi / (4.0 * PI) * n as f64).round() as usize;
                    torque.torque[(m + n - shift) % n]
                })
                .sum()
        })
        .collect();
    let big = torque
        .harmonics
        .iter()
        .map(|h| h.amplitude())
        .fold(0.0, f64::max);
    for k in 1..=24usize {
        let q = k as f64 / 2.0;
        let phased = layout.firing.iter().fold(Phasor::ZERO, |a, phi| {
            a + torque.harmonic(q) * Phasor::from_polar(1.0, -q * phi)
        });
        let direct = dft_of(&sum, k);
        let err = (phased.re - direct.re).hypot(phased.im - direct.im);
        assert!(err < 1e-9 * big, "order {q}: {phased:?} vs {direct:?}");
    }
}

fn dft_of(v: &[f64], k: usize) -> Phasor {
    let n = v.len();
    v.iter().enumerate().fold(Phasor::ZERO, |a, (m, x)| {
        a + Phasor::from_polar(2.0 * x / n as f64, -2.0 * PI * (k * m) as f64 / n as f64)
    })
}
