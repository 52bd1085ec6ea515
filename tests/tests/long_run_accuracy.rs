//! Long-run accuracy of conservative systems (issue 17 item 6): how the global error grows
//! with the run length and the tolerance. The full table is a measurement, ignored in CI
//! (minutes of integration) and run once with
//! `cargo test -p tests --test long_run_accuracy -- --ignored --nocapture`; the README's
//! "Long-run accuracy" tables are its output. The torque-free body over 100 s is also a
//! check that runs in CI (`intermediate_axis_flips_over_100_s`).
//!
//! - A pendulum (the rod of `modes.rs`, 0.5 m, 30° amplitude): after `N` exact periods
//!   (`tests::pendulum_period`, elliptic integral) the exact state is at rest at 30°; the
//!   phase error is `asin(|ω| / ω_max)` and the energy drift `|ΔE| / E_swing`.
//! - A torque-free body spinning near its intermediate axis (Dzhanibekov's wing nut): the
//!   flips of the intermediate axis (sign changes of `ω2`) happen at `t_j = (2j − 1) K(k)/λ`
//!   (Landau and Lifshitz, Mechanics, §37), the error is the time of the last flip against
//!   that, and the energy drift `|ΔE| / E`.

use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use std::f64::consts::PI;

const L: f64 = 0.5;
const M: f64 = 1.2;
const G: f64 = 9.81;

fn pendulum(theta0: f64) -> (Model, f64, f64) {
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, -G, 0.0));
    let rot = Rot3::from_axis_angle(&Vec3::z_axis(), theta0);
    let inertia = cuboid_inertia(M, 0.04, L, 0.03);
    let rod = mb.add_body(
        Body::new("rod", M, inertia)
            .at(rot * Vec3::new(0.0, -0.5 * L, 0.0))
            .oriented(rot),
    );
    let i = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    let j = mb.add_marker(
        "rod.pivot",
        BodyRef::Body(rod),
        Frame::at(Vec3::new(0.0, 0.5 * L, 0.0)),
    );
    mb.add_constraint(Joint::revolute("pivot", i, j));
    let i_o = inertia[(2, 2)] + M * 0.25 * L * L;
    let omega0 = (M * G * 0.5 * L / i_o).sqrt();
    (mb.build().unwrap(), omega0, i_o)
}

fn options(rtol: f64) -> SimulationOptions {
    SimulationOptions {
        rtol,
        ..Default::default()
    }
}

/// Pendulum: phase error (rad) and energy drift after `n` periods at `rtol`.
fn pendulum_errors(rtol: f64, periods: usize) -> (f64, f64) {
    let theta0 = 30f64.to_radians();
    let (model, omega0, i_o) = pendulum(theta0);
    let period = tests::pendulum_period(omega0, theta0);
    let mut sim = Simulation::new(&model, &options(rtol)).unwrap();
    let e_swing = M * G * 0.5 * L * (1.0 - theta0.cos());
    let omega_max = (2.0 * e_swing / i_o).sqrt();
    // Phase: `atan2(−ω/ω_max, θ/θ0)`, exact for small amplitudes, and for 30° within a few
    // per cent of the true phase error (the phase portrait is nearly an ellipse).
    let energy = |sim: &Simulation| {
        let s = sim.body(BodyId(0));
        0.5 * M * s.velocity.norm_squared()
            + 0.5
                * s.angular_velocity_body
                    .dot(&(cuboid_inertia(M, 0.04, L, 0.03) * s.angular_velocity_body))
            + M * G * s.position.y
    };
    let e0 = energy(&sim);
    // The phase in the (θ/θ0, −ω/ω_max) plane at each exact period end (0 on the exact
    // solution), unwrapped from period to period.
    let mut phase = 0.0f64;
    for k in 1..=periods {
        sim.advance_to(k as f64 * period).unwrap();
        let s = sim.body(BodyId(0));
        let theta = s.position.x.atan2(-s.position.y);
        let p = (-s.angular_velocity.z / omega_max).atan2(theta / theta0);
        let mut d = p - phase.rem_euclid(2.0 * PI);
        d = (d + PI).rem_euclid(2.0 * PI) - PI;
        phase += d;
    }
    (phase.abs(), (energy(&sim) - e0).abs() / e_swing)
}

