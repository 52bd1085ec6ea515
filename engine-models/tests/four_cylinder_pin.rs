//! The seed-002 four-cylinder engine pinned against `main` at fc9ae0d, before and after
//! `EngineSpec::build` was split into its parts (crankshaft, cylinder unit, bearing set,
//! block): the DAE's size and a handful of channels after 20 ms of a fired run at 3660 rpm,
//! rigid and elastic crankshaft. The values were printed by this test on `main` at fc9ae0d
//! (`cargo test -p engine-models --test four_cylinder_pin -- --nocapture`).
//!
//! Tolerance 1e-12 relative: the split moves code, not arithmetic; the same bodies, markers,
//! constraints and forces are added in the same order with the same floating-point
//! operations, so the run is the same to the last bit on one machine (measured: 0 difference).
//! The bound leaves room only for the round-off a reordered sum could bring (a few ulp
//! amplified by the integrator's error test, far below 1e-12 over 20 ms), not for any change
//! of the model.
// The pinned values are printed with 17 significant digits (`{:.17e}`), one more than an f64
// needs, so that they read back to the same f64 whatever the printing.
#![allow(clippy::excessive_precision)]

use engine_models::engine::{Combustion, Crankshaft, EngineSpec};
use mbd_core::math::Vec3;
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};
use std::f64::consts::PI;

/// Bodies, markers, constraints, constraint rows, forces; then the channels of [`run`].
struct Pin {
    size: [usize; 5],
    values: Vec<(&'static str, f64)>,
}

/// 20 ms from cylinder 1's firing TDC at 3660 rpm, fired from t = 0 (no starter), output
/// every 1 ms; the channels at 20 ms.
fn run(shaft: Crankshaft) -> Pin {
    let mut spec = EngineSpec::seed();
    spec.ignition_time = 0.0;
    spec.starter = None;
    let c = Combustion::seed(spec.n_cylinders()).unwrap();
    let mut mb = ModelBuilder::new();
    let parts = spec.build(&mut mb, shaft, &c, 3660.0 * PI / 30.0).unwrap();
    let model = mb.build().unwrap();
    let size = [
        model.bodies().len(),
        model.markers().len(),
        model.constraints().len(),
        model.n_constraint_rows(),
        model.forces().len(),
    ];
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-6,
            max_order: Some(2),
            ..Default::default()
        },
    )
    .unwrap();
    for k in 1..=20 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
    }
    let names = sim.channel_names();
    let mut row = Vec::new();
    sim.channel_values(&mut row);
    let ch = |n: &str| {
        let i = names
            .iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("no channel {n}"));
        row[i]
    };
    let fw = sim.body(parts.flywheel);
    // Nodding: the spin axis's tilt (global y, z components of the flywheel's body z).
    let axis = fw.orientation * Vec3::z();
    let shaft_speed = sim.body(parts.journals[0]).angular_velocity.x;
    let mut values = vec![
        ("crank speed, rad/s", shaft_speed),
        ("flywheel speed, rad/s", fw.angular_velocity.x),
        ("flywheel x, m", fw.position.x),
        ("piston1 z, m", ch("piston1.z")),
        ("piston4 vz, m/s", ch("piston4.vz")),
        ("gas1.force, N", ch("gas1.force")),
        ("cylinder3.fy, N", ch("cylinder3.fy")),
    ];
    match shaft {
        Crankshaft::Rigid => {
            values.push(("main_bearing.fz, N", ch("main_bearing.fz")));
            values.push(("main_bearing.ty, N m", ch("main_bearing.ty")));
        }
        Crankshaft::Elastic => {
            // The rigid shaft's axis stays on x to round-off: nodding only here.
            values.push(("flywheel axis y", axis.y));
            values.push(("flywheel axis z", axis.z));
            values.push(("main_bearing1.fx, N", ch("main_bearing1.fx")));
            values.push(("main_bearing3.fy, N", ch("main_bearing3.fy")));
            values.push((
                "main_bearing5.housing.fx, N",
                ch("main_bearing5.housing.fx"),
            ));
            values.push(("pin2.wx, rad/s", ch("pin2.wx")));
        }
    }
    Pin { size, values }
}

fn check(pin: &Pin, size: [usize; 5], expected: &[f64]) {
    for (n, v) in &pin.values {
        println!("{n}: {v:.17e}");
    }
    println!("size {:?}", pin.size);
    assert_eq!(pin.size, size, "bodies, markers, constraints, rows, forces");
    assert_eq!(pin.values.len(), expected.len());
    for ((name, v), e) in pin.values.iter().zip(expected) {
        let rel = (v - e).abs() / e.abs().max(1e-300);
        assert!(rel <= 1e-12, "{name}: {v:e} vs {e:e} (relative {rel:e})");
    }
}

#[test]
fn rigid_four_cylinder_is_pinned() {
    let pin = run(Crankshaft::Rigid);
    check(
        &pin,
        [10, 48, 15, 59, 14],
        &[
            3.72741753869346155e2,
            3.72741753869346155e2,
            2.94108401084010762e-1,
            1.46358339358848372e-1,
            -1.64485300553882645e1,
            3.57065106544355899e1,
            -8.12097881281632453e2,
            -9.10788742168881072e3,
            1.95275280628228688e3,
        ],
    );
}

#[test]
fn elastic_four_cylinder_is_pinned() {
    let pin = run(Crankshaft::Elastic);
    check(
        &pin,
        [32, 87, 19, 74, 38],
        &[
            3.45113573328491270e2,
            3.55591293737108970e2,
            4.23028149773281403e-1,
            1.67001304163411302e-1,
            -1.27752777112090943e1,
            4.26402000035389932e1,
            -9.60782245243996158e2,
            -1.88236800660188531e-4,
            6.64986452595302821e-5,
            -5.55877040432267768e3,
            4.09552049835931848e3,
            -4.31700468386348348e3,
            3.46965615646449919e2,
        ],
    );
}
