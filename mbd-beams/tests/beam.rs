//! Rung 1: the Euler-Bernoulli beam field (seed 002 eq 8) against the cantilever's closed
//! forms, its invariance under rigid motion, its equilibrium, and a damped cantilever
//! settling to the static deflection in a simulation.

mod common;

use common::{State, body_loads, resultant, rot, snapshot};
use mbd_beams::{Beam, BeamSection, Bushing, BushingProperties, Snapshot};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::force::{Applied, Direction, ForceElement};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{Model, ModelBuilder, Simulation, SimulationOptions};

const E: f64 = 2.1e11;
const G: f64 = 8.1e10;
const L: f64 = 0.3;

/// A steel section with distinct Iyy, Izz (a 20 x 14 mm rectangle's values, with a tube's
/// torsion constant) so that the two bending planes cannot be confused.
fn section() -> BeamSection {
    BeamSection {
        e: E,
        g: G,
        area: 2.8e-4,
        ixx: 1.2e-8,
        iyy: 9.333e-9,
        izz: 4.573e-9,
        c_ratio: 0.0,
        shear_area_y: 0.0,
        shear_area_z: 0.0,
    }
}

/// Ground marker J at the origin (x along global x), a small body with marker I at its
/// centre of mass: the cantilever of length L clamped at J.
fn cantilever() -> (Model, mbd_core::MarkerId, mbd_core::MarkerId) {
    let mut mb = ModelBuilder::new();
    let tip = mb.add_body(
        Body::new("tip", 1.0, cuboid_inertia(1.0, 0.05, 0.05, 0.05)).at(Vec3::new(L, 0.0, 0.0)),
    );
    let j = mb.add_marker("ground.root", BodyRef::Ground, Frame::identity());
    let i = mb.add_marker("tip.i", BodyRef::Body(tip), Frame::identity());
    (mb.build().unwrap(), i, j)
}

/// Linear cantilever theory: tip displacement and rotation under tip force `p` and tip
/// moment `m` (J's frame), with the shear-area ratios of `s` (Timoshenko tip deflection).
fn cantilever_tip(s: &BeamSection, p: Vec3, m: Vec3) -> (Vec3, Vec3) {
    let (eiy, eiz) = (s.e * s.iyy, s.e * s.izz);
    let shear_y = s.shear_area_y * p.y * L / (s.g * s.area);
    let shear_z = s.shear_area_z * p.z * L / (s.g * s.area);
    let d = Vec3::new(
        p.x * L / (s.e * s.area),
        p.y * L.powi(3) / (3.0 * eiz) + m.z * L * L / (2.0 * eiz) + shear_y,
        p.z * L.powi(3) / (3.0 * eiy) - m.y * L * L / (2.0 * eiy) + shear_z,
    );
    let theta = Vec3::new(
        m.x * L / (s.g * s.ixx),
        -p.z * L * L / (2.0 * eiy) + m.y * L / eiy,
        p.y * L * L / (2.0 * eiz) + m.z * L / eiz,
    );
    (d, theta)
}

