//! The example models of `examples/models`: each loads, assembles, and checks a physical
//! answer (STYLE.md rule 10: every example is executable documentation).

mod common;

use examples::slider_crank::{Drive, SliderCrank};
use mbd_core::math::Vec3;
use mbd_core::{BodyId, Simulation};
use mbd_model::{LoadedModel, load_file};
use std::f64::consts::PI;

fn load(name: &str) -> LoadedModel {
    let path = common::workspace().join("examples/models").join(name);
    load_file(&path, &common::registry()).unwrap_or_else(|e| panic!("{e}"))
}

fn body(m: &LoadedModel, name: &str) -> BodyId {
    m.model
        .body_id(name)
        .unwrap_or_else(|| panic!("no body {name}"))
}

#[test]
fn every_example_model_loads_and_assembles() {
    let files = common::example_models();
    assert!(
        files.len() >= 3,
        "examples/models has {} files",
        files.len()
    );
    for path in files {
        let loaded = load_file(&path, &common::registry()).unwrap_or_else(|e| panic!("{e}"));
        let r = mbd_core::assembly::check(&loaded.model, 0.0);
        assert!(
            r.outcome.is_ok(),
            "{}: {:?}",
            path.display(),
            r.outcome.unwrap_err()
        );
        assert!(r.redundant_equations.is_empty(), "{}", path.display());
        assert!(r.position_residual < 1e-10, "{}", path.display());
        assert!(loaded.end_time > 0.0 && loaded.output_step > 0.0);
    }
}

/// The RON slider-crank is the Rust builder's model: run with the file's solver settings to
/// 0.1 s, the slider positions agree within 1e-9 m at every output.
#[test]
fn slider_crank_ron_matches_the_rust_builder() {
    let ron = load("slider_crank.ron");
    let (rust, ids) = SliderCrank::default().build(Drive::Free).unwrap();
    assert_eq!(ron.model.n_constraint_rows(), rust.n_constraint_rows());
    let slider = body(&ron, "slider");
    assert_eq!(slider, ids.slider);
    let mut a = Simulation::new(&ron.model, &ron.options).unwrap();
    let mut b = Simulation::new(&rust, &ron.options).unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=100 {
        let t = k as f64 * 1e-3;
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        let (xa, xb) = (a.body(slider).position.x, b.body(ids.slider).position.x);
        worst = worst.max((xa - xb).abs());
    }
    println!("largest slider-position difference {worst:.3e} m");
    assert!(
        worst < 1e-9,
        "RON and Rust slider positions differ by {worst} m"
    );
    // And it is the benchmark: kinetic energy 7.1875 J.
    let e = a.kinetic_energy();
    assert!((e - 7.1875).abs() < 1e-6 * 7.1875, "kinetic energy {e} J");
}

/// The pendulum swings with the elliptic-integral period of a compound pendulum released
/// at 30°, `T = 4 K(sin 15°) / ω0` with `ω0² = m g d / I_o`, and conserves energy.
#[test]
fn pendulum_period_and_energy() {
    let m = load("pendulum.ron");
    let rod = body(&m, "rod");
    let b = &m.model.bodies()[rod.0];
    let d = 0.25;
    let i_o = b.inertia[(2, 2)] + b.mass * d * d;
    let w0 = (b.mass * 9.81 * d / i_o).sqrt();
    // K(k) = π / (2 AGM(1, sqrt(1 − k²)))
    let k = (15f64).to_radians().sin();
    let (mut x, mut y) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..20 {
        (x, y) = (0.5 * (x + y), (x * y).sqrt());
    }
    let period = 4.0 * PI / (2.0 * x) / w0;

    let mut sim = Simulation::new(&m.model, &m.options).unwrap();
    let e0 = sim.kinetic_energy() + sim.potential_energy();
    let mut crossings = Vec::new();
    let (mut t_prev, mut x_prev) = (0.0, sim.body(rod).position.x);
    let mut de: f64 = 0.0;
    for n in 1..=2000 {
        let t = n as f64 * 1e-3;
        sim.advance_to(t).unwrap();
        let x = sim.body(rod).position.x;
        if x_prev > 0.0 && x <= 0.0 || x_prev < 0.0 && x >= 0.0 {
            crossings.push(t_prev + (t - t_prev) * x_prev / (x_prev - x));
        }
        (t_prev, x_prev) = (t, x);
        de = de.max((sim.kinetic_energy() + sim.potential_energy() - e0).abs());
    }
    assert!(crossings.len() >= 3, "{crossings:?}");
    let measured = crossings[2] - crossings[0];
    let err = (measured - period).abs() / period;
    println!(
        "period {measured:.6} s, elliptic {period:.6} s, rel. error {err:.2e}, energy drift {de:.2e} J"
    );
    assert!(err < 1e-4, "period {measured} s, expected {period} s");
    let swing = b.mass * 9.81 * d * (1.0 - (30f64).to_radians().cos());
    assert!(de < 1e-5 * swing, "energy drift {de} J of {swing} J");
}

/// The driven four-bar's rocker follows the closed-form position analysis: C is where the
/// circles about B (radius 0.35 m) and D (radius 0.3 m) meet, on the open branch.
#[test]
fn four_bar_rocker_follows_closed_form() {
    let m = load("four_bar.ron");
    let rocker = body(&m, "rocker");
    let d = Vec3::new(0.4, 0.0, 0.0);
    let (a, b, c) = (0.1, 0.35, 0.3);
    let mut sim = Simulation::new(&m.model, &m.options).unwrap();
    let mut worst: f64 = 0.0;
    let mut c_prev = Vec3::new(0.2987218950531729, 0.2823875802126917, 0.0);
    for n in 1..=100 {
        let t = n as f64 * 0.01;
        sim.advance_to(t).unwrap();
        let theta = PI / 2.0 + 2.0 * PI * t; // 60 rpm from 90°
        let bp = Vec3::new(a * theta.cos(), a * theta.sin(), 0.0);
        let bd = d - bp;
        let dist = bd.norm();
        let along = (b * b - c * c + dist * dist) / (2.0 * dist);
        let across = (b * b - along * along).sqrt();
        let p = bp + bd * (along / dist);
        let perp = Vec3::new(-bd.y, bd.x, 0.0) / dist;
        let cands = [p + perp * across, p - perp * across];
        let cp = if (cands[0] - c_prev).norm() < (cands[1] - c_prev).norm() {
            cands[0]
        } else {
            cands[1]
        };
        c_prev = cp;
        let expected = (cp.y - d.y).atan2(cp.x - d.x);
        let x = sim.body(rocker).orientation * Vec3::x();
        let got = x.y.atan2(x.x);
        let mut diff = got - expected;
        diff -= 2.0 * PI * (diff / (2.0 * PI)).round();
        worst = worst.max(diff.abs());
    }
    println!("largest rocker-angle error {worst:.2e} rad");
    assert!(worst < 1e-6, "rocker angle off by {worst} rad");
}
