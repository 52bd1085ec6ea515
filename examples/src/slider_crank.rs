//! The slider-crank of `shared/BENCHMARKS.md`, built in 3-D.
//!
//! Crank about global z at the origin, slider on the global x axis, top dead centre at
//! crank angle 0 (pin at `(r, 0, 0)`, slider at `(r + l, 0, 0)`). To keep the closed loop
//! free of redundant equations the big end is an in-line primitive on the crank-pin axis
//! (as seed 002, Table 2): main bearing revolute (5) + crank-pin in-line (2) + gudgeon-pin
//! revolute (5) + slider translational (5) = 17 equations on 18 coordinates, one freedom.

use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, ModelError};
use mbd_joints::{AngleMotion, Joint, JointKind};

/// Dimensions and mass properties, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliderCrank {
    /// Crank radius, m.
    pub crank_radius: f64,
    /// Conrod length between pin centres, m.
    pub conrod_length: f64,
    /// Crank mass, kg (centre of mass on the main-bearing axis).
    pub crank_mass: f64,
    /// Crank inertia about its axis, kg m².
    pub crank_inertia: f64,
    /// Conrod mass, kg (centre of mass at mid-length).
    pub conrod_mass: f64,
    /// Conrod centroidal inertia about the axis normal to the plane, kg m².
    pub conrod_inertia: f64,
    /// Slider mass, kg.
    pub slider_mass: f64,
    /// Initial (or prescribed) crank speed, rad/s.
    pub crank_speed: f64,
}

impl Default for SliderCrank {
    /// The benchmark's values: r = 0.05 m, l = 0.2 m, 1.0 / 0.5 / 0.3 kg, 100 rad/s.
    fn default() -> Self {
        SliderCrank {
            crank_radius: 0.05,
            conrod_length: 0.2,
            crank_mass: 1.0,
            crank_inertia: 0.001,
            conrod_mass: 0.5,
            conrod_inertia: 0.002,
            slider_mass: 0.3,
            crank_speed: 100.0,
        }
    }
}

/// How the crank moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// Free: the crank starts at `crank_speed` and the mechanism coasts.
    Free,
    /// The crank angle is prescribed, `φ = crank_speed · t`.
    ConstantSpeed,
}

/// The bodies of a built slider-crank.
#[derive(Debug, Clone, Copy)]
pub struct SliderCrankBodies {
    /// The crank.
    pub crank: BodyId,
    /// The connecting rod.
    pub conrod: BodyId,
    /// The slider (piston).
    pub slider: BodyId,
}

/// Slider-crank kinetic energy at top dead centre for the crank speed `w` (J): the slider is
/// at rest and the conrod turns about the gudgeon pin at `w r / l`.
pub fn kinetic_energy_at_tdc(p: &SliderCrank) -> f64 {
    let (r, l, w) = (p.crank_radius, p.conrod_length, p.crank_speed);
    let w_rod = w * r / l;
    0.5 * p.crank_inertia * w * w
        + 0.5 * p.conrod_mass * (0.5 * w * r).powi(2)
        + 0.5 * p.conrod_inertia * w_rod * w_rod
}

impl SliderCrank {
    /// Closed-form piston position for crank angle `phi` (rad):
    /// `x = r cos φ + sqrt(l² − r² sin² φ)`, m.
    pub fn piston_position(&self, phi: f64) -> f64 {
        let (r, l) = (self.crank_radius, self.conrod_length);
        r * phi.cos() + (l * l - (r * phi.sin()).powi(2)).sqrt()
    }

    /// Build the model at top dead centre, without gravity.
    pub fn build(&self, drive: Drive) -> Result<(Model, SliderCrankBodies), ModelError> {
        let (r, l) = (self.crank_radius, self.conrod_length);
        let mut mb = ModelBuilder::new();
        let mut crank_body = Body::new(
            "crank",
            self.crank_mass,
            Mat3::from_diagonal(&Vec3::new(0.6, 0.6, 1.0)) * self.crank_inertia,
        );
        if drive == Drive::Free {
            crank_body = crank_body.with_angular_velocity(Vec3::new(0.0, 0.0, self.crank_speed));
        }
        let crank = mb.add_body(crank_body);
        // Conrod along body x; a slender rod's inertia about its own axis is small.
        let ic = self.conrod_inertia;
        let conrod = mb.add_body(
            Body::new(
                "conrod",
                self.conrod_mass,
                Mat3::from_diagonal(&Vec3::new(0.01 * ic, ic, ic)),
            )
            .at(Vec3::new(r + 0.5 * l, 0.0, 0.0)),
        );
        let slider = mb.add_body(
            Body::new("slider", self.slider_mass, Mat3::identity() * 1e-4).at(Vec3::new(
                r + l,
                0.0,
                0.0,
            )),
        );
        let (g, c, k, s) = (
            BodyRef::Ground,
            BodyRef::Body(crank),
            BodyRef::Body(conrod),
            BodyRef::Body(slider),
        );
        let main_g = mb.add_marker("ground.main", g, Frame::identity());
        let main_c = mb.add_marker("crank.main", c, Frame::identity());
        let pin_c = mb.add_marker("crank.pin", c, Frame::at(Vec3::new(r, 0.0, 0.0)));
        let big_end = mb.add_marker(
            "conrod.big_end",
            k,
            Frame::at(Vec3::new(-0.5 * l, 0.0, 0.0)),
        );
        let small_end = mb.add_marker(
            "conrod.small_end",
            k,
            Frame::at(Vec3::new(0.5 * l, 0.0, 0.0)),
        );
        let gudgeon = mb.add_marker("slider.pin", s, Frame::identity());
        let line = Frame::with_z_axis(Vec3::zeros(), Vec3::x()).expect("unit axis");
        let slide_g = mb.add_marker_global("ground.slide", g, line);
        let slide_s = mb.add_marker_global(
            "slider.slide",
            s,
            Frame {
                origin: Vec3::new(r + l, 0.0, 0.0),
                ..line
            },
        );
        mb.add_constraint(Joint::revolute("main_bearing", main_g, main_c));
        mb.add_constraint(Joint::from_primitives(
            "crankpin",
            JointKind::Cylindrical,
            pin_c,
            big_end,
            vec![mbd_joints::Primitive::InLine],
        ));
        mb.add_constraint(Joint::revolute("gudgeon_pin", small_end, gudgeon));
        mb.add_constraint(Joint::translational("slider", slide_g, slide_s));
        if drive == Drive::ConstantSpeed {
            mb.add_constraint(AngleMotion::constant_speed(
                "crank_drive",
                main_g,
                main_c,
                0.0,
                self.crank_speed,
            ));
        }
        Ok((
            mb.build()?,
            SliderCrankBodies {
                crank,
                conrod,
                slider,
            },
        ))
    }
}

/// The crank angle (rad, in `(−π, π]`) of a crank whose body x axis points at the pin.
pub fn crank_angle(orientation: &mbd_core::math::Rot3) -> f64 {
    let x = orientation * Vec3::x();
    x.y.atan2(x.x)
}
