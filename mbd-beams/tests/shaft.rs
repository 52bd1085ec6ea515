//! Rung 1: the flexible-shaft helper (lumped masses joined by beams): a spinning free shaft
//! stays undeformed (large rigid motion of a chain of beams), and a clamped shaft settles to
//! the cantilever's closed-form tip deflection and slope.

use mbd_beams::{BeamSection, ElementError, FlexibleShaft, Snapshot};
use mbd_core::force::ForceElement;
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Rot3, Vec3};
use mbd_core::{BodyRef, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::{Joint, JointKind};

const E: f64 = 2.1e11;
const G: f64 = 8.1e10;
const RHO: f64 = 7850.0;
const L: f64 = 0.3;
const D: f64 = 0.02;

/// A free steel shaft of three segments spinning at 300 rad/s about its own (oblique) axis:
/// every beam stays undeformed and the spin is unchanged. A beam whose deformation were not
/// rigid-motion free would bend the shaft as it turns through 1.4 revolutions.
///
/// Tolerances: deformation below 1e-10 m and rad (the integrator's noise at rtol 1e-10 on a
/// 0.3 m model; a wrong frame would give 1e-1); spin to 1e-9 relative, energy to 1e-8.
#[test]
fn spinning_shaft_stays_undeformed() {
    let frame = Frame {
        origin: Vec3::new(0.1, -0.2, 0.05),
        rotation: Rot3::from_scaled_axis(Vec3::new(0.3, -0.7, 0.4)),
    };
    let spin = 300.0;
    let shaft = FlexibleShaft::uniform("crank", frame, L, 3, BeamSection::circular(E, G, D), RHO)
        .with_spin(spin);
    let mut mb = ModelBuilder::new();
    let ids = shaft.add_to(&mut mb).unwrap();
    assert_eq!(
        (ids.bodies.len(), ids.markers.len(), ids.beams.len()),
        (4, 4, 3)
    );
    assert_eq!(
        model_force_names(&ids),
        ["crank.segment0", "crank.segment1", "crank.segment2"]
    );
    let model = mb.build().unwrap();
    let opts = SimulationOptions {
        rtol: 1e-10,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    let e0 = sim.kinetic_energy();
    let axis = frame.rotation * Vec3::x();
    let mut worst: f64 = 0.0;
    for k in 1..=30 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        let snap = Snapshot::of(&sim);
        let kin = snap.kinematics(&model);
        for beam in &ids.beams {
            let mut row = Vec::new();
            beam.channel_values(&kin, &mut row);
            worst = worst.max(row[..6].iter().fold(0.0f64, |m, v| m.max(v.abs())));
        }
    }
    println!(
        "spinning shaft: worst deformation {worst:.1e}; {} re-basings",
        sim.rebasings()
    );
    assert!(worst < 1e-10, "deformation {worst}");
    for b in &ids.bodies {
        let w = sim.body(*b).angular_velocity;
        assert!((w - axis * spin).norm() < 1e-9 * spin, "{w:?}");
    }
    assert!((sim.kinetic_energy() / e0 - 1.0).abs() < 1e-8);
}

/// A four-segment shaft clamped at station 0 by a fixed joint, tip loads in both bending
/// planes, damped (ζ = 0.5 at the first bending mode): it settles to the cantilever's
/// `PL³/3EI` tip deflection and `PL²/2EI` slope. Each Euler-Bernoulli element is exact for
/// end loads, so the chain is exact in linear theory; the elements are geometrically
/// nonlinear (each measures in its rotated root frame), which differs from linear theory by
/// O(θ²) ≈ 1e-5 at the 2.7e-3 rad tip slope: tolerance 1e-4 relative.
#[test]
fn clamped_shaft_settles_to_the_cantilever_closed_form() {
    let s = BeamSection::circular(E, G, D);
    let w1 = 3.516 * (E * s.iyy / (RHO * s.area * L.powi(4))).sqrt();
    let shaft = FlexibleShaft::uniform(
        "shaft",
        Frame::identity(),
        L,
        4,
        s.with_damping_ratio(0.5, w1),
        RHO,
    );
    let mut mb = ModelBuilder::new();
    let ids = shaft.add_to(&mut mb).unwrap();
    let clamp = mb.add_marker("ground.clamp", BodyRef::Ground, Frame::identity());
    mb.add_constraint(Joint::new("clamp", JointKind::Fixed, ids.markers[0], clamp));
    let p = Vec3::new(0.0, 100.0, -60.0);
    mb.add_force(Applied::force(
        "tip load",
        ids.markers[4],
        Direction::Global,
        move |_, _| p,
    ));
    let model = mb.build().unwrap();
    let opts = SimulationOptions {
        rtol: 1e-9,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    sim.advance_to(0.06).unwrap();
    let tip = sim.body(ids.bodies[4]);
    let ei = E * s.iyy;
    let (v, w) = (p.y * L.powi(3) / (3.0 * ei), p.z * L.powi(3) / (3.0 * ei));
    let (sz, sy) = (p.y * L * L / (2.0 * ei), -p.z * L * L / (2.0 * ei));
    let theta = mbd_beams::relative::rotation_vector(tip.orientation.matrix());
    let errs = [
        (tip.position.y / v - 1.0).abs(),
        (tip.position.z / w - 1.0).abs(),
        (theta.z / sz - 1.0).abs(),
        (theta.y / sy - 1.0).abs(),
    ];
    println!(
        "clamped shaft: tip ({:.6e}, {:.6e}) m vs ({v:.6e}, {w:.6e}); slopes ({:.6e}, {:.6e}) vs ({sz:.6e}, {sy:.6e}); rel. errors {errs:?}; {} steps",
        tip.position.y,
        tip.position.z,
        theta.z,
        theta.y,
        sim.statistics().steps
    );
    for e in errs {
        assert!(e < 1e-4, "{errs:?}");
    }
    // No axial load, so no element stretches along its root's x axis: the tip moves in by
    // the geometric foreshortening of the chain, Σ_k (l s_k²/2 + v_k s_k) over both planes,
    // with s_k the slope at node k and v_k = Δw_k − l s_k the element's own deflection
    // (closed forms at the nodes). Agreement to O(θ) relative: 1e-2.
    let l = L / 4.0;
    let mut shortening = 0.0;
    for pk in [p.y, p.z] {
        let w = |x: f64| pk * x * x * (3.0 * L - x) / (6.0 * ei);
        let slope = |x: f64| pk * x * (2.0 * L - x) / (2.0 * ei);
        for k in 0..4 {
            let x = k as f64 * l;
            let (sk, vk) = (slope(x), w(x + l) - w(x) - l * slope(x));
            shortening += l * sk * sk / 2.0 + vk * sk;
        }
    }
    let measured = L - tip.position.x;
    println!("foreshortening {measured:.4e} m, chain estimate {shortening:.4e} m");
    assert!(
        (measured / shortening - 1.0).abs() < 1e-2,
        "{measured} vs {shortening}"
    );
}

fn model_force_names(ids: &mbd_beams::ShaftIds) -> Vec<String> {
    ids.beams
        .iter()
        .map(|b| mbd_core::force::ForceElement::name(b).to_string())
        .collect()
}

#[test]
fn inconsistent_shafts_are_refused() {
    let s = BeamSection::circular(E, G, D);
    let mut shaft = FlexibleShaft::uniform("shaft", Frame::identity(), L, 3, s, RHO);
    shaft.sections.pop();
    let mut mb = ModelBuilder::new();
    let e = shaft.add_to(&mut mb).unwrap_err();
    assert!(matches!(e, ElementError::InvalidShaft { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("4 stations need 3 segment sections, got 2"),
        "{e}"
    );
    let mut shaft = FlexibleShaft::uniform("shaft", Frame::identity(), L, 3, s, RHO);
    shaft.stations[2].position = shaft.stations[1].position;
    let e = shaft.add_to(&mut mb).unwrap_err();
    assert!(e.to_string().contains("does not follow"), "{e}");
    let mut shaft = FlexibleShaft::uniform("shaft", Frame::identity(), L, 3, s, RHO);
    shaft.sections[1].e = 0.0;
    let e = shaft.add_to(&mut mb).unwrap_err();
    assert!(
        e.to_string()
            .contains("beam \"shaft.segment1\": Young's modulus"),
        "{e}"
    );
    assert_eq!(mb.n_bodies(), 0, "a refused shaft adds nothing");
}
