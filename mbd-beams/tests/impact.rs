//! Rung 1: a ball dropped on a one-sided impact contact (ADAMS IMPACT, e = 1.5) bounces;
//! undamped it conserves energy across the impact and rebounds to its drop height, damped its
//! coefficient of restitution is below 1; the contact force is never negative.

mod common;

use common::{assert_equilibrium, two_bodies};
use mbd_beams::{Impact, ImpactProperties, Snapshot};
use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};

const MASS: f64 = 0.2;
const G: f64 = 9.81;
const DROP: f64 = 0.05;

fn contact(c_max: f64) -> ImpactProperties {
    ImpactProperties {
        stiffness: 1e8,
        exponent: 1.5,
        damping: c_max,
        penetration: 1e-4,
        trigger: 0.0,
    }
}

/// A ball (a point contact at its centre, marker I) above a ground plane (marker J at the
/// origin, z up), at height `z0` moving down as if released from rest at `DROP` m.
fn ball(props: ImpactProperties, z0: f64) -> (Model, Impact) {
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, 0.0, -G));
    let b = mb.add_body(
        Body::new("ball", MASS, Mat3::identity() * 3.2e-5)
            .at(Vec3::new(0.0, 0.0, z0))
            .with_velocity(Vec3::new(0.0, 0.0, -(2.0 * G * (DROP - z0)).sqrt())),
    );
    let j = mb.add_marker("ground.plane", BodyRef::Ground, Frame::identity());
    let i = mb.add_marker("ball.centre", BodyRef::Body(b), Frame::identity());
    let impact = Impact::new("floor", i, j, props).unwrap();
    mb.add_force(impact.clone());
    (mb.build().unwrap(), impact)
}

struct Bounce {
    /// Energy `T + V + U_contact` before (t = 0) and at every sample, J.
    e0: f64,
    max_energy_error: f64,
    /// Height the ball would reach after the bounce, from a ballistic state, m.
    rebound: f64,
    /// Incoming and outgoing speed, m/s.
    v_in: f64,
    v_out: f64,
    /// Smallest contact force reported, and the smallest unclamped total seen, N.
    min_force: f64,
    min_unclamped: f64,
    /// Samples in contact.
    in_contact: usize,
    /// Work of the non-elastic part of the contact force, `∫ (F − k(x1 − x)^e) x' dt`
    /// (trapezoidal over the samples), J.
    damping_work: f64,
    /// `T + V` in free flight after the bounce, J.
    e_after: f64,
    /// Times the iteration matrix's pattern grew (the contact's entries, left out while open).
    pattern_growths: usize,
}

/// How a drop is run.
struct Run {
    /// Start height, m (the speed is that of a fall from `DROP`).
    z0: f64,
    /// IDA's largest step, s.
    max_step: Option<f64>,
    /// Start of the 4 ms window sampled every 5 µs around the contact, s.
    window: f64,
    /// End time, in free flight after the bounce, s.
    t_end: f64,
}

/// From rest at `DROP`: landing at sqrt(2h/g) = 0.10096 s, a 1.1 ms contact.
const FROM_REST: Run = Run {
    z0: DROP,
    max_step: None,
    window: 0.1,
    t_end: 0.15,
};

/// From just above the floor at the speed of a fall from `DROP`, with IDA's step held at
/// 2 µs through the contact: near separation the damping ramp falls faster than the elastic
/// force and the force comes back for ~40 µs at ~1 N (0.2 % of its peak) after the clamp
/// has held it at zero; from rest, IDA's steps, grown over the exactly ballistic clamped
/// phase, stride over that bump without sampling it (measured: 5e-4 of the damping work
/// missed, the same at rtol 1e-10 and 1e-12).
const RESOLVED: Run = Run {
    z0: 1e-4,
    max_step: Some(2e-6),
    window: 0.0,
    t_end: 0.01,
};

