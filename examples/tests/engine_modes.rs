//! Issue 16 item 6: the seed engine's modes with the main bearings linearized at a given
//! cycle-mean load. The journals are moved to the eccentricity at which their film carries
//! that load steadily; the eccentricity must be the short-bearing closed form's (Hamrock,
//! *Fundamentals of Fluid Film Lubrication*, ch. 10), and a heavier load must stiffen the film
//! (the shaft's whirl on its films rises in frequency).

use engine_models::engine::EngineSpec;
use examples::whirl::{engine_modes_running, flat_engine, run_engine};
use mbd_core::SimulationOptions;
use mbd_core::math::Vec3;
use std::f64::consts::PI;

/// Ocvirk's resultant load at eccentricity ratio `eps`: `√(W_r² + W_t²)` with
/// `W_r = k ε²/(1 − ε²)²`, `W_t = k π ε/(4 (1 − ε²)^{3/2})`, `k = η U L³/c²`, `U = R ω`.
fn ocvirk_load(spec: &EngineSpec, eps: f64, omega: f64) -> f64 {
    let b = &spec.bearings;
    let (r, l) = (0.5 * spec.shaft.journal_diameter, spec.shaft.journal_width);
    let k = b.viscosity * r * omega.abs() * l.powi(3) / (b.clearance * b.clearance);
    let s2 = 1.0 - eps * eps;
    (k * eps * eps / (s2 * s2)).hypot(k * PI * eps / (4.0 * s2.powf(1.5)))
}

/// The eccentricity ratio carrying `w` (bisection on the closed form to 1e-14).
fn ocvirk_eccentricity(spec: &EngineSpec, w: f64, omega: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 0.99);
    while hi - lo > 1e-14 {
        let mid = 0.5 * (lo + hi);
        if ocvirk_load(spec, mid, omega) < w {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The lowest bending mode (the shaft whirling on its films, resonant or not).
fn lowest_bending(m: &examples::whirl::EngineModes) -> f64 {
    m.modes
        .iter()
        .find(|m| m.kind == "bending" || m.kind == "film whirl")
        .map(|m| m.frequency_hz)
        .expect("a bending mode")
}

#[test]
fn modes_at_a_mean_load_put_the_journals_at_its_steady_eccentricity() {
    let spec = EngineSpec::seed();
    let (model, parts) = flat_engine(&spec, 3660.0).unwrap();
    let dir = std::env::temp_dir().join(format!("examples-engine-modes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let options = SimulationOptions {
        rtol: 1e-6,
        ..Default::default()
    };
    let run = run_engine(
        &model,
        &parts,
        &options,
        0.004,
        1e-4,
        &dir.join("results.csv"),
        &[],
        0.0039,
        |_| {},
    )
    .unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let state = run.captured.last().expect("a kept running state");
    let n = state.journal_centres.len();
    assert_eq!(n, spec.n_cylinders() + 1, "one film per main bearing");
    let mut whirl = Vec::new();
    for w in [1000.0, 8000.0] {
        // The film pushes the journals up (the shell's +x is global +z) against a load down.
        let forces = vec![Vec3::new(w, 0.0, 0.0); n];
        let m = engine_modes_running(&spec, state, &forces).unwrap();
        let expected = ocvirk_eccentricity(&spec, w, state.crank_speed);
        for (k, e) in m.bearing_eccentricity.iter().enumerate() {
            // Newton in `steady_position` stops at 1e-10 of the load; ∂ε/∂W·W/ε < 10 here.
            assert!(
                (e - expected).abs() < 1e-8,
                "bearing {}: ε {e} against the closed form's {expected} at {w} N",
                k + 1
            );
        }
        assert!(
            m.state.contains("cycle-mean load eccentricity"),
            "{}",
            m.state
        );
        whirl.push(lowest_bending(&m));
    }
    // ε 0.3 → 0.8: the film's stiffness grows several times; the whirl must rise.
    assert!(
        whirl[1] > 1.2 * whirl[0],
        "lowest bending mode {:.1} Hz at 1 kN against {:.1} Hz at 8 kN",
        whirl[0],
        whirl[1]
    );
    std::fs::remove_dir_all(&dir).ok();
}