/// The tip put at the deflection `PL³/3EI` and slope `PL²/2EI` (and the other closed
/// forms) of a static tip load: the element's force and moment on I must balance the load.
///
/// Tolerances: the imposed state is built from the formulas with a handful of roundings;
/// the largest loss is `x − L` (a 1e-5 strain read off a 0.3 m position: 1e-16 · 0.3 / 3e-6
/// ≈ 1e-11 relative), the rotation vector is recovered to ~1e-14 relative, so 1e-9 leaves a
/// margin of 100 and still fails at any wrong sign or factor. The element's force must equal
/// `−K δ` for its own reported `δ` to 1e-12 (pure 6 x 6 arithmetic).
#[test]
fn cantilever_tip_loads_are_balanced_exactly() {
    let (model, i, j) = cantilever();
    let cases = [
        ("tip force y", Vec3::new(0.0, 150.0, 0.0), Vec3::zeros()),
        ("tip force z", Vec3::new(0.0, 0.0, -90.0), Vec3::zeros()),
        ("axial force", Vec3::new(1.0e4, 0.0, 0.0), Vec3::zeros()),
        ("torque", Vec3::zeros(), Vec3::new(12.0, 0.0, 0.0)),
        ("moment y", Vec3::zeros(), Vec3::new(0.0, 8.0, 0.0)),
        ("moment z", Vec3::zeros(), Vec3::new(0.0, 0.0, -6.0)),
        (
            "combined",
            Vec3::new(-3e3, 70.0, 40.0),
            Vec3::new(-5.0, 3.0, 4.0),
        ),
    ];
    // Worst relative errors: deformation, −Kδ, load balance.
    let (mut e_delta, mut e_kd, mut e_load): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for shear in [(0.0, 0.0), (10.0 / 9.0, 1.2)] {
        let s = section().with_shear_area_ratios(shear.0, shear.1);
        let beam = Beam::new("beam", i, j, L, s).unwrap();
        let k = beam.stiffness_matrix();
        for (what, p, m) in cases {
            let (d, theta) = cantilever_tip(&s, p, m);
            let tip = State::at_rest(Vec3::new(L, 0.0, 0.0) + d, rot(theta));
            let snap = snapshot(&[tip]);
            let kin = snap.kinematics(&model);
            // The reported deformation is the imposed one.
            let delta = beam.deformation(&kin);
            let imposed = [d.x, d.y, d.z, theta.x, theta.y, theta.z];
            let scale = imposed.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for c in 0..6 {
                e_delta = e_delta.max((delta[c] - imposed[c]).abs() / scale);
                assert!(
                    (delta[c] - imposed[c]).abs() < 1e-9 * scale,
                    "{what}: δ[{c}] = {:e}, imposed {:e}",
                    delta[c],
                    imposed[c]
                );
            }
            // The force is −K δ.
            let w = beam.load_on_i(&kin);
            let got = [
                w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
            ];
            for r in 0..6 {
                let kd: f64 = (0..6).map(|c| k[r][c] * delta[c]).sum();
                let row_scale: f64 = (0..6).map(|c| (k[r][c] * delta[c]).abs()).sum();
                e_kd = e_kd.max((got[r] + kd).abs() / row_scale.max(f64::MIN_POSITIVE));
                assert!(
                    (got[r] + kd).abs() <= 1e-12 * row_scale,
                    "{what}: row {r}: {:e} vs −Kδ = {:e}",
                    got[r],
                    -kd
                );
            }
            // And it balances the applied load: force −P, moment −M on the tip.
            let load = p.norm() + m.norm() / L;
            e_load = e_load
                .max((w.force + p).norm() / load)
                .max((w.torque + m).norm() / (load * L));
            assert!(
                (w.force + p).norm() < 1e-9 * load,
                "{what} (shear {shear:?}): force {:?} vs −P = {:?}",
                w.force,
                -p
            );
            assert!(
                (w.torque + m).norm() < 1e-9 * load * L,
                "{what} (shear {shear:?}): moment {:?} vs −M = {:?}",
                w.torque,
                -m
            );
            // Through the sink: the tip body gets −P and −M (marker I at its centre).
            let (f, t) = body_loads(&model, &beam, &snap);
            assert!(
                (f[0] + p).norm() < 1e-9 * load,
                "{what}: sink force {:?}",
                f[0]
            );
            assert!(
                (t[0] + m).norm() < 1e-9 * load * L,
                "{what}: sink torque {:?}",
                t[0]
            );
        }
    }
    println!(
        "cantilever: worst rel. error of δ {e_delta:.1e}, of f + Kδ {e_kd:.1e}, of the balance {e_load:.1e}"
    );
}

/// A general state of two free bodies joined by each two-marker element, markers off the
/// centres of mass and rotated in their bodies.
struct Pair {
    model: Model,
    beam: Beam,
    bushing: Bushing,
    /// The undeformed configuration: body states, at rest.
    rest: [State; 2],
}

