//! User constraints from the registry, used from RON.

mod common;

use mbd_core::Simulation;
use mbd_model::{ErrorKind, Registry, UserConstraintArgs, load_str};

const PUCK: &str = r#"(
    format: 1,
    gravity: (0.0, 0.0, -9.81),
    bodies: [(name: "puck", mass: 0.2, inertia: Diagonal(1e-4, 1e-4, 2e-4),
              position: (0.0, 0.0, 0.3), orientation: Global,
              velocity: (x: 1.0, y: 0.0))],
    markers: [(name: "puck.centre", body: "puck", origin: (0.0, 0.0, 0.0)),
              (name: "ground.floor", body: "ground", origin: (0.0, 0.0, 0.0))],
    joints: [User(type: "height", name: "hover", i: "puck.centre", j: "ground.floor",
                  params: {"height": 0.25})],
    solver: (end_time: 0.2, output_step: 0.01, rtol: 1e-9),
)"#;

/// A free puck held 0.25 m above the floor by the user constraint: assembly moves it down from 0.3 m,
/// gravity is carried by the constraint, and it slides on at its stated 1 m/s.
#[test]
fn user_constraint_holds_its_height_from_ron() {
    let loaded = load_str(PUCK, "puck.ron", &common::registry()).unwrap();
    let r = mbd_core::assembly::check(&loaded.model, 0.0);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    assert_eq!((r.n_equations, r.dof), (1, 5));
    let puck = loaded.model.body_id("puck").unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    sim.advance_to(0.2).unwrap();
    let s = sim.body(puck);
    assert!((s.position.z - 0.25).abs() < 1e-9, "z = {}", s.position.z);
    assert!((s.position.x - 0.2).abs() < 1e-7, "x = {}", s.position.x);
    let w = sim.reaction(0);
    assert!((w.force.z.abs() - 0.2 * 9.81).abs() < 1e-6, "{:?}", w);
}

#[test]
fn unknown_type_lists_the_registered_names() {
    let registry = common::registry().with("fixed_distance", |_: &UserConstraintArgs| {
        Err("not used".to_string())
    });
    let src = PUCK.replace("\"height\", name", "\"hieght\", name");
    let e = load_str(&src, "puck.ron", &registry).err().unwrap();
    assert_eq!(e.kind(), ErrorKind::UnknownUserType);
    let help = e.help_text().unwrap();
    assert!(help.contains("did you mean \"height\"?"), "{help}");
    assert!(help.contains("\"fixed_distance\", \"height\""), "{help}");
    let e = load_str(PUCK, "puck.ron", &Registry::new()).err().unwrap();
    assert!(
        e.help_text()
            .unwrap()
            .contains("no user constraint types are registered"),
        "{e}"
    );
    assert_eq!(e.spec_path(), Some("joints[0].type"));
}

#[test]
fn constructor_errors_and_panics_become_load_errors() {
    let src = PUCK.replace("{\"height\": 0.25}", "{}");
    let e = load_str(&src, "puck.ron", &common::registry())
        .err()
        .unwrap();
    assert_eq!(e.kind(), ErrorKind::UserConstraint);
    assert!(
        e.to_string()
            .contains("needs parameter \"height\" (params is empty)"),
        "{e}"
    );
    // At the (empty) `params` map, where the parameter is missing.
    assert_eq!((e.line(), e.column()), (Some(10), Some(27)));
    assert_eq!(e.spec_path(), Some("joints[0].params"));

    let panicky = Registry::new().with("height", |_: &UserConstraintArgs| panic!("oops"));
    let e = load_str(PUCK, "puck.ron", &panicky).err().unwrap();
    assert!(e.to_string().contains("its constructor panicked"), "{e}");
}

