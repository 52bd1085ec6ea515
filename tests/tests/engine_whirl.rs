//! The seed engine's order content (seed 002 eqs 1-5, issue "flywheel whirl"): with identical
//! cylinders and a rigid crankshaft the gas torque and the crank speed hold only the even
//! orders 2, 4, 6, ...; a weak cylinder brings in orders 1/2 and 1; with the elastic
//! crankshaft the flywheel's nodding holds the half orders.
//!
//! Each run starts at the governed speed (3660 rpm) with combustion on and analyses the whole
//! engine cycles after the first 40 ms (the start transient of the elastic modes, damped in a
//! few ms, and of the bearings).

use engine_models::engine::{Combustion, Crankshaft, EngineSpec};
use engine_models::orders::{OrderSpectrum, order_spectrum_after};
use engine_models::runs::unwrap::AngleUnwrap;
use engine_models::runs::whirl::{build_engine, probe_reading, shaft_angle};
use mbd_core::{Simulation, SimulationOptions};
use std::f64::consts::PI;

struct Record {
    t: Vec<f64>,
    angle: Vec<f64>,
    speed: Vec<f64>,
    gas_torque: Vec<f64>,
    nodding: Vec<f64>,
}

fn run(shaft: Crankshaft, scale_cylinder_1: f64, t_end: f64) -> Record {
    let mut spec = EngineSpec::seed();
    spec.ignition_time = 0.0;
    spec.starter = None;
    let mut combustion = Combustion::seed(spec.n_cylinders()).unwrap();
    combustion.scale[0] = scale_cylinder_1;
    let speed0 = 3660.0 * PI / 30.0;
    let (model, parts) = build_engine(&spec, shaft, &combustion, speed0, |_, _| Ok(())).unwrap();
    let options = SimulationOptions {
        rtol: 1e-6,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    let names = sim.channel_names();
    let gas: Vec<usize> = (1..=spec.n_cylinders())
        .map(|k| {
            names
                .iter()
                .position(|n| *n == format!("gas{k}.force"))
                .unwrap()
        })
        .collect();
    let mut r = Record {
        t: vec![],
        angle: vec![],
        speed: vec![],
        gas_torque: vec![],
        nodding: vec![],
    };
    let mut unwrap = AngleUnwrap::default();
    let mut row = Vec::new();
    let dt = 5e-5;
    for k in 0..=(t_end / dt).round() as usize {
        if k > 0 {
            sim.advance_to(k as f64 * dt).unwrap();
        }
        let j = sim.body(parts.journals[0]);
        let f = sim.body(parts.flywheel);
        sim.channel_values(&mut row);
        let omega = j.angular_velocity.x;
        // Gas power on the pistons over the crank speed: Σ −F v_z / ω.
        let power: f64 = gas
            .iter()
            .zip(&parts.crank_train.pistons)
            .map(|(&c, &p)| -row[c] * sim.body(p).velocity.z)
            .sum();
        r.t.push(sim.t());
        r.angle.push(unwrap.update(shaft_angle(&j.orientation)));
        r.speed.push(omega);
        r.gas_torque.push(power / omega);
        r.nodding
            .push(probe_reading(&parts, &f.position, &f.orientation));
    }
    r
}

fn spectrum(r: &Record, v: &[f64]) -> OrderSpectrum {
    order_spectrum_after(&r.t, &r.angle, v, 0.04, 4.0 * PI, 12.0).unwrap()
}

/// `v` less its least-squares line in the crank angle over the analysed window: the mean
/// speed still drifts by a few rpm per cycle, and a ramp would leak into every order.
fn detrended(r: &Record, v: &[f64]) -> Vec<f64> {
    let w: Vec<usize> = (0..r.t.len()).filter(|&k| r.t[k] >= 0.04).collect();
    let n = w.len() as f64;
    let (sx, sy) = w
        .iter()
        .fold((0.0, 0.0), |(a, b), &k| (a + r.angle[k], b + v[k]));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = w.iter().fold((0.0, 0.0), |(a, b), &k| {
        let dx = r.angle[k] - mx;
        (a + dx * (v[k] - my), b + dx * dx)
    });
    let slope = sxy / sxx;
    v.iter()
        .zip(&r.angle)
        .map(|(y, x)| y - slope * (x - mx))
        .collect()
}

/// The largest amplitude among orders that are not multiples of 2, relative to order 2.
fn non_even_ratio(sp: &OrderSpectrum) -> (f64, f64) {
    let a2 = sp.amplitude_at(2.0).unwrap();
    sp.orders
        .iter()
        .zip(&sp.amplitude)
        .filter(|(o, _)| (*o / 2.0 - (*o / 2.0).round()).abs() > 1e-6)
        .map(|(o, a)| (*o, a / a2))
        .fold((0.0, 0.0), |b, c| if c.1 > b.1 { c } else { b })
}

#[test]
fn rigid_identical_cylinders_have_only_even_orders() {
    let r = run(Crankshaft::Rigid, 1.0, 0.24);
    let speed = detrended(&r, &r.speed);
    for (what, v) in [("gas torque", &r.gas_torque), ("crank speed", &speed)] {
        let sp = spectrum(&r, v);
        let (order, ratio) = non_even_ratio(&sp);
        println!(
            "{what}: order 2 {:.4e}, largest other order {order} at {ratio:.2e} of it",
            sp.amplitude_at(2.0).unwrap()
        );
        // Required 1 %: the bound. What remains is the curvature of the mean-speed
        // drift (the line is removed) and interpolation error.
        assert!(
            ratio < 0.01,
            "{what}: order {order} is {ratio:.3e} of order 2"
        );
    }
}

#[test]
fn a_weak_cylinder_brings_in_orders_half_and_one() {
    let r = run(Crankshaft::Rigid, 0.8, 0.14);
    let sp = spectrum(&r, &r.gas_torque);
    let a2 = sp.amplitude_at(2.0).unwrap();
    for o in [0.5, 1.0] {
        let ratio = sp.amplitude_at(o).unwrap() / a2;
        println!("order {o}: {ratio:.3e} of order 2");
        // Cylinder 1 at 80 % removes a fifth of one cylinder's torque harmonics (a quarter
        // of the engine's order-2 content at most); orders 1/2 and 1 of a single cylinder's
        // torque are of the order of its order 2, so they must rise well above 1 %.
        assert!(ratio > 0.02, "order {o} only {ratio:.3e} of order 2");
    }
}

#[test]
fn elastic_crankshaft_nodding_holds_the_half_orders() {
    let r = run(Crankshaft::Elastic, 1.0, 0.14);
    let sp = spectrum(&r, &r.nodding);
    let peak = sp.amplitude.iter().cloned().fold(0.0, f64::max);
    for (o, a) in sp.orders.iter().zip(&sp.amplitude).take(12) {
        println!("nodding order {o}: {:.3e} mm", a * 1e3);
    }
    for o in [0.5, 1.5, 2.5, 3.5] {
        let ratio = sp.amplitude_at(o).unwrap() / peak;
        // "Appear": at least 2 % of the strongest order (a rigid crankshaft in its revolute
        // bearing does not nod at all).
        assert!(
            ratio > 0.02,
            "nodding order {o} only {ratio:.3e} of the peak"
        );
    }
}
