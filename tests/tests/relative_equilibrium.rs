//! The spun hoop (`mbd-model/tests/models/spun_hoop.ron`): a bead on a hoop of radius R spun
//! at a constant Ω about its vertical diameter. In the co-rotating frame the bead has the
//! Lagrangian `L = m R² (θ'² + Ω² sin² θ) / 2 + m g R cos θ` (θ from the bottom), so its
//! equilibria are θ = 0 and, for `Ω² > g/R`, `cos θ0 = g / (R Ω²)`; about the latter
//! `θ'' = Ω² sin θ cos θ − (g/R) sin θ` linearizes to
//! `δθ'' = (Ω² cos 2θ0 − (g/R) cos θ0) δθ = −Ω² sin² θ0 δθ`, the stable branch's
//! small-oscillation frequency `ω = Ω sin θ0`. With R = 0.2 m, g = 9.81 m/s², Ω = 10 rad/s:
//! cos θ0 = 0.4905, ω = 8.71443 rad/s, 1.38694 Hz. (`mbd modes --at-time` about this steady
//! rotation gives the frozen-time 1.5915 Hz and warns: `mbd-model/tests/cli.rs`.)

use mbd_core::Simulation;
use tests::{mean_period, zero_crossings};

/// The hoop model with the bead started at `theta` (rad, from the bottom), moving with the
/// hoop (spun at `omega`, radius `r`).
fn hoop(theta: f64, omega: f64, r: f64) -> String {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../mbd-model/tests/models/spun_hoop.ron"
    ))
    .unwrap();
    let (x, z) = (r * theta.sin(), -r * theta.cos());
    src.replace(
        "position: (0.17428863, 0.0, -0.0981), orientation: Global,\n         velocity: (x: 0.0, y: 1.7428863, z: 0.0),",
        &format!(
            "position: ({x:e}, 0.0, {z:e}), orientation: Global,\n         velocity: (x: 0.0, y: {:e}, z: 0.0),",
            omega * x
        ),
    )
}

/// A run started 0.2° off the relative equilibrium oscillates about it at `Ω sin θ0`.
/// Bound 1e-4 relative: the amplitude's nonlinear frequency shift is of order δ² = 1.2e-5,
/// the crossing interpolation between 1 ms samples and rtol 1e-10 are far smaller.
#[test]
fn spun_hoop_oscillates_at_the_relative_equilibrium_frequency() {
    let (g, r, omega) = (9.81f64, 0.2f64, 10.0f64);
    let theta0 = (g / (r * omega * omega)).acos();
    let exact = omega * theta0.sin() / (2.0 * std::f64::consts::PI);
    let delta = 0.2f64.to_radians();
    let src = hoop(theta0 + delta, omega, r);
    assert!(
        src.contains(&format!("{:e}", r * (theta0 + delta).sin())),
        "model not perturbed"
    );
    let loaded = mbd_model::load_str(&src, "hoop.ron", &mbd_model::Registry::new()).unwrap();
    let bead = loaded.model.body_id("bead").unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let (mut t, mut off) = (vec![], vec![]);
    for k in 1..=5000 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        let p = sim.body(bead).position;
        t.push(sim.t());
        // θ from the bottom, from the distance to the spin axis and the depth.
        off.push(p.x.hypot(p.y).atan2(-p.z) - theta0);
    }
    let f = 1.0 / mean_period(&zero_crossings(&t, &off, 1.0)).unwrap();
    let err = (f / exact - 1.0).abs();
    println!(
        "spun hoop: {f:.6} Hz from the run, Ω sin θ0 / 2π = {exact:.6} Hz, rel. error {err:.1e}"
    );
    assert!(err < 1e-4, "{f} Hz vs {exact} Hz");
}

/// The hoop run to t = 0.5 s (turned 5 rad) and linearized in the frame spinning with it:
/// the mode is the relative equilibrium's `Ω sin θ0 / 2π`. Bound 1e-6 relative: the bead's
/// own rotational inertia (1e-9 kg m², turning with the arm) adds 2.5e-7 of `m R²`, the
/// state carries the run's error (rtol 1e-10) and the map's central differences about
/// 1e-10 (measured 1.3e-7).
#[test]
fn spun_hoop_modes_in_the_co_rotating_frame_match_the_closed_form() {
    let (g, r, omega) = (9.81f64, 0.2f64, 10.0f64);
    let theta0 = (g / (r * omega * omega)).acos();
    let exact = omega * theta0.sin() / (2.0 * std::f64::consts::PI);
    let src = hoop(theta0, omega, r);
    let loaded = mbd_model::load_str(&src, "hoop.ron", &mbd_model::Registry::new()).unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    sim.advance_to(0.5).unwrap();
    let point = sim.operating_point();
    let spin = mbd_core::linear::Spin {
        axis: mbd_core::math::Vec3::z(),
        point: mbd_core::math::Vec3::zeros(),
        rate: omega,
    };
    let lin = mbd_core::linear::linearize_rotating(&loaded.model, &point, &spin).unwrap();
    let modes = lin.modes(&loaded.model).unwrap();
    assert_eq!(modes.dof, 1);
    let f = modes.modes[0].frequency_hz;
    let err = (f / exact - 1.0).abs();
    println!(
        "spun hoop, co-rotating modes: {f:.9} Hz, closed form {exact:.9} Hz, rel. error {err:.1e}"
    );
    assert!(err < 1e-6, "{f} Hz vs {exact} Hz");
    // A wrong spin rate is not a relative equilibrium of this state.
    let wrong = mbd_core::linear::Spin { rate: 9.0, ..spin };
    let e = mbd_core::linear::linearize_rotating(&loaded.model, &point, &wrong).unwrap_err();
    assert!(e.to_string().contains("not a relative equilibrium"), "{e}");
}
