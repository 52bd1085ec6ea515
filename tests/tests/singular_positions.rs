//! The N-four-bar mechanism of the IFToMM benchmark library (problem A02,
//! `examples::parallelogram`): 40 parallelogram loops that are all flat whenever the rockers
//! are horizontal, where the constraint Jacobian loses one rank per loop.

use examples::parallelogram::{n_four_bar, reference_angles, reference_tip};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Frame, Rot3, Vec3};
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::{DisplacementMotion, Distance, Joint};

/// Runs the 40-loop mechanism at `rtol` to `t_end`, sampling every 0.05 s (the benchmark's
/// 400 output steps over 20 s), and returns the largest distance of the tip `B_0` from the
/// rigid parallelogram's, m, and the time reached (or the error).
fn tip_error(rtol: f64, t_end: f64) -> (f64, f64, Option<String>) {
    loops_tip_error(40, rtol, t_end)
}

/// [`tip_error`] for `n` loops (0: the first rocker alone, a pendulum going over the top).
fn loops_tip_error(n: usize, rtol: f64, t_end: f64) -> (f64, f64, Option<String>) {
    let (model, ids) = n_four_bar(n).unwrap();
    let mut sim = match Simulation::new(
        &model,
        &SimulationOptions {
            rtol,
            ..Default::default()
        },
    ) {
        Ok(s) => s,
        Err(e) => return (f64::NAN, 0.0, Some(e.to_string())),
    };
    let n_out = (t_end / 0.05).round() as usize;
    let times: Vec<f64> = (1..=n_out).map(|k| k as f64 * 0.05).collect();
    let reference = reference_angles(n, &times, 100_000);
    let mut worst: f64 = 0.0;
    for (t, (phi, _)) in times.iter().zip(&reference) {
        if let Err(e) = sim.advance_to(*t) {
            return (worst, sim.t(), Some(e.to_string()));
        }
        let b = sim.body(ids.rocker0);
        // B_0: the rocker's tip, half a length along its body x axis from the centre.
        let tip = b.position + b.orientation * Vec3::new(0.5, 0.0, 0.0);
        let (x, y) = reference_tip(*phi);
        worst = worst.max(((tip.x - x).powi(2) + (tip.y - y).powi(2)).sqrt());
    }
    (worst, sim.t(), None)
}

/// The tolerance table (issue 17 item 4), measured over the benchmark's 20 s:
///
/// | rtol | tip `B_0` error |
/// |---|---|
/// | 1e-6 | 0.358 m |
/// | 1e-8 | 1.76e-3 m |
/// | 1e-10 | 1.47e-4 m |
/// | 1e-12 | 6.3e-7 m |
///
/// Every run passes all the flat positions of 20 s (φ turns through 0 and π about 2 times a
/// second; at each, every loop is flat and `Φ_q` loses 40 ranks). Before the round-off
/// floors of the tolerances (`mbd_core::round_off`) the runs at 1e-10 and 1e-12 stopped
/// 2 and 7 ms before the first flat position (0.7196 s and 0.7147 s), their Newton
/// iterations stalled at round-off. The error is the phase error of the whole mechanism;
/// the flat passages make it larger than on a smooth motion (the target, 1e-3 m at
/// 1e-8, is not reached). The bounds are 1.5x to 3x the measured errors (the passages are
/// sensitive to the last bit of any change: variants of the floor moved the 1e-8 error
/// between 1.8e-3 and 1.4e-2 m), and the error must fall at least 3x per 100x tolerance
/// (measured 12x to 230x).
///
/// Why 1e-3 m at 1e-8 is out of reach: the rockers pass over the top at 1 rad/s, close to
/// the separatrix of a pendulum, where the period is very sensitive to the energy, so the
/// phase error of the motion itself is large. The first rocker alone (no loop, no singular
/// position; `n_four_bar(0)`, 20 turns in 20 s) is 4.7e-3 m off at 1e-8; the 40 loops,
/// flat positions and all, must not be worse than that.
#[test]
fn n_four_bar_passes_the_flat_positions_at_every_tolerance() {
    let (alone, _, failure) = loops_tip_error(0, 1e-8, 20.0);
    assert!(failure.is_none(), "{failure:?}");
    println!("rtol 1e-8, the first rocker alone: tip error {alone:.2e} m");
    let mut last = f64::INFINITY;
    for (rtol, bound) in [(1e-6, 0.54), (1e-8, 5e-3), (1e-10, 4.5e-4), (1e-12, 2e-6)] {
        let (error, reached, failure) = tip_error(rtol, 20.0);
        println!("rtol {rtol:e}: tip error {error:.2e} m, reached {reached} s");
        assert!(failure.is_none(), "rtol {rtol:e}: {failure:?}");
        assert!(error < bound, "rtol {rtol:e}: tip error {error} m");
        if rtol == 1e-8 {
            assert!(error < alone, "{error} m with 40 loops, {alone} m alone");
        }
        assert!(
            error < last / 3.0,
            "rtol {rtol:e}: {error} m after {last} m"
        );
        last = error;
    }
}

