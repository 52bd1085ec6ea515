//! The seed-000 inline six on its mounts: the description, the mass properties of the
//! assembled engine against Table 1, the firing order, the reading of Table 1, the static
//! preload of the mounts and the calibration of the cylinders.

use engine_models::mounted::{
    Drive, MassProperties, MountedEngineSpec, Params, Variant, preloaded, static_deflection,
};
use mbd_core::math::{Mat3, Vec3};
use mbd_core::{BodyId, ModelBuilder};
use std::f64::consts::PI;

fn assembled(spec: &MountedEngineSpec, params: Params, variant: Variant) -> MassProperties {
    let mut mb = ModelBuilder::new();
    spec.build(&mut mb, params, variant, true, &Drive::Quiescent)
        .unwrap();
    let bodies: Vec<_> = (0..mb.n_bodies())
        .map(|i| mb.body(BodyId(i)).clone())
        .collect();
    MassProperties::of_bodies(&bodies)
}

/// The block gets what Table 1 leaves after the moving parts, so the assembled perfect
/// engine (block, crankshaft with flywheel and damper, six conrods and pistons at piston 1's
/// TDC) has Table 1's mass, centre and inertia about the centre, both sets. Tolerance 1e-9
/// relative to the largest entry (the subtraction and re-addition of the parallel-axis
/// terms, kg m² of order 1e3, loses a few ulp: measured about 1e-13).
#[test]
fn the_assembled_engine_has_table_1_mass_properties() {
    let spec = MountedEngineSpec::seed();
    for params in [Params::Original, Params::Optimized] {
        let set = spec.params(params);
        let m = assembled(&spec, params, Variant::Perfect);
        let di = (m.inertia - set.inertia.tensor()).abs().max() / set.inertia.tensor().abs().max();
        let dc = (m.centre - set.inertia.centre()).norm();
        println!(
            "{params:?}: mass {:.6} kg (13 000 N: {:.6}), centre {:?}, inertia error {di:.2e}",
            m.mass,
            spec.mass(),
            m.centre
        );
        assert!((m.mass / spec.mass() - 1.0).abs() < 1e-9);
        assert!((spec.mass() - 13_000.0 / 9.80665).abs() < 1e-9);
        assert!(dc < 1e-9, "centre off by {dc} m");
        assert!(di < 1e-9, "inertia off by {di} (relative)");
        let b = spec.block_properties(params).unwrap();
        println!(
            "  block: {:.2} kg at {:?}, principal inertia {:?}",
            b.mass,
            b.centre,
            b.inertia.symmetric_eigen().eigenvalues
        );
    }
}

/// Table 1 read as about the reference point instead of the centre of mass: the original
/// set's inertia at the centre of mass would be `I_ref − M S(a)`, with `S(a) = |a|² 1 − a aᵀ`;
/// its yy entry is 484 − 1325.6 (0.422² + 0.275²) = −352 kg m² < 0, not a mass distribution,
/// which is why the description reads Table 1 about the centre of mass. With the products
/// read with the other sign (`+∫xy dm`), the optimized set stays positive definite but its
/// principal axes turn: the test shows by how much the lowest principal moment changes.
#[test]
fn table_1_about_the_reference_point_is_not_a_mass_distribution() {
    let spec = MountedEngineSpec::seed();
    let set = spec.params(Params::Original);
    let a = set.inertia.centre();
    let s = Mat3::identity() * a.norm_squared() - a * a.transpose();
    let at_com = set.inertia.tensor() - s * spec.mass();
    let eig = at_com.symmetric_eigen().eigenvalues;
    println!("original set read about the reference point, at the centre: eigenvalues {eig:?}");
    assert!(eig.min() < 0.0, "{eig:?}");
    let opt = spec.params(Params::Optimized).inertia.tensor();
    let mut flipped = opt;
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        flipped[(i, j)] = -opt[(i, j)];
        flipped[(j, i)] = -opt[(j, i)];
    }
    let (e1, e2) = (
        opt.symmetric_eigen().eigenvalues,
        flipped.symmetric_eigen().eigenvalues,
    );
    println!("optimized principal moments {e1:?}, products flipped {e2:?}");
    assert!(e2.min() > 0.0);
    // Flipping all three products keeps the determinant's sign pattern only if the product
    // Ixy Ixz Iyz term changes: the principal moments differ.
    assert!((e1.min() - e2.min()).abs() > 1.0, "{e1:?} vs {e2:?}");
}

