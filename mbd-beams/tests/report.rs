//! The output channels of every element: names in the order of the values, values equal to
//! the elements' own report methods.

mod common;

use common::{snapshot, two_bodies};
use mbd_beams::{
    Beam, BeamSection, Bushing, BushingProperties, Impact, ImpactProperties,
    RotationalSpringDamper, TranslationalSpringDamper,
};
use mbd_core::force::ForceElement;
use mbd_core::math::Vec3;

#[test]
fn channels_match_the_report_methods() {
    let tb = two_bodies();
    let snap = snapshot(&tb.states);
    let kin = snap.kinematics(&tb.model);
    let beam = Beam::new(
        "pin",
        tb.i,
        tb.j,
        0.3,
        BeamSection::circular(2.1e11, 8.1e10, 0.02),
    )
    .unwrap();
    let bushing = Bushing::new(
        "mount",
        tb.i,
        tb.j,
        BushingProperties::new(Vec3::repeat(1e5), Vec3::repeat(1e3)),
    )
    .unwrap();
    let spring = TranslationalSpringDamper::new("spring", tb.i, tb.j, 100.0, 1.0, 0.1).unwrap();
    let torsion = RotationalSpringDamper::new("torsion", tb.i, tb.j, 10.0, 0.1, 0.0).unwrap();
    let impact = Impact::new(
        "stop",
        tb.i,
        tb.j,
        ImpactProperties {
            stiffness: 1e6,
            exponent: 1.5,
            damping: 10.0,
            penetration: 1e-3,
            trigger: 1.0,
        },
    )
    .unwrap();
    let elements: [(&dyn ForceElement, usize); 5] = [
        (&beam, 12),
        (&bushing, 12),
        (&spring, 3),
        (&torsion, 3),
        (&impact, 3),
    ];
    for (e, n) in elements {
        let names = e.channel_names();
        let mut row = Vec::new();
        e.channel_values(&kin, &mut row);
        assert_eq!((names.len(), row.len()), (n, n), "{names:?}");
        assert!(row.iter().all(|v| v.is_finite()));
    }
    let mut row = Vec::new();
    beam.channel_values(&kin, &mut row);
    assert_eq!(beam.channel_names()[0], "pin.dx");
    assert_eq!(beam.channel_names()[11], "pin.tz");
    assert_eq!(row[..6], beam.deformation(&kin));
    let w = beam.load_on_i(&kin);
    assert_eq!(row[6..9], *w.force.as_slice());
    assert_eq!(row[9..], *w.torque.as_slice());
    let mut row = Vec::new();
    impact.channel_values(&kin, &mut row);
    assert_eq!(
        impact.channel_names(),
        ["stop.gap", "stop.rate", "stop.force"]
    );
    assert_eq!(row[2], impact.contact_force(&kin));
    let mut row = Vec::new();
    spring.channel_values(&kin, &mut row);
    assert_eq!(row[2], spring.force_on_i(&kin));
    let mut row = Vec::new();
    torsion.channel_values(&kin, &mut row);
    assert_eq!(row[2], torsion.torque_on_i(&kin));
}
