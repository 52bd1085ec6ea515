//! The crank train's loads on a fixed block (the one-way coupled model's first step) against
//! the classical free forces and moments of inline engines, for three cylinder counts of the
//! mounted-engine builder: the seed-000 six, the user example four
//! (`examples/user-models/inline_four_on_mounts.ron`) and a three made from it.
//!
//! The crank is driven at exactly constant speed ω (a prescribed angle), each cylinder firing
//! with the benchmark pressure trace (0.1 MPa + a 3.35 MPa bump; the gas forces are internal
//! to the engine, so they change no load on the block, and the head reactions the OWCM adds
//! are checked with them). Each slider-crank is then a closed-form mechanism: at `a = θ + throw` the pin (the piston's
//! centre of mass) is at height `h = r cos a + √(l² − r² sin² a)` with
//! `ḧ = ω² h''(a)`, `h'' = −r cos a − r² cos 2a / D − r⁴ sin² a cos² a / D³`,
//! `D = √(l² − r² sin² a)`; the crank pin at `(x, −r sin a, r cos a)`, and the conrod's centre
//! midway (the builder's convention). By Newton's laws the load the moving parts put on the
//! block is `F = −Σ m_i a_i`, and its moment about the reference point, about the y and z
//! axes, `M = −Σ r_i × m_i a_i` (the conrods turn about x only, the crank spins steadily about
//! its principal axis, so the parts' own angular momenta change about x alone; the drive's
//! reaction, a torque about x, is the ground's, as the dynamometer's is). The block's load is
//! the OWCM's own record of it, `engine_models::mounted::block_loads::FixedBlockLoads`: the
//! main bearing's and the cylinders' reactions and the gas forces on the heads.
//!
//! Classically (Heywood §2.2; Taylor, The Internal-Combustion Engine in Theory and Practice,
//! vol. 2, ch. 8): the piston acceleration is `r ω² (cos a + A₂ cos 2a + A₄ cos 4a + …)`,
//! `A₂ = λ + λ³/4 + 15λ⁵/128`, `λ = r/l`; the flat-crank four's first-order forces cancel
//! and its second-order vertical force is `4 m_osc r ω² A₂` (`m_osc` the piston and half the
//! conrod), acting at the engine's middle; the six's first- and second-order forces and
//! moments all cancel; the three's forces cancel, its first-order couple does not.

use engine_models::block::Block;
use engine_models::crank_train::CrankTrain;
use engine_models::gas::{GaussianPressure, PressureTrace};
use engine_models::mounted::MountedEngineSpec;
use engine_models::mounted::block_loads::FixedBlockLoads;
use mbd_core::math::Vec3;
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::AngleMotion;
use std::f64::consts::PI;
use std::sync::Arc;

const FOUR_RON: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../examples/user-models/inline_four_on_mounts.ron"
));

/// Samples per revolution (the orders up to 6 are resolved many times over).
const PER_REV: usize = 180;

/// The block loads of a run of [`block_loads`].
struct Loads {
    /// The crank train run.
    ct: CrankTrain,
    /// `[F, M]` as the OWCM records it (global axes, moment about the reference point), N and
    /// N m, at crank angles `2π k / PER_REV` over the second of two revolutions.
    framework: Vec<[Vec3; 2]>,
    /// Largest difference from the closed form of the forces, N.
    force_error: f64,
    /// Largest difference from the closed form of the moments M_y, M_z, N m.
    moment_error: f64,
}

/// The pin height above the crank axis `h = r cos a + √(l² − r² sin² a)` and `h'' = d²h/da²`
/// at crank angle `a` (module docs), m.
fn pin_height(r: f64, l: f64, a: f64) -> (f64, f64) {
    let (s, c) = a.sin_cos();
    let d = (l * l - r * r * s * s).sqrt();
    let h2 = -r * c - r * r * (c * c - s * s) / d - r.powi(4) * s * s * c * c / d.powi(3);
    (r * c + d, h2)
}