fn pair() -> Pair {
    let mut mb = ModelBuilder::new();
    let a_root = rot(Vec3::new(0.4, -0.3, 0.9));
    let r_root = Vec3::new(0.1, -0.2, 0.3);
    // Marker frames in their bodies.
    let j_frame = Frame {
        origin: Vec3::new(0.02, -0.03, 0.01),
        rotation: Rot3::from_scaled_axis(Vec3::new(0.3, 0.2, -0.6)),
    };
    let i_frame = Frame {
        origin: Vec3::new(-0.01, 0.04, 0.02),
        rotation: Rot3::from_scaled_axis(Vec3::new(-0.5, 0.9, 0.1)),
    };
    // Where J's marker is and how it points, globally; I is L along J's x with J's axes.
    let a_j = a_root * j_frame.rotation.matrix();
    let p_j = r_root + a_root * j_frame.origin;
    let p_i = p_j + a_j * Vec3::new(L, 0.0, 0.0);
    let a_tip_body = a_j * i_frame.rotation.matrix().transpose();
    let r_tip = p_i - a_tip_body * i_frame.origin;
    let root = mb.add_body(Body::new("root", 2.0, cuboid_inertia(2.0, 0.1, 0.2, 0.3)).at(r_root));
    let tip = mb.add_body(Body::new("tip", 1.0, cuboid_inertia(1.0, 0.1, 0.1, 0.2)).at(r_tip));
    let j = mb.add_marker("root.j", BodyRef::Body(root), j_frame);
    let i = mb.add_marker("tip.i", BodyRef::Body(tip), i_frame);
    let model = mb.build().unwrap();
    let beam = Beam::new("beam", i, j, L, section().with_c_ratio(2e-4)).unwrap();
    // The bushing is undeformed with I on J, so in the beam's rest pose it is deformed by
    // L along J's x: a loaded state for the objectivity and equilibrium tests.
    let props = BushingProperties::new(Vec3::new(1e5, 2e5, 3e5), Vec3::new(1e3, 2e3, 3e3))
        .with_damping(Vec3::new(50.0, 60.0, 70.0), Vec3::new(1.0, 2.0, 3.0));
    let bushing = Bushing::new("bushing", i, j, props).unwrap();
    Pair {
        model,
        beam,
        bushing,
        rest: [
            State::at_rest(r_root, a_root),
            State::at_rest(r_tip, a_tip_body),
        ],
    }
}

/// Two markers moved and rotated rigidly together (a 2.6 rad rotation about an oblique
/// axis, a translation, and the velocity field of a rigid motion at 20 rad/s) carry no
/// load: beam and bushing, stiffness and damping.
///
/// Tolerance: 1e-9 of a reference load (the beam's axial force at 1e-4 strain, 4.4e3 N; the
/// bushing's force at 1 mm, 100 N). Rounding gives ~1e-16 relative errors in the positions,
/// so the spurious deformation is ~1e-17 m and its force 1e-13 of the reference.
#[test]
fn rigid_motion_carries_no_load() {
    let p = pair();
    let q = Rot3::from_scaled_axis(Vec3::new(1.0, -2.0, 1.5).normalize() * 2.6);
    let s = Vec3::new(3.0, -1.0, 2.0);
    let v0 = Vec3::new(1.5, -0.5, 2.0);
    let w = Vec3::new(12.0, -9.0, 13.0);
    let beam_ref = E * section().area * 1e-4;
    // Beam: undeformed as built.
    let moved = [
        p.rest[0].moved(&q, &s, &v0, &w),
        p.rest[1].moved(&q, &s, &v0, &w),
    ];
    for (what, states) in [("at rest", p.rest), ("moved", moved)] {
        let snap = snapshot(&states);
        let (f, t) = body_loads(&p.model, &p.beam, &snap);
        for b in 0..2 {
            assert!(
                f[b].norm() < 1e-9 * beam_ref,
                "beam {what}: force {:?}",
                f[b]
            );
            assert!(
                t[b].norm() < 1e-9 * beam_ref * L,
                "beam {what}: torque {:?}",
                t[b]
            );
        }
    }
    // Bushing: undeformed when I coincides with J: move the tip so that it does.
    let mut rest = p.rest;
    let kin_snap = snapshot(&rest);
    let kin = kin_snap.kinematics(&p.model);
    let (mi, mj) = (kin.marker(p.beam.i()), kin.marker(p.beam.j()));
    rest[1].r += mj.origin() - mi.origin();
    let bushing_ref = 1e5 * 1e-3;
    let moved = [
        rest[0].moved(&q, &s, &v0, &w),
        rest[1].moved(&q, &s, &v0, &w),
    ];
    for (what, states) in [("at rest", rest), ("moved", moved)] {
        let snap = snapshot(&states);
        let (f, t) = body_loads(&p.model, &p.bushing, &snap);
        for b in 0..2 {
            assert!(
                f[b].norm() < 1e-9 * bushing_ref,
                "bushing {what}: force {:?}",
                f[b]
            );
            assert!(
                t[b].norm() < 1e-9 * bushing_ref * 0.1,
                "bushing {what}: torque {:?}",
                t[b]
            );
        }
    }
}