/// Drop, sample the contact finely (every 5 µs over a 4 ms window), and return the ball up
/// in free flight.
fn drop(props: ImpactProperties, run: &Run) -> Bounce {
    let (model, impact) = ball(props, run.z0);
    let opts = SimulationOptions {
        rtol: 1e-10,
        max_step: run.max_step,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    let energy = |sim: &Simulation| {
        let snap = Snapshot::of(sim);
        let (x, _) = impact.gap(&snap.kinematics(&model));
        sim.kinetic_energy() + sim.potential_energy() + impact.elastic_energy(x)
    };
    let e0 = energy(&sim);
    let mut out = Bounce {
        e0,
        max_energy_error: 0.0,
        rebound: 0.0,
        v_in: 0.0,
        v_out: 0.0,
        min_force: f64::INFINITY,
        min_unclamped: f64::INFINITY,
        in_contact: 0,
        damping_work: 0.0,
        e_after: 0.0,
        pattern_growths: 0,
    };
    let mut last_power = 0.0;
    sim.advance_to(run.window).unwrap();
    out.v_in = -sim.body(BodyId(0)).velocity.z;
    for k in 1..=800 {
        sim.advance_to(run.window + k as f64 * 5e-6).unwrap();
        let snap = Snapshot::of(&sim);
        let (x, v) = impact.gap(&snap.kinematics(&model));
        let (elastic, _) = impact.force_parts(x, v);
        let power = (impact.force_at(x, v) - elastic) * v;
        out.damping_work += 0.5 * 5e-6 * (power + last_power);
        last_power = power;
        if x < props.trigger {
            out.in_contact += 1;
            let (elastic, damping) = impact.force_parts(x, v);
            out.min_unclamped = out.min_unclamped.min(elastic + damping);
            out.min_force = out
                .min_force
                .min(impact.contact_force(&snap.kinematics(&model)));
        }
        out.max_energy_error = out.max_energy_error.max((energy(&sim) / e0 - 1.0).abs());
    }
    sim.advance_to(run.t_end).unwrap();
    let s = sim.body(BodyId(0));
    assert!(
        s.position.z > 0.0 && s.velocity.z > 0.0,
        "the ball must be up and rising: {s:?}"
    );
    out.v_out = (s.velocity.z.powi(2) + 2.0 * G * s.position.z).sqrt();
    out.rebound = s.position.z + s.velocity.z.powi(2) / (2.0 * G);
    out.e_after = sim.kinetic_energy() + sim.potential_energy();
    out.max_energy_error = out.max_energy_error.max((energy(&sim) / e0 - 1.0).abs());
    out.pattern_growths = sim.pattern_growths();
    out
}

/// Undamped: the ball comes back to its drop height and `T + V + k(x1 − x)^2.5/2.5` is
/// conserved through the contact. The elastic force is exactly conservative, so what remains
/// is IDA's error at rtol 1e-10 through a contact 1e4 times stiffer than the flight
/// (measured 2e-8 in energy, 4e-9 in height); tolerance 1e-6, tighter than the brief's 1e-4.
#[test]
fn undamped_bounce_conserves_energy() {
    let b = drop(contact(0.0), &FROM_REST);
    println!(
        "undamped: rebound {:.9} m of {DROP} m (rel. {:.1e}); energy error through the contact {:.1e}; {} samples in contact",
        b.rebound,
        (b.rebound / DROP - 1.0).abs(),
        b.max_energy_error,
        b.in_contact
    );
    assert!(
        b.in_contact > 50,
        "the contact must be resolved by the samples"
    );
    assert!(
        (b.rebound / DROP - 1.0).abs() < 1e-6,
        "rebound {}",
        b.rebound
    );
    assert!(
        b.max_energy_error < 1e-6,
        "energy error {}",
        b.max_energy_error
    );
    assert!(b.min_force >= 0.0);
    assert!(b.e0 > 0.0);
    // The contact opens the run with its stiffness out of the sparse pattern.
    assert!(b.pattern_growths >= 1, "{} growths", b.pattern_growths);
}

/// Damped: the coefficient of restitution `v_out/v_in` is below 1 (clearly: by more than
/// 1 %) and above 0.3 (the contact's damping ratio is ~0.07), the force stays non-negative
/// although the unclamped law goes negative as the ball leaves the floor, and the energy lost
/// is the work of the force's non-elastic part. That work is integrated by the trapezoidal
/// rule over 5 µs samples of a 1.1 ms contact: ~(h/T)²π²/12 ≈ 2e-5 relative plus the kinks
/// where the clamp engages and releases; tolerance 2e-4 (the run resolves the contact with
/// 2 µs steps, see [`RESOLVED`]).
#[test]
fn damped_bounce_loses_energy_and_never_pulls() {
    let b = drop(contact(100.0), &RESOLVED);
    let cor = b.v_out / b.v_in;
    println!(
        "damped: COR {cor:.4}; rebound {:.6} m; min force {:.3e} N, min unclamped {:.3e} N",
        b.rebound, b.min_force, b.min_unclamped
    );
    assert!(cor < 0.99 && cor > 0.3, "COR {cor}");
    assert!(b.min_force >= 0.0, "negative contact force {}", b.min_force);
    assert!(
        b.min_unclamped < 0.0,
        "the clamp was never exercised ({})",
        b.min_unclamped
    );
    let lost = b.e0 - b.e_after;
    println!(
        "energy lost {lost:.6e} J, damping work {:.6e} J",
        -b.damping_work
    );
    assert!(
        (lost / -b.damping_work - 1.0).abs() < 2e-4,
        "{lost} vs {}",
        -b.damping_work
    );
}

/// Equal and opposite, the force through I on both bodies: in contact (x1 = 1 m so the
/// general state penetrates) with damping.
#[test]
fn impact_loads_are_equal_and_opposite() {
    let tb = two_bodies();
    let props = ImpactProperties {
        stiffness: 1e6,
        exponent: 1.5,
        damping: 50.0,
        penetration: 0.01,
        trigger: 1.0,
    };
    let impact = Impact::new("contact", tb.i, tb.j, props).unwrap();
    let snap = common::snapshot(&tb.states);
    assert!(impact.contact_force(&snap.kinematics(&tb.model)) > 0.0);
    assert_equilibrium(&tb, &tb.states, &impact);
}
