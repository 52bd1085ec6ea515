//! Rung 1 (analytic): free and spinning rigid bodies — torque-free motion (Euler-Poinsot),
//! the heavy symmetric top, a fast rotor, and a body tumbling through every orientation.

use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Euler313, Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use std::f64::consts::PI;
use tests::{mean_period, torque_free_period, zero_crossings};

/// Principal moments (kg m²) and the rotation from principal axes to the body frame: the
/// body-frame tensor `R diag(I) Rᵀ` has non-zero products of inertia.
const PRINCIPAL: [f64; 3] = [0.2, 0.35, 0.45];

fn principal_axes() -> Rot3 {
    Euler313::new(0.4, 0.9, -0.3).rotation()
}

fn body_inertia() -> Mat3 {
    let r = principal_axes();
    r.matrix() * Mat3::from_diagonal(&Vec3::from(PRINCIPAL)) * r.matrix().transpose()
}

/// Torque-free body: angular momentum (global) and kinetic energy conserved to 1e-7
/// relative over 20 s; spin started near the intermediate axis flips with the period of the
/// exact elliptic-function solution within 1 %.
#[test]
fn torque_free_body_conserves_momentum_and_flips_with_exact_period() {
    let j = body_inertia();
    assert!(
        j[(0, 1)].abs() > 1e-3 && j[(1, 2)].abs() > 1e-3,
        "products of inertia are non-zero"
    );
    // Near the intermediate principal axis, in principal components.
    let w_principal = Vec3::new(0.75, 6.0, 0.75);
    let w_body = principal_axes() * w_principal;
    let orientation = Euler313::new(0.2, 1.1, 0.5).rotation();
    let mut mb = ModelBuilder::new();
    mb.add_body(
        Body::new("body", 3.0, j)
            .oriented(orientation)
            .with_angular_velocity(orientation * w_body)
            .with_velocity(Vec3::zeros()),
    );
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-11,
            ..Default::default()
        },
    )
    .unwrap();
    let h0 = sim.angular_momentum();
    let e0 = sim.kinetic_energy();
    let (mut times, mut w2) = (vec![], vec![]);
    let (mut dh, mut de): (f64, f64) = (0.0, 0.0);
    let dt = 2e-3;
    for k in 0..=10_000 {
        let t = k as f64 * dt;
        sim.advance_to(t).unwrap();
        dh = dh.max((sim.angular_momentum() - h0).norm() / h0.norm());
        de = de.max((sim.kinetic_energy() - e0).abs() / e0);
        let wp = principal_axes().inverse() * sim.body(BodyId(0)).angular_velocity_body;
        times.push(t);
        w2.push(wp.y);
    }
    let [i1, i2, i3] = PRINCIPAL;
    let exact = torque_free_period(i1, i2, i3, e0, h0.norm());
    let measured = mean_period(&zero_crossings(&times, &w2, 1.0)).unwrap();
    let err = (measured / exact - 1.0).abs();
    println!(
        "flip period {measured:.6} s, exact {exact:.6} s, rel. error {err:.2e}; |ΔH|/H {dh:.2e}, ΔT/T {de:.2e}; re-basings {}; {:?}",
        sim.rebasings(),
        sim.statistics()
    );
    assert!(20.0 > 2.0 * exact, "at least two flips in the window");
    assert!(err < 0.01, "flip period {measured} vs {exact}");
    assert!(dh < 1e-7, "angular momentum drift {dh}");
    assert!(de < 1e-7, "kinetic energy drift {de}");
}

/// Heavy symmetric top on a spherical joint, started on the exact steady-precession
/// solution: `m g l = Ω (I3 ω3 − I1 Ω cos θ)` (slow root). The precession rate is measured
/// over 2 s and must be within 0.1 % of `Ω`; the tilt must stay put.
#[test]
fn top_steady_precession_rate() {
    let (m, l, g): (f64, f64, f64) = (1.5, 0.08, 9.81);
    let (it_cm, i3): (f64, f64) = (2.0e-3, 3.0e-3);
    let theta: f64 = 30f64.to_radians();
    let w3: f64 = 150.0;
    let i1 = it_cm + m * l * l;
    let c = i1 * theta.cos();
    let omega_p = (i3 * w3 - ((i3 * w3).powi(2) - 4.0 * c * m * g * l).sqrt()) / (2.0 * c);
    let axis = Vec3::new(theta.sin(), 0.0, theta.cos());
    let omega = Vec3::z() * omega_p + axis * (w3 - omega_p * theta.cos());
    let orientation = Rot3::from_axis_angle(&Vec3::y_axis(), theta);
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, 0.0, -g));
    let top = mb.add_body(
        Body::new("top", m, Mat3::from_diagonal(&Vec3::new(it_cm, it_cm, i3)))
            .at(axis * l)
            .oriented(orientation)
            .with_angular_velocity(omega),
    );
    let pi = mb.add_marker("ground.tip", BodyRef::Ground, Frame::identity());
    let pj = mb.add_marker(
        "top.tip",
        BodyRef::Body(top),
        Frame::at(Vec3::new(0.0, 0.0, -l)),
    );
    mb.add_constraint(Joint::spherical("tip", pi, pj));
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut azimuth, mut last, mut tilt_err): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let t_end = 2.0;
    for k in 1..=2000 {
        sim.advance_to(k as f64 * t_end / 2000.0).unwrap();
        let s = sim.body(top).orientation * Vec3::z();
        let a = s.y.atan2(s.x);
        let mut d = a - last;
        d -= 2.0 * PI * (d / (2.0 * PI)).round();
        azimuth += d;
        last = a;
        tilt_err = tilt_err.max((s.z.acos() - theta).abs());
    }
    let rate = azimuth / t_end;
    let err = (rate / omega_p - 1.0).abs();
    println!(
        "precession {rate:.6} rad/s, exact {omega_p:.6} rad/s, rel. error {err:.2e}; tilt error {tilt_err:.2e} rad; {:?}",
        sim.statistics()
    );
    assert!(err < 1e-3, "precession rate {rate} vs {omega_p}");
    assert!(tilt_err < 1e-5, "tilt wandered by {tilt_err} rad");
}