#[test]
fn registry_names_are_sorted_and_replaceable() {
    let mut r = Registry::new();
    r.register("b", |_: &UserConstraintArgs| Err("b".to_string()));
    r.register("a", |_: &UserConstraintArgs| Err("a".to_string()));
    r.register("b", |_: &UserConstraintArgs| Err("b2".to_string()));
    assert_eq!(r.names().collect::<Vec<_>>(), ["a", "b"]);
    assert!(r.contains("a") && !r.contains("c"));
    assert_eq!(format!("{r:?}"), r#"{"a", "b"}"#);
}

/// The worked user primitive of `docs/extending.md` (`examples::fixed_distance`), registered
/// under a name and used from RON: a ball on a massless 0.8 m rod, released at 60°, swings
/// with the point-mass period `4 K(sin 30°) sqrt(L/g)` = 1.9255896 s.
#[test]
fn worked_fixed_distance_primitive_from_ron() {
    let registry = Registry::new().with("fixed_distance", |args: &UserConstraintArgs| {
        let length = args.param("length")?;
        let j = args.j()?;
        let c = examples::fixed_distance::FixedDistance::new(args.name, args.i()?, j, length)?;
        Ok(Box::new(c) as Box<dyn mbd_core::constraint::Constraint>)
    });
    let src = r#"(
        format: 1,
        gravity: (0.0, -9.81, 0.0),
        bodies: [(name: "ball", mass: 0.5, inertia: Diagonal(2e-4, 2e-4, 2e-4),
                  position: (0.6928203230275509, -0.4, 0.0), orientation: Global)],
        markers: [(name: "ground.pivot", body: "ground", origin: (0.0, 0.0, 0.0)),
                  (name: "ball.centre", body: "ball", origin: (0.0, 0.0, 0.0))],
        joints: [User(type: "fixed_distance", name: "rod", i: "ground.pivot", j: "ball.centre",
                      params: {"length": 0.8})],
        solver: (end_time: 2.0, output_step: 0.001, rtol: 1e-10),
    )"#;
    let loaded = load_str(src, "rod.ron", &registry).unwrap();
    let ball = loaded.model.body_id("ball").unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    // The first two downward crossings of the vertical are one period apart.
    let (mut last, mut crossings) = (f64::NAN, vec![]);
    for k in 1..=4000 {
        let t = k as f64 * 1e-3;
        sim.advance_to(t).unwrap();
        let x = sim.body(ball).position.x;
        if last > 0.0 && x <= 0.0 {
            crossings.push(t - 1e-3 * x / (x - last));
        }
        last = x;
    }
    let period = crossings[1] - crossings[0];
    assert!((period / 1.925589641 - 1.0).abs() < 1e-6, "period {period}");
}

/// A slider on a rail and a wheel on a bearing, for constructors that read several markers
/// and joints by name.
const RAIL: &str = r#"(
    format: 1,
    gravity: (0.0, 0.0, 0.0),
    bodies: [(name: "wheel", mass: 1.0, inertia: Diagonal(1e-3, 1e-3, 2e-3),
              position: (0.0, 0.0, 0.0), orientation: Global),
             (name: "slider", mass: 2.0, inertia: Diagonal(1e-3, 1e-3, 1e-3),
              position: (0.5, 0.04, 0.0), orientation: Global)],
    markers: [(name: "ground.axle", body: "ground", origin: (0.0, 0.0, 0.0)),
              (name: "wheel.hub", body: "wheel", origin: (0.0, 0.0, 0.0)),
              (name: "ground.rail", body: "ground", origin: (0.0, 0.04, 0.0),
               z_axis: (1.0, 0.0, 0.0)),
              (name: "slider.shoe", body: "slider", origin: (0.1, 0.0, 0.0),
               z_axis: (1.0, 0.0, 0.0))],
    joints: [Revolute(name: "bearing", i: "ground.axle", j: "wheel.hub"),
             Translational(name: "slide", i: "ground.rail", j: "slider.shoe"),
             User(type: "probe", name: "mesh", joints: ["bearing", "slide"],
                  markers: ["wheel.hub", "slider.shoe", "ground.rail"],
                  params: {"radius": 0.04})],
    solver: (end_time: 0.1, output_step: 0.01),
)"#;

