//! Rung 1: translational and rotational spring-dampers: energy, frequency, damping decay,
//! the piecewise-linear characteristic, and equilibrium of the pair.

mod common;

use common::{assert_equilibrium, two_bodies};
use mbd_beams::{RotationalSpringDamper, Snapshot, TranslationalSpringDamper};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use std::f64::consts::PI;

const MASS: f64 = 1.5;
const K: f64 = 400.0;
const L0: f64 = 0.25;

fn opts(rtol: f64) -> SimulationOptions {
    SimulationOptions {
        rtol,
        ..Default::default()
    }
}

/// A free block on a spring from a ground point to a point off its centre of mass, started
/// off every axis, moving and spinning, under gravity: fully coupled 3-D motion.
fn tumbling_block(
    spring: impl Fn(mbd_core::MarkerId, mbd_core::MarkerId) -> TranslationalSpringDamper,
) -> (Model, TranslationalSpringDamper) {
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, 0.0, -9.81));
    let b = mb.add_body(
        Body::new("block", MASS, cuboid_inertia(MASS, 0.1, 0.15, 0.2))
            .at(Vec3::new(0.4, 0.3, -0.2))
            .oriented(Rot3::from_scaled_axis(Vec3::new(0.2, 0.5, -0.3)))
            .with_velocity(Vec3::new(0.3, -0.5, 0.8))
            .with_angular_velocity(Vec3::new(2.0, -1.0, 3.0)),
    );
    let j = mb.add_marker(
        "ground.anchor",
        BodyRef::Ground,
        Frame::at(Vec3::new(0.1, -0.2, 0.3)),
    );
    let i = mb.add_marker(
        "block.hook",
        BodyRef::Body(b),
        Frame::at(Vec3::new(0.05, 0.02, -0.03)),
    );
    let s = spring(i, j);
    mb.add_force(s.clone());
    (mb.build().unwrap(), s)
}

fn spring_energy(model: &Model, s: &TranslationalSpringDamper, sim: &Simulation) -> f64 {
    let l = s.length(&Snapshot::of(sim).kinematics(model));
    s.spring_energy(l - s.free_length())
}

/// Energy `T + V_gravity + U_spring` of the tumbling block is conserved.
///
/// The undamped element is exactly conservative (collinear forces, exact `l'`), so the drift
/// is the integrator's; tolerance 1e-6 relative (the brief's) over 1 s ≈ 2.6 periods.
#[test]
fn spring_conserves_energy_in_3d() {
    let (model, s) =
        tumbling_block(|i, j| TranslationalSpringDamper::new("spring", i, j, K, 0.0, L0).unwrap());
    let mut sim = Simulation::new(&model, &opts(1e-11)).unwrap();
    let energy = |sim: &Simulation| {
        sim.kinetic_energy() + sim.potential_energy() + spring_energy(&model, &s, sim)
    };
    let e0 = energy(&sim);
    let scale = sim.kinetic_energy() + spring_energy(&model, &s, &sim);
    let mut drift: f64 = 0.0;
    for k in 1..=200 {
        sim.advance_to(k as f64 * 5e-3).unwrap();
        drift = drift.max((energy(&sim) - e0).abs() / scale);
    }
    println!("3-D spring: energy drift {drift:.1e} of {scale:.4} J");
    assert!(drift < 1e-6, "drift {drift}");
}

