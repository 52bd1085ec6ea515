//! Couplers, displacement motions and the `mbd-beams` elements from RON: they load, run and
//! give the closed-form answers (and, for the gear pair, the Rust model's answer).

mod common;

use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Euler313, Frame, Mat3, Vec3};
use mbd_core::{ModelBuilder, Simulation};
use mbd_joints::{Coupler, Joint};
use mbd_model::modes::{At, analyse};
use mbd_model::{LoadedModel, load_file, load_str};
use std::f64::consts::PI;

fn example(name: &str) -> LoadedModel {
    let path = common::workspace().join("examples/models").join(name);
    load_file(&path, &common::registry()).unwrap_or_else(|e| panic!("{e}"))
}

fn load(src: &str) -> LoadedModel {
    load_str(src, "test.ron", &common::registry()).unwrap_or_else(|e| panic!("{e}"))
}

/// `examples/models/gear_pair.ron` is `tests/tests/couplers.rs`'s Rust gear pair: the pair
/// accelerates as one inertia `I1 + I2/4` through 16 turns (speed error < 1e-7, energy =
/// work within 1e-7), and the RON and Rust models agree to 1e-9 rad/s at every output.
#[test]
fn gear_pair_from_ron_reproduces_the_rust_coupler() {
    let ron = example("gear_pair.ron");
    let (i1, i2, torque) = (0.01, 0.04, 1.0);

    // The Rust model of tests/tests/couplers.rs.
    let mut mb = ModelBuilder::new();
    let w1 = mb.add_body(Body::new(
        "pinion",
        1.0,
        Mat3::from_diagonal(&Vec3::new(0.006, 0.006, i1)),
    ));
    let w2 = mb.add_body(
        Body::new(
            "gear",
            2.0,
            Mat3::from_diagonal(&Vec3::new(0.025, 0.025, i2)),
        )
        .at(Vec3::new(0.3, 0.0, 0.0)),
    );
    let g1 = mb.add_marker("ground.pinion", BodyRef::Ground, Frame::identity());
    let g2 = mb.add_marker(
        "ground.gear",
        BodyRef::Ground,
        Frame::at(Vec3::new(0.3, 0.0, 0.0)),
    );
    let m1 = mb.add_marker("pinion.axis", BodyRef::Body(w1), Frame::identity());
    let m2 = mb.add_marker("gear.axis", BodyRef::Body(w2), Frame::identity());
    mb.add_constraint(Joint::revolute("pinion_bearing", g1, m1));
    mb.add_constraint(Joint::revolute("gear_bearing", g2, m2));
    mb.add_constraint(Coupler::gear("mesh", (g1, m1), (g2, m2), -0.5, 0.0).unwrap());
    mb.add_force(Applied::torque(
        "drive",
        m1,
        Direction::Global,
        move |_, _| Vec3::new(0.0, 0.0, torque),
    ));
    let rust = mb.build().unwrap();
    assert_eq!(ron.model.n_constraint_rows(), rust.n_constraint_rows());
    assert_eq!(ron.options.rtol, 1e-10);

    let mut a = Simulation::new(&ron.model, &ron.options).unwrap();
    let mut b = Simulation::new(&rust, &ron.options).unwrap();
    let alpha = torque / (i1 + 0.25 * i2);
    let (p, g) = (
        ron.model.body_id("pinion").unwrap(),
        ron.model.body_id("gear").unwrap(),
    );
    let (mut worst, mut diff): (f64, f64) = (0.0, 0.0);
    for k in 1..=200 {
        let t = k as f64 * 0.01;
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        let (w1z, w2z) = (a.body(p).angular_velocity.z, a.body(g).angular_velocity.z);
        worst = worst
            .max((w1z / (alpha * t) - 1.0).abs())
            .max((w2z / (-0.5 * alpha * t) - 1.0).abs());
        diff = diff
            .max((w1z - b.body(w1).angular_velocity.z).abs())
            .max((w2z - b.body(w2).angular_velocity.z).abs());
    }
    let turns = 0.5 * alpha * 4.0 / (2.0 * PI);
    let work = torque * 0.5 * alpha * 4.0;
    let energy_err = (a.kinetic_energy() / work - 1.0).abs();
    println!(
        "RON gear pair: {turns:.1} turns, worst speed error {worst:.2e}, energy vs work {energy_err:.2e}, \
         RON vs Rust {diff:.1e} rad/s, |Φ| {:.1e}",
        a.constraint_violation()
    );
    assert!(turns > 15.0);
    assert!(worst < 1e-7, "speed error {worst}");
    assert!(energy_err < 1e-7, "energy vs work {energy_err}");
    assert!(diff < 1e-9, "RON and Rust differ by {diff} rad/s");
    assert!(a.constraint_violation() < 1e-8);
}