/// Torque-free body near its intermediate axis: error of the last flip time (s) within
/// `t_end`, flips counted and expected, energy drift.
fn wing_nut_errors(rtol: f64, t_end: f64) -> (f64, usize, usize, f64) {
    let (i1, i2, i3) = (0.03, 0.05, 0.07);
    let w0 = Vec3::new(0.0, 10.0, 0.05);
    let mut mb = ModelBuilder::new();
    mb.add_body(
        Body::new("nut", 1.0, Mat3::from_diagonal(&Vec3::new(i1, i2, i3)))
            .with_angular_velocity(w0),
    );
    let model = mb.build().unwrap();
    // Landau-Lifshitz §37 (L² > 2 E I2): ω2 = A sn(λt + K), zero at t_j = (2j − 1) K / λ.
    let e2 = i1 * w0.x * w0.x + i2 * w0.y * w0.y + i3 * w0.z * w0.z; // 2E
    let l2 = (i1 * w0.x).powi(2) + (i2 * w0.y).powi(2) + (i3 * w0.z).powi(2);
    let lambda = ((i3 - i2) * (l2 - e2 * i1) / (i1 * i2 * i3)).sqrt();
    let k2 = (i2 - i1) * (e2 * i3 - l2) / ((i3 - i2) * (l2 - e2 * i1));
    let kk = tests::elliptic_k(k2.sqrt());
    let expected = ((t_end * lambda / kk + 1.0) / 2.0).floor() as usize;
    let t_last = (2.0 * expected as f64 - 1.0) * kk / lambda;
    let mut sim = Simulation::new(&model, &options(rtol)).unwrap();
    let inertia = Mat3::from_diagonal(&Vec3::new(i1, i2, i3));
    let energy = |sim: &Simulation| {
        let w = sim.body(BodyId(0)).angular_velocity_body;
        0.5 * w.dot(&(inertia * w))
    };
    let e0 = energy(&sim);
    // Sample finely enough to place each flip by linear interpolation (a flip lasts about
    // 1/λ; 200 samples per flip interval).
    let dt = kk / lambda / 200.0;
    let (mut t_prev, mut w_prev) = (0.0, w0.y);
    let (mut flips, mut last) = (0, f64::NAN);
    let mut t = 0.0;
    while t < t_end {
        t = (t + dt).min(t_end);
        sim.advance_to(t).unwrap();
        let w = sim.body(BodyId(0)).angular_velocity_body.y;
        if w.signum() != w_prev.signum() {
            flips += 1;
            last = t_prev + (t - t_prev) * w_prev / (w_prev - w);
        }
        (t_prev, w_prev) = (t, w);
    }
    let err = if flips == expected {
        (last - t_last).abs()
    } else {
        f64::INFINITY
    };
    (err, flips, expected, (energy(&sim) - e0).abs() / e0)
}

#[test]
#[ignore = "a measurement of minutes; run once for the README table"]
fn long_run_accuracy_table() {
    println!("pendulum 0.5 m rod, 30 deg, period {:.6} s", {
        let (_, w0, _) = pendulum(30f64.to_radians());
        tests::pendulum_period(w0, 30f64.to_radians())
    });
    println!("| rtol | periods | phase error (rad) | energy drift |");
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10, 1e-12] {
        for periods in [10, 100, 1000] {
            let start = std::time::Instant::now();
            let (phase, drift) = pendulum_errors(rtol, periods);
            println!(
                "| {rtol:.0e} | {periods} | {phase:.2e} | {drift:.2e} |   ({:.1} s)",
                start.elapsed().as_secs_f64()
            );
        }
    }
    println!("| rtol | t_end (s) | flips (expected) | last-flip time error (s) | energy drift |");
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10, 1e-12] {
        for t_end in [10.0, 100.0] {
            let (err, flips, expected, drift) = wing_nut_errors(rtol, t_end);
            println!("| {rtol:.0e} | {t_end} | {flips} ({expected}) | {err:.2e} | {drift:.2e} |");
        }
    }
}

/// The torque-free body near its intermediate axis over 100 s (issue 17 item 6; inertias
/// 0.03, 0.05, 0.07 kg m², ω = (0, 10, 0.05) rad/s; 35 flips of `ω2` in 100 s by the closed
/// form of Landau-Lifshitz §37, one every 2.83 s). Measured (the README's table):
///
/// | rtol | flips (35 exact) | last-flip time error | energy drift |
/// |---|---|---|---|
/// | 1e-6 | 40 | - | 1.07e-4 |
/// | 1e-8 | 36 | - | 4.26e-6 |
/// | 1e-10 | 35 | 1.62e-2 s | 7.86e-8 |
/// | 1e-12 | 35 | 3.39e-4 s | 1.63e-9 |
///
/// Near the intermediate axis a phase error grows exponentially between flips, so the flip
/// count is right only from rtol 1e-10 here, though the energy is kept to 1e-4 at 1e-6. The
/// bounds are 3x the measured figures (the run is deterministic; the factor leaves room for
/// another platform's round-off in the chaotic-looking flip times), and the errors must fall
/// with the tolerance. 0.5 s in the test profile.
#[test]
fn intermediate_axis_flips_over_100_s() {
    let runs: Vec<_> = [1e-6, 1e-8, 1e-10, 1e-12]
        .iter()
        .map(|&rtol| {
            let r = wing_nut_errors(rtol, 100.0);
            println!(
                "rtol {rtol:.0e}: flips {} (expected {}), last-flip error {:.2e} s, energy drift {:.2e}",
                r.1, r.2, r.0, r.3
            );
            (rtol, r)
        })
        .collect();
    for w in runs.windows(2) {
        let ((_, (_, flips_a, expected, drift_a)), (rtol, (_, flips_b, _, drift_b))) = (w[0], w[1]);
        assert!(
            drift_b < drift_a,
            "energy drift at {rtol:e}: {drift_b} vs {drift_a}"
        );
        assert!(
            flips_b.abs_diff(expected) <= flips_a.abs_diff(expected),
            "flips at {rtol:e}: {flips_b} vs {flips_a}"
        );
    }
    for (rtol, (err, flips, expected, drift)) in runs {
        assert_eq!(expected, 35, "the closed form's count");
        let (drift_bound, err_bound) = match rtol {
            1e-6 => (3.2e-4, f64::INFINITY),
            1e-8 => (1.3e-5, f64::INFINITY),
            1e-10 => (2.4e-7, 4.9e-2),
            _ => (4.9e-9, 1.0e-3),
        };
        assert!(drift < drift_bound, "energy drift {drift} at {rtol:e}");
        if err_bound.is_finite() {
            assert_eq!(flips, expected, "flips at {rtol:e}");
            assert!(err < err_bound, "last-flip time error {err} s at {rtol:e}");
        }
    }
}
