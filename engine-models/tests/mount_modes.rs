//! Quiescent modes of an engine on its mounts (seed 000, Hoffman and Dowling 2001, Part II,
//! Tables 1-4) and the identification of the mount positions from the measured frequencies.

use engine_models::block::MountSpec;
use engine_models::mounted::{MountedEngineSpec, Params};
use engine_models::mounts::identify::identify_mount_positions;
use engine_models::mounts::modal::{MountedMode, RigidEngine, quiescent_modes, rigid_engine_model};
use mbd_core::linear::rms_fractional_error;
use mbd_core::math::{Mat3, Vec3};
use std::f64::consts::PI;

/// Seed 000, Table 3, "experimental", Hz (the bundled description's modal test must hold
/// exactly these: `the_bundled_modal_test_is_tables_3_and_4`).
const MEASURED_FREQUENCIES_HZ: [f64; 6] = [5.68, 9.76, 12.84, 13.53, 20.98, 26.25];
/// Table 3, the seed's own optimized model, Hz.
const SEED_MODEL_FREQUENCIES_HZ: [f64; 6] = [5.85, 9.48, 12.47, 13.38, 21.59, 26.01];
/// Table 4, "experimental" damping, Hz (read as `ζ f`).
const MEASURED_DAMPING_HZ: [f64; 6] = [0.37644, 0.53009, 0.67417, 0.59505, 0.72919, 0.91734];
/// Table 4, the seed's model, Hz.
const SEED_MODEL_DAMPING_HZ: [f64; 6] = [0.3106, 0.4729, 0.7921, 0.4910, 0.6258, 0.7569];

/// The bundled description's modal test is the seed's Tables 3 and 4, with the bounds of
/// a real installation (rear mounts x 0.9-1.3 m, |y| 0.2-0.6 m, mirrored; the front one x
/// −0.5 to −0.05 m within 0.1 m of the centreline; z −0.35 to 0.45 m).
#[test]
fn the_bundled_modal_test_is_tables_3_and_4() {
    let spec = MountedEngineSpec::seed();
    let t = spec
        .modal_test
        .as_ref()
        .expect("the seed has its modal test");
    assert_eq!(t.frequencies_hz, MEASURED_FREQUENCIES_HZ);
    assert_eq!(t.damping_hz, MEASURED_DAMPING_HZ);
    let model = t.model.as_ref().expect("the seed's model columns");
    assert_eq!(model.frequencies_hz, SEED_MODEL_FREQUENCIES_HZ);
    assert_eq!(model.damping_hz, SEED_MODEL_DAMPING_HZ);
    assert!(t.mirrored);
    let b = t.bounds_for(spec.params(Params::Optimized)).unwrap();
    let z = (-0.35, 0.45);
    let expected = [
        (Vec3::new(0.9, -0.6, z.0), Vec3::new(1.3, -0.2, z.1)),
        (Vec3::new(0.9, 0.2, z.0), Vec3::new(1.3, 0.6, z.1)),
        (Vec3::new(-0.5, -0.1, z.0), Vec3::new(-0.05, 0.1, z.1)),
    ];
    assert_eq!(b.boxes, expected);
}