/// A slider-crank driven through its dead centre by a prescribed slider displacement
/// (crank `r` = 0.1 m about global z at the origin, a distance link `l` = 0.3 m from the
/// crank tip to a slider on the x axis, `s = √(l² − r²) + v t`, v = 0.1 m/s): the slider
/// cannot pass `r + l`, reached at `t* = (r + l − √(l² − r²))/v` = 1.1716 s, where the
/// crank and the link are aligned and `Φ_q` loses a rank (the crank turns infinitely fast
/// as `t → t*`). The run must stop there, and say why: the time, and the equations whose
/// rows have become dependent.
#[test]
fn a_failure_at_a_dead_centre_names_the_dependent_rows() {
    let (r, l, v) = (0.1f64, 0.3f64, 0.1);
    let x0 = (l * l - r * r).sqrt();
    let t_dead = (r + l - x0) / v;
    let mut mb = ModelBuilder::new();
    let up = Rot3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
    let crank = mb.add_body(
        Body::new("crank", 1.0, cuboid_inertia(1.0, r, 0.01, 0.01))
            .at(Vec3::new(0.0, 0.5 * r, 0.0))
            .oriented(up),
    );
    let pivot = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    let foot = mb.add_marker(
        "crank.foot",
        BodyRef::Body(crank),
        Frame::at(Vec3::new(-0.5 * r, 0.0, 0.0)),
    );
    let tip = mb.add_marker(
        "crank.tip",
        BodyRef::Body(crank),
        Frame::at(Vec3::new(0.5 * r, 0.0, 0.0)),
    );
    mb.add_constraint(Joint::revolute("main", pivot, foot));
    let slider = mb.add_body(
        Body::new("slider", 1.0, cuboid_inertia(1.0, 0.05, 0.05, 0.05)).at(Vec3::new(x0, 0.0, 0.0)),
    );
    let line = Frame::with_z_axis(Vec3::zeros(), Vec3::x()).unwrap();
    let gi = mb.add_marker_global("ground.line", BodyRef::Ground, line);
    let sj = mb.add_marker_global(
        "slider.line",
        BodyRef::Body(slider),
        Frame::with_z_axis(Vec3::new(x0, 0.0, 0.0), Vec3::x()).unwrap(),
    );
    mb.add_constraint(Joint::translational("guide", gi, sj));
    mb.add_constraint(DisplacementMotion::new("stroke", gi, sj, move |t| {
        [x0 + v * t, v, 0.0]
    }));
    let pin = mb.add_marker("slider.pin", BodyRef::Body(slider), Frame::identity());
    mb.add_constraint(Distance::new("link", tip, pin, l).unwrap());
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-8,
            ..Default::default()
        },
    )
    .unwrap();
    let mut failure = None;
    for k in 1..=150 {
        if let Err(e) = sim.advance_to(k as f64 * 0.01) {
            failure = Some(e.to_string());
            break;
        }
    }
    let failure = failure.expect("the slider cannot pass the dead centre");
    let reached = sim.t();
    println!("dead centre at {t_dead} s; stopped at {reached} s: {failure}");
    assert!(
        reached > t_dead - 0.01 && reached <= t_dead + 1e-9,
        "stopped at {reached} s, dead centre at {t_dead} s"
    );
    assert!(failure.contains("singular position"), "{failure}");
    assert!(failure.contains("\"link\" (equation 1)"), "{failure}");
    assert!(failure.contains(&format!("t = {reached} s")), "{failure}");
}
