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

use crate::block::Block;
use crate::gas::{GasForce, GaussianPressure, PressureTrace};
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
    /// Which joints hold each conrod.
    pub conrod_joints: ConrodJoints,
    /// Where the block-side markers go: ground, or the block body of a mounted engine.
    pub block: Block,
}

/// How a conrod is joined to its crank pin and piston; both sets remove exactly the degrees
/// of freedom that leave one per crank train, without redundancy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConrodJoints {
    /// Big end revolute on the crank pin, small end in-line on the gudgeon pin
    /// (`shared/BENCHMARKS.md`).
    BigEndRevolute,
    /// Seed 002 Table 2: small end revolute on the piston, big end in-line on the crank-pin
    /// axis (the conrod may slide along a bending pin without over-constraining it).
    SmallEndRevolute,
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
            conrod_joints: ConrodJoints::BigEndRevolute,
            block: Block::Ground,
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
    pub(crate) fn shaft_mass_properties(&self) -> (f64, f64, Mat3) {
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

    fn check(&self) -> Result<(), String> {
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
        Ok(())
    }

    /// Crank body frame: z along global x (the spin axis), x towards cylinder 1's pin.
    fn base() -> Rot3 {
        Rot3::from_matrix_unchecked(Mat3::from_columns(&[Vec3::z(), -Vec3::y(), Vec3::x()]))
    }

    /// A shaft body with its centre on the axis at `x`, spinning at the initial speed.
    pub(crate) fn shaft_body(
        &self,
        mb: &mut ModelBuilder,
        name: String,
        mass: f64,
        x: f64,
        inertia: Mat3,
    ) -> BodyId {
        let spin = Rot3::from_axis_angle(&Vec3::x_axis(), self.initial_angle);
        mb.add_body(
            Body::new(name, mass, inertia)
                .at(Vec3::new(x, 0.0, 0.0))
                .oriented(spin * Self::base())
                .with_angular_velocity(Vec3::new(self.initial_speed, 0.0, 0.0)),
        )
    }

    /// The main bearing of shaft body `body` at axial position `x`: a revolute joint to the
    /// block; returns the block marker and the shaft marker (both with z along the axis).
    pub(crate) fn main_bearing(
        &self,
        mb: &mut ModelBuilder,
        name: &str,
        body: BodyId,
        x: f64,
    ) -> (MarkerId, MarkerId) {
        let frame = Frame {
            origin: Vec3::new(x, 0.0, 0.0),
            rotation: Self::base(),
        };
        let block = self.block.marker(mb, format!("block.{name}"), frame);
        let shaft = mb.add_marker_global(
            format!("{}.{name}", mb_body_name(mb, body)),
            BodyRef::Body(body),
            frame,
        );
        mb.add_constraint(Joint::revolute(name.to_string(), block, shaft));
        (block, shaft)
    }

    /// The viscous load `−c ω` about the axis on the shaft body of `marker`.
    fn add_load(&self, mb: &mut ModelBuilder, marker: MarkerId) {
        let c = self.load_damping;
        mb.add_force(Applied::torque(
            "load",
            marker,
            Direction::Global,
            move |_, mk| Vec3::new(-c * mk.body.omega().x, 0.0, 0.0),
        ));
    }

    /// Conrod, piston, their joints and the gas force of cylinder `k` on shaft body `crank`;
    /// the crank angle for the pressure is that of `angle_marker` about `angle_axis`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_cylinder(
        &self,
        mb: &mut ModelBuilder,
        k: usize,
        crank: BodyId,
        angle_axis: MarkerId,
        angle_marker: MarkerId,
        trace: &Arc<dyn PressureTrace>,
        decorate: &dyn Fn(GasForce) -> GasForce,
        parts: &mut CrankTrainParts,
    ) {
        let (r, c) = (self.crank_radius, k + 1);
        let a = self.initial_angle + self.throw[k];
        let pin = Vec3::new(self.pin_x[k], -r * a.sin(), r * a.cos());
        let small = Vec3::new(
            self.pin_x[k],
            0.0,
            self.piston_height(k, self.initial_angle),
        );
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
        let at = |origin| Frame { origin, ..pin_axis };
        let shaft_name = mb_body_name(mb, crank);
        let crank_pin = mb.add_marker_global(
            format!("{shaft_name}.pin{c}"),
            BodyRef::Body(crank),
            at(pin),
        );
        let big_end =
            mb.add_marker_global(format!("conrod{c}.big_end"), BodyRef::Body(conrod), at(pin));
        let small_end = mb.add_marker_global(
            format!("conrod{c}.small_end"),
            BodyRef::Body(conrod),
            at(small),
        );
        let gudgeon =
            mb.add_marker_global(format!("piston{c}.pin"), BodyRef::Body(piston), at(small));
        let bore_axis = Frame::at(Vec3::new(self.pin_x[k], 0.0, 0.0));
        let cylinder = self
            .block
            .marker(mb, format!("block.cylinder{c}"), bore_axis);
        let skirt = mb.add_marker_global(
            format!("piston{c}.skirt"),
            BodyRef::Body(piston),
            Frame {
                origin: small,
                ..bore_axis
            },
        );
        match self.conrod_joints {
            ConrodJoints::BigEndRevolute => {
                mb.add_constraint(Joint::revolute(format!("big_end{c}"), crank_pin, big_end));
                mb.add_constraint(Joint::from_primitives(
                    format!("small_end{c}"),
                    JointKind::Cylindrical,
                    gudgeon,
                    small_end,
                    vec![Primitive::InLine],
                ));
            }
            ConrodJoints::SmallEndRevolute => {
                mb.add_constraint(Joint::revolute(format!("small_end{c}"), gudgeon, small_end));
                mb.add_constraint(Joint::from_primitives(
                    format!("big_end{c}"),
                    JointKind::Cylindrical,
                    crank_pin,
                    big_end,
                    vec![Primitive::InLine],
                ));
            }
        }
        mb.add_constraint(Joint::translational(
            format!("cylinder{c}"),
            cylinder,
            skirt,
        ));
        let gas = GasForce::new(
            format!("gas{c}"),
            angle_axis,
            angle_marker,
            skirt,
            cylinder,
            self.bore,
            self.firing[k],
            self.crankcase_pressure,
            trace.clone(),
        );
        mb.add_force(decorate(gas));
        parts.cylinders.push((skirt, cylinder));
        parts.pistons.push(piston);
        parts.conrods.push(conrod);
    }

    /// Add the rigid four-cylinder benchmark model of `shared/BENCHMARKS.md` to `mb`:
    /// [`CrankTrain::benchmark_four_cylinder`] with the benchmark's Gaussian gas pressure.
    pub fn add_benchmark_rigid(mb: &mut ModelBuilder) -> Result<CrankTrainParts, String> {
        Self::benchmark_four_cylinder().add_rigid(mb, Arc::new(GaussianPressure::benchmark()))
    }

    /// Add the elastic four-cylinder benchmark model of `shared/BENCHMARKS.md` to `mb`: the
    /// rigid one's shaft in nine segments joined by [`ShaftElasticity::benchmark`] elements,
    /// every journal (x = 0, 0.09, ..., 0.36 m) in its own main bearing.
    pub fn add_benchmark_elastic(mb: &mut ModelBuilder) -> Result<CrankTrainParts, String> {
        let journals: Vec<f64> = (0..5).map(|k| 0.09 * k as f64).collect();
        Self::benchmark_four_cylinder().add_elastic(
            mb,
            Arc::new(GaussianPressure::benchmark()),
            &journals,
            &ShaftElasticity::benchmark(),
        )
    }

    /// Add the crank train with a rigid crankshaft (one body, flywheel included) to `mb`, with
    /// gas forces from `trace` on every piston and the viscous load on the crank.
    pub fn add_rigid(
        &self,
        mb: &mut ModelBuilder,
        trace: Arc<dyn PressureTrace>,
    ) -> Result<CrankTrainParts, String> {
        self.add_rigid_traces(mb, &vec![trace; self.n_cylinders()])
    }

    /// [`CrankTrain::add_rigid`] with cylinder `k`'s gas force from `traces[k]` (a weak
    /// cylinder, a cylinder-to-cylinder spread); one trace per cylinder.
    pub fn add_rigid_traces(
        &self,
        mb: &mut ModelBuilder,
        traces: &[Arc<dyn PressureTrace>],
    ) -> Result<CrankTrainParts, String> {
        self.check()?;
        if traces.len() != self.n_cylinders() {
            return Err(format!(
                "{} pressure traces for {} cylinders",
                traces.len(),
                self.n_cylinders()
            ));
        }
        let (m, xc, inertia) = self.shaft_mass_properties();
        let crank = self.shaft_body(mb, "crankshaft".into(), m, xc, inertia);
        let (block, shaft) = self.main_bearing(mb, "main_bearing", crank, 0.0);
        self.add_load(mb, shaft);
        let mut parts = CrankTrainParts {
            shaft: vec![crank],
            pistons: vec![],
            conrods: vec![],
            crank_axis_block: block,
            crank_axis: shaft,
            elastic: vec![],
            cylinders: vec![],
        };
        for (k, trace) in traces.iter().enumerate() {
            self.add_cylinder(mb, k, crank, block, shaft, trace, &|g| g, &mut parts);
        }
        Ok(parts)
    }

    /// Add the crank train with an elastic crankshaft: every segment of
    /// [`CrankTrain::segments`] but the last a rigid body (the last, the flywheel, rigid on
    /// the segment before it), consecutive segments joined by six-component linear elastic
    /// elements (`mbd_beams::Bushing`) at the mid-points between their centres, every
    /// journal (segments at the positions `journal_x`) in its own main bearing, the load on
    /// the last journal, and each cylinder's gas-force crank angle that of its own pin
    /// segment (`shared/BENCHMARKS.md`, elastic case).
    pub fn add_elastic(
        &self,
        mb: &mut ModelBuilder,
        trace: Arc<dyn PressureTrace>,
        journal_x: &[f64],
        elastic: &ShaftElasticity,
    ) -> Result<CrankTrainParts, String> {
        self.check()?;
        let (flywheel, shaft) = self.segments.split_last().ok_or("no shaft segments")?;
        let mut order: Vec<&ShaftSegment> = shaft.iter().collect();
        order.sort_by(|a, b| a.x.total_cmp(&b.x));
        let last = order.len() - 1;
        let mut bodies = Vec::with_capacity(order.len());
        for (k, seg) in order.iter().enumerate() {
            let name = format!("shaft{}", k + 1);
            if k == last {
                // The last segment carries the flywheel.
                let m = seg.mass + flywheel.mass;
                let xc = (seg.mass * seg.x + flywheel.mass * flywheel.x) / m;
                let tr = seg.transverse
                    + seg.mass * (seg.x - xc).powi(2)
                    + flywheel.transverse
                    + flywheel.mass * (flywheel.x - xc).powi(2);
                let inertia = Mat3::from_diagonal(&Vec3::new(tr, tr, seg.polar + flywheel.polar));
                bodies.push(self.shaft_body(mb, name, m, xc, inertia));
            } else {
                let inertia =
                    Mat3::from_diagonal(&Vec3::new(seg.transverse, seg.transverse, seg.polar));
                bodies.push(self.shaft_body(mb, name, seg.mass, seg.x, inertia));
            }
        }
        let mut parts = CrankTrainParts {
            shaft: bodies.clone(),
            pistons: vec![],
            conrods: vec![],
            crank_axis_block: MarkerId(0),
            crank_axis: MarkerId(0),
            elastic: vec![],
            cylinders: vec![],
        };
        let frame_at = |x: f64| Frame {
            origin: Vec3::new(x, 0.0, 0.0),
            rotation: Self::base(),
        };
        for k in 0..last {
            let xm = 0.5 * (order[k].x + order[k + 1].x);
            let name = format!("shaft_elastic{}", k + 1);
            let j = mb.add_marker_global(
                format!("shaft{}.{name}", k + 1),
                BodyRef::Body(bodies[k]),
                frame_at(xm),
            );
            let i = mb.add_marker_global(
                format!("shaft{}.{name}", k + 2),
                BodyRef::Body(bodies[k + 1]),
                frame_at(xm),
            );
            let props =
                mbd_beams::BushingProperties::new(elastic.translational, elastic.rotational)
                    .with_damping(
                        elastic.translational * elastic.damping_time,
                        elastic.rotational * elastic.damping_time,
                    );
            mb.add_force(mbd_beams::Bushing::new(name, i, j, props).map_err(|e| e.to_string())?);
            parts.elastic.push((bodies[k], bodies[k + 1]));
        }
        let mut bearings = Vec::new();
        for (k, (b, seg)) in bodies.iter().zip(&order).enumerate() {
            if journal_x.iter().any(|x| (x - seg.x).abs() < 1e-9) {
                let name = format!("main_bearing{}", bearings.len() + 1);
                let (block, shaft) = self.main_bearing(mb, &name, *b, seg.x);
                if k == last {
                    // The load acts on the flywheel end.
                    self.add_load(mb, shaft);
                }
                bearings.push((block, shaft));
            }
        }
        let &(block, shaft) = bearings
            .first()
            .ok_or("no journal among the shaft segments")?;
        parts.crank_axis_block = block;
        parts.crank_axis = shaft;
        for k in 0..self.n_cylinders() {
            // The pin segment of cylinder k: the shaft body whose segment sits at pin_x[k].
            let seg = order
                .iter()
                .position(|s| (s.x - self.pin_x[k]).abs() < 1e-9)
                .ok_or(format!("no shaft segment at the pin of cylinder {}", k + 1))?;
            let body = bodies[seg];
            let axis =
                self.block
                    .marker(mb, format!("block.angle{}", k + 1), frame_at(self.pin_x[k]));
            let pointer = mb.add_marker_global(
                format!("shaft{}.angle{}", seg + 1, k + 1),
                BodyRef::Body(body),
                Frame {
                    origin: Vec3::new(self.pin_x[k], 0.0, 0.0),
                    rotation: Rot3::from_axis_angle(&Vec3::x_axis(), self.initial_angle)
                        * Self::base(),
                },
            );
            self.add_cylinder(mb, k, body, axis, pointer, &trace, &|g| g, &mut parts);
        }
        Ok(parts)
    }
}

