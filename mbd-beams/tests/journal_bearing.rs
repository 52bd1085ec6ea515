//! The short (Ocvirk) journal bearing with half-Sommerfeld cavitation against the closed forms
//! of Hamrock, *Fundamentals of Fluid Film Lubrication*, ch. 10 (with `U = R ω`):
//!
//! ```text
//! W_r = (η U L³/c²) ε²/(1 − ε²)²              along the line of centres
//! W_t = (η U L³/(4 c²)) π ε/(1 − ε²)^{3/2}     across it
//! tan φ = π √(1 − ε²)/(4 ε)
//! ```
//!
//! the dynamic coefficients from differentiating the short-bearing π-film forces with squeeze
//! (`ε̇`) and whirl (`φ̇`) terms, a direct quadrature of the film's defining integral at
//! general squeezing states, a journal settling under a static load in an IDA run, and the
//! orbit of a rotating unbalanced journal against its linearized prediction.

use mbd_beams::{JournalBearing, JournalBearingProperties, ShearArc};
use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{MarkerId, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::{AngleMotion, Joint, JointKind};
use std::f64::consts::PI;

/// The seed engine's main bearing: a 58 mm journal, 24 mm wide, 40 µm radial clearance, SAE
/// 10W-30 near 100 °C (0.010 Pa s).
const R: f64 = 0.029;
const L: f64 = 0.024;
const C: f64 = 4.0e-5;
const ETA: f64 = 0.010;

fn props() -> JournalBearingProperties {
    JournalBearingProperties::new(R, L, C, ETA)
}

fn element() -> JournalBearing {
    JournalBearing::new("mb", MarkerId(1), MarkerId(0), props()).unwrap()
}

/// Hamrock's `(W_r, W_t)` at eccentricity ratio `eps` and spin `omega`.
fn hamrock(eps: f64, omega: f64) -> (f64, f64) {
    let u = R * omega;
    let s2 = 1.0 - eps * eps;
    let k = ETA * u * L.powi(3) / (C * C);
    (
        k * eps * eps / (s2 * s2),
        k * PI * eps / (4.0 * s2.powf(1.5)),
    )
}

/// The unit vector at angle `a` in the xy plane and its normal `z × u`.
fn dirs(a: f64) -> (Vec3, Vec3) {
    (
        Vec3::new(a.cos(), a.sin(), 0.0),
        Vec3::new(-a.sin(), a.cos(), 0.0),
    )
}

/// (a) Steady film: the force along and across the line of centres and the attitude angle
/// against Hamrock's closed forms at ε = 0.1 ... 0.95, with the line of centres at several
/// angles in the shell and both senses of rotation. The element integrates the same film in
/// closed form (Sommerfeld's substitution), so the bound is rounding: 1e-10 relative
/// (measured ≤ 1e-13). The friction torque: the π-film Couette torque
/// `π η ω R³ L/(c √(1 − ε²))` plus `e W_t / 2`, and at ε → 0 seed 002's Petroff π-film torque.
#[test]
fn steady_load_and_attitude_match_hamrock() {
    let b = element();
    let mut worst = 0.0f64;
    for &eps in &[0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95] {
        for &omega in &[383.0, -250.0] {
            for &angle in &[0.0, 1.1, -2.7] {
                let (u, w) = dirs(angle);
                let l = b.film(&(u * (eps * C)), &Vec3::zeros(), omega);
                let f = l.force();
                let (wr, wt) = hamrock(eps, omega);
                // On the journal: |W_r| towards the shell's centre whatever the sense of
                // rotation, W_t across in the sense of rotation (Hamrock's U is a speed).
                let er = (f.dot(&u) + wr.abs()).abs() / wr.abs();
                let et = (f.dot(&w) - wt).abs() / wt.abs();
                let phi = (f.dot(&w) / -f.dot(&u)).atan();
                let phi_h = (PI * (1.0 - eps * eps).sqrt() / (4.0 * eps)).atan();
                let ep = (phi.abs() - phi_h).abs() / phi_h;
                assert!(
                    er < 1e-10 && et < 1e-10 && ep < 1e-10,
                    "ε {eps}, ω {omega}, angle {angle}: {er:e} {et:e} {ep:e}"
                );
                assert_eq!(l.contact_force, Vec3::zeros(), "no contact at ε {eps}");
                let s = (1.0 - eps * eps).sqrt();
                let t = -PI * ETA * omega * R.powi(3) * L / (C * s) - 0.5 * eps * C * wt;
                let etq = (l.torque - t).abs() / t.abs();
                assert!(etq < 1e-10, "torque at ε {eps}: {} vs {t}", l.torque);
                worst = worst.max(er).max(et).max(ep).max(etq);
            }
        }
    }
    println!("steady film against Hamrock: worst relative error {worst:.1e}");
    // Concentric: no load, the Petroff π-film torque (seed 002 eq 19).
    let l = b.film(&Vec3::zeros(), &Vec3::zeros(), 383.0);
    assert_eq!(l.force(), Vec3::zeros());
    let petroff = PI * ETA * 383.0 * R.powi(3) * L / C;
    assert!((l.torque + petroff).abs() < 1e-12 * petroff);
    let full = JournalBearing::new(
        "mb",
        MarkerId(1),
        MarkerId(0),
        JournalBearingProperties {
            shear_arc: ShearArc::Full,
            ..props()
        },
    )
    .unwrap();
    let l = full.film(&Vec3::zeros(), &Vec3::zeros(), 383.0);
    assert!((l.torque + 2.0 * petroff).abs() < 1e-12 * petroff);
}

/// The film force by direct quadrature of its definition: `(η L³ R/2) ∫ G (cos θ, sin θ)/h³`
/// over the arc where `G < 0` (composite Gauss-Legendre, 4 points on each of 4000 panels over
/// the whole circle with `min(G, 0)`: the kink at the arc's ends costs `O(panel²)` ≈ 1e-8
/// relative).
fn quadrature(e: Vec3, ed: Vec3, omega: f64) -> Vec3 {
    let a = omega * e.x - 2.0 * ed.y;
    let b = omega * e.y + 2.0 * ed.x;
    let nodes = [
        (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
        (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
        (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    ];
    let panels = 4000;
    let w = 2.0 * PI / panels as f64;
    let mut f = Vec3::zeros();
    for k in 0..panels {
        let mid = (k as f64 + 0.5) * w;
        for (x, wt) in nodes {
            let th = mid + 0.5 * w * x;
            let g = (a * th.sin() - b * th.cos()).min(0.0);
            let h = C - e.x * th.cos() - e.y * th.sin();
            f += Vec3::new(th.cos(), th.sin(), 0.0) * (g / h.powi(3) * wt * 0.5 * w);
        }
    }
    f * (0.5 * ETA * L.powi(3) * R)
}

/// The moving π-arc at general states (squeeze in and out, whirl, pure squeeze without spin,
/// reverse spin) against direct quadrature. Bound 1e-6 of the force (the quadrature's kink
/// error, measured ≤ 1e-8, at ε ≤ 0.8 where 4000 panels resolve the film's peak).
#[test]
fn moving_arc_matches_quadrature() {
    let b = element();
    let mut worst = 0.0f64;
    for (e, ed, omega) in [
        (
            Vec3::new(0.3 * C, 0.1 * C, 0.0),
            Vec3::new(0.01, 0.0, 0.0),
            383.0,
        ),
        (
            Vec3::new(-0.5 * C, 0.4 * C, 0.0),
            Vec3::new(-0.004, 0.003, 0.0),
            383.0,
        ),
        (
            Vec3::new(0.0, -0.7 * C, 0.0),
            Vec3::new(0.002, -0.005, 0.0),
            100.0,
        ),
        (
            Vec3::new(0.2 * C, 0.2 * C, 0.0),
            Vec3::new(0.003, 0.001, 0.0),
            0.0,
        ),
        (
            Vec3::new(0.6 * C, -0.3 * C, 0.0),
            Vec3::new(0.0, 0.004, 0.0),
            -300.0,
        ),
    ] {
        let f = b.film(&e, &ed, omega).force();
        let q = quadrature(e, ed, omega);
        let err = (f - q).norm() / q.norm();
        assert!(
            err < 1e-6,
            "e {e:?}, ė {ed:?}, ω {omega}: {f:?} vs {q:?} ({err:e})"
        );
        worst = worst.max(err);
    }
    println!("moving arc against quadrature: worst relative error {worst:.1e}");
}

/// Stiffness and damping coefficients of the steady short bearing, from differentiating the
/// π-film forces with squeeze and whirl (`ε̇`, `φ̇`; the arc's ends do not move to first
/// order, as `G = 0` there), `K = ηRL³/c²`:
///
/// ```text
/// F_r = −K [ε²(ω − 2φ̇)/(1 − ε²)² + π ε̇ (1 + 2ε²)/(2 (1 − ε²)^{5/2})]
/// F_t =  K [π ε (ω − 2φ̇)/(4 (1 − ε²)^{3/2}) + 2 ε ε̇/(1 − ε²)²]
/// ```
///
/// in the frame of the line of centres (x along e): `k_xx = −∂F_r/∂ε / c`, `k_yx = −∂F_t/∂ε /
/// c`, `k_xy = F_t/e`, `k_yy = −F_r/e`, `c_xx = −∂F_r/∂ε̇ / c`, `c_yx = −∂F_t/∂ε̇ / c`,
/// `c_xy = −∂F_r/∂φ̇ / e`, `c_yy = −∂F_t/∂φ̇ / e`.
pub fn coefficients(eps: f64, omega: f64) -> (Mat3, Mat3) {
    let k = ETA * R * L.powi(3) / (C * C);
    let s2 = 1.0 - eps * eps;
    let e = eps * C;
    let fr = -k * omega * eps * eps / (s2 * s2);
    let ft = k * omega * PI * eps / (4.0 * s2.powf(1.5));
    let dfr_de = -k * omega * 2.0 * eps * (1.0 + eps * eps) / s2.powi(3);
    let dft_de = k * omega * PI * (1.0 + 2.0 * eps * eps) / (4.0 * s2.powf(2.5));
    let dfr_ded = -k * PI * (1.0 + 2.0 * eps * eps) / (2.0 * s2.powf(2.5));
    let dft_ded = k * 2.0 * eps / (s2 * s2);
    let dfr_dpd = k * 2.0 * eps * eps / (s2 * s2);
    let dft_dpd = -k * 2.0 * PI * eps / (4.0 * s2.powf(1.5));
    let stiff = Mat3::new(
        -dfr_de / C,
        ft / e,
        0.0,
        -dft_de / C,
        -fr / e,
        0.0,
        0.0,
        0.0,
        0.0,
    );
    let damp = Mat3::new(
        -dfr_ded / C,
        -dfr_dpd / e,
        0.0,
        -dft_ded / C,
        -dft_dpd / e,
        0.0,
        0.0,
        0.0,
        0.0,
    );
    (stiff, damp)
}

/// (b) The element's analytic derivatives (`∂F/∂e = −K`, `∂F/∂ė = −C`) against the closed-form
/// coefficients, the line of centres along x and turned (the coefficients then turn as
/// `Q K Qᵀ`). Bound 1e-9 of `|K|`, `|C|` (both sides exact; measured ~1e-14).
#[test]
fn stiffness_and_damping_match_closed_forms() {
    let b = element();
    let omega = 383.0;
    let mut worst = 0.0f64;
    for &eps in &[0.1, 0.3, 0.5, 0.7, 0.9] {
        let (k, c) = coefficients(eps, omega);
        for &angle in &[0.0, 0.8, 2.9] {
            let (u, _) = dirs(angle);
            let q = Mat3::new(
                angle.cos(),
                -angle.sin(),
                0.0,
                angle.sin(),
                angle.cos(),
                0.0,
                0.0,
                0.0,
                0.0,
            );
            let l = b.film(&(u * (eps * C)), &Vec3::zeros(), omega);
            let ek = (l.d_position + q * k * q.transpose()).norm() / k.norm();
            let ec = (l.d_velocity + q * c * q.transpose()).norm() / c.norm();
            assert!(
                ek < 1e-9 && ec < 1e-9,
                "ε {eps}, angle {angle}: K {ek:e}, C {ec:e}\n{}\n{}",
                l.d_position,
                k
            );
            worst = worst.max(ek).max(ec);
        }
        println!(
            "ε {eps}: Kxx {:.4e} Kxy {:.4e} Kyx {:.4e} Kyy {:.4e} N/m; Cxx {:.4e} Cxy {:.4e} Cyx {:.4e} Cyy {:.4e} N s/m",
            k[(0, 0)],
            k[(0, 1)],
            k[(1, 0)],
            k[(1, 1)],
            c[(0, 0)],
            c[(0, 1)],
            c[(1, 0)],
            c[(1, 1)]
        );
    }
    println!("coefficients against closed forms: worst relative error {worst:.1e}");
}

/// The journal's translational mass in the IDA runs, kg (a main journal with its webs).
const MASS: f64 = 1.5;
/// Spin, rad/s (3660 rpm).
const SPIN: f64 = 383.27;

/// A journal body free in the shell's plane (a planar joint to ground, z along the axis),
/// spun at `SPIN` by an angle motion, in the film `element()`'s bearing, loaded by `load`
/// (global force at its centre as a function of time).
fn journal_model(
    load: impl Fn(f64) -> Vec3 + Send + Sync + 'static,
) -> (mbd_core::Model, JournalBearing, mbd_core::BodyId) {
    let mut mb = ModelBuilder::new();
    let body = mb.add_body(
        Body::new(
            "journal",
            MASS,
            Mat3::from_diagonal(&Vec3::new(1e-3, 1e-3, 1.5e-3)),
        )
        .with_angular_velocity(Vec3::new(0.0, 0.0, SPIN)),
    );
    let shell = mb.add_marker("ground.shell", BodyRef::Ground, Frame::identity());
    let centre = mb.add_marker("journal.centre", BodyRef::Body(body), Frame::identity());
    mb.add_constraint(Joint::new("plane", JointKind::Planar, shell, centre));
    mb.add_constraint(AngleMotion::constant_speed(
        "spin", shell, centre, 0.0, SPIN,
    ));
    let b = JournalBearing::new("mb", centre, shell, props()).unwrap();
    mb.add_force(b.clone());
    mb.add_force(Applied::force(
        "load",
        centre,
        Direction::Global,
        move |t, _| load(t),
    ));
    (mb.build().unwrap(), b, body)
}

/// The eccentricity ratio at which the steady film carries `w` (N) at `SPIN`: bisection of
/// Hamrock's `√(W_r² + W_t²)`, increasing in ε.
fn steady_eccentricity(w: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 0.99);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let (wr, wt) = hamrock(mid, SPIN);
        if wr.hypot(wt) < w {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// (c) A journal started at the shell's centre under a static 2 kN load (−y) settles at the
/// eccentricity and attitude where Hamrock's film carries the load: ε from bisection of
/// `√(W_r² + W_t²) = W`, the line of centres turned by φ from the load in the sense of
/// rotation. Run 0.1 s at rtol 1e-9 (the film's settling time `C/K` is ~1 ms: 100 of them);
/// bound 1e-6 relative on ε and φ (IDA's tolerance on a 10-30 µm position, and the
/// transient's remainder e^{-100}).
#[test]
fn journal_settles_at_the_predicted_eccentricity() {
    let w = 2000.0;
    let (model, b, body) = journal_model(move |_| Vec3::new(0.0, -w, 0.0));
    let opts = SimulationOptions {
        rtol: 1e-9,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    sim.advance_to(0.1).unwrap();
    let snap = mbd_beams::Snapshot::of(&sim);
    let kin = snap.kinematics(&model);
    let mut row = Vec::new();
    mbd_core::force::ForceElement::channel_values(&b, &kin, &mut row);
    let (eps, phi) = (row[0], row[1]);
    let eps_h = steady_eccentricity(w);
    let phi_h = (PI * (1.0 - eps_h * eps_h).sqrt() / (4.0 * eps_h)).atan();
    let p = sim.body(body).position;
    let dir = p.y.atan2(p.x);
    println!(
        "settled: ε {eps:.9} (Hamrock {eps_h:.9}), attitude {:.6}° ({:.6}°), centre at {:.3} µm, {:.4}°",
        phi.to_degrees(),
        phi_h.to_degrees(),
        p.norm() * 1e6,
        dir.to_degrees()
    );
    assert!((eps - eps_h).abs() < 1e-6 * eps_h, "ε {eps} vs {eps_h}");
    assert!((phi - phi_h).abs() < 1e-6 * phi_h, "φ {phi} vs {phi_h}");
    // The line of centres: the load's direction (−90°) turned by φ with the rotation.
    assert!((dir - (-0.5 * PI + phi_h)).abs() < 1e-6, "direction {dir}");
    assert!((p.norm() / C - eps_h).abs() < 1e-6 * eps_h);
}

/// Solve `(K − ω² M + iω C) X = F` for the complex 2-vector `X` (x, y), `F = (f₁, f₂)`.
fn linear_orbit(k: &Mat3, c: &Mat3, omega: f64, f: [(f64, f64); 2]) -> [(f64, f64); 2] {
    type Cx = (f64, f64);
    let mul = |a: Cx, b: Cx| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let sub = |a: Cx, b: Cx| (a.0 - b.0, a.1 - b.1);
    let div = |a: Cx, b: Cx| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let m = |r: usize, s: usize| {
        let diag = if r == s { MASS * omega * omega } else { 0.0 };
        (k[(r, s)] - diag, omega * c[(r, s)])
    };
    let det = sub(mul(m(0, 0), m(1, 1)), mul(m(0, 1), m(1, 0)));
    let x = div(sub(mul(m(1, 1), f[0]), mul(m(0, 1), f[1])), det);
    let y = div(sub(mul(m(0, 0), f[1]), mul(m(1, 0), f[0])), det);
    [x, y]
}

/// (d) A rotating unbalance `F_u (cos ωt, sin ωt)` (F_u = 40 N, 2 % of the 2 kN static load,
/// e.g. 1.5 kg at 0.18 mm) on the loaded journal: the steady orbit stays bounded, and its
/// synchronous component (Fourier coefficient at ω over 10 revolutions after 0.15 s of
/// settling) matches the linearized prediction `(K − ω²M + iωC)⁻¹ F̂` with the film's K and C
/// at the static eccentricity. The orbit's radius (0.64 µm) is 5 % of the distance to the
/// wall `c(1 − ε)`; the film's cubic terms change the synchronous response by the square
/// of that (~0.2 %); bound 0.5 % (measured 6.9e-4).
#[test]
fn unbalanced_journal_orbit_matches_linear_prediction() {
    let w = 2000.0;
    let fu = 40.0;
    let (model, b, body) =
        journal_model(move |t| Vec3::new(fu * (SPIN * t).cos(), fu * (SPIN * t).sin() - w, 0.0));
    let opts = SimulationOptions {
        rtol: 1e-9,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &opts).unwrap();
    let t0 = 0.15;
    sim.advance_to(t0).unwrap();
    let period = 2.0 * PI / SPIN;
    let revs = 10;
    let n = 400 * revs;
    let dt = revs as f64 * period / n as f64;
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        sim.advance_to(t0 + (k + 1) as f64 * dt).unwrap();
        samples.push((sim.t(), sim.body(body).position));
    }
    let mean = samples.iter().map(|s| s.1).sum::<Vec3>() / n as f64;
    let radius = samples
        .iter()
        .map(|s| (s.1 - mean).norm())
        .fold(0.0, f64::max);
    // X̂ = (2/N) Σ (x − x̄) e^{−iωt} (rectangle rule over whole periods: exact for the
    // harmonics below the 200th).
    let mut xh = [(0.0, 0.0); 2];
    for (t, p) in &samples {
        let (s, c) = (SPIN * t).sin_cos();
        for (k, v) in [(p - mean).x, (p - mean).y].iter().enumerate() {
            xh[k].0 += 2.0 / n as f64 * v * c;
            xh[k].1 -= 2.0 / n as f64 * v * s;
        }
    }
    // The linear prediction at the static eccentricity.
    let l = b.film(&mean, &Vec3::zeros(), SPIN);
    let (k, c) = (-l.d_position, -l.d_velocity);
    let pred = linear_orbit(&k, &c, SPIN, [(fu, 0.0), (0.0, -fu)]);
    let diff = ((xh[0].0 - pred[0].0).powi(2)
        + (xh[0].1 - pred[0].1).powi(2)
        + (xh[1].0 - pred[1].0).powi(2)
        + (xh[1].1 - pred[1].1).powi(2))
    .sqrt();
    let size =
        (pred[0].0.powi(2) + pred[0].1.powi(2) + pred[1].0.powi(2) + pred[1].1.powi(2)).sqrt();
    println!(
        "orbit: radius {:.4} µm about ε {:.5}; synchronous x {:.4} µm, y {:.4} µm (linear {:.4}, {:.4}); difference {:.2e} of the prediction",
        radius * 1e6,
        mean.norm() / C,
        xh[0].0.hypot(xh[0].1) * 1e6,
        xh[1].0.hypot(xh[1].1) * 1e6,
        pred[0].0.hypot(pred[0].1) * 1e6,
        pred[1].0.hypot(pred[1].1) * 1e6,
        diff / size
    );
    assert!(
        radius < 0.1 * C,
        "the orbit is not bounded near the static point: {radius}"
    );
    assert!(diff < 5e-3 * size, "{diff:e} against {size:e}");
    let _ = Direction::Marker;
}

/// The steady position under a given load inverts Hamrock's closed forms: at ε = 0.1 ... 0.9
/// and both senses of rotation, the load `W = √(W_r² + W_t²)` applied in a direction gives
/// back ε and the attitude angle (the line of centres `φ` from the load, towards the sense of
/// rotation). Bound 1e-9: Newton stops at a force residual of 1e-10 |W|, and the relative
/// sensitivity `(W/ε) ∂ε/∂W` is at most 1 over this range (W grows like ε or faster).
#[test]
fn steady_position_inverts_hamrock() {
    let b = element();
    for &eps in &[0.1, 0.3, 0.6, 0.9] {
        for &omega in &[383.0, -250.0] {
            let (wr, wt) = hamrock(eps, omega);
            let w = wr.hypot(wt);
            for &load_angle in &[-PI / 2.0, 0.4] {
                let (u, _) = dirs(load_angle);
                // The film pushes the journal against the load it carries.
                let e = b
                    .steady_position(&(-u * w), omega)
                    .expect("a steady position");
                let eps_found = e.norm() / C;
                let phi_h = (PI * (1.0 - eps * eps).sqrt() / (4.0 * eps)).atan();
                let phi = u.cross(&e).z.atan2(u.dot(&e)) * omega.signum();
                assert!(
                    (eps_found - eps).abs() < 1e-9 && (phi - phi_h).abs() < 1e-9,
                    "ε {eps} ω {omega}: found ε {eps_found}, attitude {phi} vs {phi_h}"
                );
                let f = b.film(&e, &Vec3::zeros(), omega).force();
                assert!((f + u * w).norm() < 1e-9 * w);
            }
        }
    }
    assert_eq!(
        b.steady_position(&Vec3::zeros(), 383.0),
        Some(Vec3::zeros())
    );
    assert_eq!(b.steady_position(&Vec3::new(1.0, 0.0, 0.0), 0.0), None);
    assert_eq!(
        b.steady_position(&Vec3::new(f64::NAN, 0.0, 0.0), 383.0),
        None
    );
}
