//! Rung 1: a rigid body on a six-component bushing to ground oscillates at `sqrt(k/m)` per
//! translational direction and `sqrt(kt/J)` per principal rotation, and conserves energy
//! without damping.

mod common;

use common::{State, rot, snapshot};
use mbd_beams::{Bushing, BushingProperties, Snapshot};
use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};

const MASS: f64 = 2.0;

fn inertia() -> Mat3 {
    Mat3::from_diagonal(&Vec3::new(0.02, 0.03, 0.04))
}

/// A body on a bushing to a ground marker whose frame is rotated off the global axes; the
/// body's principal axes and its marker I are those of J at rest. The body starts displaced
/// by `d0` (J's frame), rotated by `theta0` (rotation vector in J's frame) and moving at
/// `v0`, `w0` (J's frame).
fn bushing_model(
    props: BushingProperties,
    d0: Vec3,
    theta0: Vec3,
    v0: Vec3,
    w0: Vec3,
) -> (Model, Bushing, BodyId) {
    let a_j = Rot3::from_scaled_axis(Vec3::new(0.3, -0.5, 0.7));
    let p_j = Vec3::new(0.5, 0.2, -0.1);
    let mut mb = ModelBuilder::new();
    let body = mb.add_body(
        Body::new("mass", MASS, inertia())
            .at(p_j + a_j * d0)
            .oriented(a_j * Rot3::from_scaled_axis(theta0))
            .with_velocity(a_j * v0)
            .with_angular_velocity(a_j * w0),
    );
    let j = mb.add_marker(
        "ground.mount",
        BodyRef::Ground,
        Frame {
            origin: p_j,
            rotation: a_j,
        },
    );
    let i = mb.add_marker("mass.mount", BodyRef::Body(body), Frame::identity());
    let bushing = Bushing::new("mount", i, j, props).unwrap();
    mb.add_force(bushing.clone());
    (mb.build().unwrap(), bushing, body)
}

/// Times of the zero crossings of a sampled signal, by linear interpolation between samples.
fn zero_crossings(t: &[f64], x: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..t.len() {
        if x[k - 1] != 0.0 && x[k - 1].signum() != x[k].signum() {
            out.push(t[k - 1] - x[k - 1] * (t[k] - t[k - 1]) / (x[k] - x[k - 1]));
        }
    }
    out
}