/// A rack and pinion as a general `Linear` coupler, `r θ − x = 0`: a torque on the pinion
/// accelerates pinion and rack as one inertia `I + m r²` reflected to the pinion, through
/// five turns.
///
/// Without `max_step` IDA, integrating an exactly quadratic motion, grows its step past half
/// a turn of the pinion and `mbd_joints::RotationAngle` unwraps onto the wrong branch
/// (error-test failures at 0.17 s); the file bounds the step (docs/model-format.md).
#[test]
fn rack_and_pinion_as_a_linear_coupler() {
    let (r, inertia, m, torque) = (0.05, 2e-3, 1.5, 0.4);
    let src = format!(
        r#"(
    format: 1,
    gravity: (0.0, 0.0, 0.0),
    bodies: [
        (name: "pinion", mass: 0.5, inertia: Diagonal(1e-3, 1e-3, {inertia}),
         position: (0.0, 0.0, 0.0), orientation: Global),
        (name: "rack", mass: {m}, inertia: Diagonal(1e-3, 1e-3, 1e-3),
         position: (0.0, -{r}, 0.0), orientation: Global),
    ],
    markers: [
        (name: "ground.pinion", body: "ground", origin: (0.0, 0.0, 0.0)),
        (name: "pinion.axis", body: "pinion", origin: (0.0, 0.0, 0.0)),
        (name: "ground.rail", body: "ground", origin: (0.0, -{r}, 0.0), z_axis: (1.0, 0.0, 0.0)),
        (name: "rack.rail", body: "rack", origin: (0.0, 0.0, 0.0), z_axis: (1.0, 0.0, 0.0)),
    ],
    joints: [
        Revolute(name: "bearing", i: "ground.pinion", j: "pinion.axis"),
        Translational(name: "rail", i: "ground.rail", j: "rack.rail"),
    ],
    couplers: [
        Linear(name: "mesh", terms: [
            (i: "ground.pinion", j: "pinion.axis", coordinate: Rotation, ratio: {r}),
            (i: "ground.rail", j: "rack.rail", coordinate: Translation, ratio: -1.0),
        ], constant: 0.0),
    ],
    forces: [Torque(name: "drive", marker: "pinion.axis", direction: Global, value: (0.0, 0.0, {torque}))],
    // The coupler's angle unwraps against its previous evaluation: steps must stay below
    // half a turn (70 rad/s at the end), which a constant acceleration does not enforce.
    solver: (end_time: 1.0, rtol: 1e-10, max_step: 0.01),
)"#
    );
    let loaded = load(&src);
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let (p, k) = (
        loaded.model.body_id("pinion").unwrap(),
        loaded.model.body_id("rack").unwrap(),
    );
    let alpha = torque / (inertia + m * r * r);
    let mut worst: f64 = 0.0;
    for n in 1..=50 {
        let t = n as f64 * 0.02;
        sim.advance_to(t).unwrap();
        let (w, v) = (sim.body(p).angular_velocity.z, sim.body(k).velocity.x);
        let x = sim.body(k).position.x;
        worst = worst
            .max((w / (alpha * t) - 1.0).abs())
            .max((v / (r * alpha * t) - 1.0).abs())
            .max((x / (0.5 * r * alpha * t * t) - 1.0).abs());
    }
    println!("rack and pinion: worst rel. error {worst:.2e}");
    assert!(worst < 1e-7, "{worst}");
}

