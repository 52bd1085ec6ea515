//! The seed's four-cylinder engine (seed 002 §3.5, Tables 1-2) from a RON description: the
//! crankshaft rigid, or elastic as lumped journals-with-webs joined through elastic crankpins
//! (Euler-Bernoulli beam fields, eq 8) with the flywheel on an elastic flange; pistons,
//! conrods and the cam gear joined as Table 2; main bearings as elastic supports; gas forces;
//! the starter (eq 18), Petroff bearing friction (eq 19) and a load torque.
//!
//! Axes as [`crate::crank_train`]: the crank axis is global +x (front at x = 0, flywheel at the
//! rear), cylinders point up (+z). Each shaft body's frame has z along the crank axis and x
//! towards cylinder 1's pin at crank angle 0; a part's inertia in the description is given in
//! the axes of seed Table 1 (listed per field below).
//!
//! **Elastic crankshaft.** Journal `k` (k = 1..=n+1, centre at `x = (k − 1) p` for the pitch
//! `p`) is one rigid body, with the webs beside it lumped into it (`shaft.web_width`
//! omitted, as the seed's) or, with `web_width`, each web a body of its own on the axis
//! joined to its journal by a web beam (section `web_width` × `web_thickness`, from the axis
//! out to the crank radius: its bending lets the pin move along the axis; the bundled
//! description has them); crank pin `k` (centre at `x = (k − ½) p`, radius `r` at its throw
//! angle) is a body joined to the web on each side by a beam field of the pin's section
//! reaching from the web's mid-plane to the pin's centre (length `t_web/2 + l_pin/2`,
//! Timoshenko shear 10/9: the pin is stubby).
//! The flywheel is a body on a beam of the flange's section from the last journal's rear face
//! to its centre. Every journal sits in a main bearing, one of them also the thrust bearing.
//!
//! **Main bearings** (`bearings.support`). `Hydrodynamic`: the
//! short-bearing oil film ([`mbd_beams::JournalBearing`]: wedge, squeeze, half-Sommerfeld
//! cavitation, its own π-film friction torque, so no Petroff element) between the journal
//! centre and a light shell node (`main_bearingK.shell`, `node_mass`), which a guide holds in
//! the bearing's plane without rotation and a radial bushing (`main_bearingK.housing`,
//! `housing_stiffness`, `housing_damping`) ties to the block: film and housing (shell, cap,
//! block) in series. The thrust journal carries two one-sided contacts on the block
//! (`thrust_front`, `thrust_rear`: `thrust_stiffness`, `thrust_damping` at 10 µm), `end_float`
//! apart: the shaft floats freely in between. `Linear`: the old linearized film-and-shell
//! spring ([`crate::bearing::MainBearing`]) with Petroff friction and an axial thrust spring
//! (an option; the bundled description is hydrodynamic).
//! The rigid crankshaft always runs in one revolute joint with Petroff friction.

use crate::bearing::SupportSpec;
use crate::block::Block;
use crate::crank_train::{ConrodJoints, CrankTrain, CrankTrainParts, ShaftSegment};
use crate::drive::StarterMotor;
use crate::gas::PressureTrace;
use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, MarkerId, ModelBuilder};
use mbd_joints::{Coupler, Joint};
use mbd_model::LoadError;
use mbd_model::locate::SpecPath;
use serde::Deserialize;
use std::f64::consts::PI;
use std::sync::Arc;

mod bearings;
mod crankshaft;
mod cylinder;

/// The seed engine's description, bundled: `engine-models/models/engine_1_8l.ron`.
pub const SEED_ENGINE_RON: &str = include_str!("../../models/engine_1_8l.ron");

/// Mass and principal inertias of a part, in the axes of seed Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// Mass, kg.
    pub mass: f64,
    /// `(Ixx, Iyy, Izz)` about the centre of mass, kg m² (Table 1 gives kg mm²).
    pub inertia: (f64, f64, f64),
}

/// Crankshaft geometry and material.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftGeometry {
    /// Main journal diameter, m (Petroff friction).
    pub journal_diameter: f64,
    /// Main journal (bearing) width, m.
    pub journal_width: f64,
    /// Crank-pin diameter, m (beam section).
    pub pin_diameter: f64,
    /// Crank-pin length between the webs, m.
    pub pin_length: f64,
    /// Web thickness along the axis, m.
    pub web_thickness: f64,
    /// Web width across the throw, m: with it, every web is a body joined to its journal by
    /// a web beam (module docs); without it (omitted), the webs are lumped into the journals
    /// (rigid webs).
    #[serde(default)]
    pub web_width: Option<f64>,
    /// Flange (rear spigot) diameter, m.
    pub flange_diameter: f64,
    /// Flywheel centre behind the last journal's centre, m.
    pub flywheel_offset: f64,
    /// Radius on the flywheel face where nodding is measured (the eddy-current probes), m.
    pub probe_radius: f64,
    /// Flywheel thickness, m (its clutch face is half of it behind the centre).
    pub flywheel_thickness: f64,
    /// Young's modulus, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus, Pa.
    pub shear_modulus: f64,
    /// Beam damping `D = c_ratio K`, s.
    pub c_ratio: f64,
}

