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
    assert_eq!((e.line(), e.column()), (Some(9), Some(14)));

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
        let c = examples::fixed_distance::FixedDistance::new(args.name, args.i, j, length)?;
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
