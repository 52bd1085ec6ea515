//! Couplers and motions in running models: a gear pair over many turns, a prescribed slide.

use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::{Coupler, DisplacementMotion, Joint};

/// Two wheels on parallel revolute axes coupled as an external gear pair, `θ2 = −θ1/2`, and a
/// constant torque on wheel 1: the pair accelerates as one inertia `I1 + I2/4`, through 16
/// turns of wheel 1 (the coupler's angles unwrap across ±π every half turn).
#[test]
fn gear_pair_accelerates_with_the_reflected_inertia() {
    let (i1, i2, torque) = (0.01, 0.04, 1.0);
    let mut mb = ModelBuilder::new();
    let w1 = mb.add_body(Body::new(
        "pinion",
        1.0,
        Mat3::from_diagonal(&Vec3::new(0.006, 0.006, i1)),
    ));
    let w2 = mb.add_body(
        Body::new(
            "gear",
            2.0,
            Mat3::from_diagonal(&Vec3::new(0.025, 0.025, i2)),
        )
        .at(Vec3::new(0.3, 0.0, 0.0)),
    );
    let g1 = mb.add_marker("ground.pinion", BodyRef::Ground, Frame::identity());
    let g2 = mb.add_marker(
        "ground.gear",
        BodyRef::Ground,
        Frame::at(Vec3::new(0.3, 0.0, 0.0)),
    );
    let m1 = mb.add_marker("pinion.axis", BodyRef::Body(w1), Frame::identity());
    let m2 = mb.add_marker("gear.axis", BodyRef::Body(w2), Frame::identity());
    mb.add_constraint(Joint::revolute("pinion_bearing", g1, m1));
    mb.add_constraint(Joint::revolute("gear_bearing", g2, m2));
    mb.add_constraint(Coupler::gear("mesh", (g1, m1), (g2, m2), -0.5, 0.0).unwrap());
    mb.add_force(Applied::torque(
        "drive",
        m1,
        Direction::Global,
        move |_, _| Vec3::new(0.0, 0.0, torque),
    ));
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let alpha = torque / (i1 + 0.25 * i2);
    let mut worst: f64 = 0.0;
    for k in 1..=200 {
        let t = k as f64 * 0.01;
        sim.advance_to(t).unwrap();
        let (w1z, w2z) = (
            sim.body(w1).angular_velocity.z,
            sim.body(w2).angular_velocity.z,
        );
        worst = worst
            .max((w1z / (alpha * t) - 1.0).abs())
            .max((w2z / (-0.5 * alpha * t) - 1.0).abs());
    }
    let turns = 0.5 * alpha * 4.0 / (2.0 * std::f64::consts::PI);
    let work = torque * 0.5 * alpha * 4.0;
    let energy_err = (sim.kinetic_energy() / work - 1.0).abs();
    println!(
        "gear pair: {turns:.1} turns, worst speed error {worst:.2e}, energy vs work {energy_err:.2e}, |Φ| {:.1e}",
        sim.constraint_violation()
    );
    assert!(turns > 15.0);
    assert!(worst < 1e-7, "speed error {worst}");
    assert!(energy_err < 1e-7, "energy vs work {energy_err}");
    assert!(sim.constraint_violation() < 1e-8);
}

/// A slider driven by a prescribed displacement `s = A sin ωt` along a translational joint:
/// position follows it exactly, and the joint reaction along the slide is `m s''`.
#[test]
fn displacement_motion_drives_a_slider() {
    let (m, a, w) = (2.0, 0.02, 30.0);
    let mut mb = ModelBuilder::new();
    let s = mb.add_body(Body::new("slider", m, Mat3::identity() * 1e-3));
    let line = Frame::with_z_axis(Vec3::zeros(), Vec3::x()).unwrap();
    let gi = mb.add_marker_global("ground.line", BodyRef::Ground, line);
    let sj = mb.add_marker_global("slider.line", BodyRef::Body(s), line);
    mb.add_constraint(Joint::translational("guide", gi, sj));
    mb.add_constraint(DisplacementMotion::new("stroke", gi, sj, move |t| {
        [
            a * (w * t).sin(),
            a * w * (w * t).cos(),
            -a * w * w * (w * t).sin(),
        ]
    }));
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut pos_err, mut force_err): (f64, f64) = (0.0, 0.0);
    for k in 1..=300 {
        let t = k as f64 * 1e-3;
        sim.advance_to(t).unwrap();
        pos_err = pos_err.max((sim.body(s).position.x - a * (w * t).sin()).abs());
        // The motion's reaction on ground (marker I of "stroke"): −m s'' along x, with
        // s'' = −a ω² sin ωt.
        let f = sim.reaction(1).force.x;
        force_err = force_err.max((f - m * a * w * w * (w * t).sin()).abs());
    }
    println!(
        "displacement motion: position error {pos_err:.1e} m, force error {force_err:.1e} N of {:.1} N",
        m * a * w * w
    );
    assert!(pos_err < 1e-9, "{pos_err}");
    assert!(force_err < 1e-6 * m * a * w * w, "{force_err}");
}
