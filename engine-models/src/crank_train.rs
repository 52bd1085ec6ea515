//! Crank-train builder: crankshaft, conrods, pistons, main bearings and gas forces from a
//! small description (DESIGN.md §8).
//!
//! Geometry: the crank axis is global x, cylinders point up (+z towards the head). The crank
//! angle `α` is the rotation of the crankshaft about +x, zero with cylinder 1's pin at the top.
//! Cylinder `k`'s pin leads cylinder 1's by its throw angle `θ_k`: it is at
//! `p = (x_k, −r sin(α + θ_k), r cos(α + θ_k))`, at the top (TDC) when `α + θ_k = 0 mod 2π`,
//! and its piston is at `z = r cos(α + θ_k) + sqrt(l² − r² sin²(α + θ_k))`.
//!
//! Joints per cylinder, free of redundancy (seed 002, Table 2): big end revolute about x, small
//! end in-line (the conrod's small end on the gudgeon-pin axis: two lateral translations), piston
//! translational along the cylinder axis. The crankshaft turns in one revolute main bearing.

use crate::gas::{GasForce, PressureTrace};
use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, MarkerId, ModelBuilder};
use mbd_joints::{Joint, JointKind, Primitive};
use std::f64::consts::PI;
use std::sync::Arc;

/// A rigid segment of the crankshaft (journal, web-and-pin, flywheel) with its centre on the
/// spin axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftSegment {
    /// Position of its centre along the crank axis, m.
    pub x: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Polar moment of inertia about the crank axis, kg m².
    pub polar: f64,
    /// Transverse moment of inertia about its own centre, kg m².
    pub transverse: f64,
}

/// A crank-train description. All SI.
#[derive(Debug, Clone, PartialEq)]
pub struct CrankTrain {
    /// Crank radius (half the stroke), m.
    pub crank_radius: f64,
    /// Conrod length between pin centres, m.
    pub conrod_length: f64,
    /// Bore, m.
    pub bore: f64,
    /// Crank-pin positions along the crank axis, m, one per cylinder.
    pub pin_x: Vec<f64>,
    /// Throw angles, rad: the crank angle of cylinder k's pin relative to cylinder 1's.
    pub throw: Vec<f64>,
    /// Crank angle of each cylinder's firing TDC within the 720° cycle, rad.
    pub firing: Vec<f64>,
    /// Conrod mass, kg (centre at mid-length).
    pub conrod_mass: f64,
    /// Conrod inertia about its centre, body axes (x = pin axis, z = along the rod), kg m².
    pub conrod_inertia: Vec3,
    /// Piston mass, kg (centre at the gudgeon pin).
    pub piston_mass: f64,
    /// Piston inertia, kg m².
    pub piston_inertia: Vec3,
    /// The crankshaft's segments (flywheel included), rigidly joined.
    pub segments: Vec<ShaftSegment>,
    /// Crank speed at the start, rad/s.
    pub initial_speed: f64,
    /// Crank angle at the start, rad (0: cylinder 1 at its TDC).
    pub initial_angle: f64,
    /// Viscous load on the crank, N m s/rad.
    pub load_damping: f64,
    /// Crankcase pressure, Pa (gauge zero = 0).
    pub crankcase_pressure: f64,
}

impl CrankTrain {
    /// The rigid four-cylinder crank train of `shared/BENCHMARKS.md`: r = 41.5 mm,
    /// l = 140 mm, bore 80 mm, pitch 90 mm, throws 0-180-180-0°, firing 1-3-4-2, 3600 rpm.
    pub fn benchmark_four_cylinder() -> Self {
        let deg = |d: f64| d.to_radians();
        let mut segments = Vec::new();
        for k in 0..5 {
            segments.push(ShaftSegment {
                x: 0.09 * k as f64,
                mass: 1.2,
                polar: 5.4e-4,
                transverse: 3.6e-4,
            });
        }
        for k in 0..4 {
            segments.push(ShaftSegment {
                x: 0.045 + 0.09 * k as f64,
                mass: 2.5,
                polar: 3.0e-3,
                transverse: 2.0e-3,
            });
        }
        segments.push(ShaftSegment {
            x: 0.42,
            mass: 10.0,
            polar: 0.07,
            transverse: 0.036,
        });
        let l = 0.14;
        CrankTrain {
            crank_radius: 0.0415,
            conrod_length: l,
            bore: 0.08,
            pin_x: (0..4).map(|k| 0.045 + 0.09 * k as f64).collect(),
            throw: vec![0.0, deg(180.0), deg(180.0), 0.0],
            firing: vec![0.0, deg(540.0), deg(180.0), deg(360.0)],
            conrod_mass: 0.9,
            conrod_inertia: Vec3::new(0.9 * l * l / 12.0, 0.9 * l * l / 12.0, 4.5e-5),
            piston_mass: 0.65,
            piston_inertia: Vec3::new(5.25e-4, 5.25e-4, 5.2e-4),
            segments,
            initial_speed: 3600.0 * 2.0 * PI / 60.0,
            initial_angle: 0.0,
            load_damping: 0.16110,
            crankcase_pressure: 0.0,
        }
    }