/// The crank train of `spec` on a fixed block at exactly `omega`, every cylinder firing (the
/// gas forces checked present: above 10 kN): the block loads as the OWCM records them and
/// their differences from the closed form.
fn block_loads(spec: &MountedEngineSpec, omega: f64) -> Loads {
    let ct = spec.crank_train(Block::Ground, omega);
    let n = ct.n_cylinders();
    // The closed form below reads the crank train; it is the description's.
    assert_eq!(ct.crank_radius, 0.5 * spec.stroke);
    assert_eq!(ct.conrod_length, spec.conrod_length);
    assert_eq!(
        (ct.piston_mass, ct.conrod_mass),
        (spec.piston.mass, spec.conrod.mass)
    );
    assert_eq!(n, spec.throws_deg.len());
    for k in 0..n {
        assert_eq!(ct.throw[k], spec.throws_deg[k].to_radians());
        assert!((ct.pin_x[k] - k as f64 * spec.cylinder_pitch).abs() < 1e-15);
    }
    let mut mb = ModelBuilder::new();
    let gas: Arc<dyn PressureTrace> = Arc::new(GaussianPressure::benchmark());
    let parts = ct.add_rigid_traces(&mut mb, &vec![gas; n]).unwrap();
    mb.add_constraint(AngleMotion::constant_speed(
        "drive",
        parts.crank_axis_block,
        parts.crank_axis,
        0.0,
        omega,
    ));
    let model = mb.build().unwrap();
    let loads = FixedBlockLoads::new(&model, &parts.pistons).unwrap();
    let gas_channels: Vec<usize> = (1..=n)
        .map(|c| {
            let name = format!("gas{c}.force");
            model
                .force_channel_names()
                .iter()
                .position(|n| *n == name)
                .unwrap()
        })
        .collect();
    let mut row = Vec::new();
    let mut largest_gas = 0.0f64;
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let (r, l) = (ct.crank_radius, ct.conrod_length);
    let (mp, mc) = (ct.piston_mass, ct.conrod_mass);
    let period = 2.0 * PI / omega;
    let (mut framework, mut exact) = (Vec::new(), Vec::new());
    for k in 1..=2 * PER_REV {
        let t = period * k as f64 / PER_REV as f64;
        sim.advance_to(t).unwrap();
        if k <= PER_REV {
            continue;
        }
        sim.force_channel_values(&mut row);
        for &g in &gas_channels {
            largest_gas = largest_gas.max(row[g].abs());
        }
        let w = loads.wrench(&mut sim, &row);
        framework.push([Vec3::new(w[0], w[1], w[2]), Vec3::new(w[3], w[4], w[5])]);
        let theta = omega * t;
        let (mut fe, mut me) = (Vec3::zeros(), Vec3::zeros());
        for c in 0..n {
            let a = theta + ct.throw[c];
            let (s, co) = a.sin_cos();
            let (h, h2) = pin_height(r, l, a);
            let x = ct.pin_x[c];
            let pin = Vec3::new(x, 0.0, h);
            let pin_acc = Vec3::new(0.0, 0.0, omega * omega * h2);
            let crank_pin = Vec3::new(x, -r * s, r * co);
            let crank_pin_acc = -omega * omega * Vec3::new(0.0, -r * s, r * co);
            let rod = 0.5 * (pin + crank_pin);
            let rod_acc = 0.5 * (pin_acc + crank_pin_acc);
            for (p, acc, mass) in [(pin, pin_acc, mp), (rod, rod_acc, mc)] {
                fe -= mass * acc;
                me -= p.cross(&(mass * acc));
            }
        }
        exact.push([fe, me]);
    }
    // The gas forces are there, and far larger than the loads compared.
    println!("largest gas force {largest_gas:.0} N");
    assert!(largest_gas > 1.0e4, "{largest_gas}");
    let diff = |i: usize, axes: &[usize]| {
        framework
            .iter()
            .zip(&exact)
            .flat_map(|(f, e)| axes.iter().map(move |&a| (f[i][a] - e[i][a]).abs()))
            .fold(0.0f64, f64::max)
    };
    let (force_error, moment_error) = (diff(0, &[0, 1, 2]), diff(1, &[1, 2]));
    Loads {
        ct,
        framework,
        force_error,
        moment_error,
    }
}

/// The complex amplitude of `order` (per revolution) of the samples `v` over one revolution.
fn harmonic(v: &[f64], order: usize) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (k, x) in v.iter().enumerate() {
        let a = 2.0 * PI * (order * (k + 1)) as f64 / v.len() as f64;
        re += x * a.cos();
        im += x * a.sin();
    }
    2.0 * (re * re + im * im).sqrt() / v.len() as f64
}

/// `A_k`, the k-th harmonic of the piston acceleration over `r ω²` (the exact Fourier
/// coefficient of `h''(a) / r`, trapezoid rule over 20 000 points: a periodic analytic
/// integrand, so converged to round-off).
fn piston_harmonic(r: f64, l: f64, k: usize) -> f64 {
    let n = 20_000;
    let (mut re, mut im) = (0.0, 0.0);
    for j in 0..n {
        let a = 2.0 * PI * j as f64 / n as f64;
        let h2 = pin_height(r, l, a).1;
        re += h2 * (k as f64 * a).cos();
        im += h2 * (k as f64 * a).sin();
    }
    2.0 * (re * re + im * im).sqrt() / (n as f64 * r)
}