/// A slider driven along a translational joint by `Displacement`: `s = s0 + v t + A sin ωt`.
/// Its position follows the profile, and the motion's reaction along the slide is `m s''`
/// (as in tests/tests/couplers.rs, with a ramp added).
#[test]
fn displacement_motion_drives_a_slider() {
    let (m, s0, v, a, w) = (2.0, 0.01, 0.1, 0.02, 30.0);
    let src = format!(
        r#"(
    format: 1,
    gravity: (0.0, 0.0, 0.0),
    bodies: [(name: "slider", mass: {m}, inertia: Diagonal(1e-3, 1e-3, 1e-3),
              position: (0.0, 0.0, 0.0), orientation: Global)],
    markers: [
        (name: "ground.line", body: "ground", origin: (0.0, 0.0, 0.0), z_axis: (1.0, 0.0, 0.0)),
        (name: "slider.line", body: "slider", origin: (0.0, 0.0, 0.0), z_axis: (1.0, 0.0, 0.0)),
    ],
    joints: [Translational(name: "guide", i: "ground.line", j: "slider.line")],
    motions: [
        Displacement(name: "stroke", i: "ground.line", j: "slider.line", start: {s0}, speed: {v},
                     harmonics: [(amplitude: {a}, frequency: {f}, phase: Deg(0.0))]),
    ],
    solver: (end_time: 0.3, rtol: 1e-10),
)"#,
        f = w / (2.0 * PI)
    );
    let loaded = load(&src);
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let s = loaded.model.body_id("slider").unwrap();
    // Assembly moved the slider to the profile's start.
    assert!((sim.body(s).position.x - s0).abs() < 1e-12);
    let (mut pos_err, mut vel_err, mut force_err): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 1..=300 {
        let t = k as f64 * 1e-3;
        sim.advance_to(t).unwrap();
        let b = sim.body(s);
        pos_err = pos_err.max((b.position.x - (s0 + v * t + a * (w * t).sin())).abs());
        vel_err = vel_err.max((b.velocity.x - (v + a * w * (w * t).cos())).abs());
        // The motion's reaction on ground (its marker I): −m s'' along x.
        let f = sim.reaction(1).force.x;
        force_err = force_err.max((f - m * a * w * w * (w * t).sin()).abs());
    }
    println!(
        "displacement motion: position error {pos_err:.1e} m, speed error {vel_err:.1e} m/s, \
         force error {force_err:.1e} N of {:.1} N",
        m * a * w * w
    );
    assert!(pos_err < 1e-9, "{pos_err}");
    assert!(vel_err < 1e-7, "{vel_err}");
    assert!(force_err < 1e-6 * m * a * w * w, "{force_err}");
}

/// `examples/models/cantilever.ron`: a damped beam cantilever under a constant 100 N tip
/// force settles to the static tip deflection `P L³ / (3 E I)` (1e-6 relative at the
/// file's end time, 0.15 s), and its static equilibrium has that deflection to 1e-9.
#[test]
fn beam_cantilever_from_ron_settles_to_the_static_deflection() {
    let loaded = example("cantilever.ron");
    let (e, d, l, p) = (2.1e11, 0.02, 0.3, 100.0);
    let i = PI * d * d * d * d / 64.0;
    let static_y = p * l * l * l / (3.0 * e * i);
    let slope = p * l * l / (2.0 * e * i);
    let tip = loaded.model.body_id("tip").unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    sim.advance_to(loaded.end_time).unwrap();
    let b = sim.body(tip);
    let y = b.position.y;
    let turn = (b.orientation * Vec3::x())
        .y
        .atan2((b.orientation * Vec3::x()).x);
    let err = (y / static_y - 1.0).abs();
    let slope_err = (turn / slope - 1.0).abs();
    println!(
        "cantilever after {} s: tip {y:.9e} m, P L³/3EI {static_y:.9e} m (rel. error {err:.1e}); \
         slope {turn:.6e} rad vs P L²/2EI {slope:.6e} (rel. error {slope_err:.1e}); {} steps",
        loaded.end_time,
        sim.statistics().steps
    );
    assert!(err < 1e-6, "tip deflection {y} m, static {static_y} m");
    assert!(slope_err < 1e-6, "tip slope {turn} rad, static {slope} rad");

    let op = mbd_core::linear::static_equilibrium(&loaded.model, 0.0).unwrap();
    let y_eq = op.y[1];
    assert!(
        (y_eq / static_y - 1.0).abs() < 1e-9,
        "equilibrium {y_eq} m vs {static_y} m"
    );
}