/// The same motion with the spring given as a linear table `s(x) = K x` (points at −1 m and
/// 2 m) reproduces the linear spring: the element's force to 1e-13 relative (interpolation
/// rounding), the trajectory to 1e-7 m. The forces differ by round-off only, but that changes
/// IDA's step-size decisions, so the two runs differ by their global errors at rtol 1e-10
/// (measured 1.1e-8 m after 0.5 s); a table slope wrong by ε would show as ~0.3 ε m.
#[test]
fn linear_table_reproduces_linear_spring() {
    let linear = |i, j| TranslationalSpringDamper::new("spring", i, j, K, 0.0, L0).unwrap();
    let table = |i, j| {
        TranslationalSpringDamper::new("spring", i, j, 0.0, 0.0, L0)
            .unwrap()
            .with_force_table(&[(-1.0, -K), (2.0, 2.0 * K)])
            .unwrap()
    };
    let (m1, s1) = tumbling_block(linear);
    let (m2, s2) = tumbling_block(table);
    for x in [-0.3, -1e-3, 0.0, 2e-2, 0.7, 3.0] {
        let (a, b) = (s1.spring_force(x), s2.spring_force(x));
        assert!(
            (a - b).abs() <= 1e-13 * K * (1.0 + x.abs()),
            "at {x}: {a} vs {b}"
        );
        assert!((s1.spring_energy(x) - s2.spring_energy(x)).abs() <= 1e-13 * K * (1.0 + x * x));
    }
    let mut sim1 = Simulation::new(&m1, &opts(1e-10)).unwrap();
    let mut sim2 = Simulation::new(&m2, &opts(1e-10)).unwrap();
    sim1.advance_to(0.5).unwrap();
    sim2.advance_to(0.5).unwrap();
    let (p1, p2) = (sim1.body(BodyId(0)).position, sim2.body(BodyId(0)).position);
    println!(
        "linear table vs linear spring after 0.5 s: |Δr| = {:.1e} m",
        (p1 - p2).norm()
    );
    assert!((p1 - p2).norm() < 1e-7, "{p1:?} vs {p2:?}");
}

/// A stiffening table (kinks at 0 and 20 mm) conserves `T + V + ∫ s`: the table's integral
/// is its energy. Tolerance 1e-6 relative; the kinks cost the integrator a few extra steps
/// but the continuous problem is conservative.
#[test]
fn stiffening_table_conserves_its_energy() {
    let table = [(-0.1, -30.0), (0.0, 0.0), (0.02, 6.0), (0.05, 40.0)];
    let (model, s) = tumbling_block(|i, j| {
        TranslationalSpringDamper::new("spring", i, j, 0.0, 0.0, L0)
            .unwrap()
            .with_force_table(&table)
            .unwrap()
    });
    let mut sim = Simulation::new(&model, &opts(1e-11)).unwrap();
    let energy = |sim: &Simulation| {
        sim.kinetic_energy() + sim.potential_energy() + spring_energy(&model, &s, sim)
    };
    let e0 = energy(&sim);
    let scale = sim.kinetic_energy() + spring_energy(&model, &s, &sim);
    let mut drift: f64 = 0.0;
    for k in 1..=200 {
        sim.advance_to(k as f64 * 5e-3).unwrap();
        drift = drift.max((energy(&sim) - e0).abs() / scale);
    }
    println!("stiffening table: energy drift {drift:.1e} of {scale:.4} J");
    assert!(drift < 1e-6, "drift {drift}");
}