/// The four: the reactions give the closed-form load at every sample to 1e-6 of the
/// second-order force (IDA at rtol 1e-10; measured 1.2e-10); the second-order vertical force
/// is the classical `4 m_osc r ω² A₂` to 5e-4 (the series truncated after λ⁵ leaves terms of
/// order λ⁷, 4e-4 of A₂ at λ = 0.33; measured 1e-4) and to 1e-6 with the exact `A₂`, and it
/// acts at the engine's middle (`M_y = −x_mid F_z`, to 1e-6); the first and third orders
/// vanish (below 1e-6 of it).
#[test]
fn the_flat_four_has_its_second_order_free_force() {
    let spec = MountedEngineSpec::from_ron(FOUR_RON, "inline_four_on_mounts.ron").unwrap();
    let omega = 1750.0 * PI / 30.0;
    let Loads {
        ct,
        framework,
        force_error: ef,
        moment_error: em,
    } = block_loads(&spec, omega);
    let (r, l) = (ct.crank_radius, ct.conrod_length);
    let lambda = r / l;
    let a2 = lambda + lambda.powi(3) / 4.0 + 15.0 * lambda.powi(5) / 128.0;
    let m_osc = ct.piston_mass + 0.5 * ct.conrod_mass;
    let classical = 4.0 * m_osc * r * omega * omega * a2;
    let fz: Vec<f64> = framework.iter().map(|s| s[0].z).collect();
    let my: Vec<f64> = framework.iter().map(|s| s[1].y).collect();
    let f2 = harmonic(&fz, 2);
    let exact_a2 = 4.0 * m_osc * r * omega * omega * piston_harmonic(r, l, 2);
    let x_mid = ct.pin_x.iter().sum::<f64>() / ct.pin_x.len() as f64;
    println!(
        "four: F_z order 2 {f2:.3} N (classical {classical:.3} N), orders 1 and 3 {:.2e} {:.2e} \
         N, M_y order 2 {:.4} N m (−x_mid F_z: {:.4}); largest differences from the closed \
         form {ef:.1e} (forces), {em:.1e} (M_y, M_z)",
        harmonic(&fz, 1),
        harmonic(&fz, 3),
        harmonic(&my, 2),
        x_mid * f2
    );
    assert!(ef < 1e-6 * f2 && em < 1e-6 * x_mid * f2, "{ef} N, {em} N m");
    assert!((f2 / classical - 1.0).abs() < 5e-4, "{f2} vs {classical}");
    assert!((f2 / exact_a2 - 1.0).abs() < 1e-6, "{f2} vs {exact_a2}");
    assert!(harmonic(&fz, 1) < 1e-6 * f2 && harmonic(&fz, 3) < 1e-6 * f2);
    let fy: Vec<f64> = framework.iter().map(|s| s[0].y).collect();
    assert!(harmonic(&fy, 1) < 1e-6 * f2 && harmonic(&fy, 2) < 1e-6 * f2);
    // The resultant at the middle: the moment about y is the force's at x_mid, sign included.
    let residual: Vec<f64> = framework.iter().map(|s| s[1].y + x_mid * s[0].z).collect();
    assert!(
        harmonic(&residual, 2) < 1e-6 * x_mid * f2,
        "{}",
        harmonic(&residual, 2)
    );
}

/// The six: the reactions give the closed-form load to 1e-8 of a single cylinder's
/// first-order force `m_rec r ω²` (`m_rec` the piston and the conrod: the scale of the terms
/// that cancel; measured 2e-9 with the gas forces of 44 kN), the moments M_y, M_z to 1e-8 of
/// it times the engine's length; every force and moment of the first and second order
/// cancels (below 1e-8 of it: the crank's symmetry, not the integration), and the
/// sixth-order vertical force is
/// `6 m_osc r ω² A₆` with the exact `A₆` (1e-6; the λ⁵ term alone, `9λ⁵/128`, is 11 % short
/// at λ = 0.30).
#[test]
fn the_inline_six_has_no_first_or_second_order_free_forces() {
    let spec = MountedEngineSpec::seed();
    let omega = 1200.0 * PI / 30.0;
    let Loads {
        ct,
        framework,
        force_error: ef,
        moment_error: em,
    } = block_loads(&spec, omega);
    let (r, l) = (ct.crank_radius, ct.conrod_length);
    let single = (ct.piston_mass + ct.conrod_mass) * r * omega * omega;
    let length = ct.pin_x.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let m_osc = ct.piston_mass + 0.5 * ct.conrod_mass;
    let a6 = 6.0 * m_osc * r * omega * omega * piston_harmonic(r, l, 6);
    // The largest first- or second-order force (N) and moment M_y, M_z (N m).
    let mut largest = [0.0f64; 2];
    for (i, a) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2)] {
        let v: Vec<f64> = framework.iter().map(|s| s[i][a]).collect();
        for order in [1, 2] {
            largest[i] = largest[i].max(harmonic(&v, order));
        }
    }
    let fz: Vec<f64> = framework.iter().map(|s| s[0].z).collect();
    let f6 = harmonic(&fz, 6);
    println!(
        "six: largest order 1-2 force and moment {:.2e} N, {:.2e} N m against a cylinder's \
         {single:.0} N; F_z order 6 {f6:.4} N (exact A6: {a6:.4}); largest differences from \
         the closed form {ef:.1e} N, {em:.1e} N m (M_y, M_z)",
        largest[0], largest[1]
    );
    assert!(
        ef < 1e-8 * single && em < 1e-8 * single * length,
        "{ef} N, {em} N m"
    );
    assert!(
        largest[0] < 1e-8 * single && largest[1] < 1e-8 * single * length,
        "{largest:?}"
    );
    assert!((f6 / a6 - 1.0).abs() < 1e-6, "{f6} vs {a6}");
}