/// Angular frequency from zero crossings (half a period apart), rad/s.
fn frequency(crossings: &[f64]) -> f64 {
    let n = crossings.len();
    assert!(n >= 4, "too few zero crossings: {n}");
    let half_period = (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    std::f64::consts::PI / half_period
}

/// Run and sample the bushing deformation (6 components) every `dt` up to `t_end`.
fn deformation_history(
    model: &Model,
    bushing: &Bushing,
    t_end: f64,
    dt: f64,
) -> (Vec<f64>, Vec<[f64; 6]>) {
    let opts = SimulationOptions {
        rtol: 1e-10,
        ..Default::default()
    };
    let mut sim = Simulation::new(model, &opts).unwrap();
    let (mut t, mut d) = (
        vec![0.0],
        vec![bushing.deformation(&Snapshot::of(&sim).kinematics(model))],
    );
    let n = (t_end / dt).round() as usize;
    for k in 1..=n {
        sim.advance_to(k as f64 * dt).unwrap();
        t.push(sim.t());
        d.push(bushing.deformation(&Snapshot::of(&sim).kinematics(model)));
    }
    (t, d)
}

/// Each translational direction of J's frame oscillates at `sqrt(k_i/m)`, all three at once
/// (the body's centre is at I, so translation does not couple into rotation).
///
/// Tolerance 1e-7 relative: a secant zero crossing between samples `h` = 1/400 of a period
/// apart errs in phase by at most ~(ωh)³/24 ≈ 1.6e-7 rad (a sine has no curvature at its
/// zero), spread over the ~6π rad between the first and last crossings: ≤ 1e-8; IDA at rtol
/// 1e-10 adds ~1e-10 (measured: 2e-12 to 4e-11).
#[test]
fn translational_frequencies_are_sqrt_k_over_m() {
    let k = Vec3::new(2.0e4, 5.0e4, 8.0e4);
    let props = BushingProperties::new(k, Vec3::new(500.0, 600.0, 700.0));
    let d0 = Vec3::new(1e-3, -2e-3, 1.5e-3);
    let (model, bushing, _) = bushing_model(props, d0, Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    let w_min = (k.x / MASS).sqrt();
    let period = 2.0 * std::f64::consts::PI / w_min;
    let (t, d) = deformation_history(&model, &bushing, 3.0 * period, period / 400.0);
    for c in 0..3 {
        let x: Vec<f64> = d.iter().map(|v| v[c]).collect();
        let w = frequency(&zero_crossings(&t, &x));
        let exact = (k[c] / MASS).sqrt();
        let err = (w / exact - 1.0).abs();
        println!("direction {c}: ω = {w:.6} rad/s, sqrt(k/m) = {exact:.6}, rel. error {err:.1e}");
        assert!(err < 1e-7, "direction {c}: {w} vs {exact}");
        // No rotation is excited.
        assert!(d.iter().all(|v| v[3..].iter().all(|a| a.abs() < 1e-12)));
    }
}

/// Rotations about the principal axes J's z and J's x oscillate at `sqrt(kt/J)`; with the
/// rotation-vector angle a rotation about a fixed axis is exactly harmonic, so a 0.4 rad
/// amplitude is fine. Tolerance as for the translational test (measured ~1e-10).
#[test]
fn rotational_frequencies_are_sqrt_kt_over_j() {
    let kt = Vec3::new(300.0, 400.0, 500.0);
    let props = BushingProperties::new(Vec3::repeat(1e4), kt);
    let j = inertia();
    for (axis, amplitude) in [(2usize, 0.4), (0usize, 0.3)] {
        let mut theta0 = Vec3::zeros();
        theta0[axis] = amplitude;
        let (model, bushing, _) =
            bushing_model(props, Vec3::zeros(), theta0, Vec3::zeros(), Vec3::zeros());
        let exact = (kt[axis] / j[(axis, axis)]).sqrt();
        let period = 2.0 * std::f64::consts::PI / exact;
        let (t, d) = deformation_history(&model, &bushing, 3.0 * period, period / 400.0);
        let a: Vec<f64> = d.iter().map(|v| v[3 + axis]).collect();
        let w = frequency(&zero_crossings(&t, &a));
        let err = (w / exact - 1.0).abs();
        println!(
            "rotation about {axis}: ω = {w:.6} rad/s, sqrt(kt/J) = {exact:.6}, rel. error {err:.1e}"
        );
        assert!(err < 1e-7, "axis {axis}: {w} vs {exact}");
        let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((peak / amplitude - 1.0).abs() < 1e-4, "amplitude {peak}");
    }
}

/// Energy `T + U` of a general 3-D motion (all six components excited, anisotropic k,
/// isotropic kt, 0.3 rad rotations) is conserved without damping, and only decreases with it.
///
/// With isotropic kt the linear torque is the exact gradient of `kt |θ|²/2` (module docs of
/// `bushing`), so the element is exactly conservative and the drift is the integrator's:
/// tolerance 1e-6 relative (the brief's) over 0.5 s, about 8 periods of the slowest mode.
/// Measured drift at rtol 1e-10, 1e-11, 1e-12: 3.6e-7, 4.5e-8, 5.6e-9, the integrator's
/// (it falls with the tolerance); the test runs at 1e-11.
#[test]
fn energy_is_conserved_without_damping() {
    let k = Vec3::new(2.0e4, 5.0e4, 8.0e4);
    let kt = Vec3::repeat(400.0);
    let d0 = Vec3::new(2e-3, -1e-3, 1.5e-3);
    let theta0 = Vec3::new(0.2, -0.15, 0.1);
    let (v0, w0) = (Vec3::new(0.1, 0.05, -0.08), Vec3::new(3.0, -2.0, 4.0));
    for damped in [false, true] {
        let mut props = BushingProperties::new(k, kt);
        if damped {
            props = props.with_damping(Vec3::repeat(5.0), Vec3::repeat(0.05));
        }
        let (model, bushing, _) = bushing_model(props, d0, theta0, v0, w0);
        let opts = SimulationOptions {
            rtol: 1e-11,
            ..Default::default()
        };
        let mut sim = Simulation::new(&model, &opts).unwrap();
        let energy = |sim: &Simulation| {
            sim.kinetic_energy() + bushing.elastic_energy(&Snapshot::of(sim).kinematics(&model))
        };
        let e0 = energy(&sim);
        let (mut drift, mut last, mut rises): (f64, f64, usize) = (0.0, e0, 0);
        for step in 1..=500 {
            sim.advance_to(step as f64 * 1e-3).unwrap();
            let e = energy(&sim);
            drift = drift.max((e / e0 - 1.0).abs());
            if e > last * (1.0 + 1e-9) {
                rises += 1;
            }
            last = e;
        }
        if damped {
            println!("damped: energy from {e0:.6e} to {last:.6e} J, {rises} rises above 1e-9");
            assert!(last < 0.9 * e0, "damping must dissipate: {e0} → {last}");
            assert_eq!(rises, 0, "energy rose with damping");
        } else {
            println!("undamped: energy {e0:.6e} J, max rel. drift {drift:.1e}");
            assert!(drift < 1e-6, "energy drift {drift}");
        }
    }
}

/// A preload is the force on I in the undeformed state, and the static position under it
/// is `d = f0/k`: there the load vanishes (to 1e-10: positions of 0.5 m carry 1e-16 m
/// rounding on a 1e-3 m offset), and at the undeformed pose it is the preload (1e-12).
#[test]
fn preload_sets_the_static_offset() {
    let (f0, t0) = (Vec3::new(100.0, -50.0, 20.0), Vec3::new(2.0, -1.0, 0.5));
    let k = Vec3::new(1e5, 2e5, 4e5);
    let kt = Vec3::new(1e3, 2e3, 4e3);
    let props = BushingProperties::new(k, kt).with_preload(f0, t0);
    let d = f0.component_div(&k);
    let theta = t0.component_div(&kt);
    let (model, bushing, _) = bushing_model(props, d, theta, Vec3::zeros(), Vec3::zeros());
    // The model starts at the offset: evaluate there, and at the undeformed pose.
    let sim = Simulation::new(&model, &SimulationOptions::default()).unwrap();
    let w = bushing.load_on_i(&Snapshot::of(&sim).kinematics(&model));
    assert!(w.force.norm() < 1e-10 * f0.norm(), "{w:?}");
    assert!(w.torque.norm() < 1e-10 * t0.norm(), "{w:?}");
    let a_j = rot(Vec3::new(0.3, -0.5, 0.7));
    let rest = State::at_rest(Vec3::new(0.5, 0.2, -0.1), a_j);
    let w = bushing.load_on_i(&snapshot(&[rest]).kinematics(&model));
    assert!((w.force - f0).norm() < 1e-12 * f0.norm(), "{w:?}");
    assert!((w.torque - t0).norm() < 1e-12 * t0.norm(), "{w:?}");
}
