//! Rung 1: the starter motor (seed 002 eq 18) and Petroff bearing friction (eq 19) on a
//! flywheel in a revolute bearing, against the closed-form speed histories.

use engine_models::drive::{Film, JournalBearing, PetroffBearing, StarterMotor};
use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{BodyId, MarkerId, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;

/// A flywheel (polar inertia `j`, kg m²) about global z; returns the builder, the body and the
/// shaft and block markers.
fn flywheel(j: f64, w0: f64) -> (ModelBuilder, BodyId, MarkerId, MarkerId) {
    let mut mb = ModelBuilder::new();
    let mut body = Body::new(
        "flywheel",
        10.0,
        Mat3::from_diagonal(&Vec3::new(0.6 * j, 0.6 * j, j)),
    );
    if w0 != 0.0 {
        body = body.with_angular_velocity(Vec3::new(0.0, 0.0, w0));
    }
    let b = mb.add_body(body);
    let block = mb.add_marker("block.axis", BodyRef::Ground, Frame::identity());
    let shaft = mb.add_marker("flywheel.axis", BodyRef::Body(b), Frame::identity());
    mb.add_constraint(Joint::revolute("main_bearing", block, shaft));
    (mb, b, shaft, block)
}

/// `J ω' = T_s (1 − ω/ω_f)` from rest: `ω = ω_f (1 − exp(−T_s t / (J ω_f)))` while engaged,
/// then constant; 1e-6 relative.
#[test]
fn starter_spins_up_on_its_torque_speed_line() {
    let (j, ts, wf) = (0.08, 300.0, 400.0);
    let (mut mb, b, shaft, block) = flywheel(j, 0.0);
    mb.add_force(StarterMotor::new("starter", shaft, block, ts, wf, (0.0, 0.1)).unwrap());
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            max_step: Some(1e-3),
            ..Default::default()
        },
    )
    .unwrap();
    let exact = |t: f64| wf * (1.0 - (-ts * t.min(0.1) / (j * wf)).exp());
    let mut worst: f64 = 0.0;
    for k in 1..=40 {
        let t = k as f64 * 5e-3;
        sim.advance_to(t).unwrap();
        if (t - 0.1).abs() > 2e-3 {
            worst = worst.max((sim.body(b).angular_velocity.z / exact(t) - 1.0).abs());
        }
    }
    println!(
        "starter spin-up: worst relative speed error {worst:.2e}; ω(0.2 s) = {:.3} rad/s",
        sim.body(b).angular_velocity.z
    );
    assert!(worst < 1e-6, "{worst}");
}

/// Petroff torque `−c_t ω`, `c_t = π η R³ l / c` (π film): `ω = ω0 exp(−c_t t / J)`, 1e-6.
#[test]
fn petroff_bearing_spins_the_flywheel_down() {
    let (j, w0) = (0.08, 377.0);
    let bearing = JournalBearing {
        viscosity: 0.01,
        radius: 0.03,
        width: 0.02,
        clearance: 2e-5,
        film: Film::Half,
    };
    let (mut mb, b, shaft, block) = flywheel(j, w0);
    let petroff = PetroffBearing::new("oil_film", shaft, block, &bearing).unwrap();
    let ct = std::f64::consts::PI * 0.01 * 0.03f64.powi(3) * 0.02 / 2e-5;
    assert!((petroff.coefficient / ct - 1.0).abs() < 1e-14);
    mb.add_force(petroff);
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    sim.advance_to(2.0).unwrap();
    let exact = w0 * (-ct * 2.0 / j).exp();
    let got = sim.body(b).angular_velocity.z;
    println!("Petroff spin-down: ω(2 s) = {got:.6} rad/s, exact {exact:.6}");
    assert!((got / exact - 1.0).abs() < 1e-6, "{got} vs {exact}");
    let bad = JournalBearing {
        clearance: 0.0,
        ..bearing
    };
    assert!(
        PetroffBearing::new("b", shaft, block, &bad)
            .unwrap_err()
            .contains("must be positive")
    );
    assert!(StarterMotor::new("s", shaft, block, 300.0, 400.0, (0.1, 0.0)).is_err());
}
