//! The clutch release system (seed 002, section 3.6, Fig 14; `engine_models::clutch`): the
//! lever mode from the closed-form tuning against the modal analysis of the full model, the
//! time-domain response of the lever to an axial harmonic motion of the flywheel, the
//! Belleville table against Almen–László, the one-sided contact, and refused specs.

use engine_models::clutch::{
    AlmenLaszlo, ClutchError, ClutchParts, ClutchSpec, PedalProfile, PivotStiffness, lever_mode,
};
use mbd_core::body::{Body, BodyRef};
use mbd_core::function::{ScalarFunction, Step5};
use mbd_core::linear::{modes, static_equilibrium};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::{DisplacementMotion, Joint};
use std::f64::consts::PI;
use std::time::Instant;

/// The clutch face: 50 mm behind the flywheel centre on the crank axis (global +x), lever up
/// (face x = global y, as `Frame::with_z_axis` picks it).
fn face() -> Frame {
    Frame::with_z_axis(Vec3::new(0.05, 0.0, 0.0), Vec3::x()).unwrap()
}

/// How the flywheel is held in the rig.
enum Mount {
    /// Free to spin on a revolute joint about the crank axis.
    Revolute,
    /// Axial harmonic displacement `A sin(2π f t)` along the crank axis, faded in over
    /// `ramp` s with a quintic step (no rotation).
    Axial { amplitude: f64, hz: f64, ramp: f64 },
}

/// A 10 kg flywheel (polar 0.07 kg m²) with `spec` on its face.
fn rig(spec: &ClutchSpec, mount: Mount) -> (Model, ClutchParts, BodyId) {
    let mut mb = ModelBuilder::new();
    let flywheel = mb.add_body(Body::new(
        "flywheel",
        10.0,
        Mat3::from_diagonal(&Vec3::new(0.07, 0.036, 0.036)),
    ));
    let axis = Frame::with_z_axis(Vec3::zeros(), Vec3::x()).unwrap();
    let g = mb.add_marker("ground.crank_axis", BodyRef::Ground, axis);
    let f = mb.add_marker_global("flywheel.axis", BodyRef::Body(flywheel), axis);
    match mount {
        Mount::Revolute => {
            mb.add_constraint(Joint::revolute("main_bearing", g, f));
        }
        Mount::Axial {
            amplitude,
            hz,
            ramp,
        } => {
            mb.add_constraint(Joint::translational("crank_end_float", g, f));
            let fade = Step5::new(0.0, 0.0, ramp, 1.0).unwrap();
            let w = 2.0 * PI * hz;
            mb.add_constraint(DisplacementMotion::new("nodding", g, f, move |t| {
                let (e, ed, edd) = (fade.value(t), fade.derivative(t), fade.second_derivative(t));
                let (s, c) = (w * t).sin_cos();
                [
                    amplitude * e * s,
                    amplitude * (ed * s + e * w * c),
                    amplitude * (edd * s + 2.0 * ed * w * c - e * w * w * s),
                ]
            }));
        }
    }
    let parts = spec.add(&mut mb, flywheel, face()).unwrap();
    (mb.build().unwrap(), parts, flywheel)
}

/// The seed clutch (or its fix) with the pedal held fully down.
fn held(fix: bool) -> ClutchSpec {
    let spec = ClutchSpec::seed_default();
    let travel = spec.pedal.travel;
    let spec = spec.with_pedal(PedalProfile::held(travel));
    if fix { spec.with_fix() } else { spec }
}

/// The lever-dominated mode of the full model about its static equilibrium, Hz, with its
/// share of the kinetic energy in the lever.
fn modal_lever_frequency(spec: &ClutchSpec) -> (f64, f64) {
    let (model, parts, _) = rig(spec, Mount::Revolute);
    let op = static_equilibrium(&model, 0.0).unwrap();
    let analysis = modes(&model, &op).unwrap();
    let mode = lever_mode(&analysis, &parts).unwrap();
    (mode.frequency_hz, mode.energy[parts.lever.0].fraction)
}