/// Each element, alone on a body, against its closed form through the modal analysis: a
/// torsion spring on a rotor (`sqrt(k/I)/2π`, `ζ = c/(2 sqrt(k I))`), a bushing holding a
/// block at its centre of mass (six uncoupled modes), a spring-damper given by a force table
/// (the spring-mass example's mode), and a ball resting on an impact contact
/// (`x = x1 − (m g / k)^(1/e)`, linear stiffness `k e (x1 − x)^(e−1)`).
#[test]
fn elements_against_their_closed_forms() {
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();

    // Torsion spring: rotor on a revolute about z, relaxed at 30°.
    let (k, c, izz): (f64, f64, f64) = (50.0, 0.02, 4e-3);
    let src = format!(
        r#"(
    format: 1,
    gravity: (0.0, 0.0, 0.0),
    bodies: [(name: "rotor", mass: 1.0, inertia: Diagonal(2e-3, 2e-3, {izz}),
              position: (0.0, 0.0, 0.0), orientation: Global)],
    markers: [(name: "ground.axis", body: "ground", origin: (0.0, 0.0, 0.0)),
              (name: "rotor.axis", body: "rotor", origin: (0.0, 0.0, 0.0))],
    joints: [Revolute(name: "bearing", i: "ground.axis", j: "rotor.axis")],
    elements: [TorsionSpring(name: "spring", i: "rotor.axis", j: "ground.axis",
                             stiffness: {k}, damping: {c}, free_angle: Deg(30.0))],
    solver: (end_time: 1.0),
)"#
    );
    let loaded = load(&src);
    let r = analyse(&loaded, "torsion", At::Equilibrium).unwrap();
    let m = &r.modes[0];
    let f = (k / izz).sqrt() / (2.0 * PI);
    let zeta = c / (2.0 * (k * izz).sqrt());
    println!(
        "torsion spring: {:.9} Hz (exact {f:.9}), ζ {:.3e} (exact {zeta:.3e})",
        m.frequency_hz, m.damping_ratio
    );
    assert!(rel(m.frequency_hz, f) < 1e-6);
    assert!(rel(m.damping_ratio, zeta) < 1e-6);
    // The spring holds the rotor at its free angle in the equilibrium.
    let op = mbd_core::linear::static_equilibrium(&loaded.model, 0.0).unwrap();
    let e = Euler313::new(op.y[3], op.y[4], op.y[5]).rotation();
    let a = op.reference[0] * e.matrix();
    let turned = a[(1, 0)].atan2(a[(0, 0)]);
    assert!((turned - 30f64.to_radians()).abs() < 1e-9, "{turned}");

    // Bushing: a block held at its centre of mass, isotropic stiffness, no damping.
    let (mass, kt, ktr): (f64, f64, f64) = (2.0, 8e4, 300.0);
    let inertia: [f64; 3] = [0.01, 0.02, 0.025];
    let src = format!(
        r#"(
    format: 1,
    gravity: (0.0, 0.0, 0.0),
    bodies: [(name: "block", mass: {mass}, inertia: Diagonal({}, {}, {}),
              position: (0.1, 0.2, 0.3), orientation: Global)],
    markers: [(name: "ground.mount", body: "ground", origin: (0.1, 0.2, 0.3)),
              (name: "block.mount", body: "block", origin: (0.0, 0.0, 0.0))],
    elements: [Bushing(name: "mount", i: "block.mount", j: "ground.mount",
                       stiffness: ({kt}, {kt}, {kt}), torsional_stiffness: ({ktr}, {ktr}, {ktr}),
                       damping: (0.0, 0.0, 0.0), torsional_damping: (0.0, 0.0, 0.0))],
    solver: (end_time: 1.0),
)"#,
        inertia[0], inertia[1], inertia[2]
    );
    let loaded = load(&src);
    let r = analyse(&loaded, "bushing", At::Equilibrium).unwrap();
    let mut got: Vec<f64> = r.modes.iter().map(|m| m.frequency_hz).collect();
    got.sort_by(f64::total_cmp);
    let mut want: Vec<f64> = [kt / mass, kt / mass, kt / mass]
        .into_iter()
        .chain(inertia.iter().map(|i| ktr / i))
        .map(|w2| w2.sqrt() / (2.0 * PI))
        .collect();
    want.sort_by(f64::total_cmp);
    println!("bushing: {got:.6?} Hz, exact {want:.6?} Hz");
    assert_eq!(got.len(), 6);
    for (g, w) in got.iter().zip(&want) {
        assert!(rel(*g, *w) < 1e-6, "{g} vs {w}");
    }

    // Spring-damper by a force table: the spring-mass example with k = 2000 N/m tabulated.
    let path = common::workspace().join("examples/models/spring_mass.ron");
    let src = std::fs::read_to_string(path).unwrap().replace(
        "stiffness: 2000.0",
        "table: [(-0.1, -200.0), (0.0, 0.0), (0.1, 200.0)]",
    );
    let loaded = load(&src);
    let r = analyse(&loaded, "table", At::Equilibrium).unwrap();
    let f = (2000.0f64 / 0.8).sqrt() / (2.0 * PI);
    assert!(
        rel(r.modes[0].frequency_hz, f) < 1e-6,
        "{}",
        r.modes[0].frequency_hz
    );

    // Impact: a 1 kg ball on a vertical guide resting on a Hertzian contact (trigger 0).
    let (ki, e, g): (f64, f64, f64) = (1e7, 1.5, 9.81);
    let src = format!(
        r#"(
    format: 1,
    gravity: (0.0, 0.0, -{g}),
    bodies: [(name: "ball", mass: 1.0, inertia: Diagonal(1e-4, 1e-4, 1e-4),
              position: (0.0, 0.0, -5e-5), orientation: Global)],
    markers: [(name: "ground.floor", body: "ground", origin: (0.0, 0.0, 0.0)),
              (name: "ball.bottom", body: "ball", origin: (0.0, 0.0, 0.0))],
    joints: [Translational(name: "guide", i: "ground.floor", j: "ball.bottom")],
    elements: [Impact(name: "contact", i: "ball.bottom", j: "ground.floor", stiffness: {ki},
                      exponent: {e}, damping: 0.0, penetration: 1e-5, trigger: 0.0)],
    solver: (end_time: 1.0),
)"#
    );
    let loaded = load(&src);
    let r = analyse(&loaded, "impact", At::Equilibrium).unwrap();
    let z = r.operating_point.bodies[0].position[2];
    let depth = (g / ki).powf(1.0 / e);
    let f = (ki * e * depth.powf(e - 1.0)).sqrt() / (2.0 * PI);
    println!(
        "impact: rests at {z:.9e} m (exact {:.9e}), {:.6} Hz (exact {f:.6})",
        -depth, r.modes[0].frequency_hz
    );
    assert!(rel(z, -depth) < 1e-9, "{z}");
    assert!(rel(r.modes[0].frequency_hz, f) < 1e-6);
}

