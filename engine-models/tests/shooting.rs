//! Shooting to the periodic state (`engine_models::mounted::shooting`): against the
//! closed-form steady state of the rigid engine on its mounts, and the default settling of
//! the running engine against a long settling without it.

use engine_models::block::add_mounts;
use engine_models::mounted::run::RunOptions;
use engine_models::mounted::shooting::Shooting;
use engine_models::mounted::{MountedEngineSpec, Params};
use engine_models::mounts::modal::{RigidEngine, rigid_engine_matrices};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Vec3};
use mbd_core::{Body, BodyRef, ModelBuilder, Simulation, SimulationOptions};
use nalgebra::{Complex, SMatrix, SVector};
use std::f64::consts::PI;

mod support;
use support::{fcm_imperfect, largest_order_difference};

/// The set crank speed, rad/s (1200 rpm): an engine cycle of 0.1 s.
const OMEGA: f64 = 1200.0 * PI / 30.0;

/// Force (N) and moment (N m) amplitudes at the centre of mass, global axes, of a forcing
/// `F sin(ω t) + F' cos(ω/2 t)` at orders 1 and 0.5 (the second a tenth of the first).
const FORCE: [f64; 6] = [150.0, 300.0, -400.0, 200.0, -120.0, 250.0];

/// The force (`k` 0, N) or moment (`k` 3, N m) of [`FORCE`] at `t`.
fn shaker(t: f64, k: usize) -> Vec3 {
    let f = &FORCE[k..k + 3];
    let (s, c) = ((OMEGA * t).sin(), 0.1 * (0.5 * OMEGA * t).cos());
    Vec3::new(f[0], f[1], f[2]) * s + Vec3::new(f[2], f[0], f[1]) * c
}