/// A body at its centre of mass on four identical isotropic mounts at (±a, ±b, 0), no
/// gravity, principal axes along x, y, z: six uncoupled modes in closed form,
/// `f = sqrt(k_eff / m_eff) / 2π` with `4k` in translation, `4k b²` about x, `4k a²` about y,
/// `4k (a² + b²)` about z. Tolerance 1e-9 relative: the eigenproblem is solved to round-off
/// (~1e-14), the margin covers the conditioning of the 6x6 problem.
#[test]
fn a_body_on_four_symmetric_mounts_has_its_closed_form_modes() {
    let (m, k, a, b) = (800.0, 1.5e6, 0.7, 0.3);
    let inertia = Mat3::from_diagonal(&Vec3::new(90.0, 260.0, 300.0));
    let engine = RigidEngine {
        mass: m,
        centre_of_mass: Vec3::zeros(),
        inertia,
    };
    let mounts: Vec<MountSpec> = [(a, b), (a, -b), (-a, b), (-a, -b)]
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| MountSpec {
            name: format!("m{i}"),
            position: [x, y, 0.0],
            stiffness: [k; 3],
            damping: [0.0; 3],
            preload: [0.0; 3],
        })
        .collect();
    let (model, body) = rigid_engine_model(&engine, &mounts, false).unwrap();
    let modes = quiescent_modes(&model, body, &mounts).unwrap();
    let f = |stiff: f64, inertia: f64| (stiff / inertia).sqrt() / (2.0 * PI);
    let mut expected = vec![
        f(4.0 * k, m),
        f(4.0 * k, m),
        f(4.0 * k, m),
        f(4.0 * k * b * b, 90.0),
        f(4.0 * k * a * a, 260.0),
        f(4.0 * k * (a * a + b * b), 300.0),
    ];
    expected.sort_by(f64::total_cmp);
    assert_eq!(modes.len(), 6);
    for (mode, e) in modes.iter().zip(&expected) {
        assert!(
            (mode.frequency_hz / e - 1.0).abs() < 1e-9,
            "{} vs {e}",
            mode.frequency_hz
        );
        assert_eq!(mode.damping_ratio, 0.0);
    }
    // Roll about x (the lowest, 4 k b² / 90): the mounts at +y push down on the structure
    // as those at -y pull, equal in size, and nothing along x or y.
    let roll = &modes[0];
    assert!((roll.frequency_hz / f(4.0 * k * b * b, 90.0) - 1.0).abs() < 1e-9);
    for (s, mt) in roll.force_signature.iter().zip(&mounts) {
        assert!(s[0].abs() < 1e-9 && s[1].abs() < 1e-9, "{s:?}");
        assert!((s[2].abs() - 1.0).abs() < 1e-9, "{s:?}");
        assert_eq!(
            s[2].signum(),
            roll.force_signature[0][2].signum()
                * mt.position[1].signum()
                * mounts[0].position[1].signum()
        );
    }
}

/// The bundled engine's Table 1 and Table 2 set (with its chosen mount positions).
fn seed(params: Params) -> (RigidEngine, Vec<MountSpec>) {
    let spec = MountedEngineSpec::seed();
    let set = spec.params(params);
    (RigidEngine::of(&spec, params), set.mounts.clone())
}

fn modes_of(
    engine: &RigidEngine,
) -> impl Fn(&[MountSpec]) -> Result<Vec<MountedMode>, String> + '_ {
    move |mounts: &[MountSpec]| {
        let (model, body) = rigid_engine_model(engine, mounts, true)?;
        quiescent_modes(&model, body, mounts).map_err(|e| e.to_string())
    }
}