/// A 10 kg rotor with a 1 mm unbalance spinning at 3600 rpm about a horizontal revolute
/// joint for 1 s: no integrator failure, energy (kinetic + gravity) conserved to 1e-6.
#[test]
fn rotor_at_3600_rpm_conserves_energy() {
    let omega = 3600.0 * 2.0 * PI / 60.0;
    // Body z along global x: A maps body z to global x.
    let orientation = Rot3::from_axis_angle(&Vec3::y_axis(), PI / 2.0);
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, 0.0, -9.81));
    let rotor = mb.add_body(
        Body::new(
            "rotor",
            10.0,
            Mat3::from_diagonal(&Vec3::new(0.06, 0.06, 0.1)),
        )
        .at(Vec3::new(0.0, 0.0, -0.001))
        .oriented(orientation)
        .with_angular_velocity(Vec3::new(omega, 0.0, 0.0)),
    );
    let axis = Frame::with_z_axis(Vec3::zeros(), Vec3::x()).unwrap();
    let gi = mb.add_marker("ground.axis", BodyRef::Ground, axis);
    let rj = mb.add_marker_global("rotor.axis", BodyRef::Body(rotor), axis);
    mb.add_constraint(Joint::revolute("bearing", gi, rj));
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-9,
            ..Default::default()
        },
    )
    .unwrap();
    let e0 = sim.kinetic_energy() + sim.potential_energy();
    let mut de: f64 = 0.0;
    for k in 1..=1000 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        de = de.max((sim.kinetic_energy() + sim.potential_energy() - e0).abs() / e0);
    }
    let w = sim.body(rotor).angular_velocity;
    println!(
        "rotor: ΔE/E {de:.2e}, ω at 1 s {w:?}, |Φ| {:.2e}, {:?}",
        sim.constraint_violation(),
        sim.statistics()
    );
    assert!(de < 1e-6, "energy drift {de}");
    assert!((w.x / omega - 1.0).abs() < 1e-4, "speed {w:?}");
    assert!(
        w.y.abs() < 1e-6 && w.z.abs() < 1e-6,
        "spin axis left the bearing: {w:?}"
    );
}

/// A free body spinning about its body x axis (a principal axis; the other two principal
/// axes are tilted, so products of inertia are non-zero) with a wobble: its body z axis
/// sweeps a great circle through the Euler reference axis again and again, where `sin θ`
/// would vanish. Re-basing must happen (and is counted), and energy and momentum are still
/// conserved to 1e-6 over 10 s. (The flip test above re-bases too, through a general motion.)
#[test]
fn tumbling_body_rebases_and_conserves_energy() {
    let tilt = Rot3::from_axis_angle(&Vec3::x_axis(), 0.5);
    let j = tilt.matrix() * Mat3::from_diagonal(&Vec3::from(PRINCIPAL)) * tilt.matrix().transpose();
    let orientation = Euler313::new(1.0, 0.5, 2.0).rotation();
    let w = orientation * Vec3::new(8.0, 0.3, 0.2);
    let mut mb = ModelBuilder::new();
    mb.add_body(
        Body::new("tumbler", 2.0, j)
            .oriented(orientation)
            .with_angular_velocity(w)
            .with_velocity(Vec3::new(0.1, 0.0, 0.0)),
    );
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let e0 = sim.kinetic_energy();
    let h0 = sim.angular_momentum();
    let (mut de, mut dh): (f64, f64) = (0.0, 0.0);
    let mut min_cos: f64 = 1.0;
    let mut max_cos: f64 = -1.0;
    for k in 1..=2000 {
        sim.advance_to(k as f64 * 5e-3).unwrap();
        de = de.max((sim.kinetic_energy() - e0).abs() / e0);
        dh = dh.max((sim.angular_momentum() - h0).norm() / h0.norm());
        let z = sim.body(BodyId(0)).orientation * Vec3::z();
        min_cos = min_cos.min(z.z);
        max_cos = max_cos.max(z.z);
    }
    println!(
        "tumbler: {} re-basings, ΔE/E {de:.2e}, |ΔH|/H {dh:.2e}, body z·Z in [{min_cos:.3}, {max_cos:.3}], {:?}",
        sim.rebasings(),
        sim.statistics()
    );
    assert!(sim.rebasings() > 20, "re-basing was exercised");
    assert!(max_cos - min_cos > 1.5, "the body turned over");
    assert!(de < 1e-6 && dh < 1e-6, "drift ΔE/E {de}, |ΔH|/H {dh}");
}