/// Radial motion of a point mass (spring at the centre of mass, no gravity) along an oblique
/// line: `l − l0` oscillates at `sqrt(k/m)`; with damping at `ω sqrt(1 − ζ²)`, its peaks
/// decaying by `exp(−ζ ω T_d)` per period.
///
/// Tolerances: frequency 1e-7 (secant zero crossings 1/400 of a period apart, as in the
/// bushing test); the decay ratio 1e-4, read off sampled peaks (a peak sampled `h/2` off has
/// an amplitude error ~(ωh)²/8 ≈ 3e-5).
#[test]
fn radial_oscillation_frequency_and_decay() {
    let w_n = (K / MASS).sqrt();
    for zeta in [0.0, 0.05] {
        let c = 2.0 * zeta * (K * MASS).sqrt();
        let dir = Vec3::new(1.0, 2.0, -2.0) / 3.0;
        let anchor = Vec3::new(0.1, 0.0, -0.1);
        let mut mb = ModelBuilder::new();
        let b = mb.add_body(
            Body::new("mass", MASS, Mat3::identity() * 1e-3).at(anchor + dir * (L0 + 0.02)),
        );
        let j = mb.add_marker("ground.anchor", BodyRef::Ground, Frame::at(anchor));
        let i = mb.add_marker("mass.c", BodyRef::Body(b), Frame::identity());
        let s = TranslationalSpringDamper::new("spring", i, j, K, c, L0).unwrap();
        mb.add_force(s.clone());
        let model = mb.build().unwrap();
        let mut sim = Simulation::new(&model, &opts(1e-10)).unwrap();
        let w_d = w_n * (1.0 - zeta * zeta).sqrt();
        let period = 2.0 * PI / w_d;
        let h = period / 400.0;
        let (mut t, mut x) = (vec![0.0], vec![0.02]);
        for k in 1..=1200 {
            sim.advance_to(k as f64 * h).unwrap();
            t.push(sim.t());
            x.push(s.length(&Snapshot::of(&sim).kinematics(&model)) - L0);
        }
        let mut crossings = Vec::new();
        for k in 1..t.len() {
            if x[k - 1].signum() != x[k].signum() {
                crossings.push(t[k - 1] - x[k - 1] * (t[k] - t[k - 1]) / (x[k] - x[k - 1]));
            }
        }
        let n = crossings.len();
        let w = PI * (n - 1) as f64 / (crossings[n - 1] - crossings[0]);
        let err = (w / w_d - 1.0).abs();
        // Peaks (maxima of x) one and two periods in.
        let peak = |k0: usize| x[k0 - 20..k0 + 20].iter().fold(f64::MIN, |m, v| m.max(*v));
        let ratio = peak(800) / peak(400);
        let expected = (-zeta * w_n * period).exp();
        println!(
            "ζ = {zeta}: ω = {w:.6} vs {w_d:.6} (rel. {err:.1e}); decay per period {ratio:.6} vs {expected:.6}"
        );
        assert!(err < 1e-7, "frequency {w} vs {w_d}");
        assert!(
            (ratio / expected - 1.0).abs() < 1e-4,
            "decay {ratio} vs {expected}"
        );
        // Radial motion stays on the line.
        let p = sim.body(b).position - anchor;
        assert!(
            (p - dir * p.dot(&dir)).norm() < 1e-10,
            "left the line: {p:?}"
        );
    }
}

/// A disc on a revolute joint with a torsional spring about the joint axis: period
/// `2π sqrt(J/k)` for a 0.5 rad amplitude (the atan2 angle is exact, so the motion is
/// exactly harmonic), energy `T + kΔ²/2` conserved; with damping, energy only falls.
/// Tolerances as for the radial oscillation (frequency 1e-7) and energy 1e-6.
#[test]
fn torsional_spring_on_a_revolute_joint() {
    let (j_z, k) = (0.04, 10.0);
    for c in [0.0, 0.02] {
        let mut mb = ModelBuilder::new();
        // J's x axis off the global one; the z axis is global z because a revolute joint
        // about an oblique axis, turned 0.5 rad and under a torque, does not start at rtol
        // 1e-10 in the current mbd-core (IDA_CONV_FAIL at t = 0, also with a plain applied
        // torque instead of this element: see the report).
        let axis = Frame {
            origin: Vec3::new(0.2, 0.1, 0.0),
            rotation: Rot3::from_axis_angle(&Vec3::z_axis(), 0.7),
        };
        let disc = mb.add_body(
            Body::new(
                "disc",
                3.0,
                Mat3::from_diagonal(&Vec3::new(0.025, 0.025, j_z)),
            )
            .at(axis.origin)
            .oriented(axis.rotation * Rot3::from_axis_angle(&Vec3::z_axis(), 0.5)),
        );
        let j = mb.add_marker("ground.axis", BodyRef::Ground, axis);
        let i = mb.add_marker("disc.axis", BodyRef::Body(disc), Frame::identity());
        mb.add_constraint(Joint::revolute("hinge", i, j));
        let s = RotationalSpringDamper::new("torsion", i, j, k, c, 0.0).unwrap();
        mb.add_force(s.clone());
        let model = mb.build().unwrap();
        let mut sim = Simulation::new(&model, &opts(1e-10)).unwrap();
        let w_n = (k / j_z).sqrt();
        let period = 2.0 * PI / w_n;
        let h = period / 400.0;
        let energy = |sim: &Simulation| {
            sim.kinetic_energy() + s.spring_energy(&Snapshot::of(sim).kinematics(&model))
        };
        let e0 = energy(&sim);
        let (mut t, mut a) = (vec![0.0], vec![0.5]);
        let (mut drift, mut last, mut rises): (f64, f64, usize) = (0.0, e0, 0);
        for n in 1..=1200 {
            sim.advance_to(n as f64 * h).unwrap();
            t.push(sim.t());
            a.push(s.state(&Snapshot::of(&sim).kinematics(&model)).1);
            let e = energy(&sim);
            drift = drift.max((e / e0 - 1.0).abs());
            rises += usize::from(e > last * (1.0 + 1e-9));
            last = e;
        }
        if c == 0.0 {
            let mut crossings = Vec::new();
            for n in 1..t.len() {
                if a[n - 1].signum() != a[n].signum() {
                    crossings.push(t[n - 1] - a[n - 1] * (t[n] - t[n - 1]) / (a[n] - a[n - 1]));
                }
            }
            let m = crossings.len();
            let w = PI * (m - 1) as f64 / (crossings[m - 1] - crossings[0]);
            println!(
                "torsion: ω = {w:.6} vs {w_n:.6} (rel. {:.1e}); energy drift {drift:.1e}",
                (w / w_n - 1.0).abs()
            );
            assert!((w / w_n - 1.0).abs() < 1e-7, "{w} vs {w_n}");
            assert!(drift < 1e-6, "energy drift {drift}");
        } else {
            println!("damped torsion: energy {e0:.4} → {last:.4} J");
            assert!(
                last < 0.8 * e0 && rises == 0,
                "damping must dissipate monotonically"
            );
        }
    }
}

