//! Rung 2: the rigid four-cylinder crank train of `shared/BENCHMARKS.md` (gas force on every
//! piston, viscous load, 0.5 s from firing TDC at 3600 rpm) against the peer code's reference
//! behaviour, and rung 1 checks on the same run (piston kinematics, analytic order content).

use engine_models::crank_train::CrankTrain;
use engine_models::gas::GaussianPressure;
use engine_models::orders::order_spectrum;
use mbd_core::math::Vec3;
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};
use std::f64::consts::PI;
use std::sync::Arc;

#[test]
fn rigid_four_cylinder_matches_the_benchmark_reference() {
    let ct = CrankTrain::benchmark_four_cylinder();
    let mut mb = ModelBuilder::new();
    let parts = ct
        .add_rigid(&mut mb, Arc::new(GaussianPressure::benchmark()))
        .unwrap();
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-7,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut angle, mut speed) = (vec![], vec![]);
    let (mut a, mut last) = (0.0f64, 0.0f64);
    let mut piston_err: f64 = 0.0;
    for k in 0..=5000 {
        sim.advance_to(k as f64 * 1e-4).unwrap();
        // Crank angle: rotation of the crank's body x (cylinder 1's pin) about global x.
        let x = sim.body(parts.shaft[0]).orientation * Vec3::x();
        let raw = (-x.y).atan2(x.z);
        let mut d = raw - last;
        d -= 2.0 * PI * (d / (2.0 * PI)).round();
        a += d;
        last = raw;
        angle.push(a);
        speed.push(sim.body(parts.shaft[0]).angular_velocity.x * 60.0 / (2.0 * PI));
        for (c, p) in parts.pistons.iter().enumerate() {
            piston_err = piston_err.max((sim.body(*p).position.z - ct.piston_height(c, a)).abs());
        }
    }
    let s = order_spectrum(&angle, &speed, 4.0 * PI, 10, 8.0).unwrap();
    let first = angle.iter().position(|x| *x >= s.window.0).unwrap();
    let (lo, hi) = speed[first..]
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    let order = |o: f64| s.amplitude_at(o).unwrap();
    println!(
        "rigid 4-cyl: mean {:.1} rpm (ref 3568), p2p {:.1} (ref 137), orders 2 {:.2} (59), 4 {:.2} (5.5), 6 {:.2} (1.4), half orders max {:.3} (< 1); piston error {piston_err:.1e} m; {:?}",
        s.mean,
        hi - lo,
        order(2.0),
        order(4.0),
        order(6.0),
        [0.5, 1.5, 2.5, 3.5]
            .map(order)
            .iter()
            .fold(0.0f64, |m, v| m.max(*v)),
        sim.statistics()
    );
    // The reference figures carry three significant digits. rtol 1e-7 (as `mbd-bench`) holds
    // the crank speed to 6e-4 of the mean against rtol 1e-9 (measured there). At 1e-6 the
    // error is about 1e-3 of the mean, 3.6 rpm, which the peak-to-peak reads directly: it
    // moved from 136.8 to 140.4 rpm, across the 2 % bound, with a change of the matrix's
    // finite-difference scheme alone.
    assert!(
        (s.mean - 3568.0).abs() < 0.002 * 3568.0,
        "mean speed {}",
        s.mean
    );
    assert!(
        ((hi - lo) - 137.0).abs() < 0.02 * 137.0,
        "peak-to-peak {}",
        hi - lo
    );
    assert!(
        (order(2.0) - 59.0).abs() < 0.02 * 59.0,
        "order 2: {}",
        order(2.0)
    );
    assert!(
        (order(4.0) - 5.5).abs() < 0.05 * 5.5,
        "order 4: {}",
        order(4.0)
    );
    assert!(
        (order(6.0) - 1.4).abs() < 0.1 * 1.4,
        "order 6: {}",
        order(6.0)
    );
    // Identical cylinders on a rigid shaft: no half orders beyond the slow start's transient
    // (seed 002 eqs 1-2: torque only at orders 2, 4, 6, ...).
    for o in [0.5, 1.0, 1.5, 2.5, 3.0, 3.5] {
        assert!(order(o) < 1.0, "order {o}: {} rpm", order(o));
    }
    // Outputs are interpolated between steps taken at rtol 1e-6 (position tolerance 4e-7 m):
    // the closed-form kinematics hold to a few of those (1e-8 m at tight tolerances in
    // `slider_crank_piston_matches_closed_form`).
    assert!(piston_err < 1e-5, "piston kinematics error {piston_err} m");
}