/// The seed's engine (Tables 1-2 optimized) at the chosen starting positions has six modes
/// in the measured band, and the identification of the mount positions (rear pair mirrored)
/// brings Table 3's RMS fractional error (eq 1) below the 0.021 that the paper reached by
/// fitting inertia, centre of mass and mount stiffness as well: the positions alone, within
/// installation bounds, can carry the fit. The threshold is the paper's figure (this fit,
/// under gravity, gives 0.019); the damping it gives is a prediction, reported, not fitted (Table 4 read as
/// ζ f), and only required to stay within the 0.5 that separates "the right modes" from
/// "a mode mislaid".
#[test]
fn the_identified_mount_positions_reproduce_table_3() {
    let (engine, mounts) = seed(Params::Optimized);
    let start = modes_of(&engine)(&mounts).unwrap();
    assert!(start.len() >= 6);
    assert!(
        start[0].frequency_hz > 4.0 && start[5].frequency_hz < 30.0,
        "{start:?}"
    );
    let spec = MountedEngineSpec::seed();
    let bounds = spec
        .modal_test
        .as_ref()
        .unwrap()
        .bounds_for(spec.params(Params::Optimized))
        .unwrap();
    let fit = identify_mount_positions(
        modes_of(&engine),
        &mounts,
        &bounds,
        true,
        &MEASURED_FREQUENCIES_HZ,
        &[1.0; 6],
    )
    .unwrap();
    assert!(fit.fit.rms_fractional_error < 0.021, "{:?}", fit.fit);
    assert!(fit.fit.rms_fractional_error < fit.fit.initial_rms_fractional_error / 3.0);
    for (p, (lo, hi)) in fit.positions.iter().zip(&bounds.boxes) {
        for a in 0..3 {
            assert!(p[a] >= lo[a] - 1e-12 && p[a] <= hi[a] + 1e-12, "{p:?}");
        }
    }
    // Mirrored: the rear pair's x and z equal, y opposite.
    assert_eq!(fit.positions[0][0], fit.positions[1][0]);
    assert_eq!(fit.positions[0][1], -fit.positions[1][1]);
    assert_eq!(fit.positions[0][2], fit.positions[1][2]);
    let damping: Vec<f64> = fit.modes.iter().take(6).map(|m| m.damping_hz).collect();
    let e = rms_fractional_error(&MEASURED_DAMPING_HZ, &damping);
    assert!(e < 0.5, "damping RMS {e}: {damping:?}");
    // Every mode's signature has its largest component +1.
    for m in &fit.modes {
        let big = m
            .force_signature
            .iter()
            .flatten()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        assert!((big - 1.0).abs() < 1e-12 && m.force_signature.iter().flatten().any(|&v| v == 1.0));
    }
}