/// Main bearings: the support of every journal, the thrust bearing and the lubricant.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingsSpec {
    /// Radial support of every journal: the oil film in series with the housing
    /// (`Hydrodynamic`), or a linear spring for both with Petroff friction (`Linear`).
    pub support: SupportSpec,
    /// Which journal (1-based) is also the thrust bearing.
    pub thrust_journal: usize,
    /// Axial stiffness of the thrust bearing, N/m: the spring of a `Linear` support, the
    /// contact stiffness of each thrust face of a `Hydrodynamic` one.
    pub thrust_stiffness: f64,
    /// Axial damping of the thrust bearing, N s/m (a thrust face's largest contact damping,
    /// reached at 10 µm penetration, with a `Hydrodynamic` support).
    pub thrust_damping: f64,
    /// Total axial clearance of the thrust bearing (end float), m; `Hydrodynamic` only (the
    /// shaft moves freely over it between the two thrust faces); 0 if omitted.
    #[serde(default)]
    pub end_float: Option<f64>,
    /// Oil dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Radial clearance, m.
    pub clearance: f64,
}

impl BearingsSpec {
    /// The film of one journal (radius and width from the shaft), π-film friction.
    pub fn film(&self, shaft: &ShaftGeometry) -> mbd_beams::JournalBearingProperties {
        mbd_beams::JournalBearingProperties::new(
            0.5 * shaft.journal_diameter,
            shaft.journal_width,
            self.clearance,
            self.viscosity,
        )
    }
}

/// The starter motor (eq 18): `T = T_stall (1 − ω/ω_free)` from t = 0 to `duration`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StarterSpec {
    /// Stall torque at the crank, N m.
    pub stall_torque: f64,
    /// Crank speed at which the torque vanishes, rad/s.
    pub free_speed: f64,
    /// Engagement time, s.
    pub duration: f64,
}

/// The resistive load `T = T_ref (ω/ω_ref)^n` against the rotation, on the flywheel.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Torque at the reference speed, N m.
    pub torque: f64,
    /// Reference speed, rpm.
    pub speed_rpm: f64,
    /// Exponent `n` (2: a hydraulic dynamometer).
    pub exponent: f64,
}

/// The four-stroke engine description of the module docs. Read it with
/// [`EngineSpec::from_ron`]; the seed's is [`EngineSpec::seed`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Name.
    pub name: String,
    /// Bore, m.
    pub bore: f64,
    /// Stroke, m (twice the crank radius).
    pub stroke: f64,
    /// Conrod length between pin centres, m.
    pub conrod_length: f64,
    /// Cylinder pitch (distance between crank pins), m.
    pub cylinder_pitch: f64,
    /// Throw angle of each cylinder's pin relative to cylinder 1's, degrees.
    pub throws_deg: Vec<f64>,
    /// Firing order, cylinder numbers from 1 (e.g. `[1, 3, 4, 2]`), evenly spaced over 720°.
    pub firing_order: Vec<usize>,
    /// Piston (Table 1 axes: z along the bore).
    pub piston: PartSpec,
    /// Conrod (Table 1 axes: y along the rod, x along the pin axis).
    pub conrod: PartSpec,
    /// Crank pin (z along its axis).
    pub crankpin: PartSpec,
    /// Main journal (z along the axis).
    pub journal: PartSpec,
    /// Web (z along the crank axis, y radial towards the pin); its centre of mass on the axis
    /// (counterweighted).
    pub web: PartSpec,
    /// Flywheel (z along the axis), clutch cover included.
    pub flywheel: PartSpec,
    /// Cam gear (z along its axis), driven 2:1 by a coupler.
    pub cam_gear: PartSpec,
    /// Crankshaft geometry and material.
    pub shaft: ShaftGeometry,
    /// Main bearings.
    pub bearings: BearingsSpec,
    /// Starter motor (none: a run that starts at speed).
    pub starter: Option<StarterSpec>,
    /// Combustion starts (cylinders fired instead of motored) at this time, s.
    pub ignition_time: f64,
    /// Resistive load.
    pub load: LoadSpec,
    /// Fuel governor (none: full fuel at every speed).
    pub governor: Option<GovernorSpec>,
}

/// A droop governor: full fuel up to `full_fuel_rpm`, none from `no_fuel_rpm`
/// ([`crate::gas::Governor`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct GovernorSpec {
    /// Highest speed with full fuel, rpm.
    pub full_fuel_rpm: f64,
    /// Lowest speed with no fuel, rpm.
    pub no_fuel_rpm: f64,
}

/// How the crankshaft is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crankshaft {
    /// One rigid body in one revolute main bearing.
    Rigid,
    /// Elastic crankpins between lumped journals and webs, elastic bearings (module docs).
    Elastic,
}

/// The gas pressure sources: fired and motored.
#[derive(Clone)]
pub struct Combustion {
    /// Pressure of a firing cylinder.
    pub fired: Arc<dyn PressureTrace>,
    /// Pressure of a motored cylinder (before ignition).
    pub motored: Arc<dyn PressureTrace>,
    /// Pressure scale per cylinder (1 = as the trace; 0.8 = a weak cylinder), by cylinder.
    pub scale: Vec<f64>,
}

/// What [`EngineSpec::build`] added.
#[derive(Debug, Clone)]
pub struct EngineParts {
    /// Pistons, conrods, cylinder markers, and the crank-angle markers of journal 1.
    pub crank_train: CrankTrainParts,
    /// Journal bodies (one, the whole shaft, when rigid).
    pub journals: Vec<BodyId>,
    /// Crank-pin bodies (empty when rigid).
    pub pins: Vec<BodyId>,
    /// The flywheel body (the shaft itself when rigid).
    pub flywheel: BodyId,
    /// The cam gear.
    pub cam_gear: BodyId,
    /// The flywheel's clutch face centre in the flywheel body's frame, m.
    pub face_centre: Vec3,
    /// The face normal (the spin axis) in the flywheel body's frame.
    pub face_normal: Vec3,
    /// The nodding probe's position on the block, global, m: on the face at the probe
    /// radius, above the axis.
    pub probe: Vec3,
}