/// Each cylinder's piston is at TDC at its firing angle (1-5-3-6-2-4 every 120°).
#[test]
fn each_cylinder_fires_at_its_top_dead_centre() {
    let spec = MountedEngineSpec::seed();
    let ct = spec.crank_train(engine_models::block::Block::Ground, 0.0);
    let top = ct.crank_radius + ct.conrod_length;
    for (k, f) in spec.firing_angles().iter().enumerate() {
        assert!(
            (ct.piston_height(k, *f) - top).abs() < 1e-12,
            "cylinder {}",
            k + 1
        );
    }
    // Cylinder 5 fires 120° after cylinder 1, cylinder 6 at 360°.
    assert!((spec.firing_angles()[4] - 2.0 * PI / 3.0).abs() < 1e-12);
    assert!(
        (spec.firing_angles()[5] - PI).abs() < 1e-12
            || (spec.firing_angles()[5] - 2.0 * PI).abs() < 1e-12
    );
}

/// The preload: the mounts' forces on the block at the static deflection balance the static
/// load (the couple of the set torque): `Σ f0 = −f`, `Σ r × f0 = −t` to round-off (1e-9 of
/// the torque); and the deflection is a roll of a few mrad.
#[test]
fn the_mount_preload_balances_the_static_load() {
    let spec = MountedEngineSpec::seed();
    for params in [Params::Original, Params::Optimized] {
        let mounts = &spec.params(params).mounts;
        let t = Vec3::new(-2061.0, 0.0, 0.0);
        let (u, th) = static_deflection(mounts, Vec3::zeros(), t).unwrap();
        let pre = preloaded(mounts, Vec3::zeros(), t).unwrap();
        let (mut f, mut m) = (Vec3::zeros(), Vec3::zeros());
        for p in &pre {
            let f0 = Vec3::from(p.preload);
            f += f0;
            m += Vec3::from(p.position).cross(&f0);
        }
        println!("{params:?}: u {u:?} m, θ {th:?} rad, Σf {f:?}, Σm {m:?}");
        assert!(f.norm() < 1e-9 * 2061.0);
        assert!((m + t).norm() < 1e-9 * 2061.0);
        assert!(th.x.abs() > 1e-4 && th.x.abs() < 2e-2, "roll {}", th.x);
    }
}

/// The calibration: the fuel solved so the cycle-mean indicated torque of the six cylinders
/// equals the operating point's torque (to the 1e-9 of the secant's stop), for the perfect
/// and the imperfect (pressure-spread) engine; a plausible full-load peak (10-20 MPa: the
/// design peak pressure of 1990s heavy-duty diesels is 14-18 MPa, which the peak-torque
/// point reaches or stays below) and fuel (λ > 1: below the charge's stoichiometric fuel).
#[test]
fn the_cylinders_deliver_the_operating_point_torque() {
    let spec = MountedEngineSpec::seed();
    for point in &spec.operating_points {
        for variant in [Variant::Perfect, Variant::Imperfect] {
            let c = spec.calibrate(point, variant).unwrap();
            let total: f64 = c
                .traces
                .iter()
                .map(|t| spec.cylinder_torque(t.as_ref()))
                .sum();
            println!(
                "{} rpm {variant:?}: fuel {:.2} mg/cycle, peak {:.2} MPa at {:.1}°, torque {total:.6} N m",
                point.rpm,
                c.fuel_mass * 1e6,
                c.peak_pressure * 1e-6,
                c.peak_angle_deg
            );
            assert!((total / point.torque - 1.0).abs() < 1e-8, "{total}");
            assert!(
                (10e6..20e6).contains(&c.peak_pressure),
                "{}",
                c.peak_pressure
            );
            let m = spec.combustion_model(point, c.fuel_mass).unwrap();
            let stoich = m.trapped_mass() / 14.5;
            assert!(c.fuel_mass < stoich, "{} vs {stoich}", c.fuel_mass);
        }
    }
}