/// Stand-alone rig, pedal held down: the lever mode of the modal analysis of the full 3-D
/// model (flywheel free to spin, fingers and diaphragm turning with it) is at the closed-form
/// tuning target, 260 Hz, within 1 % (the planar chain of the closed form is the exact
/// reduction of the model; what is left is the finite-difference linearization, about
/// 1e-6, and the effect of damping on |s|, of order ζ² ≈ 2e-3). With the fix the lever mode
/// is in the seed's 450–520 Hz.
#[test]
fn lever_mode_is_at_the_tuned_frequency_and_the_fix_moves_it() {
    let start = Instant::now();
    let spec = held(false);
    let PivotStiffness::Tuned { frequency_hz } = spec.pivot else {
        panic!("the seed clutch tunes its pivot")
    };
    let (f, share) = modal_lever_frequency(&spec);
    let err = f / frequency_hz - 1.0;
    println!(
        "lever mode {f:.3} Hz (target {frequency_hz} Hz, error {err:.2e}), lever share {share:.3}, \
         k_p = {:.1} N m/rad",
        spec.pivot_stiffness().unwrap()
    );
    assert!((250.0..=270.0).contains(&f), "{f} Hz");
    assert!(err.abs() < 0.01, "{f} Hz vs {frequency_hz} Hz");
    assert!(share > 0.5, "lever share {share}");

    let fixed = held(true);
    let (ff, fshare) = modal_lever_frequency(&fixed);
    let target = fixed.fix.unwrap().frequency;
    println!(
        "with the fix: lever mode {ff:.3} Hz (target {target} Hz), lever share {fshare:.3}, \
         rubber {:?}",
        fixed.rubber().unwrap()
    );
    assert!((450.0..=520.0).contains(&ff), "{ff} Hz");
    assert!((ff / target - 1.0).abs() < 0.01, "{ff} Hz vs {target} Hz");
    println!("modal test: {:.2} s", start.elapsed().as_secs_f64());
}

/// Steady amplitude of the lever's release angle (rad) at the drive frequency under an axial
/// flywheel motion of `amplitude` m at `hz`: the lock-in (single-frequency Fourier)
/// component over the last `cycles` whole periods after `settle` s.
fn lever_response(spec: &ClutchSpec, amplitude: f64, hz: f64) -> f64 {
    let ramp = 0.02;
    let (model, parts, _) = rig(
        spec,
        Mount::Axial {
            amplitude,
            hz,
            ramp,
        },
    );
    let period = 1.0 / hz;
    let per_cycle = 16;
    let options = SimulationOptions {
        rtol: 1e-7,
        max_step: Some(period / per_cycle as f64),
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    let settle = ramp + 0.07;
    let cycles = 10;
    let t0 = (settle / period).ceil() * period;
    sim.advance_to(t0).unwrap();
    let (mut re, mut im) = (0.0, 0.0);
    let n = cycles * per_cycle;
    for k in 1..=n {
        let t = t0 + k as f64 * period / per_cycle as f64;
        sim.advance_to(t).unwrap();
        let angle = parts.lever_angle(&sim.body(parts.lever).orientation);
        let phase = 2.0 * PI * hz * t;
        re += angle * phase.cos();
        im += angle * phase.sin();
    }
    2.0 * re.hypot(im) / n as f64
}

/// Axial harmonic motion of the flywheel face, 5 µm (small enough to keep the bearing on
/// the fingers: the contact stays closed and the response linear), at frequencies around the
/// modal lever frequency: the lever's steady response peaks at the modal frequency within
/// 2 % (the peak from a parabola through the largest sample and its neighbours, 3 % apart).
/// With the fix, the response at the old lever frequency drops (the measured factor is
/// printed and must be at least 3).
#[test]
fn lever_response_peaks_at_the_lever_mode_and_the_fix_lowers_it() {
    let start = Instant::now();
    let spec = held(false);
    let (f_modal, _) = modal_lever_frequency(&spec);
    let amplitude = 5e-6;
    let ratios = [0.91, 0.94, 0.97, 1.0, 1.03, 1.06, 1.09];
    let amps: Vec<f64> = ratios
        .iter()
        .map(|r| lever_response(&spec, amplitude, r * f_modal))
        .collect();
    for (r, a) in ratios.iter().zip(&amps) {
        println!("  {:.1} Hz: lever {a:.4e} rad", r * f_modal);
    }
    let k = (0..amps.len())
        .max_by(|&a, &b| amps[a].total_cmp(&amps[b]))
        .unwrap();
    assert!(k > 0 && k + 1 < amps.len(), "peak at the edge of the scan");
    let (y0, y1, y2) = (amps[k - 1], amps[k], amps[k + 1]);
    let shift = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
    let f_peak = (ratios[k] + shift * 0.03) * f_modal;
    let err = f_peak / f_modal - 1.0;
    println!("response peak {f_peak:.2} Hz, modal {f_modal:.2} Hz, error {err:.2e}");
    assert!(err.abs() < 0.02, "{f_peak} Hz vs {f_modal} Hz");

    let base = lever_response(&spec, amplitude, f_modal);
    let fixed = lever_response(&held(true), amplitude, f_modal);
    println!(
        "at {f_modal:.1} Hz: lever {base:.4e} rad, with the fix {fixed:.4e} rad, factor {:.2}",
        base / fixed
    );
    assert!(base / fixed > 3.0, "{base} vs {fixed}");
    println!("response test: {:.2} s", start.elapsed().as_secs_f64());
}

/// The default diaphragm table is the Almen–László formula at its nodes (to round-off), and
/// has the characteristic falling branch (a maximum, then a fall of more than 10 %); the
/// release characteristic is the same table through the diaphragm ratio.
#[test]
fn belleville_table_is_almen_laszlo_with_a_falling_branch() {
    let spring = AlmenLaszlo::seed_default();
    let spec = ClutchSpec::seed_default();
    for &(d, f) in &spec.diaphragm_table {
        assert!(
            (f - spring.load(d)).abs() <= 1e-12 * spring.load(d).abs().max(1.0),
            "δ = {d} m: {f} N vs {} N",
            spring.load(d)
        );
    }
    // A closed-form point: h0/t = 1.68, δ = t gives F = C (0.68 · 1.18 + 1), C = 4E t⁴/((1 − ν²) K1 De²).
    let (t, h) = (spring.thickness, spring.cone_height);
    let c = 4.0 * spring.youngs_modulus * t.powi(4)
        / ((1.0 - spring.poisson_ratio.powi(2)) * spring.k1() * spring.outer_diameter.powi(2));
    let expected = c * ((h / t - 1.0) * (h / t - 0.5) + 1.0);
    assert!((spring.load(t) / expected - 1.0).abs() < 1e-14);
    let loads: Vec<f64> = spec.diaphragm_table.iter().map(|p| p.1).collect();
    // The first local maximum (the table rises again past the flat point, towards 8 mm).
    let imax = (1..loads.len())
        .find(|&k| loads[k] < loads[k - 1])
        .map_or(loads.len() - 1, |k| k - 1);
    let fmax = loads[imax];
    let fmin_after = loads[imax..].iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "diaphragm: max {fmax:.0} N at {:.2} mm, then down to {fmin_after:.0} N",
        spec.diaphragm_table[imax].0 * 1e3
    );
    assert!((4000.0..=6000.0).contains(&fmax), "clamp-load range {fmax}");
    assert!(fmin_after < 0.9 * fmax, "no falling branch");
    let i = spec.diaphragm_ratio;
    for (&(d, f), &(s, p)) in spec
        .diaphragm_table
        .iter()
        .zip(&spec.release_characteristic())
    {
        assert!((s - (d - spec.lift_off_deflection) * i).abs() < 1e-15);
        assert!((p - f / i).abs() < 1e-9);
    }
}