/// The other reading of Table 1's products (issue 18): with the opposite sign (`+∫xy dm`),
/// the optimized set moves the quiescent frequencies by more than 1 % on some mode (so the
/// reading matters at the level of the paper's 2 % fit). The reading about the reference
/// point is `six_cylinder.rs`'s `table_1_about_the_reference_point_is_not_a_mass_distribution`.
#[test]
fn the_products_sign_moves_the_modes() {
    let (engine, mounts) = seed(Params::Optimized);
    let mut flipped = engine.clone();
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        flipped.inertia[(i, j)] = -engine.inertia[(i, j)];
        flipped.inertia[(j, i)] = -engine.inertia[(j, i)];
    }
    let f0 = modes_of(&engine)(&mounts).unwrap();
    let f1 = modes_of(&flipped)(&mounts).unwrap();
    let change = f0
        .iter()
        .zip(&f1)
        .map(|(a, b)| (b.frequency_hz / a.frequency_hz - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!("largest frequency change with the products flipped: {change:.4}");
    assert!(change > 0.01, "largest change {change}");
}

/// The quiescent full model (the crank train locked to the block,
/// `MountedEngineSpec::quiescent_model`) and the assembled engine as one rigid body have the
/// same six modes: the block is built as Table 1 less the moving parts, so the locked
/// assembly is Table 1 again, on the same preloaded mounts in the same configuration.
/// Tolerance 1e-6 relative on frequency and 1e-6 absolute on damping ratio: the two differ by
/// the round-off of the block's parallel-axis subtraction and of the many-body null-space
/// projection (about 1e-10); the margin covers the static-equilibrium search's tolerance.
#[test]
fn the_locked_crank_train_is_the_rigid_engine() {
    for params in [Params::Optimized, Params::Original] {
        let spec = MountedEngineSpec::seed();
        let (model, names) = spec.quiescent_model(params).unwrap();
        let block = model.body_id("block").expect("a body named block");
        let (engine, mounts) = seed(params);
        let own: Vec<String> = mounts.iter().map(|m| m.name.clone()).collect();
        assert_eq!(names, own);
        let full = quiescent_modes(&model, block, &mounts).unwrap();
        // Under gravity if the full model is (the geometric stiffness of the preloaded mounts
        // moves mode 1 by 0.3 %).
        let gravity = model.gravity().norm() > 0.0;
        let (rigid_model, body) = rigid_engine_model(&engine, &mounts, gravity).unwrap();
        let rigid = quiescent_modes(&rigid_model, body, &mounts).unwrap();
        assert_eq!(full.len(), 6, "{full:?}");
        for (a, b) in full.iter().zip(&rigid) {
            let df = (a.frequency_hz / b.frequency_hz - 1.0).abs();
            assert!(df < 1e-6, "{params:?}: {a:?} vs {b:?}");
            let dz = (a.damping_ratio - b.damping_ratio).abs();
            assert!(dz < 1e-6, "{params:?}: {a:?} vs {b:?}");
        }
    }
}

/// The summary's modal comparison (without gravity, as the running model) is the same fit,
/// reported: six modes with a
/// nine-component signature each, eq 1 recomputed from the reported modes, the identified
/// positions the ones the modes were computed at.
#[test]
fn the_modal_report_states_the_fit() {
    use engine_models::mounts::report::modal_report;
    let spec = MountedEngineSpec::seed();
    let (report, identified) = modal_report(&spec, Params::Optimized, false).unwrap();
    assert_eq!(report.modes.len(), 6);
    for m in &report.modes {
        assert_eq!(m.force_signature.len(), 3);
    }
    let f: Vec<f64> = report.modes.iter().map(|m| m.frequency_hz).collect();
    let fit_error = report.modal_frequency_rms_error.unwrap();
    assert_eq!(
        fit_error,
        rms_fractional_error(&MEASURED_FREQUENCIES_HZ, &f)
    );
    assert!(fit_error < 0.021, "{report:?}");
    assert!(report.chosen_positions_frequency_rms_error.unwrap() > fit_error);
    let positions = report.identified_mount_positions_m.as_ref().unwrap();
    for m in &identified {
        assert_eq!(positions[&m.name], m.position);
    }
    let d: Vec<f64> = report.modes.iter().map(|m| m.damping_hz).collect();
    assert_eq!(
        report.modal_damping_rms_error.unwrap(),
        rms_fractional_error(&MEASURED_DAMPING_HZ, &d)
    );
    // The seed's own model against its measurements: eq 1 gives the 0.021 and 0.16 it
    // prints under Tables 3 and 4 (to their rounding), a check of eq 1 and of the tables.
    let seed_f = rms_fractional_error(&MEASURED_FREQUENCIES_HZ, &SEED_MODEL_FREQUENCIES_HZ);
    let seed_d = rms_fractional_error(&MEASURED_DAMPING_HZ, &SEED_MODEL_DAMPING_HZ);
    assert!((seed_f - 0.021).abs() < 5e-4, "{seed_f}");
    assert!((seed_d - 0.16).abs() < 5e-3, "{seed_d}");
    assert_eq!(
        report.published_model_hz.as_ref().unwrap().frequencies_hz,
        SEED_MODEL_FREQUENCIES_HZ
    );
}

/// The closed form the identification evaluates gives the framework's quiescent modes
/// (one rigid body on the mounts, no gravity): both parameter sets, at the chosen positions
/// and at three others inside the bounds, frequencies and damping ratios to 1e-9.
#[test]
fn the_closed_form_rigid_engine_is_the_framework_s() {
    use engine_models::mounts::modal::rigid_engine_frequencies;
    for params in [Params::Optimized, Params::Original] {
        let (engine, mounts) = seed(params);
        let moved = |dx: f64, dy: f64, dz: f64| -> Vec<MountSpec> {
            mounts
                .iter()
                .map(|m| MountSpec {
                    position: [m.position[0] + dx, m.position[1] + dy, m.position[2] + dz],
                    ..m.clone()
                })
                .collect()
        };
        for set in [
            moved(0.0, 0.0, 0.0),
            moved(-0.1, 0.05, -0.2),
            moved(0.08, -0.03, 0.3),
            moved(0.0, 0.0, -0.25),
        ] {
            let (model, body) = rigid_engine_model(&engine, &set, false).unwrap();
            let framework = quiescent_modes(&model, body, &set).unwrap();
            let closed = rigid_engine_frequencies(&engine, &set).unwrap();
            assert_eq!(closed.len(), framework.len());
            for (c, f) in closed.iter().zip(&framework) {
                assert!(
                    (c.0 / f.frequency_hz - 1.0).abs() < 1e-9,
                    "{params:?}: {} Hz against {} Hz",
                    c.0,
                    f.frequency_hz
                );
                assert!(
                    (c.1 - f.damping_ratio).abs() < 1e-9,
                    "{params:?}: ζ {} against {}",
                    c.1,
                    f.damping_ratio
                );
            }
        }
    }
}

/// With Table 1's moments fitted too (factors within 0.8-1.2), the optimized set meets the
/// measured frequencies far closer than with the positions alone (measured eq 1 RMS 0.0021
/// against 0.019), and the report is the fit: its factors within their bounds, its inertia
/// Table 1's times them, its modes those of the rigid engine with that inertia at the
/// identified positions (the closed form, to 1e-9). Without the inertia fit the factors are 1
/// and the inertia the description's. (All three factors end on a bound and the damping
/// prediction worsens, 0.38 to 0.56: docs/engine-mounts.md.)
#[test]
fn the_inertia_fit_is_reported_as_fitted() {
    use engine_models::mounts::identify::InertiaBounds;
    use engine_models::mounts::modal::{RigidEngine, rigid_engine_frequencies};
    use engine_models::mounts::report::{modal_report, modal_report_with};
    let spec = MountedEngineSpec::seed();
    let set = spec.params(Params::Optimized);
    let (plain, _) = modal_report(&spec, Params::Optimized, false).unwrap();
    assert!(!plain.inertia_fitted);
    assert_eq!(plain.inertia_scale, [1.0; 3]);
    assert_eq!(plain.inertia_kg_m2, set.inertia.inertia);
    let bounds = InertiaBounds::table_1_spread();
    let (fit, identified) =
        modal_report_with(&spec, Params::Optimized, false, Some(bounds)).unwrap();
    println!(
        "inertia factors {:?} (on bound {:?}), eq 1 {:.4} (positions alone {:.4}), damping {:.3}",
        fit.inertia_scale,
        fit.inertia_on_bound,
        fit.modal_frequency_rms_error.unwrap(),
        plain.modal_frequency_rms_error.unwrap(),
        fit.modal_damping_rms_error.unwrap()
    );
    assert!(fit.inertia_fitted);
    assert!(
        fit.modal_frequency_rms_error.unwrap() < 0.5 * plain.modal_frequency_rms_error.unwrap()
    );
    for (k, s) in fit.inertia_scale.iter().enumerate() {
        assert!((bounds.lower..=bounds.upper).contains(s), "{s}");
        assert_eq!(fit.inertia_kg_m2[k], set.inertia.inertia[k] * s);
    }
    assert_eq!(fit.inertia_kg_m2[3..], set.inertia.inertia[3..]);
    let mut inertia = set.inertia;
    inertia.inertia = fit.inertia_kg_m2;
    let engine = RigidEngine {
        inertia: inertia.tensor(),
        ..RigidEngine::of(&spec, Params::Optimized)
    };
    let f = rigid_engine_frequencies(&engine, &identified).unwrap();
    for (m, (f, _)) in fit.modes.iter().zip(&f) {
        assert!(
            (m.frequency_hz - f).abs() < 1e-9 * f,
            "{} vs {f}",
            m.frequency_hz
        );
    }
}

/// A user's description with its own modal test (`MountedEngineSpec::modal_test`): the
/// example four on four mounts, its front pair mirrored, four measured frequencies only.
/// The "measurement" is the four's own four lowest frequencies with the mounts moved to
/// known positions inside the boxes (the rear pair 6 cm lower, the front pair 4 cm higher
/// and 3 cm further out), so a fit exists: the identification from the chosen positions meets
/// them to 1e-4 (eq 1; measured below 1e-6), keeps the front pair mirrored and every mount in
/// its box, and reports four measured figures and six modes.
#[test]
fn a_user_modal_test_with_four_frequencies_on_four_mounts_is_fitted() {
    use engine_models::mounts::modal::rigid_engine_frequencies;
    use engine_models::mounts::report::modal_report;
    let src = include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/user-models/inline_four_on_mounts.ron"
    ));
    let four = MountedEngineSpec::from_ron(src, "four.ron").unwrap();
    let engine = RigidEngine::of(&four, Params::Optimized);
    let mut moved = four.params(Params::Optimized).mounts.clone();
    for m in &mut moved {
        if m.position[0] > 0.2 {
            m.position[2] -= 0.06;
        } else {
            m.position[2] += 0.04;
            m.position[1] += 0.03 * m.position[1].signum();
        }
    }
    let target: Vec<f64> = rigid_engine_frequencies(&engine, &moved)
        .unwrap()
        .iter()
        .take(4)
        .map(|f| f.0)
        .collect();
    let f = |v: &[f64]| format!("{v:?}");
    let test = format!(
        r#"    modal_test: (
        source: "the four's own modes with the mounts moved (a test)",
        frequencies_hz: {},
        damping_hz: [0.3, 0.3, 0.3, 0.3],
        mirrored: true,
        bounds: [
            (name: "mount_fl", lower: (-0.1, -0.35, -0.15), upper: (0.05, -0.15, 0.15)),
            (name: "mount_fr", lower: (-0.1, 0.15, -0.15), upper: (0.05, 0.35, 0.15)),
            (name: "mount_rl", lower: (0.35, -0.3, -0.2), upper: (0.55, -0.1, 0.1)),
            (name: "mount_rr", lower: (0.35, 0.1, -0.2), upper: (0.55, 0.3, 0.1)),
        ],
    ),
)
"#,
        f(&target)
    );
    let end = src.trim_end().strip_suffix(')').unwrap();
    let with_test = format!("{end}{test}");
    let spec = MountedEngineSpec::from_ron(&with_test, "four.ron").unwrap();
    let (report, identified) = modal_report(&spec, Params::Optimized, false).unwrap();
    let error = report.modal_frequency_rms_error.unwrap();
    println!(
        "four, 4 frequencies {target:?}: eq 1 {error:.2e} after {} evaluations (chosen \
         positions {:.3}); identified {:?}",
        report.fit_evaluations,
        report.chosen_positions_frequency_rms_error.unwrap(),
        identified.iter().map(|m| m.position).collect::<Vec<_>>()
    );
    assert!(error < 1e-4, "{error}");
    assert!(report.chosen_positions_frequency_rms_error.unwrap() > 10.0 * error);
    assert_eq!(report.measured_frequencies_hz.as_ref().unwrap().len(), 4);
    assert_eq!(report.modes.len(), 6);
    let (a, b) = (identified[0].position, identified[1].position);
    assert_eq!(
        (a[0], -a[1], a[2]),
        (b[0], b[1], b[2]),
        "the front pair mirrored"
    );
    let boxes = spec
        .modal_test
        .as_ref()
        .unwrap()
        .bounds_for(spec.params(Params::Optimized));
    for (m, (lo, hi)) in identified.iter().zip(&boxes.unwrap().boxes) {
        for k in 0..3 {
            assert!(
                lo[k] - 1e-12 <= m.position[k] && m.position[k] <= hi[k] + 1e-12,
                "{m:?}"
            );
        }
    }
}
