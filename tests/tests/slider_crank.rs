//! Slider-crank: rung 1 (closed-form kinematics under a prescribed crank speed) and rung 2
//! (the `shared/BENCHMARKS.md` free slider-crank with its reference crank angle).

use examples::slider_crank::{Drive, SliderCrank, crank_angle, kinetic_energy_at_tdc};
use mbd_core::{Simulation, SimulationOptions};
use std::f64::consts::PI;

/// Prescribed 100 rad/s: the piston stays within 1e-8 m of
/// `r cos φ + sqrt(l² − r² sin² φ)` over three revolutions, and the constraint residual
/// within 1e-8.
#[test]
fn slider_crank_piston_matches_closed_form() {
    let p = SliderCrank::default();
    let (model, ids) = p.build(Drive::ConstantSpeed).unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-9,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut err, mut angle_err, mut violation): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let t_end = 3.0 * 2.0 * PI / p.crank_speed;
    for k in 1..=600 {
        let t = k as f64 * t_end / 600.0;
        sim.advance_to(t).unwrap();
        let phi = crank_angle(&sim.body(ids.crank).orientation);
        let mut d = phi - p.crank_speed * t;
        d -= 2.0 * PI * (d / (2.0 * PI)).round();
        angle_err = angle_err.max(d.abs());
        err = err.max((sim.body(ids.slider).position.x - p.piston_position(phi)).abs());
        violation = violation.max(sim.constraint_violation());
    }
    println!(
        "piston error {err:.2e} m, drive error {angle_err:.2e} rad, max |Φ| {violation:.2e}, {:?}",
        sim.statistics()
    );
    assert!(err < 1e-8, "piston position error {err} m");
    assert!(
        angle_err < 1e-8,
        "prescribed angle missed by {angle_err} rad"
    );
    assert!(violation < 1e-8, "constraint violation {violation}");
}

/// BENCHMARKS.md slider-crank, free from top dead centre at 100 rad/s: the kinetic energy
/// stays 7.1875 J, and the unwrapped crank angle at t = 1 s is 80.947491 rad (reference from
/// the energy integral of the one-degree-of-freedom equation). Tolerance 1e-4 rad, the
/// benchmark suite's accuracy target.
#[test]
fn slider_crank_free_benchmark_angle() {
    let p = SliderCrank::default();
    let e_ref = kinetic_energy_at_tdc(&p);
    assert!(
        (e_ref - 7.1875).abs() < 1e-12,
        "the benchmark's energy: {e_ref}"
    );
    let (model, ids) = p.build(Drive::Free).unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-11,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut unwrapped, mut last, mut de): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 1..=2000 {
        sim.advance_to(k as f64 * 5e-4).unwrap();
        let a = crank_angle(&sim.body(ids.crank).orientation);
        let mut d = a - last;
        d -= 2.0 * PI * (d / (2.0 * PI)).round();
        unwrapped += d;
        last = a;
        de = de.max((sim.kinetic_energy() - e_ref).abs() / e_ref);
    }
    let err = (unwrapped - 80.947491).abs();
    println!(
        "crank angle at 1 s {unwrapped:.7} rad (reference 80.947491), error {err:.2e} rad, ΔE/E {de:.2e}, {:?}",
        sim.statistics()
    );
    assert!(err < 1e-4, "crank angle {unwrapped}");
    assert!(de < 1e-6, "energy drift {de}");
}