/// The rigid engine (optimized set) on its unloaded mounts as chosen, driven by the
/// forcing of [`FORCE`] at its centre of mass, from rest at the static position: its mount
/// modes ring down over seconds (the slowest at 0.8 % of critical) while shooting, from the
/// first cycle on, finds the periodic state at once. After three corrections its position
/// and rotation agree with the closed-form steady state `x = Im Σ (K − Ω²M + iΩC)⁻¹ F e^{iΩt}`
/// to 0.2 % of the motion's amplitude over the next cycle (measured 2.3e-4), where the run
/// without shooting is still more than 10 % off (measured 0.40). (The crank angle passed is
/// the set one: the forcing is periodic in time, so there is no lead to follow.) With `Φ`
/// from mounts a fifth as stiff the iteration diverges, and the shooting stops at the second
/// correction, larger than the first (measured 1283 and 3323 N), without applying it.
#[test]
fn shooting_finds_the_rigid_engine_s_steady_state() {
    let spec = MountedEngineSpec::seed();
    let engine = RigidEngine::of(&spec, Params::Optimized);
    let mounts: Vec<_> = spec.params(Params::Optimized).mounts.to_vec();
    let build = || {
        let mut mb = ModelBuilder::new();
        let body =
            mb.add_body(Body::new("block", engine.mass, engine.inertia).at(engine.centre_of_mass));
        add_mounts(&mut mb, body, &mounts).unwrap();
        let at = mb.add_marker("block.centre", BodyRef::Body(body), Frame::identity());
        mb.add_force(Applied::force(
            "shaker_force",
            at,
            Direction::Global,
            |t, _| shaker(t, 0),
        ));
        mb.add_force(Applied::torque(
            "shaker_moment",
            at,
            Direction::Global,
            |t, _| shaker(t, 3),
        ));
        (mb.build().unwrap(), body)
    };
    // The closed-form steady state: per harmonic, X = (K − Ω²M + iΩC)⁻¹ F.
    let (m, k, c) = rigid_engine_matrices(&engine, &mounts).unwrap();
    let response = |omega: f64, f: SVector<f64, 6>| {
        let z = SMatrix::<Complex<f64>, 6, 6>::from_fn(|i, j| {
            Complex::new(k[(i, j)] - omega * omega * m[(i, j)], omega * c[(i, j)])
        });
        z.try_inverse().unwrap() * f.map(|v| Complex::new(v, 0.0))
    };
    let f1 = SVector::<f64, 6>::from_column_slice(&FORCE);
    let f2 = SVector::<f64, 6>::from_column_slice(&[
        FORCE[2], FORCE[0], FORCE[1], FORCE[5], FORCE[3], FORCE[4],
    ]) * 0.1;
    let (x1, x2) = (response(OMEGA, f1), response(0.5 * OMEGA, f2));
    // sin(Ωt) = Im e^{iΩt}; cos(Ωt/2) = Re e^{iΩt/2}.
    let steady = |t: f64| -> SVector<f64, 6> {
        let e1 = Complex::new(0.0, OMEGA * t).exp();
        let e2 = Complex::new(0.0, 0.5 * OMEGA * t).exp();
        (x1 * e1).map(|z| z.im) + (x2 * e2).map(|z| z.re)
    };
    let amplitude = (0..200)
        .map(|i| steady(i as f64 * 5e-4).norm())
        .fold(0.0, f64::max);
    let period = 4.0 * PI / OMEGA;
    let options = SimulationOptions {
        rtol: 1e-9,
        ..Default::default()
    };
    // Three corrections (boundaries at 0, T, 2T, 3T), then one cycle compared.
    let worst_after = |shoot: bool, model_mounts: &[engine_models::block::MountSpec]| {
        let (model, body) = build();
        let mut sim = Simulation::new(&model, &options).unwrap();
        let mut shooting = Shooting::new(&engine, model_mounts, OMEGA, body, vec![body]).unwrap();
        let start = sim.body(body);
        for j in 0..=3 {
            let t = j as f64 * period;
            sim.advance_to(t).unwrap();
            if shoot {
                shooting.boundary(&mut sim, OMEGA * t).unwrap();
            }
        }
        let mut worst = 0.0f64;
        for i in 1..=100 {
            let t = 3.0 * period + i as f64 * period / 100.0;
            sim.advance_to(t).unwrap();
            let b = sim.body(body);
            let rotation = (b.orientation * start.orientation.inverse()).scaled_axis();
            let x = SVector::<f64, 6>::from_iterator(
                (b.position - start.position)
                    .iter()
                    .chain(rotation.iter())
                    .copied(),
            );
            worst = worst.max((x - steady(t)).norm() / amplitude);
        }
        (worst, shooting.corrections().to_vec(), shooting.stopped())
    };
    let (with, corrections, stopped) = worst_after(true, &mounts);
    let (without, _, _) = worst_after(false, &mounts);
    // With a monodromy matrix from mounts a fifth as stiff, the iteration diverges: the
    // shooting stops at the first correction larger than the first, unapplied.
    let soft: Vec<_> = mounts
        .iter()
        .map(|m| engine_models::block::MountSpec {
            stiffness: m.stiffness.map(|k| 0.2 * k),
            ..m.clone()
        })
        .collect();
    let (wrong, wrong_corrections, wrong_stopped) = worst_after(true, &soft);
    println!(
        "with a wrong Φ: {wrong:.2e} off, corrections {wrong_corrections:.3?} N, stopped {wrong_stopped}"
    );
    println!(
        "amplitude {amplitude:.3e}; off the steady state: {with:.2e} with shooting (corrections \
         {corrections:.3?} N), {without:.2e} without"
    );
    assert_eq!(corrections.len(), 3);
    assert!(!stopped);
    assert!(with < 2e-3, "{with}");
    assert!(without > 0.1, "{without}");
    assert!(
        wrong_stopped && wrong_corrections.len() == 2,
        "{wrong_corrections:?}"
    );
    assert!(wrong_corrections[1] > wrong_corrections[0]);
}

/// The default settling (7 cycles: 4 with the settling damper and dynamometer, 3 shooting)
/// against 60 cycles of the damper and dynamometer without shooting (30 still leave 0.3 %:
/// docs/engine-mounts.md), the FCM's imperfect engine at 1200 rpm, 2 cycles analysed: every
/// channel's orders 0.5, 1, 2 and 3 agree within 0.5 % of the channel's largest of them, in
/// less than a quarter of the steps, and the corrections fall (the last below 1 % of the
/// first). Measured: 0.17 %, 3 390 steps against 18 250, corrections 16.7, 0.27 and
/// 0.075 N.
#[test]
fn the_default_settling_reaches_the_long_settled_state() {
    let run = fcm_imperfect();
    let short = run(&RunOptions {
        cycles: 2,
        ..Default::default()
    });
    let long = run(&RunOptions {
        cycles: 2,
        settle_cycles: 60,
        shooting_cycles: 0,
        ..Default::default()
    });
    let worst = largest_order_difference(&short, &long, 2, &[0.5, 1.0, 2.0, 3.0]);
    let c = &short.shooting_corrections_n;
    let (s_short, s_long) = (short.statistics.steps, long.statistics.steps);
    println!(
        "largest order difference {:.3} %, steps {s_short} against {s_long}, corrections {c:.3?} N",
        100.0 * worst
    );
    assert!(worst < 5e-3, "{worst}");
    assert!(
        (s_short as f64) < 0.25 * s_long as f64,
        "{s_short} vs {s_long}"
    );
    assert_eq!(c.len(), 3);
    assert!(c[2] < 0.01 * c[0], "{c:?}");
}
