//! The two user primitives of `docs/extending.md` run from RON on cases with closed forms
//! (their derivatives are checked in `tests/check.rs`).

use mbd_core::Simulation;
use tests::{mean_period, pendulum_period, zero_crossings};

fn load(file: &str) -> mbd_model::LoadedModel {
    let path = format!("{}/models/{file}", env!("CARGO_MANIFEST_DIR"));
    mbd_model::load_file(&path, &user_primitives::registry()).unwrap()
}

/// Runs `loaded` to its end time, sampling channel `name` at every output step.
fn channel(loaded: &mbd_model::LoadedModel, name: &str) -> (Vec<f64>, Vec<f64>) {
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let k = sim.channel_names().iter().position(|n| n == name).unwrap();
    let (mut t, mut v, mut row) = (vec![], vec![], vec![]);
    let steps = (loaded.end_time / loaded.output_step).round() as usize;
    for s in 1..=steps {
        sim.advance_to(s as f64 * loaded.output_step).unwrap();
        row.clear();
        sim.channel_values(&mut row);
        t.push(sim.t());
        v.push(row[k]);
    }
    (t, v)
}

/// The bead on the tilted ring (from RON, `on_circle`): a pendulum in `g cos 30°`, released
/// 40° from the lowest point, period `4 K(sin 20°) sqrt(R / (g cos 30°))` = 1.572052811 s.
/// Bound 1e-6 relative: the run at rtol 1e-10 and the crossing interpolation between 1 ms
/// samples (error O(Δt²) ~ 1e-7 per crossing, averaged over two periods) are both smaller.
#[test]
fn bead_on_a_tilted_ring_has_the_pendulum_period() {
    let loaded = load("bead_on_tilted_circle.ron");
    let (t, angle) = channel(&loaded, "wire.angle");
    // The lowest point is at −90° on the ring.
    let from_bottom: Vec<f64> = angle
        .iter()
        .map(|a| a + std::f64::consts::FRAC_PI_2)
        .collect();
    let period = mean_period(&zero_crossings(&t, &from_bottom, 1.0)).unwrap();
    let (g, r, tilt, amplitude) = (9.81, 0.5, 30f64.to_radians(), 40f64.to_radians());
    let exact = pendulum_period((g * tilt.cos() / r).sqrt(), amplitude);
    let err = (period / exact - 1.0).abs();
    println!(
        "bead on a tilted ring: period {period:.9} s, exact {exact:.9} s, rel. error {err:.1e}"
    );
    assert!(err < 1e-6, "{period} vs {exact}");
}

/// The rack on a spring (from RON, `rack` reading two joints by name): the mesh adds the
/// pinion's `J / r²` to the rack's mass, `f = sqrt(k / (m + J / r²)) / 2π` = 3.948148225 Hz.
/// From the run (travel channel, 0.5 ms samples, 7 periods: bound 1e-6 relative) and from
/// `mbd_core::linear::modes` about the static equilibrium (exact for this linear system:
/// bound 1e-9, round-off of the eigenproblem).
#[test]
fn rack_on_a_spring_has_the_closed_form_frequency() {
    let loaded = load("rack_on_spring.ron");
    let (k, m, j, r): (f64, f64, f64, f64) = (2000.0, 2.0, 2e-3, 0.04);
    let exact = (k / (m + j / (r * r))).sqrt() / (2.0 * std::f64::consts::PI);
    let (t, travel) = channel(&loaded, "mesh.travel");
    // The rack starts 10 mm past the spring's free length: it swings about travel −10 mm.
    let about_rest: Vec<f64> = travel.iter().map(|s| s + 0.01).collect();
    let f_run = 1.0 / mean_period(&zero_crossings(&t, &about_rest, 1.0)).unwrap();
    let (_, angle) = channel(&loaded, "mesh.pinion_angle");
    let mesh_err = travel
        .iter()
        .zip(&angle)
        .fold(0.0f64, |e, (s, a)| e.max((s - r * a).abs()));
    let point = mbd_core::linear::static_equilibrium(&loaded.model, 0.0).unwrap();
    let modes = mbd_core::linear::modes(&loaded.model, &point).unwrap();
    assert_eq!(modes.dof, 1);
    let f_modes = modes.modes[0].frequency_hz;
    let (e_run, e_modes) = ((f_run / exact - 1.0).abs(), (f_modes / exact - 1.0).abs());
    println!(
        "rack on a spring: run {f_run:.9} Hz, modes {f_modes:.9} Hz, exact {exact:.9} Hz; \
         rel. errors {e_run:.1e}, {e_modes:.1e}; mesh held to {mesh_err:.1e} m"
    );
    assert!(e_run < 1e-6, "{f_run} vs {exact}");
    assert!(e_modes < 1e-9, "{f_modes} vs {exact}");
    assert!(mesh_err < 1e-9, "{mesh_err}");
}

/// Without `radius`, `on_circle` takes the bead's stated distance from the ring's axis,
/// read from the marker frames: the stated position is then on the circle, and the
/// assembly leaves it in place.
#[test]
fn on_circle_radius_defaults_to_the_stated_position() {
    let path = format!(
        "{}/models/bead_on_tilted_circle.ron",
        env!("CARGO_MANIFEST_DIR")
    );
    let src = std::fs::read_to_string(path).unwrap();
    let src = src.replace("params: {\"radius\": 0.5}", "params: {}");
    let loaded = mbd_model::load_str(&src, "bead.ron", &user_primitives::registry()).unwrap();
    let sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let p = sim.body(loaded.model.body_id("bead").unwrap()).position;
    assert!((p.norm() - 0.5).abs() < 1e-12, "{}", p.norm());
    let e = mbd_model::load_str(
        &src.replace("params: {}", "params: {\"radius\": -0.5}"),
        "bead.ron",
        &user_primitives::registry(),
    )
    .err()
    .unwrap();
    assert_eq!(e.spec_path(), Some("joints[0].params{\"radius\"}"), "{e}");
}
