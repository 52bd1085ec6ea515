//! Loads scaled by functions of time, of a joint angle and of a speed (`scale: Time(..)`,
//! `Angle(..)`, `Speed(..)`) on a flywheel in a revolute joint: closed-form answers.

mod common;

use mbd_core::Simulation;
use mbd_model::{LoadedModel, load_str};

const J: f64 = 0.02;

fn load(src: &str) -> LoadedModel {
    load_str(src, "test.ron", &common::registry()).unwrap_or_else(|e| panic!("{e}"))
}

/// A flywheel (polar inertia `J` about global z) in a revolute joint to ground, spinning at
/// `omega0`, with one torque `(0, 0, torque)` scaled by `scale`.
fn flywheel(omega0: f64, torque: f64, scale: &str, solver: &str) -> LoadedModel {
    load(&format!(
        r#"(
    format: 1,
    gravity: (0.0, 0.0, -9.81),
    bodies: [
        (name: "wheel", mass: 3.0, inertia: Diagonal(0.011, 0.011, {J}),
         position: (0.0, 0.0, 0.0), orientation: Global, angular_velocity: (z: {omega0})),
    ],
    markers: [
        (name: "ground.axis", body: "ground", origin: (0.0, 0.0, 0.0)),
        (name: "wheel.axis", body: "wheel", origin: (0.0, 0.0, 0.0)),
    ],
    joints: [Revolute(name: "bearing", i: "ground.axis", j: "wheel.axis")],
    forces: [
        Torque(name: "drive", marker: "wheel.axis", direction: Global,
               value: (0.0, 0.0, {torque}), scale: {scale}),
    ],
    solver: {solver},
)"#
    ))
}

/// `T = T0 sin(Ω t + φ)`: `ω(t) = (T0 / (J Ω)) (cos φ − cos(Ω t + φ))`.
#[test]
fn harmonic_torque_of_time_gives_the_integrated_speed() {
    let (t0, big_omega, phase) = (0.3, 8.0, 30f64.to_radians());
    let loaded = flywheel(
        0.0,
        t0,
        "Time(Harmonic(amplitude: 1.0, omega: 8.0, phase: Deg(30.0), offset: 0.0))",
        "(end_time: 2.0, rtol: 1e-10, max_step: 0.01)",
    );
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let w = loaded.model.body_id("wheel").unwrap();
    let mut worst: f64 = 0.0;
    for n in 1..=100 {
        let t = n as f64 * 0.02;
        sim.advance_to(t).unwrap();
        let exact = t0 / (J * big_omega) * (phase.cos() - (big_omega * t + phase).cos());
        worst = worst.max((sim.body(w).angular_velocity.z - exact).abs());
    }
    println!("harmonic of time: worst speed error {worst:.2e} rad/s");
    assert!(worst < 1e-6, "{worst}");
}

/// `T = −k θ` from a table of the flywheel's own angle: a torsional pendulum of angular
/// frequency `sqrt(k / J)`, measured from the zero crossings of ω over several periods.
#[test]
fn torque_of_its_own_angle_is_a_torsional_pendulum() {
    let k = 0.5;
    let loaded = flywheel(
        1.0,
        k,
        r#"Angle(i: "ground.axis", j: "wheel.axis",
                 shape: Table([(Rad(-2.0), 2.0), (Deg(0.0), 0.0), (Rad(2.0), -2.0)]))"#,
        "(end_time: 6.0, rtol: 1e-10, max_step: 0.005)",
    );
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let w = loaded.model.body_id("wheel").unwrap();
    let (dt, mut last, mut crossings) = (1e-3, 1.0_f64, Vec::new());
    for n in 1..=6000 {
        let t = n as f64 * dt;
        sim.advance_to(t).unwrap();
        let omega = sim.body(w).angular_velocity.z;
        if omega.signum() != last.signum() {
            crossings.push(t - dt + dt * last / (last - omega));
        }
        last = omega;
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let half_periods = (crossings.len() - 1) as f64;
    let measured = std::f64::consts::PI * half_periods / (crossings.last().unwrap() - crossings[0]);
    let exact = (k / J).sqrt();
    println!("torsional pendulum: {measured} rad/s, exact {exact}");
    assert!(
        (measured / exact - 1.0).abs() < 1e-4,
        "{measured} vs {exact}"
    );
}

/// `T = −c ω` from a table of the relative speed: `ω = ω0 exp(−c t / J)`.
#[test]
fn torque_of_its_speed_spins_the_flywheel_down_exponentially() {
    let (c, omega0) = (0.01, 50.0);
    let loaded = flywheel(
        omega0,
        c,
        r#"Speed(i: "ground.axis", j: "wheel.axis", shape: Table([(-100.0, 100.0), (100.0, -100.0)]))"#,
        "(end_time: 4.0, rtol: 1e-11, max_step: 0.01)",
    );
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let w = loaded.model.body_id("wheel").unwrap();
    let mut worst: f64 = 0.0;
    for n in 1..=100 {
        let t = n as f64 * 0.04;
        sim.advance_to(t).unwrap();
        let exact = omega0 * (-c * t / J).exp();
        worst = worst.max((sim.body(w).angular_velocity.z - exact).abs());
    }
    let names = sim.channel_names();
    assert!(names.iter().any(|n| n == "drive.argument"), "{names:?}");
    assert!(names.iter().any(|n| n == "drive.factor"), "{names:?}");
    println!("speed damper: worst speed error {worst:.2e} rad/s");
    assert!(worst < 1e-6, "{worst}");
}