/// A deformed, deforming pair moved rigidly: the loads in J's frame are unchanged and the
/// global ones turn with the pair (objectivity). Tolerance 1e-11 of the load: rounding only.
#[test]
fn deformed_pair_loads_are_objective() {
    let p = pair();
    let mut deformed = p.rest;
    deformed[1].r += Vec3::new(2e-4, -1e-4, 3e-4);
    deformed[1].a = rot(Vec3::new(1e-3, -2e-3, 1.5e-3)) * deformed[1].a;
    deformed[1].v = Vec3::new(0.01, 0.02, -0.01);
    deformed[1].w = Vec3::new(0.3, -0.1, 0.2);
    let q = Rot3::from_scaled_axis(Vec3::new(-0.3, 0.8, 0.5).normalize() * 2.2);
    let s = Vec3::new(-1.0, 4.0, 0.5);
    let (v0, w) = (Vec3::new(0.5, 1.0, -2.0), Vec3::new(-7.0, 3.0, 11.0));
    let moved = [
        deformed[0].moved(&q, &s, &v0, &w),
        deformed[1].moved(&q, &s, &v0, &w),
    ];
    let (s0, s1) = (snapshot(&deformed), snapshot(&moved));
    let (k0, k1) = (s0.kinematics(&p.model), s1.kinematics(&p.model));
    let elements = [
        ("beam", p.beam.load_on_i(&k0), p.beam.load_on_i(&k1)),
        (
            "bushing",
            p.bushing.load_on_i(&k0),
            p.bushing.load_on_i(&k1),
        ),
    ];
    for (what, w0, w1) in elements {
        let scale = w0.force.norm() + w0.torque.norm() / L;
        assert!(scale > 1.0, "{what}: the state must be loaded ({scale} N)");
        assert!(
            (w0.force - w1.force).norm() < 1e-11 * scale
                && (w0.torque - w1.torque).norm() < 1e-11 * scale * L,
            "{what}: {w0:?} vs {w1:?}"
        );
    }
    let (f0, _) = body_loads(&p.model, &p.beam, &s0);
    let (f1, _) = body_loads(&p.model, &p.beam, &s1);
    assert!(
        (q * f0[1] - f1[1]).norm() < 1e-11 * f0[1].norm(),
        "global force turns with the pair"
    );
}

/// Equal and opposite: in an arbitrary deformed, deforming state the loads of each element
/// on the two bodies sum to zero, and so do their moments about any point. Tolerance 1e-12
/// of the force scale (times the lever arm for moments): rounding of a few products.
#[test]
fn loads_are_equal_and_opposite() {
    let p = pair();
    let mut st = p.rest;
    st[1].r += Vec3::new(3e-4, 2e-4, -1e-4);
    st[1].a = rot(Vec3::new(-2e-3, 1e-3, 3e-3)) * st[1].a;
    st[0].v = Vec3::new(0.3, -0.2, 0.1);
    st[0].w = Vec3::new(2.0, 1.0, -3.0);
    st[1].v = Vec3::new(-0.1, 0.4, 0.2);
    st[1].w = Vec3::new(1.5, 0.5, -2.0);
    let snap = snapshot(&st);
    let elements: [&dyn ForceElement; 2] = [&p.beam, &p.bushing];
    for e in elements {
        let (f, t) = body_loads(&p.model, e, &snap);
        let scale = f[0].norm().max(t[0].norm() / L);
        assert!(scale > 1.0, "{}: loaded", e.name());
        for c in [Vec3::zeros(), Vec3::new(5.0, -3.0, 2.0)] {
            let (force, moment) = resultant(&snap, &f, &t, &c);
            let arm = 1.0 + c.norm();
            assert!(
                force.norm() < 1e-12 * scale,
                "{}: Σ F = {force:?}",
                e.name()
            );
            assert!(
                moment.norm() < 1e-12 * scale * arm,
                "{}: Σ M = {moment:?} about {c:?}",
                e.name()
            );
        }
    }
}