/// The four's description made a three (throws 0°, 240°, 120°, firing 1-3-2).
fn three() -> MountedEngineSpec {
    let mut src = FOUR_RON.to_string();
    for (old, new) in [
        (
            "throws_deg: [0.0, 180.0, 180.0, 0.0]",
            "throws_deg: [0.0, 240.0, 120.0]",
        ),
        ("firing_order: [1, 3, 4, 2]", "firing_order: [1, 3, 2]"),
        (
            "piston_mass_percent: [1.0, -1.0, 0.5, -0.5]",
            "piston_mass_percent: [1.0, -1.0, 0.0]",
        ),
        (
            "pressure_scale: [1.010, 0.990, 1.005, 0.995]",
            "pressure_scale: [1.01, 0.99, 1.0]",
        ),
    ] {
        assert!(src.contains(old), "{old}");
        src = src.replace(old, new);
    }
    MountedEngineSpec::from_ron(&src, "three.ron").unwrap()
}

/// The three: the reactions give the closed-form load (forces to 1e-8 of a cylinder's
/// first-order force, moments M_y, M_z to 1e-8 of it times the engine's length); its forces of
/// the first and second order cancel (below 1e-8 of it), its first-order couple does not:
/// classically `√3 p r ω² (m_p + m_c)` about y (the z forces of the piston and the whole
/// conrod: its reciprocating and rotating halves) and `√3 p r ω² m_c / 2` about z (the y
/// forces of the conrod's rotating half; the crank is balanced on its axis), p the cylinder
/// pitch, to 1e-6. The closed form places the pins in the sense the crank turns (+x): a
/// framework turning the other way, or placing a pin on the wrong side in y, fails the M_z
/// waveform check.
#[test]
fn the_inline_three_has_its_first_order_couple() {
    let spec = three();
    let omega = 1750.0 * PI / 30.0;
    let Loads {
        ct,
        framework,
        force_error: ef,
        moment_error: em,
    } = block_loads(&spec, omega);
    let r = ct.crank_radius;
    let single = (ct.piston_mass + ct.conrod_mass) * r * omega * omega;
    let length = ct.pin_x.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let series = |i: usize, a: usize| framework.iter().map(|s| s[i][a]).collect::<Vec<f64>>();
    let forces = [0, 1, 2]
        .iter()
        .flat_map(|&a| [1, 2].map(|o| harmonic(&series(0, a), o)))
        .fold(0.0f64, f64::max);
    let (my1, mz1) = (harmonic(&series(1, 1), 1), harmonic(&series(1, 2), 1));
    // The first-order couple, classically: the reciprocating part (piston and half the
    // conrod) acts along z only, the rotating half of the conrod along y and z: about y,
    // √3 p (m_osc + m_c/2) r ω²; about z, √3 p (m_c/2) r ω².
    let root3p = 3f64.sqrt() * spec.cylinder_pitch * r * omega * omega;
    let classical_y = root3p * (ct.piston_mass + ct.conrod_mass);
    let classical_z = root3p * 0.5 * ct.conrod_mass;
    println!(
        "three: order 1-2 forces {forces:.2e} N against a cylinder's {single:.0} N; first-order \
         couple M_y {my1:.3} N m (classical {classical_y:.3}), M_z {mz1:.3} N m (classical \
         {classical_z:.3}); largest differences from the closed form {ef:.1e} N, {em:.1e} N m"
    );
    assert!(
        ef < 1e-8 * single && em < 1e-8 * single * length,
        "{ef} N, {em} N m"
    );
    assert!(forces < 1e-8 * single, "{forces}");
    assert!(
        (my1 / classical_y - 1.0).abs() < 1e-6,
        "{my1} vs {classical_y}"
    );
    assert!(
        (mz1 / classical_z - 1.0).abs() < 1e-6,
        "{mz1} vs {classical_z}"
    );
}