/// The bearing–finger contact is one-sided. Pedal up (clutch engaged, the diaphragm on the
/// stiff cushion spring, the bearing on the fingers with its 80 N preload), the seed's
/// measured nodding amplitude (0.14 mm) at 260 Hz lifts the fingers off the bearing and
/// strikes them again (the impact of the seed's Fig 14); at every output the contact force
/// is zero where the gap is open and positive where it is closed, and at rest it is the
/// static preload (within 1e-6 of the closed-form statics).
#[test]
fn release_contact_is_one_sided_and_reported() {
    let start = Instant::now();
    let spec = ClutchSpec::seed_default().with_pedal(PedalProfile::held(0.0));
    let hz = 260.0;
    let (model, parts, _) = rig(
        &spec,
        Mount::Axial {
            amplitude: 1.4e-4,
            hz,
            ramp: 0.01,
        },
    );
    let options = SimulationOptions {
        rtol: 1e-6,
        max_step: Some(1.0 / (hz * 40.0)),
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    let names = sim.channel_names();
    let col = |c: &str| {
        names
            .iter()
            .position(|n| *n == format!("{}.{c}", parts.contact))
            .unwrap()
    };
    let (gap_col, force_col) = (col("gap"), col("force"));
    let mut row = Vec::new();
    sim.channel_values(&mut row);
    let f0 = row[force_col];
    println!(
        "at rest: contact force {f0:.3} N, statics {:.3} N",
        parts.initial.bearing_force
    );
    assert!((f0 / parts.initial.bearing_force - 1.0).abs() < 1e-6);
    let (mut open, mut closed) = (0, 0);
    for k in 1..=1200 {
        sim.advance_to(k as f64 * 5e-5).unwrap();
        row.clear();
        sim.channel_values(&mut row);
        let (gap, force) = (row[gap_col], row[force_col]);
        if gap > 0.0 {
            open += 1;
            assert_eq!(force, 0.0, "open gap {gap} m with force {force} N");
        } else if gap < -1e-9 {
            closed += 1;
            assert!(force > 0.0, "closed gap {gap} m without force");
        }
    }
    println!(
        "0.06 s at 0.14 mm, 260 Hz: {open} outputs open, {closed} closed; {:.2} s",
        start.elapsed().as_secs_f64()
    );
    assert!(open > 0 && closed > 0, "open {open}, closed {closed}");
}

/// Bad specs are refused with an error naming the field.
#[test]
fn bad_specs_name_the_field() {
    let check = |spec: ClutchSpec, field: &str| {
        let mut mb = ModelBuilder::new();
        let fw = mb.add_body(Body::new("flywheel", 10.0, Mat3::identity() * 0.05));
        let e = spec.add(&mut mb, fw, face()).unwrap_err();
        println!("{e}");
        assert!(e.to_string().contains(field), "{e} should name {field}");
        e
    };
    let mut s = ClutchSpec::seed_default();
    s.finger_stiffness = -1.0;
    check(s, "finger_stiffness");
    let mut s = ClutchSpec::seed_default();
    s.cable_stiffness = -8e4;
    check(s, "cable_stiffness");
    let mut s = ClutchSpec::seed_default();
    s.diaphragm_table.clear();
    let e = check(s, "diaphragm_table");
    assert!(matches!(e, ClutchError::InvalidTable { .. }));
    let mut s = ClutchSpec::seed_default();
    s.diaphragm_table = vec![(0.0, 0.0), (1e-3, 1e3), (1e-3, 2e3)];
    check(s, "diaphragm_table");
    let mut s = ClutchSpec::seed_default();
    s.pivot = PivotStiffness::Tuned { frequency_hz: 0.0 };
    check(s, "pivot target frequency");
    let mut s = ClutchSpec::seed_default();
    s.pivot = PivotStiffness::Tuned {
        frequency_hz: -260.0,
    };
    check(s, "pivot target frequency");
    let mut s = ClutchSpec::seed_default().with_fix();
    if let Some(f) = s.fix.as_mut() {
        f.frequency = 0.0;
    }
    check(s, "fix frequency");
    let mut s = ClutchSpec::seed_default();
    s.pedal.depress_time = 0.0;
    check(s, "depress_time");
    // A flywheel id that is not in the model.
    let mut mb = ModelBuilder::new();
    let e = ClutchSpec::seed_default()
        .add(&mut mb, BodyId(3), face())
        .unwrap_err();
    assert!(e.to_string().contains("flywheel"), "{e}");
}

/// Issue 20 item 2: the examples' descriptions take `--set` paths. `clutch.` and `engine.`
/// name the file; the numbers set are the ones read, everything else is the bundled
/// description; a path without a prefix, and an out-of-range value, are refused with the
/// path and (for the value) the file, line and column.
#[test]
fn clutch_and_engine_numbers_are_set_by_path() {
    use engine_models::runs::whirl::{clutch_spec_with, engine_spec_with, split_overrides};
    use mbd_model::Override;
    let sets: Vec<Override> = [
        "clutch.lever_mass=0.25",
        "clutch.pivot.frequency_hz=250",
        "clutch.diaphragm.spring.thickness=2.6e-3",
        "engine.shaft.web_width=0.06",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let (engine_sets, clutch_sets) = split_overrides(&sets).unwrap();
    let clutch = clutch_spec_with(None, &clutch_sets).unwrap();
    let mut expected = ClutchSpec::seed_default();
    expected.lever_mass = 0.25;
    expected.pivot = PivotStiffness::Tuned {
        frequency_hz: 250.0,
    };
    if let engine_models::clutch::DiaphragmSpec::AlmenLaszlo { spring, .. } =
        &mut expected.diaphragm
    {
        spring.thickness = 2.6e-3;
    }
    expected.tabulate_diaphragm();
    assert_eq!(clutch, expected);
    assert_ne!(
        clutch.diaphragm_table,
        ClutchSpec::seed_default().diaphragm_table
    );
    let engine = engine_spec_with(None, &engine_sets).unwrap();
    assert_eq!(engine.shaft.web_width, Some(0.06));

    let bare: Override = "lever_mass=0.2".parse().unwrap();
    let e = split_overrides(&[bare]).unwrap_err().to_string();
    assert!(
        e.contains("engine.PATH=VALUE") && e.contains("clutch.PATH=VALUE"),
        "{e}"
    );
    let bad: Override = "clutch.pedal.travel=-0.01".parse().unwrap();
    let (_, c) = split_overrides(&[bad]).unwrap();
    let e = clutch_spec_with(None, &c).unwrap_err().to_string();
    let line = engine_models::clutch::SEED_CLUTCH_RON
        .lines()
        .position(|l| l.trim_start().starts_with("pedal:"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!("clutch_220mm.ron:{line}:")), "{e}");
    assert!(e.contains("pedal travel"), "{e}");
}
