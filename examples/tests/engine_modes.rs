//! Issue 16 item 6: the seed engine's modes with the main bearings linearized at a given
//! cycle-mean load. The journals are moved to the eccentricity at which their film carries
//! that load steadily: read back from the state handed to the modal analysis, the journal
//! centres must sit at the short-bearing closed form's eccentricity and attitude (Hamrock,
//! *Fundamentals of Fluid Film Lubrication*, ch. 10) in each shell's frame and move with their
//! shells; and a heavier load must stiffen the film (the shaft's whirl on its films rises).

use engine_models::engine::EngineSpec;
use engine_models::runs::whirl::{engine_modes_running, flat_engine, mean_load_state, run_engine};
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
fn lowest_bending(m: &engine_models::runs::whirl::EngineModes) -> f64 {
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
        let expected = ocvirk_eccentricity(&spec, w, state.crank_speed);
        let attitude = (PI * (1.0 - expected * expected).sqrt() / (4.0 * expected)).atan();
        let (op, _) = mean_load_state(&spec, &model, state, &forces).unwrap();
        let c = spec.bearings.clearance;
        for k in 0..n {
            // With web beams the journal body is the journal alone: its centre marker is its
            // centre of mass (slots 0..3 of its coordinates, 6..9 of its velocities).
            let jb = parts.journals[k].0;
            let shell = model
                .marker_id(&format!("main_bearing{}.shell.centre", k + 1))
                .unwrap();
            let mbd_core::body::BodyRef::Body(sb) = model.markers()[shell.0].body else {
                panic!("a shell on ground")
            };
            let q = |b: usize| Vec3::new(op.y[15 * b], op.y[15 * b + 1], op.y[15 * b + 2]);
            let u = |b: usize| Vec3::new(op.y[15 * b + 6], op.y[15 * b + 7], op.y[15 * b + 8]);
            // The shell's frame: x = global z, y = −global y, z = global x.
            let d = q(jb) - q(sb.0);
            let e = Vec3::new(d.z, -d.y, d.x);
            // The load on the film points down the shell's −x; the journal sits at the
            // attitude angle from it, towards the sense of rotation (+z).
            let load = Vec3::new(-1.0, 0.0, 0.0);
            let phi = load.cross(&e).z.atan2(load.dot(&e));
            let eps = e.x.hypot(e.y) / c;
            // Newton in `steady_position` stops at 1e-10 of the load and `(W/ε) ∂ε/∂W` is at
            // most 1 here; the positions are differences of coordinates of about 0.1 m (1e-17
            // m of round-off, 1e-12 of c).
            assert!(
                (eps - expected).abs() < 1e-9 && (phi - attitude).abs() < 1e-9,
                "bearing {}: ε {eps}, attitude {phi} against the closed form's {expected}, {attitude} at {w} N",
                k + 1
            );
            let v = u(jb) - u(sb.0);
            assert!(
                v.y.abs() < 1e-12 && v.z.abs() < 1e-12,
                "bearing {}: the journal moves against its shell at {v:?} m/s",
                k + 1
            );
        }
        let m = engine_modes_running(&spec, state, &forces).unwrap();
        for e in &m.bearing_eccentricity {
            assert!(
                (e - expected).abs() < 1e-9,
                "reported ε {e} against {expected}"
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