/// Every parameter an `mbd-beams` constructor can refuse comes out as a located error that
/// names the element and points at the parameter (the spec path below), the offending
/// component of a vector included.
#[test]
fn every_refused_element_parameter_is_located() {
    const BASE: &str = r#"(
    format: 1,
    gravity: (0.0, 0.0, 0.0),
    bodies: [(name: "b", mass: 1.0, inertia: Diagonal(1e-3, 1e-3, 1e-3),
              position: (0.3, 0.0, 0.0), orientation: Global)],
    markers: [(name: "ground.o", body: "ground", origin: (0.0, 0.0, 0.0)),
              (name: "b.o", body: "b", origin: (0.0, 0.0, 0.0))],
    elements: [
        Beam(name: "beam", i: "b.o", j: "ground.o", length: 0.3,
             section: General(e: 2.1e11, g: 8.1e10, area: 2.8e-4, ixx: 1.2e-8, iyy: 9.3e-9, izz: 4.5e-9),
             damping: 1e-3, shear_area_ratios: (1.1, 1.2)),
        Beam(name: "tube", i: "b.o", j: "ground.o", length: 0.3,
             section: Tube(e: 2.1e11, g: 8.1e10, outer_diameter: 0.02, inner_diameter: 0.01),
             damping: 1e-3),
        Bushing(name: "mount", i: "b.o", j: "ground.o",
                stiffness: (1e5, 2e5, 3e5), torsional_stiffness: (10.0, 20.0, 30.0),
                damping: (1.0, 2.0, 3.0), torsional_damping: (0.1, 0.2, 0.3),
                preload_force: (0.0, 0.0, 5.0), preload_torque: (0.0, 0.5, 0.0)),
        SpringDamper(name: "spring", i: "b.o", j: "ground.o", stiffness: 100.0, damping: 1.0,
                     free_length: 0.3, preload: 2.0),
        SpringDamper(name: "table", i: "b.o", j: "ground.o", damping: 1.0, free_length: 0.3,
                     table: [(-0.1, -10.0), (0.0, 0.0), (0.1, 10.0)]),
        TorsionSpring(name: "twist", i: "b.o", j: "ground.o", stiffness: 10.0, damping: 0.1,
                      free_angle: Deg(5.0), preload: 0.5),
        Impact(name: "stop", i: "b.o", j: "ground.o", stiffness: 1e8, exponent: 1.5,
               damping: 500.0, penetration: 1e-4, trigger: 0.0),
    ],
    solver: (end_time: 1.0),
)"#;
    load(BASE);
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "e: 2.1e11, g: 8.1e10, area",
            "e: -2.1e11, g: 8.1e10, area",
            "elements[0].section.e",
            "beam \"beam\": Young's modulus",
        ),
        (
            "g: 8.1e10, area",
            "g: 0.0, area",
            "elements[0].section.g",
            "beam \"beam\": shear modulus",
        ),
        (
            "area: 2.8e-4",
            "area: 0.0",
            "elements[0].section.area",
            "beam \"beam\": area",
        ),
        (
            "ixx: 1.2e-8",
            "ixx: -1.0",
            "elements[0].section.ixx",
            "beam \"beam\": torsion constant",
        ),
        (
            "izz: 4.5e-9",
            "izz: 0.0",
            "elements[0].section.izz",
            "beam \"beam\": second moment Izz",
        ),
        (
            "(1.1, 1.2)",
            "(-1.1, 1.2)",
            "elements[0].shear_area_ratios[0]",
            "beam \"beam\": shear-area ratio ASY",
        ),
        (
            "(1.1, 1.2)",
            "(1.1, -1.2)",
            "elements[0].shear_area_ratios[1]",
            "beam \"beam\": shear-area ratio ASZ",
        ),
        (
            "damping: 1e-3, shear",
            "damping: inf, shear",
            "elements[0].damping",
            "beam \"beam\": damping",
        ),
        (
            "outer_diameter: 0.02",
            "outer_diameter: 0.0",
            "elements[1].section.outer_diameter",
            "beam \"tube\": outer diameter",
        ),
        (
            "inner_diameter: 0.01",
            "inner_diameter: -0.01",
            "elements[1].section.inner_diameter",
            "beam \"tube\": the inner diameter",
        ),
        (
            "(1e5, 2e5, 3e5)",
            "(1e5, 2e5, -3e5)",
            "elements[2].stiffness[2]",
            "bushing \"mount\": stiffness k",
        ),
        (
            "(10.0, 20.0, 30.0)",
            "(-10.0, 20.0, 30.0)",
            "elements[2].torsional_stiffness[0]",
            "bushing \"mount\": rotational stiffness",
        ),
        (
            "(1.0, 2.0, 3.0)",
            "(1.0, -2.0, 3.0)",
            "elements[2].damping[1]",
            "bushing \"mount\": damping c",
        ),
        (
            "(0.1, 0.2, 0.3)",
            "(0.1, 0.2, -0.3)",
            "elements[2].torsional_damping[2]",
            "bushing \"mount\": rotational damping",
        ),
        (
            "(0.0, 0.5, 0.0)",
            "(0.0, NaN, 0.0)",
            "elements[2].preload_torque[1]",
            "bushing \"mount\": preload torque",
        ),
        (
            "stiffness: 100.0",
            "stiffness: -100.0",
            "elements[3].stiffness",
            "spring-damper \"spring\": stiffness k",
        ),
        (
            "damping: 1.0,\n                     free_length: 0.3, preload",
            "damping: -1.0,\n                     free_length: 0.3, preload",
            "elements[3].damping",
            "spring-damper \"spring\": damping c",
        ),
        (
            "preload: 2.0",
            "preload: -inf",
            "elements[3].preload",
            "spring-damper \"spring\": preload",
        ),
        (
            "(0.1, 10.0)]",
            "(0.1, NaN)]",
            "elements[4].table[2][1]",
            "spring-damper \"table\": table force",
        ),
        (
            "(0.0, 0.0), (0.1",
            "(-0.2, 0.0), (0.1",
            "elements[4].table[1][0]",
            "spring-damper \"table\": table deflections must increase",
        ),
        (
            "stiffness: 10.0",
            "stiffness: -10.0",
            "elements[5].stiffness",
            "torsion spring \"twist\": stiffness k",
        ),
        (
            "damping: 0.1,\n",
            "damping: -0.1,\n",
            "elements[5].damping",
            "torsion spring \"twist\": damping c",
        ),
        (
            "free_angle: Deg(5.0)",
            "free_angle: Deg(inf)",
            "elements[5].free_angle[0]",
            "torsion spring \"twist\": free angle",
        ),
        (
            "preload: 0.5",
            "preload: NaN",
            "elements[5].preload",
            "torsion spring \"twist\": preload",
        ),
        (
            "stiffness: 1e8",
            "stiffness: -1e8",
            "elements[6].stiffness",
            "impact \"stop\": stiffness k",
        ),
        (
            "exponent: 1.5",
            "exponent: 0.9",
            "elements[6].exponent",
            "impact \"stop\": exponent e",
        ),
        (
            "damping: 500.0",
            "damping: -500.0",
            "elements[6].damping",
            "impact \"stop\": damping c_max",
        ),
        (
            "penetration: 1e-4",
            "penetration: 0.0",
            "elements[6].penetration",
            "impact \"stop\": penetration depth",
        ),
        (
            "trigger: 0.0",
            "trigger: NaN",
            "elements[6].trigger",
            "impact \"stop\": trigger",
        ),
    ];
    let mut failures = Vec::new();
    for (old, new, path, fragment) in cases {
        assert_eq!(
            BASE.matches(old).count(),
            1,
            "{old:?} is not unique in the base model"
        );
        let src = BASE.replacen(old, new, 1);
        match load_str(&src, "e.ron", &common::registry()) {
            Ok(_) => failures.push(format!("{new:?}: loaded")),
            Err(e) => {
                if e.spec_path() != Some(*path)
                    || e.line().is_none()
                    || !e.message().contains(fragment)
                {
                    failures.push(format!(
                        "{new:?}: expected {path} and {fragment:?}, got {:?} {:?}: {e}",
                        e.spec_path(),
                        e.line().zip(e.column())
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `tests/models/all_elements.ron`, every coupler, motion and element together, runs to its
/// end time; a few answers that hold exactly in it: the slider follows its stroke, the rack
/// follows the pinion (`x = 0.05 θ`), the gear turns at −1/2 of the pinion, the bushing's
/// preload carries the block's weight and the impact contact the resting ball's.
#[test]
fn a_model_with_every_element_runs() {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/models/all_elements.ron");
    let loaded = load_file(&path, &common::registry()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.model.forces().len(), 7);
    let id = |n: &str| loaded.model.body_id(n).unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    sim.advance_to(loaded.end_time).unwrap();
    let t = sim.t();
    let stroke = 0.1 * t + 0.02 * (2.0 * PI * 4.7746 * t).sin();
    let (pinion, gear, rack) = (
        sim.body(id("pinion")),
        sim.body(id("gear")),
        sim.body(id("rack")),
    );
    let theta = pinion.orientation * Vec3::x();
    let theta = theta.y.atan2(theta.x);
    let checks = [
        (
            "slider stroke",
            sim.body(id("slider")).position.x - 1.0 - stroke,
            1e-9,
        ),
        ("rack", rack.position.x - 0.05 * theta, 1e-9),
        (
            "gear speed",
            gear.angular_velocity.z + 0.5 * pinion.angular_velocity.z,
            1e-8,
        ),
        ("block", sim.body(id("block")).position.z, 1e-9),
        (
            "ball",
            sim.body(id("ball")).position.z + 9.872928797e-5,
            1e-12,
        ),
    ];
    println!("every element after {t} s: {checks:?}");
    for (what, err, tol) in checks {
        assert!(err.abs() < tol, "{what}: {err}");
    }
    assert!(pinion.angular_velocity.z > 1.0, "the pinion is driven");
}