/// A bad value is located in the file.
#[test]
fn a_bad_mount_is_located_in_the_file() {
    let src = engine_models::mounted::SIX_CYLINDER_RON;
    let good = "stiffness: (3.22e6, 3.22e6, 12.1e6)";
    assert!(src.contains(good));
    let bad = src.replace(good, "stiffness: (3.22e6, -3.22e6, 12.1e6)");
    let err = MountedEngineSpec::from_ron(&bad, "six.ron").unwrap_err();
    let line = bad.lines().position(|l| l.contains("-3.22e6")).unwrap() + 1;
    println!("{err}");
    assert!(
        err.message().contains("stiffness along y"),
        "{}",
        err.message()
    );
    assert!(
        err.line().is_some_and(|l| l.abs_diff(line) <= 1),
        "{err:?} vs line {line}"
    );
}

/// A modal test that does not fit the description is refused where it is wrong, at the
/// line of the element at fault: a box for a mount the sets do not have, two boxes for one
/// mount, a mirrored pair whose boxes are not mirror images (reported at `mirrored`), a box
/// upside down, damping values missing; without a modal test the description still reads
/// (the runs then use the chosen positions).
#[test]
fn a_bad_modal_test_is_located_in_the_file() {
    let src = engine_models::mounted::SIX_CYLINDER_RON;
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    // (good text, bad text, message, the text on the line the error must point at)
    for (good, bad, message, at) in [
        (
            "(name: \"mount_front\", lower:",
            "(name: \"mount_frnt\", lower:",
            "a box for mount mount_frnt, which parameter set original does not have",
            "(name: \"mount_frnt\", lower:",
        ),
        (
            "(name: \"mount_rr\", lower: (0.9, 0.2",
            "(name: \"mount_rl\", lower: (0.9, 0.2",
            "a second box for mount mount_rl",
            "(name: \"mount_rl\", lower: (0.9, 0.2",
        ),
        (
            "lower: (0.9, -0.6, -0.35), upper: (1.3, -0.2, 0.45)",
            "lower: (0.9, -0.6, -0.35), upper: (1.2, -0.2, 0.45)",
            "their boxes must be mirror images in y, the first at −y",
            "mirrored: true",
        ),
        (
            "lower: (0.9, 0.2, -0.35), upper: (1.3, 0.6, 0.45)",
            "lower: (1.3, 0.2, -0.35), upper: (0.9, 0.6, 0.45)",
            "mount mount_rr: every lower bound must be below its upper bound",
            "lower: (1.3, 0.2, -0.35)",
        ),
        (
            "damping_hz: [0.37644, 0.53009, 0.67417, 0.59505, 0.72919, 0.91734]",
            "damping_hz: [0.37644, 0.53009]",
            "6 positive damping values",
            "damping_hz: [0.37644, 0.53009]",
        ),
    ] {
        assert!(src.contains(good), "{good}");
        let text = src.replace(good, bad);
        let err = MountedEngineSpec::from_ron(&text, "six.ron").unwrap_err();
        println!("{err}");
        assert!(err.message().contains(message), "{}", err.message());
        let line = line_of(&text, at);
        assert_eq!(err.line(), Some(line), "{err:?}");
    }
    let start = src.find("    modal_test: (").unwrap();
    let end = start + src[start..].find("\n    ),\n").unwrap() + "\n    ),\n".len();
    let without = format!("{}{}", &src[..start], &src[end..]);
    let spec = MountedEngineSpec::from_ron(&without, "six.ron").unwrap();
    assert!(spec.modal_test.is_none());
}

/// The two parameter sets must describe the same mounts in the same order (their runs are
/// compared channel by channel): a renamed mount in one of them is refused, at that set.
#[test]
fn the_parameter_sets_have_the_same_mounts() {
    let src = engine_models::mounted::SIX_CYLINDER_RON;
    let mount = "(name: \"mount_front\", position:";
    let second = src.rfind(mount).unwrap();
    assert!(
        src.find(mount).unwrap() < second,
        "a front mount in each set"
    );
    let text = format!(
        "{}(name: \"front\", position:{}",
        &src[..second],
        &src[second + mount.len()..]
    );
    let err = MountedEngineSpec::from_ron(&text, "six.ron").unwrap_err();
    println!("{err}");
    assert!(
        err.message()
            .contains("the two parameter sets must have the same mounts in the same order"),
        "{}",
        err.message()
    );
    // Located at the optimized set's list of mounts.
    let set = text.find("    optimized: (").unwrap();
    let list = set + text[set..].find("mounts: [").unwrap();
    assert_eq!(err.line(), Some(text[..list].lines().count()), "{err:?}");
}