/// The damping part is `−c_ratio K δ'` with `δ' = (d', ω)`: a pair at its undeformed pose
/// with relative velocities only. Tolerance 1e-12: linear algebra on exact inputs.
#[test]
fn beam_damping_is_c_ratio_times_stiffness() {
    let (model, i, j) = cantilever();
    let c_ratio = 3e-4;
    let beam = Beam::new("beam", i, j, L, section().with_c_ratio(c_ratio)).unwrap();
    let mut tip = State::at_rest(Vec3::new(L, 0.0, 0.0), Mat3::identity());
    tip.v = Vec3::new(0.01, -0.02, 0.03);
    tip.w = Vec3::new(0.5, -0.4, 0.3);
    let snap = snapshot(&[tip]);
    let kin = snap.kinematics(&model);
    let rate = beam.deformation_rate(&kin);
    assert_eq!(rate, [0.01, -0.02, 0.03, 0.5, -0.4, 0.3]);
    let d = beam.damping_matrix();
    let w = beam.load_on_i(&kin);
    let got = [
        w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
    ];
    for r in 0..6 {
        let expected: f64 = -(0..6).map(|c| d[r][c] * rate[c]).sum::<f64>();
        let scale: f64 = (0..6).map(|c| (d[r][c] * rate[c]).abs()).sum::<f64>();
        assert!(
            (got[r] - expected).abs() <= 1e-12 * scale,
            "row {r}: {} vs {expected}",
            got[r]
        );
    }
}