/// Name of a body already added to a builder.
fn mb_body_name(mb: &ModelBuilder, b: BodyId) -> String {
    mb.body(b).name.clone()
}

/// The six-component elastic elements of an elastic crankshaft (in each element's frame: z
/// along the crank axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftElasticity {
    /// Translational stiffness along x, y, z, N/m.
    pub translational: Vec3,
    /// Bending (x, y) and torsional (z) stiffness, N m/rad.
    pub rotational: Vec3,
    /// Damping as a multiple of the stiffness, s.
    pub damping_time: f64,
}

impl ShaftElasticity {
    /// The benchmark's elements: torsion and bending 1e5 N m/rad, translation 1e8 N/m,
    /// damping 1e-5 s times the stiffness.
    pub fn benchmark() -> Self {
        ShaftElasticity {
            translational: Vec3::repeat(1e8),
            rotational: Vec3::repeat(1e5),
            damping_time: 1e-5,
        }
    }
}

/// The bodies and key markers of a built crank train.
#[derive(Debug, Clone)]
pub struct CrankTrainParts {
    /// The crankshaft: one body when rigid, the segments in axial order when elastic (the
    /// last carries the flywheel).
    pub shaft: Vec<BodyId>,
    /// Pistons, by cylinder.
    pub pistons: Vec<BodyId>,
    /// Conrods, by cylinder.
    pub conrods: Vec<BodyId>,
    /// Marker on the block on the crank axis at the first main bearing (z along the axis,
    /// x up).
    pub crank_axis_block: MarkerId,
    /// Marker on the shaft at the first main bearing.
    pub crank_axis: MarkerId,
    /// Pairs of shaft bodies joined by elastic elements.
    pub elastic: Vec<(BodyId, BodyId)>,
    /// Per cylinder: the piston skirt marker and the block's cylinder marker (z along the
    /// bore towards the head).
    pub cylinders: Vec<(MarkerId, MarkerId)>,
}