/// The angle is the atan2 of I's x axis in J's xy plane, in (−π, π], and the deflection is
/// wrapped: with θ0 = 3 rad an angle of −3 rad is a deflection of 2π − 6 ≈ 0.283 rad, and
/// the torque pulls back towards θ0 (negative), exactly (1e-12).
#[test]
fn rotational_angle_range_and_wrapping() {
    let mut mb = ModelBuilder::new();
    let disc = mb.add_body(
        Body::new("disc", 1.0, Mat3::identity() * 0.01)
            .oriented(Rot3::from_axis_angle(&Vec3::z_axis(), -3.0)),
    );
    let j = mb.add_marker("ground.axis", BodyRef::Ground, Frame::identity());
    let i = mb.add_marker("disc.axis", BodyRef::Body(disc), Frame::identity());
    let model = mb.build().unwrap();
    let s = RotationalSpringDamper::new("torsion", i, j, 10.0, 0.0, 3.0).unwrap();
    let snap = Snapshot::new(
        0.0,
        vec![mbd_beams::snapshot::body_kin(
            &Vec3::zeros(),
            Rot3::from_axis_angle(&Vec3::z_axis(), -3.0).matrix(),
            &Vec3::zeros(),
            &Vec3::zeros(),
        )],
    );
    let (theta, delta, _, torque) = s.state(&snap.kinematics(&model));
    assert!((theta + 3.0).abs() < 1e-12, "θ = {theta}");
    assert!((delta - (2.0 * PI - 6.0)).abs() < 1e-12, "Δ = {delta}");
    assert!(
        (torque + 10.0 * (2.0 * PI - 6.0)).abs() < 1e-11,
        "T = {torque}"
    );
}

/// Equal and opposite in a general two-body state (both elements, damping on).
#[test]
fn spring_loads_are_equal_and_opposite() {
    let tb = two_bodies();
    let spring = TranslationalSpringDamper::new("s", tb.i, tb.j, K, 3.0, 0.1)
        .unwrap()
        .with_preload(5.0)
        .unwrap();
    assert_equilibrium(&tb, &tb.states, &spring);
    let torsion = RotationalSpringDamper::new("r", tb.i, tb.j, 20.0, 0.5, 0.3).unwrap();
    assert_equilibrium(&tb, &tb.states, &torsion);
}
