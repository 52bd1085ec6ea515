//! The spun hoop (`mbd-model/tests/models/spun_hoop.ron`): a bead on a hoop of radius R spun
//! at a constant Ω about its vertical diameter. In the co-rotating frame the bead has the
//! Lagrangian `L = m R² (θ'² + Ω² sin² θ) / 2 + m g R cos θ` (θ from the bottom), so its
//! equilibria are θ = 0 and, for `Ω² > g/R`, `cos θ0 = g / (R Ω²)`; about the latter
//! `θ'' = Ω² sin θ cos θ − (g/R) sin θ` linearizes to
//! `δθ'' = (Ω² cos 2θ0 − (g/R) cos θ0) δθ = −Ω² sin² θ0 δθ`, the stable branch's
//! small-oscillation frequency `ω = Ω sin θ0`. With R = 0.2 m, g = 9.81 m/s², Ω = 10 rad/s:
//! cos θ0 = 0.4905, ω = 8.71443 rad/s, 1.38694 Hz. `mbd_core::linear::linearize_rotating`
//! gives it in the co-rotating frame; the frozen-time linearization gives the spin rate
//! 1.5915 Hz (`mbd modes --at-time` warns, `--spin` fixes it: `mbd-cli/tests/cli.rs`).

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

/// A sleeping top: a symmetric top (mass m = 0.5 kg, centre of mass l = 0.04 m above the
/// pivot, moments 1.5e-4 and I3 = 2e-4 kg m² about the centre of mass, so I1 = 1.5e-4 + m l²
/// = 9.5e-4 kg m² about the pivot) spinning upright at ω3 = 150 rad/s. Its tilt
/// `w = δx + i δy` obeys `I1 w'' − i I3 ω3 w' − m g l w = 0` (Goldstein §5.7): precession
/// rates `μ± = (I3 ω3 ± sqrt(I3² ω3² − 4 I1 m g l)) / (2 I1)` = 22.329, 9.249 rad/s
/// (inertial). In the frame turning with the top (Ω = ω3 about the vertical) the tilt turns
/// at `μ± − Ω`: modes at `|μ± − ω3| / 2π` = 20.32 and 22.40 Hz, and the spin about the
/// axis is a rigid-body freedom. Bound 1e-6 relative (round-off and the map's differences).
#[test]
fn sleeping_top_modes_in_the_co_rotating_frame_match_the_closed_form() {
    let (m, l, i1, i3, w3, g) = (
        0.5f64,
        0.04f64,
        1.5e-4 + 0.5 * 0.04 * 0.04,
        2e-4f64,
        150.0f64,
        9.81f64,
    );
    let src = format!(
        r#"(
        format: 1,
        gravity: (0.0, 0.0, -{g}),
        bodies: [(name: "top", mass: {m}, inertia: Diagonal(1.5e-4, 1.5e-4, {i3}),
                  position: (0.0, 0.0, {l}), orientation: Global,
                  angular_velocity: (x: 0.0, y: 0.0, z: {w3}))],
        markers: [(name: "ground.pivot", body: "ground", origin: (0.0, 0.0, 0.0)),
                  (name: "top.tip", body: "top", origin: (0.0, 0.0, -{l}))],
        joints: [Spherical(name: "pivot", i: "ground.pivot", j: "top.tip")],
        solver: (end_time: 0.1, output_step: 0.01, rtol: 1e-10),
    )"#
    );
    let loaded = mbd_model::load_str(&src, "top.ron", &mbd_model::Registry::new()).unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    sim.advance_to(0.05).unwrap();
    let point = sim.operating_point();
    let spin = mbd_core::linear::Spin {
        axis: mbd_core::math::Vec3::z(),
        point: mbd_core::math::Vec3::zeros(),
        rate: w3,
    };
    let lin = mbd_core::linear::linearize_rotating(&loaded.model, &point, &spin).unwrap();
    let modes = lin.modes(&loaded.model).unwrap();
    let root = (i3 * i3 * w3 * w3 - 4.0 * i1 * m * g * l).sqrt();
    let mut exact: Vec<f64> = [(i3 * w3 + root) / (2.0 * i1), (i3 * w3 - root) / (2.0 * i1)]
        .iter()
        .map(|mu| (mu - w3).abs() / (2.0 * std::f64::consts::PI))
        .collect();
    exact.sort_by(f64::total_cmp);
    let rigid = modes.modes.iter().filter(|m| m.rigid_body).count();
    let got: Vec<f64> = modes
        .modes
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| m.frequency_hz)
        .collect();
    println!(
        "sleeping top, co-rotating modes: {got:?} Hz (rigid {rigid}), closed form {exact:?} Hz"
    );
    assert_eq!(
        (modes.dof, rigid, got.len()),
        (3, 1, 2),
        "{:?}",
        modes.modes
    );
    for (f, e) in got.iter().zip(&exact) {
        assert!((f / e - 1.0).abs() < 1e-6, "{f} Hz vs {e} Hz");
    }
}