/// A 1 kg tip body on a cantilever clamped to ground, released from rest undeformed under a
/// constant tip force and moment (all six components), with structural damping chosen for a
/// damping ratio of 0.5 in the first bending mode (428 rad/s): it settles to the static
/// closed-form deflection and slopes.
///
/// The slowest transient decays at ζω ≈ 214 1/s (the overdamped higher modes at 1/c_ratio ≈
/// 428 1/s), so after 0.15 s it is e^-32 of the initial 1e-3 m; what remains is the
/// integrator's steady-state error. Tolerance 1e-6 relative per component (the brief's).
#[test]
fn damped_cantilever_settles_to_the_static_deflection() {
    let s = BeamSection::circular(E, G, 0.02);
    let mut mb = ModelBuilder::new();
    let tip = mb.add_body(
        Body::new("tip", 1.0, cuboid_inertia(1.0, 0.05, 0.05, 0.05)).at(Vec3::new(L, 0.0, 0.0)),
    );
    let j = mb.add_marker("ground.root", BodyRef::Ground, Frame::identity());
    let i = mb.add_marker("tip.i", BodyRef::Body(tip), Frame::identity());
    let omega1 = (3.0 * E * s.iyy / L.powi(3) / 1.0).sqrt();
    let beam = Beam::new("beam", i, j, L, s.with_damping_ratio(0.5, omega1)).unwrap();
    mb.add_force(beam.clone());
    let (p, m) = (Vec3::new(2.0e3, 100.0, -80.0), Vec3::new(5.0, 3.0, -4.0));
    mb.add_force(Applied::force("load", i, Direction::Global, move |_, _| p));
    mb.add_force(Applied::torque(
        "moment",
        i,
        Direction::Global,
        move |_, _| m,
    ));
    let model = mb.build().unwrap();
    let opts = SimulationOptions {
        rtol: 1e-9,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    sim.advance_to(0.15).unwrap();
    let snap = Snapshot::of(&sim);
    let delta = beam.deformation(&snap.kinematics(&model));
    let (d, theta) = cantilever_tip(&s, p, m);
    let expected = [d.x, d.y, d.z, theta.x, theta.y, theta.z];
    let mut worst: f64 = 0.0;
    for c in 0..6 {
        let err = (delta[c] / expected[c] - 1.0).abs();
        worst = worst.max(err);
        assert!(
            err < 1e-6,
            "δ[{c}] = {:e}, static {:e} (rel. error {err:e})",
            delta[c],
            expected[c]
        );
    }
    println!(
        "settled to the static deflection: worst rel. error {worst:.1e}; {:?}",
        sim.statistics()
    );
}

/// Two free bodies joined by a beam, spinning together at 40 rad/s about global z (about
/// 1.3 turns) while vibrating in the plane (bending in xy, both markers moving):
/// `T + δᵀKδ/2` is conserved. The relative rotation is about the fixed z axis, for which the
/// beam is exactly conservative (module docs), so a missing or wrong moment transfer to J, or
/// a deformation that is not rigid-motion free, shows as drift; what remains is the
/// integrator's (measured 1.2e-7, 1.8e-8, 2.9e-9 of the total energy at rtol 1e-10, 1e-11,
/// 1e-12). The spin holds 1e4 times the elastic energy, so the error is measured against
/// the largest elastic energy: tolerance 1e-3 of it at rtol 1e-12 (measured ~3e-5).
#[test]
fn spinning_free_free_beam_conserves_energy() {
    let s = BeamSection::circular(E, G, 0.02);
    let mut mb = ModelBuilder::new();
    let spin = Vec3::new(0.0, 0.0, 40.0);
    // The tip starts bent (1e-4 m off the axis, turned 3e-4 rad) and stretched by the
    // centrifugal tension of its spin (m ω² r / (EA/L) ≈ 7e-7 m), so the stiff axial mode
    // (2.3e4 rad/s, which BDF would slowly damp) is barely excited.
    let stretch = 1.0 * 40.0f64.powi(2) * 0.15 / (E * s.area / 0.2);
    let (r0, r1) = (
        Vec3::new(-0.15, 0.0, 0.0),
        Vec3::new(0.15 + stretch, 1e-4, 0.0),
    );
    let inertia = cuboid_inertia(1.0, 0.05, 0.05, 0.05);
    let root = mb.add_body(
        Body::new("root", 1.5, inertia * 1.5)
            .at(r0)
            .with_velocity(spin.cross(&r0) + Vec3::new(0.0, -0.05, 0.0))
            .with_angular_velocity(spin),
    );
    let tip = mb.add_body(
        Body::new("tip", 1.0, inertia)
            .at(r1)
            .oriented(Rot3::from_axis_angle(&Vec3::z_axis(), 3e-4))
            .with_velocity(spin.cross(&r1) + Vec3::new(0.01, 0.08, 0.0))
            .with_angular_velocity(spin + Vec3::new(0.0, 0.0, 0.5)),
    );
    // J 0.05 m ahead of the root's centre, I 0.05 m behind the tip's: L = 0.2 m.
    let j = mb.add_marker(
        "root.j",
        BodyRef::Body(root),
        Frame::at(Vec3::new(0.05, 0.0, 0.0)),
    );
    let i = mb.add_marker(
        "tip.i",
        BodyRef::Body(tip),
        Frame::at(Vec3::new(-0.05, 0.0, 0.0)),
    );
    let beam = Beam::new("beam", i, j, 0.2, s).unwrap();
    mb.add_force(beam.clone());
    let model = mb.build().unwrap();
    let opts = SimulationOptions {
        rtol: 1e-12,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    let energy = |sim: &Simulation| {
        sim.kinetic_energy() + beam.elastic_energy(&Snapshot::of(sim).kinematics(&model))
    };
    let e0 = energy(&sim);
    let u0 = beam.elastic_energy(&Snapshot::of(&sim).kinematics(&model));
    let mut drift: f64 = 0.0;
    let mut u_max: f64 = 0.0;
    for k in 1..=200 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        let u = beam.elastic_energy(&Snapshot::of(&sim).kinematics(&model));
        u_max = u_max.max(u);
        drift = drift.max((energy(&sim) / e0 - 1.0).abs());
    }
    let w = sim.body(root).angular_velocity;
    println!(
        "spinning beam pair: energy drift {drift:.1e} of {e0:.4} J (elastic up to {u_max:.3e} J, from {u0:.3e}); ω_root {w:?}; {} re-basings",
        sim.rebasings()
    );
    let err = drift * e0 / u_max;
    println!("energy error {err:.1e} of the largest elastic energy");
    assert!(err < 1e-3, "energy drift {drift} of {e0} J");
}
