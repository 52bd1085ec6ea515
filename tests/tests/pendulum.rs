//! Rung 1 (analytic): a 3-D rigid body on a revolute joint under gravity.

use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Frame, Rot3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use std::f64::consts::PI;
use tests::{mean_period, pendulum_period, zero_crossings};

const MASS: f64 = 1.2; // kg
const LENGTH: f64 = 0.5; // m, rod along body y
const G: f64 = 9.81; // m/s²

/// Rod of 0.5 x 0.04 x 0.03 m hanging from a revolute joint about global z at the origin,
/// released from rest at `theta0` from the downward vertical (gravity along −y).
fn pendulum(theta0: f64) -> (Model, f64) {
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, -G, 0.0));
    let half = 0.5 * LENGTH;
    let rot = Rot3::from_axis_angle(&Vec3::z_axis(), theta0);
    let inertia = cuboid_inertia(MASS, 0.04, LENGTH, 0.03);
    let rod = mb.add_body(
        Body::new("rod", MASS, inertia)
            .at(rot * Vec3::new(0.0, -half, 0.0))
            .oriented(rot),
    );
    let pivot_i = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    let pivot_j = mb.add_marker(
        "rod.pivot",
        BodyRef::Body(rod),
        Frame::at(Vec3::new(0.0, half, 0.0)),
    );
    mb.add_constraint(Joint::revolute("pivot", pivot_i, pivot_j));
    let i_o = inertia[(2, 2)] + MASS * half * half;
    let omega0 = (MASS * G * half / i_o).sqrt();
    (mb.build().unwrap(), omega0)
}

struct Swing {
    period: f64,
    energy_drift: f64,
    max_violation: f64,
}

fn swing(theta0: f64, t_end: f64, rtol: f64) -> Swing {
    let (model, _) = pendulum(theta0);
    let options = SimulationOptions {
        rtol,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    let e0 = sim.kinetic_energy() + sim.potential_energy();
    // Largest kinetic energy of the swing: the scale of the energy error.
    let scale = MASS * G * 0.5 * LENGTH * (1.0 - theta0.cos());
    let (mut times, mut angles) = (vec![], vec![]);
    let (mut drift, mut violation): (f64, f64) = (0.0, 0.0);
    let dt = 1e-3;
    for k in 0..=(t_end / dt).round() as usize {
        let t = k as f64 * dt;
        sim.advance_to(t).unwrap();
        let p = sim.body(BodyId(0)).position;
        times.push(t);
        angles.push(p.x.atan2(-p.y));
        drift = drift.max((sim.kinetic_energy() + sim.potential_energy() - e0).abs() / scale);
        violation = violation.max(sim.constraint_violation());
    }
    let down = zero_crossings(&times, &angles, -1.0);
    Swing {
        period: mean_period(&down).unwrap(),
        energy_drift: drift,
        max_violation: violation,
    }
}

/// Small amplitude (1°): within 0.1 % of `2π sqrt(I_o / (m g l))`.
#[test]
fn pendulum_small_amplitude_period() {
    let theta0 = 1f64.to_radians();
    let (_, omega0) = pendulum(theta0);
    let s = swing(theta0, 6.0, 1e-8);
    let linear = 2.0 * PI / omega0;
    let err = (s.period / linear - 1.0).abs();
    println!(
        "small-amplitude period {:.9} s, linear theory {linear:.9} s, rel. error {err:.2e}",
        s.period
    );
    assert!(err < 1e-3, "period {} vs {linear}", s.period);
    assert!(
        s.max_violation < 1e-8,
        "constraint violation {}",
        s.max_violation
    );
}

/// 90° amplitude: within 1e-4 of the elliptic-integral period; energy drift below 1e-6 of
/// the swing's kinetic energy over 10 s; constraint residual below 1e-8.
#[test]
fn pendulum_large_amplitude_period_and_energy() {
    let theta0 = PI / 2.0;
    let (_, omega0) = pendulum(theta0);
    let s = swing(theta0, 10.0, 1e-10);
    let exact = pendulum_period(omega0, theta0);
    let err = (s.period / exact - 1.0).abs();
    println!(
        "90° period {:.9} s, exact {exact:.9} s, rel. error {err:.2e}; energy drift {:.2e}; max |Φ| {:.2e}",
        s.period, s.energy_drift, s.max_violation
    );
    assert!(err < 1e-4, "period {} vs exact {exact}", s.period);
    assert!(s.energy_drift < 1e-6, "energy drift {}", s.energy_drift);
    assert!(
        s.max_violation < 1e-8,
        "constraint violation {}",
        s.max_violation
    );
}

/// The joint reaction balances gravity and the centripetal force: at the bottom of the swing
/// `|F| = m g + m ω² l`, with `ω² = 2 m g l (1 − cos θ0) / I_o` from energy.
#[test]
fn pendulum_reaction_at_the_bottom() {
    let theta0 = PI / 2.0;
    let (model, omega0) = pendulum(theta0);
    let options = SimulationOptions {
        rtol: 1e-10,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    // First pass through the bottom at a quarter period.
    sim.advance_to(0.25 * pendulum_period(omega0, theta0))
        .unwrap();
    let half = 0.5 * LENGTH;
    let w2 = 2.0 * omega0 * omega0 * (1.0 - theta0.cos());
    let expected = MASS * G + MASS * w2 * half;
    // Reaction on the ground marker (I): equal and opposite to that on the rod.
    let f = sim.reaction(0).force;
    println!("bottom reaction {f:?}, expected |F| = {expected}");
    assert!(
        (f.y + expected).abs() < 1e-6 * expected,
        "{f:?} vs {expected}"
    );
    assert!(
        f.x.abs() < 1e-5 * expected && f.z.abs() < 1e-9 * expected,
        "{f:?}"
    );
}