    /// Number of cylinders.
    pub fn n_cylinders(&self) -> usize {
        self.pin_x.len()
    }

    /// Closed-form piston height of cylinder `k` (m above the crank axis) at crank angle `α`.
    pub fn piston_height(&self, k: usize, alpha: f64) -> f64 {
        let (r, l) = (self.crank_radius, self.conrod_length);
        let a = alpha + self.throw[k];
        r * a.cos() + (l * l - (r * a.sin()).powi(2)).sqrt()
    }

    /// Mass, centre (x on the axis) and inertia (body frame: z along the crank axis) of the
    /// rigid crankshaft.
    fn shaft_mass_properties(&self) -> (f64, f64, Mat3) {
        let m: f64 = self.segments.iter().map(|s| s.mass).sum();
        let xc = self.segments.iter().map(|s| s.mass * s.x).sum::<f64>() / m;
        let polar: f64 = self.segments.iter().map(|s| s.polar).sum();
        let transverse: f64 = self
            .segments
            .iter()
            .map(|s| s.transverse + s.mass * (s.x - xc).powi(2))
            .sum();
        (
            m,
            xc,
            Mat3::from_diagonal(&Vec3::new(transverse, transverse, polar)),
        )
    }

    /// Add the rigid crank train to `mb`, with gas forces from `trace` on every piston and the
    /// viscous load on the crank.
    pub fn add_rigid(
        &self,
        mb: &mut ModelBuilder,
        trace: Arc<dyn PressureTrace>,
    ) -> Result<CrankTrainParts, String> {
        let n = self.n_cylinders();
        if self.throw.len() != n || self.firing.len() != n {
            return Err(format!(
                "{n} crank pins but {} throws and {} firing angles",
                self.throw.len(),
                self.firing.len()
            ));
        }
        let (r, l) = (self.crank_radius, self.conrod_length);
        if !(r > 0.0 && l > r) {
            return Err(format!(
                "need 0 < crank radius < conrod length, got r = {r} m, l = {l} m"
            ));
        }
        let (m, xc, inertia) = self.shaft_mass_properties();
        // Crank body frame: z along global x (the spin axis), x towards cylinder 1's pin.
        let a0 = self.initial_angle;
        let spin = Rot3::from_axis_angle(&Vec3::x_axis(), a0);
        let base =
            Rot3::from_matrix_unchecked(Mat3::from_columns(&[Vec3::z(), -Vec3::y(), Vec3::x()]));
        let crank = mb.add_body(
            Body::new("crankshaft", m, inertia)
                .at(Vec3::new(xc, 0.0, 0.0))
                .oriented(spin * base)
                .with_angular_velocity(Vec3::new(self.initial_speed, 0.0, 0.0)),
        );
        let axis_frame = Frame {
            origin: Vec3::zeros(),
            rotation: base,
        };
        let ground_axis = mb.add_marker("block.crank_axis", BodyRef::Ground, axis_frame);
        let crank_axis = mb.add_marker(
            "crankshaft.axis",
            BodyRef::Body(crank),
            Frame::at(Vec3::new(0.0, 0.0, -xc)),
        );
        mb.add_constraint(Joint::revolute("main_bearing", ground_axis, crank_axis));
        let speed = self.load_damping;
        mb.add_force(Applied::torque(
            "load",
            crank_axis,
            Direction::Global,
            move |_, mk| {
                let w = mk.body.omega();
                Vec3::new(-speed * w.x, 0.0, 0.0)
            },
        ));
        let mut pistons = Vec::with_capacity(n);
        let mut conrods = Vec::with_capacity(n);
        for k in 0..n {
            let c = k + 1;
            let a = a0 + self.throw[k];
            let pin = Vec3::new(self.pin_x[k], -r * a.sin(), r * a.cos());
            let z_piston = self.piston_height(k, a0);
            let small = Vec3::new(self.pin_x[k], 0.0, z_piston);
            // Conrod: body z from the big end to the small end, x along the pin axis.
            let along = (small - pin).normalize();
            let rod_rot = Rot3::from_matrix_unchecked(Mat3::from_columns(&[
                Vec3::x(),
                along.cross(&Vec3::x()),
                along,
            ]));
            let conrod = mb.add_body(
                Body::new(
                    format!("conrod{c}"),
                    self.conrod_mass,
                    Mat3::from_diagonal(&self.conrod_inertia),
                )
                .at(0.5 * (pin + small))
                .oriented(rod_rot),
            );
            let piston = mb.add_body(
                Body::new(
                    format!("piston{c}"),
                    self.piston_mass,
                    Mat3::from_diagonal(&self.piston_inertia),
                )
                .at(small),
            );
            let pin_axis = Frame::with_z_axis(Vec3::zeros(), Vec3::x()).expect("unit axis");
            let crank_pin = mb.add_marker_global(
                format!("crankshaft.pin{c}"),
                BodyRef::Body(crank),
                Frame {
                    origin: pin,
                    ..pin_axis
                },
            );
            let big_end = mb.add_marker_global(
                format!("conrod{c}.big_end"),
                BodyRef::Body(conrod),
                Frame {
                    origin: pin,
                    ..pin_axis
                },
            );
            let small_end = mb.add_marker_global(
                format!("conrod{c}.small_end"),
                BodyRef::Body(conrod),
                Frame {
                    origin: small,
                    ..pin_axis
                },
            );
            let gudgeon = mb.add_marker_global(
                format!("piston{c}.pin"),
                BodyRef::Body(piston),
                Frame {
                    origin: small,
                    ..pin_axis
                },
            );
            let bore_axis = Frame::at(Vec3::new(self.pin_x[k], 0.0, 0.0));
            let cylinder = mb.add_marker(format!("block.cylinder{c}"), BodyRef::Ground, bore_axis);
            let skirt = mb.add_marker_global(
                format!("piston{c}.skirt"),
                BodyRef::Body(piston),
                Frame {
                    origin: small,
                    ..bore_axis
                },
            );
            mb.add_constraint(Joint::revolute(format!("big_end{c}"), crank_pin, big_end));
            mb.add_constraint(Joint::from_primitives(
                format!("small_end{c}"),
                JointKind::Cylindrical,
                gudgeon,
                small_end,
                vec![Primitive::InLine],
            ));
            mb.add_constraint(Joint::translational(
                format!("cylinder{c}"),
                cylinder,
                skirt,
            ));
            mb.add_force(GasForce::new(
                format!("gas{c}"),
                ground_axis,
                crank_axis,
                skirt,
                cylinder,
                self.bore,
                self.firing[k],
                self.crankcase_pressure,
                trace.clone(),
            ));
            pistons.push(piston);
            conrods.push(conrod);
        }
        Ok(CrankTrainParts {
            crankshaft: crank,
            pistons,
            conrods,
            crank_axis_block: ground_axis,
            crank_axis,
        })
    }
}

/// The bodies and key markers of a built crank train.
#[derive(Debug, Clone)]
pub struct CrankTrainParts {
    /// The rigid crankshaft with flywheel.
    pub crankshaft: BodyId,
    /// Pistons, by cylinder.
    pub pistons: Vec<BodyId>,
    /// Conrods, by cylinder.
    pub conrods: Vec<BodyId>,
    /// Marker on the block on the crank axis (z along the axis, x up).
    pub crank_axis_block: MarkerId,
    /// Marker on the crankshaft on the crank axis.
    pub crank_axis: MarkerId,
}