fn err(src: &str, file: &str, path: SpecPath, msg: String) -> LoadError {
    LoadError::invalid_value(src, file, path, msg, "out of range")
}

impl EngineSpec {
    /// The seed's 1.81 L engine ([`SEED_ENGINE_RON`]).
    pub fn seed() -> Self {
        Self::from_ron(SEED_ENGINE_RON, "engine_1_8l.ron").expect("the bundled engine is valid")
    }

    /// Read and check a description; errors give the file, line and column.
    pub fn from_ron(src: &str, file: &str) -> Result<Self, LoadError> {
        let spec: EngineSpec = mbd_model::parse_ron(src, file)?;
        spec.validate()
            .map_err(|(path, msg)| err(src, file, path, msg))?;
        Ok(spec)
    }

    /// Read a description file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, Box<dyn std::error::Error>> {
        let src = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Ok(Self::from_ron(&src, &path.display().to_string())?)
    }

    fn validate(&self) -> Result<(), (SpecPath, String)> {
        let root = SpecPath::root();
        let positive = |path: SpecPath, v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((path, format!("{what} must be positive and finite, got {v}")))
            }
        };
        for (f, v) in [
            ("bore", self.bore),
            ("stroke", self.stroke),
            ("conrod_length", self.conrod_length),
            ("cylinder_pitch", self.cylinder_pitch),
        ] {
            positive(root.field(f), v, f)?;
        }
        if self.conrod_length <= 0.5 * self.stroke {
            return Err((
                root.field("conrod_length"),
                format!(
                    "the conrod ({} m) must be longer than the crank radius ({} m)",
                    self.conrod_length,
                    0.5 * self.stroke
                ),
            ));
        }
        let n = self.throws_deg.len();
        if n == 0 {
            return Err((root.field("throws_deg"), "no cylinders".into()));
        }
        let mut seen = vec![false; n];
        if self.firing_order.len() != n {
            return Err((
                root.field("firing_order"),
                format!(
                    "{n} throws but {} cylinders in the firing order",
                    self.firing_order.len()
                ),
            ));
        }
        for (k, &c) in self.firing_order.iter().enumerate() {
            if c == 0 || c > n || seen[c - 1] {
                return Err((
                    root.field("firing_order").index(k),
                    format!(
                        "the firing order must name each cylinder 1..={n} once; {c} is not valid here"
                    ),
                ));
            }
            seen[c - 1] = true;
        }
        for (name, p) in [
            ("piston", &self.piston),
            ("conrod", &self.conrod),
            ("crankpin", &self.crankpin),
            ("journal", &self.journal),
            ("web", &self.web),
            ("flywheel", &self.flywheel),
            ("cam_gear", &self.cam_gear),
        ] {
            positive(
                root.field(name).field("mass"),
                p.mass,
                &format!("{name} mass"),
            )?;
            let (a, b, c) = p.inertia;
            for v in [a, b, c] {
                positive(
                    root.field(name).field("inertia"),
                    v,
                    &format!("{name} inertia"),
                )?;
            }
            if a + b < c || b + c < a || a + c < b {
                return Err((
                    root.field(name).field("inertia"),
                    format!(
                        "{name} inertia ({a}, {b}, {c}) kg m² violates the triangle inequality"
                    ),
                ));
            }
        }
        let s = &self.shaft;
        let sp = root.field("shaft");
        for (f, v) in [
            ("journal_diameter", s.journal_diameter),
            ("journal_width", s.journal_width),
            ("pin_diameter", s.pin_diameter),
            ("pin_length", s.pin_length),
            ("web_thickness", s.web_thickness),
            ("flange_diameter", s.flange_diameter),
            ("flywheel_offset", s.flywheel_offset),
            ("probe_radius", s.probe_radius),
            ("flywheel_thickness", s.flywheel_thickness),
            ("youngs_modulus", s.youngs_modulus),
            ("shear_modulus", s.shear_modulus),
        ] {
            positive(sp.field(f), v, f)?;
        }
        if let Some(b) = s.web_width {
            positive(sp.field("web_width"), b, "web_width")?;
        }
        if !(s.c_ratio.is_finite() && s.c_ratio >= 0.0) {
            return Err((
                sp.field("c_ratio"),
                format!("c_ratio must not be negative, got {}", s.c_ratio),
            ));
        }
        let half = 0.5 * s.journal_width + s.web_thickness + 0.5 * s.pin_length;
        if half > 0.5 * self.cylinder_pitch + 1e-12 {
            return Err((
                sp.field("pin_length"),
                format!(
                    "half a journal, a web and half a pin ({half} m) do not fit in half the pitch ({} m)",
                    0.5 * self.cylinder_pitch
                ),
            ));
        }
        if s.flywheel_offset <= 0.5 * s.journal_width {
            return Err((
                sp.field("flywheel_offset"),
                "the flywheel must sit behind the last journal's rear face".into(),
            ));
        }
        let b = &self.bearings;
        let bp = root.field("bearings");
        b.support.check().map_err(|e| (bp.field("support"), e))?;
        if let Some(f) = b.end_float
            && !(f.is_finite() && f >= 0.0)
        {
            return Err((
                bp.field("end_float"),
                format!("end_float must be finite and not negative, got {f}"),
            ));
        }
        if b.thrust_journal == 0 || b.thrust_journal > n + 1 {
            return Err((
                bp.field("thrust_journal"),
                format!("journals are numbered 1..={}", n + 1),
            ));
        }
        for (f, v) in [
            ("thrust_stiffness", b.thrust_stiffness),
            ("viscosity", b.viscosity),
            ("clearance", b.clearance),
        ] {
            positive(bp.field(f), v, f)?;
        }
        if !(b.thrust_damping.is_finite() && b.thrust_damping >= 0.0) {
            return Err((
                bp.field("thrust_damping"),
                "thrust_damping must not be negative".into(),
            ));
        }
        if let Some(starter) = &self.starter {
            let st = root.field("starter");
            positive(
                st.field("stall_torque"),
                starter.stall_torque,
                "stall torque",
            )?;
            positive(st.field("free_speed"), starter.free_speed, "free speed")?;
            positive(st.field("duration"), starter.duration, "duration")?;
        }
        if !(self.ignition_time.is_finite() && self.ignition_time >= 0.0) {
            return Err((
                root.field("ignition_time"),
                "ignition_time must not be negative".into(),
            ));
        }
        let lp = root.field("load");
        if !(self.load.torque.is_finite() && self.load.torque >= 0.0) {
            return Err((
                lp.field("torque"),
                "the load torque must not be negative".into(),
            ));
        }
        positive(
            lp.field("speed_rpm"),
            self.load.speed_rpm,
            "reference speed",
        )?;
        positive(lp.field("exponent"), self.load.exponent, "exponent")?;
        if let Some(g) = &self.governor {
            let gp = root.field("governor");
            positive(gp.field("full_fuel_rpm"), g.full_fuel_rpm, "full_fuel_rpm")?;
            if !(g.no_fuel_rpm.is_finite() && g.no_fuel_rpm > g.full_fuel_rpm) {
                return Err((
                    gp.field("no_fuel_rpm"),
                    format!(
                        "no_fuel_rpm ({}) must exceed full_fuel_rpm ({})",
                        g.no_fuel_rpm, g.full_fuel_rpm
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Number of cylinders.
    pub fn n_cylinders(&self) -> usize {
        self.throws_deg.len()
    }

    /// Axial position of crank pin `k` (0-based), m.
    pub fn pin_x(&self, k: usize) -> f64 {
        (k as f64 + 0.5) * self.cylinder_pitch
    }

    /// Axial position of journal `k` (0-based), m.
    pub fn journal_x(&self, k: usize) -> f64 {
        k as f64 * self.cylinder_pitch
    }

    /// Crank angle of each cylinder's firing TDC within the 720° cycle, rad: the i-th
    /// cylinder of the firing order (from 0) fires at `i · 720°/n`. The throws must put that
    /// cylinder's pin at the top there (checked by the tests for the seed engine).
    pub fn firing_angles(&self) -> Vec<f64> {
        let n = self.n_cylinders();
        let mut out = vec![0.0; n];
        for (i, &c) in self.firing_order.iter().enumerate() {
            out[c - 1] = i as f64 * 4.0 * PI / n as f64;
        }
        out
    }

    /// The crank-train description (pistons, conrods, gas) for [`CrankTrain`]'s cylinder
    /// builder; `segments` are the rigid crankshaft's lumped parts.
    pub fn crank_train(&self) -> CrankTrain {
        let n = self.n_cylinders();
        let (c, p) = (&self.conrod, &self.piston);
        CrankTrain {
            crank_radius: 0.5 * self.stroke,
            conrod_length: self.conrod_length,
            bore: self.bore,
            pin_x: (0..n).map(|k| self.pin_x(k)).collect(),
            throw: self.throws_deg.iter().map(|d| d.to_radians()).collect(),
            firing: self.firing_angles(),
            conrod_mass: c.mass,
            // Table 1 conrod axes (x pin, y rod, z in-plane) to the builder's (x pin, z rod).
            conrod_inertia: Vec3::new(c.inertia.0, c.inertia.2, c.inertia.1),
            piston_mass: p.mass,
            piston_inertia: Vec3::new(p.inertia.0, p.inertia.1, p.inertia.2),
            segments: self.rigid_segments(),
            initial_speed: 0.0,
            initial_angle: 0.0,
            load_damping: 0.0,
            crankcase_pressure: 1.0e5,
            conrod_joints: ConrodJoints::SmallEndRevolute,
            block: Block::Ground,
        }
    }

    /// Lumped parts of the rigid crankshaft (journals, webs, pins, flywheel) as segments on the
    /// axis; a pin's `polar` includes `m r²`.
    fn rigid_segments(&self) -> Vec<ShaftSegment> {
        let n = self.n_cylinders();
        let r = 0.5 * self.stroke;
        let mut out = Vec::new();
        let seg = |x: f64, p: &PartSpec, extra_polar: f64| ShaftSegment {
            x,
            mass: p.mass,
            polar: p.inertia.2 + extra_polar,
            transverse: 0.5 * (p.inertia.0 + p.inertia.1),
        };
        for k in 0..=n {
            out.push(seg(self.journal_x(k), &self.journal, 0.0));
        }
        for k in 0..n {
            let d = 0.5 * (self.shaft.pin_length + self.shaft.web_thickness);
            out.push(seg(self.pin_x(k) - d, &self.web, 0.0));
            out.push(seg(self.pin_x(k) + d, &self.web, 0.0));
            out.push(seg(
                self.pin_x(k),
                &self.crankpin,
                self.crankpin.mass * r * r,
            ));
        }
        out.push(seg(self.flywheel_x(), &self.flywheel, 0.0));
        out
    }

    /// Axial position of the flywheel's centre, m.
    pub fn flywheel_x(&self) -> f64 {
        self.journal_x(self.n_cylinders()) + self.shaft.flywheel_offset
    }

    /// The nominal load torque at crank speed `omega` (rad/s), N m (positive: resisting).
    pub fn load_torque(&self, omega: f64) -> f64 {
        let w_ref = self.load.speed_rpm * PI / 30.0;
        self.load.torque * (omega.abs() / w_ref).powf(self.load.exponent) * omega.signum()
    }

    /// Add the engine to `mb`, cylinder 1 at its firing TDC, the crankshaft turning at
    /// `initial_speed` (rad/s; 0: from rest, as the seed's run), on a fixed block (ground).
    /// The parts, each in its file: the crankshaft ([`crankshaft`]: rigid, or elastic with
    /// its bearing set, [`bearings`]), the Petroff friction of the bearing set, the cylinder
    /// units ([`cylinder`]), then the starter, the load and the cam gear.
    pub fn build(
        &self,
        mb: &mut ModelBuilder,
        shaft: Crankshaft,
        combustion: &Combustion,
        initial_speed: f64,
    ) -> Result<EngineParts, String> {
        let on = Block::Ground;
        let spin = Vec3::new(initial_speed, 0.0, 0.0);
        let n = self.n_cylinders();
        if combustion.scale.len() != n {
            return Err(format!(
                "{} pressure scales for {n} cylinders",
                combustion.scale.len()
            ));
        }
        let ct = CrankTrain {
            initial_speed,
            block: on,
            ..self.crank_train()
        };
        let base = shaft_axes();
        let frame_at = |x: f64| Frame {
            origin: Vec3::new(x, 0.0, 0.0),
            rotation: base,
        };
        let mut parts = CrankTrainParts {
            shaft: vec![],
            pistons: vec![],
            conrods: vec![],
            crank_axis_block: MarkerId(0),
            crank_axis: MarkerId(0),
            elastic: vec![],
            cylinders: vec![],
        };
        let fly_x = self.flywheel_x();
        let bodies = match shaft {
            Crankshaft::Rigid => self.add_rigid_crankshaft(mb, &ct, &mut parts),
            Crankshaft::Elastic => {
                let b = self.add_elastic_crankshaft(mb, &ct, &mut parts)?;
                self.add_main_bearings(mb, on, &b.journals, &mut parts)?;
                b
            }
        };
        let crankshaft::ShaftBodies {
            journals,
            pins,
            flywheel,
            pin_body,
        } = bodies;
        parts.shaft = journals.clone();
        // Petroff friction in every main bearing (on the whole shaft when rigid), unless the
        // films give it.
        let films = shaft == Crankshaft::Elastic
            && matches!(self.bearings.support, SupportSpec::Hydrodynamic(_));
        if !films {
            self.add_petroff_friction(mb, on, &journals)?;
        }
        self.add_cylinders(mb, on, &ct, combustion, &pin_body, &mut parts)?;
        // Starter and load on the flywheel (the ring gear, the clutch).
        let fb = on.marker(mb, "block.flywheel", frame_at(fly_x));
        let fm = mb.add_marker_global(
            format!("{}.ring_gear", mb.body(flywheel).name.clone()),
            BodyRef::Body(flywheel),
            frame_at(fly_x),
        );
        if let Some(st) = &self.starter {
            mb.add_force(StarterMotor::new(
                "starter",
                fm,
                fb,
                st.stall_torque,
                st.free_speed,
                (0.0, st.duration),
            )?);
        }
        let this = self.clone();
        mb.add_force(Applied::torque(
            "load",
            fm,
            Direction::Global,
            move |_, mk| Vec3::new(-this.load_torque(mk.body.omega().x), 0.0, 0.0),
        ));
        // Cam gear: revolute above the front journal, coupled 1:2 to journal 1.
        let cam_at = Vec3::new(-0.03, 0.0, 0.5 * self.stroke + self.conrod_length + 0.12);
        let cam = mb.add_body(
            Body::new(
                "cam_gear",
                self.cam_gear.mass,
                part_inertia(&self.cam_gear, 0.0),
            )
            .at(cam_at)
            .oriented(base)
            .with_angular_velocity(0.5 * spin),
        );
        let cf = Frame {
            origin: cam_at,
            rotation: base,
        };
        let cb = on.marker(mb, "block.cam_bearing", cf);
        let cm = mb.add_marker_global("cam_gear.bearing", BodyRef::Body(cam), cf);
        mb.add_constraint(Joint::revolute("cam_bearing", cb, cm));
        mb.add_constraint(Coupler::gear(
            "cam_drive",
            (parts.crank_axis_block, parts.crank_axis),
            (cb, cm),
            0.5,
            0.0,
        )?);
        let face_x = fly_x + 0.5 * self.shaft.flywheel_thickness;
        let (fw_pos, fw_rot) = match shaft {
            Crankshaft::Rigid => {
                let b = mb.body(flywheel);
                (b.position, b.orientation)
            }
            Crankshaft::Elastic => (Vec3::new(fly_x, 0.0, 0.0), base),
        };
        let face_centre = fw_rot.inverse() * (Vec3::new(face_x, 0.0, 0.0) - fw_pos);
        Ok(EngineParts {
            crank_train: parts,
            journals,
            pins,
            flywheel,
            cam_gear: cam,
            face_centre,
            face_normal: Vec3::z(),
            probe: Vec3::new(face_x, 0.0, self.shaft.probe_radius),
        })
    }
}

/// The cycle-mean torques of the engine running steadily at one crank speed, N m (the
/// quasi-static energy balance over one 720° cycle; the inertia torques of the reciprocating
/// parts and the elastic twist do no net work over a cycle and are left out).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TorqueBalance {
    /// Crank speed, rpm.
    pub speed_rpm: f64,
    /// Indicated torque `Σ_j (1/4π) ∮ (s_j p − p_cc) A ds/dφ dφ` of the cylinders' traces.
    pub indicated: f64,
    /// Ring friction `Σ_j (1/4π) ∮ 0.25 A f(ω) (2/π) atan(k ω s') s' dφ` (seed eq 21).
    pub ring_friction: f64,
    /// Main-bearing friction: Petroff `c_t ω` on every journal (seed eq 19).
    pub bearing_friction: f64,
    /// What is left for the load: `indicated − ring_friction − bearing_friction`.
    pub load: f64,
}

impl EngineSpec {
    /// `ds/dφ = r sin φ (1 + r cos φ / √(l² − r² sin² φ))`, m/rad: the rate at which the
    /// piston moves away from the head (`s` measured from TDC) per crank angle after TDC.
    pub fn piston_stroke_rate(&self, phi: f64) -> f64 {
        let (r, l) = (0.5 * self.stroke, self.conrod_length);
        let (s, c) = phi.sin_cos();
        r * s * (1.0 + r * c / (l * l - r * r * s * s).sqrt())
    }

    /// The cycle-mean torque balance ([`TorqueBalance`]) at `rpm` with the fired traces of
    /// `combustion` on every cylinder (scaled per cylinder), the ring friction of
    /// [`crate::friction::piston_assembly_fmep`] and the Petroff friction of the main
    /// bearings, as [`EngineSpec::build`] applies them. The integrals are midpoint sums over
    /// 0.05° (14 400 points per cycle): the integrands are smooth and periodic, so the sums
    /// converge far faster than the 1e-6 the calibration needs.
    pub fn torque_balance(&self, combustion: &Combustion, rpm: f64) -> TorqueBalance {
        use mbd_core::function::ScalarFunction;
        let omega = rpm * PI / 30.0;
        let area = 0.25 * PI * self.bore * self.bore;
        let p_cc = self.crank_train().crankcase_pressure;
        let fmep = crate::friction::piston_assembly_fmep().value(omega.abs());
        let n = 14_400;
        let h = 4.0 * PI / n as f64;
        let (mut work, mut ring) = (0.0, 0.0);
        for m in 0..n {
            let phi = -2.0 * PI + (m as f64 + 0.5) * h;
            let ds = self.piston_stroke_rate(phi);
            let p = combustion.fired.pressure(phi);
            work += combustion
                .scale
                .iter()
                .map(|s| (s * p - p_cc) * area * ds)
                .sum::<f64>();
            // −F_f v_p / ω with v_p = −ω ds/dφ (the crown moving away from the head).
            let f = -crate::friction::ring_friction_force(
                area,
                fmep,
                crate::friction::SEED_SMOOTHING,
                omega * ds,
            );
            ring += f * ds * self.n_cylinders() as f64;
        }
        let (indicated, ring_friction) = (work * h / (4.0 * PI), ring * h / (4.0 * PI));
        // Petroff as the build adds it: half film (k = 1), every journal.
        let c_t = PI
            * self.bearings.viscosity
            * (0.5 * self.shaft.journal_diameter).powi(3)
            * self.shaft.journal_width
            / self.bearings.clearance;
        let bearing_friction = (self.n_cylinders() + 1) as f64 * c_t * omega;
        TorqueBalance {
            speed_rpm: rpm,
            indicated,
            ring_friction,
            bearing_friction,
            load: indicated - ring_friction - bearing_friction,
        }
    }

    /// The load that holds the engine at `rpm` on the full traces of `combustion` without a
    /// governor: `T_ref` of [`LoadSpec`] with `speed_rpm = rpm` and this description's
    /// exponent, from the cycle-mean balance ([`EngineSpec::torque_balance`]): at `rpm` the
    /// load takes what the gas gives less the friction. The seed's resistive torque is
    /// measured and not given; this is how `load.torque` in `engine_1_8l.ron` was obtained
    /// (at the seed's mean speed, 3660 rpm). Errors if the friction takes all the gas torque.
    pub fn calibrated_load(&self, combustion: &Combustion, rpm: f64) -> Result<LoadSpec, String> {
        let b = self.torque_balance(combustion, rpm);
        if !(b.load.is_finite() && b.load > 0.0) {
            return Err(format!(
                "at {rpm} rpm the friction ({:.2} N m) takes all the indicated torque ({:.2} N m): no load can hold that speed",
                b.ring_friction + b.bearing_friction,
                b.indicated
            ));
        }
        Ok(LoadSpec {
            torque: b.load,
            speed_rpm: rpm,
            exponent: self.load.exponent,
        })
    }
}

/// The trace scaled by `s` (`s · p`: a weaker or stronger cylinder).
fn scaled(trace: &Arc<dyn PressureTrace>, s: f64) -> Arc<dyn PressureTrace> {
    if s == 1.0 {
        trace.clone()
    } else {
        Arc::new(Scaled(trace.clone(), s))
    }
}

struct Scaled(Arc<dyn PressureTrace>, f64);

impl PressureTrace for Scaled {
    fn pressure(&self, cycle_angle: f64) -> f64 {
        self.1 * self.0.pressure(cycle_angle)
    }
    fn derivative(&self, cycle_angle: f64) -> f64 {
        self.1 * self.0.derivative(cycle_angle)
    }
}

/// Shaft body frame: z along global x (the crank axis), x up (towards cylinder 1's pin at
/// crank angle 0); also the clutch face frame's axes.
pub fn shaft_axes() -> Rot3 {
    Rot3::from_matrix_unchecked(Mat3::from_columns(&[Vec3::z(), -Vec3::y(), Vec3::x()]))
}

/// A part's inertia in the shaft body frame, its Table 1 axes turned by `angle` about z.
fn part_inertia(p: &PartSpec, angle: f64) -> Mat3 {
    let d = Mat3::from_diagonal(&Vec3::new(p.inertia.0, p.inertia.1, p.inertia.2));
    let r = Rot3::from_axis_angle(&Vec3::z_axis(), angle);
    r.matrix() * d * r.matrix().transpose()
}

impl Combustion {
    /// Every cylinder fired by the bundled trace (the stand-in for the seed's Fig 3,
    /// [`crate::combustion::seed_fig3_trace`]) and motored by the same single-zone model
    /// without fuel, all at full pressure.
    pub fn seed(n_cylinders: usize) -> Result<Self, String> {
        use crate::combustion::{SingleZoneModel, seed_fig3_trace};
        let fired = seed_fig3_trace().map_err(|e| e.to_string())?;
        let model = SingleZoneModel::seed_1_8l(3600.0 * PI / 30.0).map_err(|e| e.to_string())?;
        let mut p = *model.parameters();
        p.fuel_mass = 0.0;
        let motored = SingleZoneModel::new(p)
            .and_then(|m| m.pressure_trace())
            .map_err(|e| e.to_string())?;
        Ok(Combustion {
            fired: Arc::new(fired),
            motored: Arc::new(motored),
            scale: vec![1.0; n_cylinders],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_engine_is_within_table_1_and_fits_1_81_litres() {
        let e = EngineSpec::seed();
        let v = e.n_cylinders() as f64 * 0.25 * PI * e.bore * e.bore * e.stroke;
        assert!((v - 1.81e-3).abs() < 0.005e-3, "displacement {v} m³");
        // Table 1 ranges, kg and kg m² (the table gives kg mm²).
        let within = |p: &PartSpec, m: (f64, f64), i: [(f64, f64); 3]| {
            let ii = [p.inertia.0, p.inertia.1, p.inertia.2];
            (m.0..=m.1).contains(&p.mass)
                && ii
                    .iter()
                    .zip(i)
                    .all(|(v, (lo, hi))| (lo * 1e-6..=hi * 1e-6).contains(v))
        };
        assert!(within(
            &e.piston,
            (0.5, 0.8),
            [(500.0, 900.0), (500.0, 900.0), (450.0, 870.0)]
        ));
        assert!(within(
            &e.conrod,
            (0.8, 1.0),
            [(2e3, 5e3), (400.0, 650.0), (2e3, 5e3)]
        ));
        assert!(within(
            &e.crankpin,
            (0.2, 0.5),
            [(75.0, 90.0), (75.0, 90.0), (100.0, 150.0)]
        ));
        assert!(within(
            &e.journal,
            (0.5, 0.7),
            [(150.0, 175.0), (150.0, 175.0), (200.0, 275.0)]
        ));
        assert!(within(
            &e.web,
            (0.5, 0.9),
            [(450.0, 700.0), (90.0, 200.0), (450.0, 900.0)]
        ));
        assert!(within(
            &e.flywheel,
            (7.0, 10.0),
            [(2e4, 5e4), (2e4, 5e4), (6e4, 8e4)]
        ));
        assert!(within(
            &e.cam_gear,
            (0.03, 0.07),
            [(1.0, 6.0), (1.0, 6.0), (3.5, 8.5)]
        ));
    }

    #[test]
    fn each_cylinder_fires_with_its_pin_at_the_top() {
        let e = EngineSpec::seed();
        let ct = e.crank_train();
        for (k, &f) in e.firing_angles().iter().enumerate() {
            // The piston is highest (TDC) at its firing angle.
            let top = ct.piston_height(k, f);
            assert!(
                (top - (ct.crank_radius + ct.conrod_length)).abs() < 1e-12,
                "cylinder {}",
                k + 1
            );
        }
        // 1-3-4-2: cylinder 3 fires 180° after cylinder 1.
        assert!((e.firing_angles()[2] - PI).abs() < 1e-12);
    }

    /// The calibration of the load (`load.torque` in the RON): the indicated torque of the
    /// bundled trace against an independent cycle work, the trapezoid `∮ p dV` over the CSV's
    /// own 1° samples with the single-zone model's volume law (the trapezoid on 1° of a trace
    /// whose combustion peak is about 30° wide differs from the spline's integral by about
    /// h²/12 of the curvature scale, a few 1e-4: bound 0.2 %); the ring friction against its
    /// definition fmep·V_d/(4π) (the atan smoothing removes the force near the dead centres,
    /// where the piston is slower than 0.64 m/s for about 4 % of the cycle: bound 0.97-1);
    /// and the RON's value equal to the calibration (written with 4 decimals: bound 5e-4 N m).
    /// Measured: 49.196 N m against the trapezoid's 49.193 (7e-5), share 0.999.
    #[test]
    fn the_load_in_the_ron_is_the_calibrated_one() {
        use crate::combustion::{SEED_FIG3_CSV, SingleZoneModel, parse_trace_csv};
        use mbd_core::function::ScalarFunction;
        let e = EngineSpec::seed();
        let c = Combustion::seed(4).unwrap();
        let b = e.torque_balance(&c, 3660.0);
        let (deg, pa) = parse_trace_csv(SEED_FIG3_CSV).unwrap();
        let zone = SingleZoneModel::seed_1_8l(3600.0 * PI / 30.0).unwrap();
        let v = |d: f64| zone.volume(d.to_radians());
        let mut work = 0.0;
        for k in 0..deg.len() {
            let (d1, p1) = if k + 1 < deg.len() {
                (deg[k + 1], pa[k + 1])
            } else {
                (deg[0] + 720.0, pa[0])
            };
            work += 0.5 * (pa[k] + p1) * (v(d1) - v(deg[k]));
        }
        let indicated = 4.0 * work / (4.0 * PI);
        println!(
            "balance at 3660 rpm: {b:?}; trapezoid indicated {indicated:.4} N m, IMEP {:.3} bar",
            work / (0.25 * PI * e.bore * e.bore * e.stroke) * 1e-5
        );
        assert!(
            (b.indicated / indicated - 1.0).abs() < 2e-3,
            "{} vs {indicated}",
            b.indicated
        );
        let omega = 3660.0 * PI / 30.0;
        let vd = 4.0 * 0.25 * PI * e.bore * e.bore * e.stroke;
        let full = crate::friction::piston_assembly_fmep().value(omega) * vd / (4.0 * PI);
        let share = b.ring_friction / full;
        assert!(
            (0.97..1.0).contains(&share),
            "ring friction {share} of fmep V_d/4π"
        );
        assert_eq!(e.load.speed_rpm, 3660.0);
        assert!(e.governor.is_none(), "the seed runs the full trace");
        assert!(
            (e.load.torque - b.load).abs() < 5e-4,
            "RON load {} N m, calibrated {} N m",
            e.load.torque,
            b.load
        );
        // A load can hold any speed of the running range (the whoop sweep's).
        for rpm in [1000.0, 2500.0, 5000.0] {
            let l = e.calibrated_load(&c, rpm).unwrap();
            assert!(l.torque > 0.0 && l.speed_rpm == rpm);
        }
    }

    #[test]
    fn a_bad_value_is_located_in_the_file() {
        // The bundled support line, replaced by each bad one.
        let hydro = "support: Hydrodynamic(housing_stiffness: 5.0e8, housing_damping: 600.0, node_mass: 0.3),";
        for (bad, field) in [
            (
                "support: Linear(radial_stiffness: -5.0e8, radial_damping: 3.0e4),",
                "radial_stiffness",
            ),
            (
                "support: Hydrodynamic(housing_stiffness: -5.0e8, housing_damping: 600.0, node_mass: 0.3),",
                "housing_stiffness",
            ),
            (
                "support: Hydrodynamic(housing_stiffness: 5.0e8, housing_damping: 600.0, node_mass: 0.0),",
                "node_mass",
            ),
        ] {
            assert!(SEED_ENGINE_RON.contains(hydro));
            let src = SEED_ENGINE_RON.replace(hydro, bad);
            let err = EngineSpec::from_ron(&src, "engine.ron").unwrap_err();
            let line = src.lines().position(|l| l.contains(bad)).unwrap() + 1;
            assert_eq!(err.line(), Some(line), "{err:?}");
            assert!(err.message().contains(field), "{}", err.message());
        }
        let src = SEED_ENGINE_RON.replace("end_float: 1.5e-4", "end_float: -1.5e-4");
        let err = EngineSpec::from_ron(&src, "engine.ron").unwrap_err();
        assert!(err.message().contains("end_float"), "{}", err.message());
        let src =
            SEED_ENGINE_RON.replace("firing_order: [1, 3, 4, 2]", "firing_order: [1, 3, 3, 2]");
        let err = EngineSpec::from_ron(&src, "engine.ron").unwrap_err();
        assert!(err.message().contains("each cylinder"), "{}", err.message());
        let err = EngineSpec::from_ron("(name: 1)", "engine.ron").unwrap_err();
        assert_eq!(err.line(), Some(1));
    }

    #[test]
    fn rigid_and_elastic_shafts_have_the_same_mass_and_polar_inertia() {
        // Check through the lumped parts: the rigid body's mass and polar inertia equal the
        // sum over the elastic model's shaft bodies (pins counted with m r²).
        let e = EngineSpec::seed();
        let c = Combustion::seed(4).unwrap();
        let mut rigid = ModelBuilder::new();
        let pr = e.build(&mut rigid, Crankshaft::Rigid, &c, 0.0).unwrap();
        let mut el = ModelBuilder::new();
        let pe = e.build(&mut el, Crankshaft::Elastic, &c, 0.0).unwrap();
        let body = rigid.body(pr.flywheel);
        // Journals, pins, the webs on their beams (every body of an elastic pair), flywheel.
        let mut bodies: Vec<BodyId> = pe.journals.clone();
        bodies.extend(&pe.pins);
        bodies.extend(pe.crank_train.elastic.iter().flat_map(|&(a, b)| [a, b]));
        bodies.push(pe.flywheel);
        bodies.sort_by_key(|b| b.0);
        bodies.dedup();
        assert!(
            bodies.len() > pe.journals.len() + pe.pins.len() + 1,
            "the bundled description has web bodies"
        );
        let (mut m, mut polar) = (0.0, 0.0);
        for b in bodies {
            let b = el.body(b);
            m += b.mass;
            polar += b.inertia[(2, 2)] + b.mass * (b.position.y.powi(2) + b.position.z.powi(2));
        }
        assert!((m - body.mass).abs() < 1e-12, "{m} vs {}", body.mass);
        assert!(
            (polar - body.inertia[(2, 2)]).abs() < 1e-12,
            "{polar} vs {}",
            body.inertia[(2, 2)]
        );
    }
}