/// What the `probe` constructor saw, as text.
fn probe_registry(seen: std::sync::Arc<std::sync::Mutex<String>>) -> Registry {
    Registry::new().with("probe", move |args: &UserConstraintArgs| {
        let (bearing, slide) = (args.joint(0)?, args.joint(1)?);
        let shoe = args.frame(args.marker(1)?);
        *seen.lock().unwrap() = format!(
            "i {:?} j {:?}; markers {}; joints {} {} {:?}-{:?}, {} {}; radius {} ratio {}; shoe {} at ({:.3}, {:.3}, {:.3}) local x {:.3}, z axis x {:.3}",
            args.i,
            args.j,
            args.markers.len(),
            bearing.name,
            bearing.kind,
            bearing.i,
            bearing.j,
            slide.name,
            slide.kind,
            args.param("radius")?,
            args.param_or("ratio", 1.5),
            shoe.name,
            shoe.initial.origin.x,
            shoe.initial.origin.y,
            shoe.initial.origin.z,
            shoe.local.origin.x,
            (shoe.initial.rotation * mbd_core::math::Vec3::z()).x,
        );
        args.only_params(&["radius", "ratio"])?;
        let gear = mbd_joints::Coupler::new(
            args.name,
            vec![
                mbd_joints::CouplerTerm::new(
                    bearing.i,
                    bearing.j,
                    mbd_joints::JointCoordinate::Rotation,
                    args.positive_param("radius", None)?,
                ),
                mbd_joints::CouplerTerm::new(
                    slide.i,
                    slide.j,
                    mbd_joints::JointCoordinate::Translation,
                    -1.0,
                ),
            ],
            0.0,
        )?;
        Ok(Box::new(gear))
    })
}

/// A user constructor gets the `joints` by name with their markers, the `markers` list, every
/// marker's frame (on its body and at the stated initial position: the shoe 0.1 m ahead of
/// the slider's centre of mass at x = 0.5 m, its z axis along global x), the parameters with
/// a default for an absent one, and its constraint is built and assembled.
#[test]
fn constructors_read_joints_markers_frames_and_defaults() {
    let seen = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let loaded = load_str(RAIL, "rail.ron", &probe_registry(seen.clone())).unwrap();
    assert_eq!(
        *seen.lock().unwrap(),
        "i None j None; markers 3; joints bearing Revolute MarkerId(0)-MarkerId(1), slide \
         Translational; radius 0.04 ratio 1.5; shoe slider.shoe at (0.600, 0.040, 0.000) \
         local x 0.100, z axis x 1.000"
    );
    let r = mbd_core::assembly::check(&loaded.model, 0.0);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    // Revolute 5 + translational 5 + the rack 1 of 12 coordinates: one freedom left.
    assert_eq!((r.n_equations, r.dof), (11, 1));
}

/// A constructor's refusal points at the entry it is about: the parameter's value, the
/// unknown parameter's key, the missing `joints` entry; an unknown joint name gets a
/// did-you-mean.
#[test]
fn constructor_errors_point_at_the_offending_entry() {
    let seen = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let registry = probe_registry(seen);
    let at = |src: &str| {
        let e = load_str(src, "rail.ron", &registry).err().unwrap();
        (
            e.spec_path().map(str::to_string),
            e.to_string(),
            e.help_text().map(str::to_string),
        )
    };
    let (path, msg, _) = at(&RAIL.replace("{\"radius\": 0.04}", "{\"radius\": -0.04}"));
    assert_eq!(
        path.as_deref(),
        Some("joints[2].params{\"radius\"}"),
        "{msg}"
    );
    assert!(
        msg.contains("parameter \"radius\" must be positive, got -0.04"),
        "{msg}"
    );
    let (path, msg, _) =
        at(&RAIL.replace("{\"radius\": 0.04}", "{\"radius\": 0.04, \"raito\": 2.0}"));
    assert_eq!(
        path.as_deref(),
        Some("joints[2].params{\"raito\"}"),
        "{msg}"
    );
    assert!(msg.contains("unknown parameter \"raito\""), "{msg}");
    let (path, msg, _) = at(&RAIL.replace("[\"bearing\", \"slide\"]", "[\"bearing\"]"));
    assert_eq!(path.as_deref(), Some("joints[2].joints"), "{msg}");
    assert!(
        msg.contains("needs at least 2 entries in `joints`, got 1"),
        "{msg}"
    );
    let (path, msg, help) =
        at(&RAIL.replace("[\"bearing\", \"slide\"]", "[\"bearing\", \"slyde\"]"));
    assert_eq!(path.as_deref(), Some("joints[2].joints[1]"), "{msg}");
    assert!(msg.contains("unknown joint \"slyde\""), "{msg}");
    assert!(help.unwrap().contains("did you mean \"slide\"?"));
    let (path, msg, _) = at(&RAIL.replace("\"ground.rail\"]", "\"ground.rial\"]"));
    assert_eq!(path.as_deref(), Some("joints[2].markers[2]"), "{msg}");
}
