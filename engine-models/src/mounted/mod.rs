//! An inline engine on elastic mounts (seed 000, Hoffman & Dowling 2001): any cylinder count,
//! firing order and throw angles, a rigid crankshaft (with the flywheel and the front damper)
//! jointed to a block that is either a body on N mounts (the fully coupled model, FCM) or
//! ground (the crank train of the one-way coupled model, OWCM), from a RON description; the
//! seed's 12.7 L inline six is [`MountedEngineSpec::seed`] (`models/six_cylinder_12_7l.ron`,
//! where every value and its source is given).
//!
//! Axes (the seed's): x from the front to the rear along the crank axis, y out of the right
//! side seen from behind, z up; origin at the reference point, the crank axis ∩ cylinder 1's
//! axis; cylinder k's axis at `x = (k − 1) pitch`. The crank turns positively about +x
//! (clockwise seen from the front); crank angle 0 is piston 1 at TDC, the build
//! configuration. The crank-train parts are those of [`crate::crank_train`] (the cylinder
//! unit: piston, conrod, joints, gas force) with the block side on [`Block`].
//!
//! **Mass properties.** Table 1 (either set) and the wet weight describe the assembled
//! engine. The block body gets what remains after the moving parts of the *perfect* engine
//! at the build configuration: `m_b = M − Σ m`, `c_b = (M a − Σ m c)/m_b`, and the inertia by
//! the parallel-axis theorem about the reference point, `I_b = J_M − Σ J_part − m_b S(c_b)`
//! with `J = I_c + m S(c)`, `S(c) = |c|² 1 − c cᵀ` ([`MountedEngineSpec::block_properties`]).
//! The imperfections of Table 5 are deviations of the moving parts from nominal; the block
//! keeps the nominal remainder.
//!
//! **Load.** A dynamometer on the flywheel, `T = T_set + g (ω − ω_set)` against the rotation
//! (ground-fixed: its reaction does not reach the block), which holds the set speed.
//!
//! **Static load.** The mounts are built with the preload of the engine's mean load (the
//! reaction of the set torque, a couple `−T_set x̂` on the block): the force each mount would
//! carry at the block's static deflection under it ([`static_deflection`]), so the run starts
//! at that equilibrium to first order in the deflection (a few mrad) instead of ringing in
//! the mount modes. The mount force channels include this static part; no gravity (it would
//! add a constant to the vertical mount forces and change no order).

use crate::block::{Block, MountSpec, add_mounts};
use crate::crank_train::{ConrodJoints, CrankTrain, CrankTrainParts, ShaftSegment};
use crate::engine::PartSpec;
use crate::gas::PressureTrace;
use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{BodyId, MarkerId, Model, ModelBuilder};
use mbd_joints::{Joint, JointKind};
use mbd_model::LoadError;
use mbd_model::locate::SpecPath;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

pub mod block_loads;
mod modal_test;
pub mod run;
pub mod shooting;

pub use modal_test::{ModalFigures, ModalTest, MountBox};

/// The seed-000 engine's description, bundled: `engine-models/models/six_cylinder_12_7l.ron`.
pub const SIX_CYLINDER_RON: &str = include_str!("../../models/six_cylinder_12_7l.ron");

/// Standard gravity, m/s² (the wet weight to a mass).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// A rigid part of the crankshaft on the axis.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Centre on the crank axis, m.
    pub x: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Polar moment of inertia about the crank axis, kg m².
    pub polar: f64,
    /// Transverse moment of inertia about its centre, kg m².
    pub transverse: f64,
}

/// The assembled engine's inertia and centre of mass (seed Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EngineInertia {
    /// `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` about the centre of mass, reference axes, kg m²; the
    /// products are tensor entries (`Ixy = −∫xy dm`).
    pub inertia: [f64; 6],
    /// Centre of mass from the reference point, m.
    pub com: [f64; 3],
}

impl EngineInertia {
    /// The inertia tensor about the centre of mass, kg m².
    pub fn tensor(&self) -> Mat3 {
        let [xx, yy, zz, xy, xz, yz] = self.inertia;
        Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }
    /// The centre of mass, m.
    pub fn centre(&self) -> Vec3 {
        Vec3::from(self.com)
    }
}

/// One of the seed's parameter sets: Table 1 and Table 2 (with the chosen mount positions).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSet {
    /// Inertia and centre of mass of the assembled engine.
    pub inertia: EngineInertia,
    /// The mounts (named `mount_rl`, `mount_rr`, `mount_front` in the bundled description).
    pub mounts: Vec<MountSpec>,
}

/// A point mass on the crankshaft (Table 5).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PointMass {
    /// Mass, kg.
    pub mass: f64,
    /// Distance from the crank axis, m.
    pub radius: f64,
    /// Axial position, m.
    pub x: f64,
    /// Angle about +x (the sense of rotation) from +z with piston 1 at TDC, degrees: the mass
    /// sits at `(x, −r sin θ, r cos θ)`.
    pub angle_deg: f64,
}

impl PointMass {
    /// Position at crank angle 0, m.
    pub fn position(&self) -> Vec3 {
        let (s, c) = self.angle_deg.to_radians().sin_cos();
        Vec3::new(self.x, -self.radius * s, self.radius * c)
    }
}

/// The imperfect engine (Table 5, and a spread of the cylinder pressures).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Imperfections {
    /// Change of each piston's mass, per cent (its inertia scales with it).
    pub piston_mass_percent: Vec<f64>,
    /// Point masses on the crankshaft.
    pub point_masses: Vec<PointMass>,
    /// Pressure scale of each cylinder (1: the calibrated trace).
    pub pressure_scale: Vec<f64>,
}

/// The fixed inputs of the single-zone cylinder model ([`crate::combustion`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CombustionSpec {
    /// Compression ratio.
    pub compression_ratio: f64,
    /// Wall temperature, K.
    pub wall_temperature: f64,
    /// Lower heating value of the fuel, J/kg.
    pub lower_heating_value: f64,
    /// Wiebe efficiency parameter `a`.
    pub wiebe_a: f64,
    /// Wiebe form factor `m`.
    pub wiebe_m: f64,
    /// Start of combustion, degrees after firing TDC.
    pub start_deg: f64,
    /// Burn duration, degrees.
    pub duration_deg: f64,
    /// Ratio of specific heats.
    pub gamma: f64,
    /// Inlet valve closing, degrees after firing TDC.
    pub ivc_deg: f64,
    /// Exhaust valve opening, degrees after firing TDC.
    pub evo_deg: f64,
}

/// An operating point: speed, torque and the charge.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Crank speed, rpm.
    pub rpm: f64,
    /// Load torque the engine delivers at that speed, N m.
    pub torque: f64,
    /// Charge pressure at IVC, Pa absolute.
    pub intake_pressure: f64,
    /// Charge temperature at IVC, K.
    pub intake_temperature: f64,
    /// Exhaust back pressure, Pa absolute.
    pub exhaust_pressure: f64,
}

impl OperatingPoint {
    /// Crank speed, rad/s.
    pub fn omega(&self) -> f64 {
        self.rpm * PI / 30.0
    }
}

/// The dynamometer: `T = T_set + g (ω − ω_set)`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Dynamometer {
    /// `g`, N m s/rad.
    pub speed_gain: f64,
}

/// The description of an inline engine on mounts (module docs; the bundled one documents
/// every value).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountedEngineSpec {
    /// Name.
    pub name: String,
    /// Wet weight of the assembled engine, N.
    pub weight: f64,
    /// Bore, m.
    pub bore: f64,
    /// Stroke, m.
    pub stroke: f64,
    /// Conrod length between pin centres, m.
    pub conrod_length: f64,
    /// Distance between cylinder axes, m.
    pub cylinder_pitch: f64,
    /// Throw of each cylinder's pin relative to cylinder 1's, degrees about +x.
    pub throws_deg: Vec<f64>,
    /// Firing order, cylinder numbers from 1, evenly spaced over 720°.
    pub firing_order: Vec<usize>,
    /// Piston assembly (z along the bore).
    pub piston: PartSpec,
    /// Conrod: inertia about x (pin axis), y, z (along the rod).
    pub conrod: PartSpec,
    /// The crankshaft without flywheel and damper.
    pub crankshaft: SegmentSpec,
    /// Flywheel.
    pub flywheel: SegmentSpec,
    /// Front damper and pulley.
    pub damper: SegmentSpec,
    /// Table 1 and 2, non-optimized.
    pub original: ParameterSet,
    /// Table 1 and 2, optimized.
    pub optimized: ParameterSet,
    /// The imperfect engine.
    pub imperfections: Imperfections,
    /// The single-zone model's fixed inputs.
    pub combustion: CombustionSpec,
    /// Operating points.
    pub operating_points: Vec<OperatingPoint>,
    /// The load.
    pub dynamometer: Dynamometer,
    /// The measured modes the mount positions are identified from (Tables 3-4 for the
    /// bundled engine); none: the runs use the chosen positions.
    #[serde(default)]
    pub modal_test: Option<ModalTest>,
}

/// Which of the seed's parameter sets (Tables 1-2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Params {
    /// Non-optimized.
    Original,
    /// Optimized.
    Optimized,
}

/// The perfect engine (nominal parts, equal cylinders) or the imperfect one (Table 5 and the
/// pressure spread).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Nominal parts, equal cylinder pressures.
    Perfect,
    /// Table 5's piston masses and point masses, the pressure spread.
    Imperfect,
}

/// Mass, centre of mass and inertia about it (global axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub centre: Vec3,
    /// Inertia about the centre of mass, kg m².
    pub inertia: Mat3,
}

/// `S(c) = |c|² 1 − c cᵀ`: the parallel-axis term per unit mass.
fn shift(c: &Vec3) -> Mat3 {
    Mat3::identity() * c.norm_squared() - c * c.transpose()
}

impl MassProperties {
    /// The combined properties of the bodies of `mb` (every body, global axes at the
    /// build configuration).
    pub fn of_bodies<'a>(bodies: impl IntoIterator<Item = &'a Body>) -> Self {
        let (mut m, mut s, mut j) = (0.0, Vec3::zeros(), Mat3::zeros());
        for b in bodies {
            let r = b.orientation.matrix();
            m += b.mass;
            s += b.position * b.mass;
            j += r * b.inertia * r.transpose() + shift(&b.position) * b.mass;
        }
        let c = s / m;
        MassProperties {
            mass: m,
            centre: c,
            inertia: j - shift(&c) * m,
        }
    }
}

/// What [`MountedEngineSpec::build`] added.
#[derive(Debug, Clone)]
pub struct MountedParts {
    /// The block body (none: the block is ground).
    pub block: Option<BodyId>,
    /// The crankshaft (flywheel and damper included).
    pub crank: BodyId,
    /// Pistons, conrods, cylinder markers, the crank-angle markers.
    pub crank_train: CrankTrainParts,
    /// The mounts' bushing element names (empty on ground).
    pub mounts: Vec<String>,
    /// The mounts as built (with their static preload; empty on ground).
    pub mount_specs: Vec<MountSpec>,
    /// The main bearing's constraint name (a revolute joint; a fixed one when quiescent).
    pub main_bearing: String,
    /// The names of the cylinder constraints and gas forces, by cylinder.
    pub cylinders: Vec<(String, String)>,
}

/// How the model is loaded.
#[derive(Clone)]
pub enum Drive {
    /// Running at an operating point: each cylinder's pressure trace (already scaled), the
    /// dynamometer holding the speed.
    Running {
        /// The operating point.
        point: OperatingPoint,
        /// One trace per cylinder.
        traces: Vec<Arc<dyn PressureTrace>>,
    },
    /// Quiescent: no gas, no load, the crank locked to the block (a fixed main bearing).
    Quiescent,
}

fn err(src: &str, file: &str, path: SpecPath, msg: String) -> LoadError {
    LoadError::invalid_value(src, file, path, msg, "out of range")
}

impl MountedEngineSpec {
    /// The seed's 12.7 L inline six ([`SIX_CYLINDER_RON`]).
    pub fn seed() -> Self {
        Self::from_ron(SIX_CYLINDER_RON, "six_cylinder_12_7l.ron")
            .expect("the bundled engine is valid")
    }

    /// Read and check a description; errors give the file, line and column.
    pub fn from_ron(src: &str, file: &str) -> Result<Self, LoadError> {
        let spec: MountedEngineSpec = mbd_model::parse_ron(src, file)?;
        spec.validate()
            .map_err(|(path, msg)| err(src, file, path, msg))?;
        Ok(spec)
    }

    fn validate(&self) -> Result<(), (SpecPath, String)> {
        let root = SpecPath::root();
        let positive = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((
                    root.field(f),
                    format!("{f} must be positive and finite, got {v}"),
                ))
            }
        };
        for (f, v) in [
            ("weight", self.weight),
            ("bore", self.bore),
            ("stroke", self.stroke),
            ("conrod_length", self.conrod_length),
            ("cylinder_pitch", self.cylinder_pitch),
        ] {
            positive(f, v)?;
        }
        if self.conrod_length <= 0.5 * self.stroke {
            return Err((
                root.field("conrod_length"),
                "the conrod must be longer than the crank radius".into(),
            ));
        }
        let n = self.throws_deg.len();
        if n == 0 {
            return Err((root.field("throws_deg"), "no cylinders".into()));
        }
        if self.firing_order.len() != n {
            return Err((
                root.field("firing_order"),
                format!(
                    "{n} throws but {} cylinders in the firing order",
                    self.firing_order.len()
                ),
            ));
        }
        let mut seen = vec![false; n];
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
        for (name, p) in [("piston", &self.piston), ("conrod", &self.conrod)] {
            let (a, b, c) = p.inertia;
            if !(p.mass > 0.0 && a > 0.0 && b > 0.0 && c > 0.0) {
                return Err((
                    root.field(name),
                    format!("{name}: mass and inertias must be positive"),
                ));
            }
        }
        for (name, s) in [
            ("crankshaft", &self.crankshaft),
            ("flywheel", &self.flywheel),
            ("damper", &self.damper),
        ] {
            if !(s.mass > 0.0 && s.polar > 0.0 && s.transverse > 0.0 && s.x.is_finite()) {
                return Err((
                    root.field(name),
                    format!("{name}: mass, polar and transverse inertia must be positive"),
                ));
            }
        }
        for (name, set) in [("original", &self.original), ("optimized", &self.optimized)] {
            for (k, m) in set.mounts.iter().enumerate() {
                m.check()
                    .map_err(|e| (root.field(name).field("mounts").index(k), e))?;
            }
            if set.mounts.len() < 3 {
                return Err((
                    root.field(name).field("mounts"),
                    "at least three mounts are needed to hold the block".into(),
                ));
            }
        }
        // The two sets describe the same mounts (the runs of both are compared channel by
        // channel, and their channels named after the set run).
        let names = |set: &ParameterSet| {
            set.mounts
                .iter()
                .map(|m| m.name.clone())
                .collect::<Vec<_>>()
        };
        if names(&self.original) != names(&self.optimized) {
            return Err((
                root.field("optimized").field("mounts"),
                format!(
                    "the two parameter sets must have the same mounts in the same order: \
                     original {:?}, optimized {:?}",
                    names(&self.original),
                    names(&self.optimized)
                ),
            ));
        }
        let im = &self.imperfections;
        if im.piston_mass_percent.len() != n || im.pressure_scale.len() != n {
            return Err((
                root.field("imperfections"),
                format!("piston_mass_percent and pressure_scale need {n} values"),
            ));
        }
        if im
            .piston_mass_percent
            .iter()
            .any(|p| !(p.is_finite() && *p > -100.0))
        {
            return Err((
                root.field("imperfections").field("piston_mass_percent"),
                "a piston mass change must be finite and above -100 %".into(),
            ));
        }
        if im
            .pressure_scale
            .iter()
            .any(|s| !(s.is_finite() && *s > 0.0))
        {
            return Err((
                root.field("imperfections").field("pressure_scale"),
                "pressure scales must be positive".into(),
            ));
        }
        if self.operating_points.is_empty() {
            return Err((
                root.field("operating_points"),
                "at least one operating point is needed (its charge and torque)".into(),
            ));
        }
        for (k, op) in self.operating_points.iter().enumerate() {
            let p = root.field("operating_points").index(k);
            for v in [
                op.rpm,
                op.torque,
                op.intake_pressure,
                op.intake_temperature,
                op.exhaust_pressure,
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err((p, "operating point values must be positive".into()));
                }
            }
        }
        if !(self.dynamometer.speed_gain.is_finite() && self.dynamometer.speed_gain >= 0.0) {
            return Err((
                root.field("dynamometer").field("speed_gain"),
                "speed_gain must not be negative".into(),
            ));
        }
        if let Some(test) = &self.modal_test {
            test.check(
                &root.field("modal_test"),
                &[("original", &self.original), ("optimized", &self.optimized)],
            )?;
        }
        Ok(())
    }

    /// Number of cylinders.
    pub fn n_cylinders(&self) -> usize {
        self.throws_deg.len()
    }

    /// Axial position of each cylinder's axis, m (cylinder 1 at the reference point).
    pub fn cylinder_x(&self) -> Vec<f64> {
        (0..self.n_cylinders())
            .map(|k| k as f64 * self.cylinder_pitch)
            .collect()
    }

    /// The mass of the assembled engine, kg.
    pub fn mass(&self) -> f64 {
        self.weight / STANDARD_GRAVITY
    }

    /// The parameter set `p`.
    pub fn params(&self, p: Params) -> &ParameterSet {
        match p {
            Params::Original => &self.original,
            Params::Optimized => &self.optimized,
        }
    }

    /// The parameter set `p`, to change (the modal fit moves the mounts).
    pub fn params_mut(&mut self, p: Params) -> &mut ParameterSet {
        match p {
            Params::Original => &mut self.original,
            Params::Optimized => &mut self.optimized,
        }
    }

    /// Crank angle of each cylinder's firing TDC in the 720° cycle, rad (the i-th of the
    /// firing order at `i · 720°/n`).
    pub fn firing_angles(&self) -> Vec<f64> {
        let n = self.n_cylinders();
        let mut out = vec![0.0; n];
        for (i, &c) in self.firing_order.iter().enumerate() {
            out[c - 1] = i as f64 * 4.0 * PI / n as f64;
        }
        out
    }

    /// The crank-train description (nominal parts) on `block`.
    pub fn crank_train(&self, block: Block, initial_speed: f64) -> CrankTrain {
        let (c, p) = (&self.conrod, &self.piston);
        let seg = |s: &SegmentSpec| ShaftSegment {
            x: s.x,
            mass: s.mass,
            polar: s.polar,
            transverse: s.transverse,
        };
        CrankTrain {
            crank_radius: 0.5 * self.stroke,
            conrod_length: self.conrod_length,
            bore: self.bore,
            pin_x: self.cylinder_x(),
            throw: self.throws_deg.iter().map(|d| d.to_radians()).collect(),
            firing: self.firing_angles(),
            conrod_mass: c.mass,
            conrod_inertia: Vec3::new(c.inertia.0, c.inertia.1, c.inertia.2),
            piston_mass: p.mass,
            piston_inertia: Vec3::new(p.inertia.0, p.inertia.1, p.inertia.2),
            segments: vec![
                seg(&self.crankshaft),
                seg(&self.flywheel),
                seg(&self.damper),
            ],
            initial_speed,
            initial_angle: 0.0,
            load_damping: 0.0,
            crankcase_pressure: 1.0e5,
            conrod_joints: ConrodJoints::BigEndRevolute,
            block,
        }
    }

    /// The block's share of the parameter set `p` (module docs): the assembled engine's mass
    /// properties less those of the perfect engine's moving parts at the build
    /// configuration. Errors if the remainder is not a mass distribution (a mass or a
    /// principal inertia not positive, or a triangle inequality violated).
    pub fn block_properties(&self, p: Params) -> Result<MassProperties, String> {
        let set = self.params(p);
        let mut mb = ModelBuilder::new();
        self.add_crank_train(&mut mb, Block::Ground, Variant::Perfect, &Drive::Quiescent)?;
        let moving: Vec<Body> = (0..mb.n_bodies())
            .map(|i| mb.body(BodyId(i)).clone())
            .collect();
        let parts = MassProperties::of_bodies(&moving);
        let m_e = self.mass();
        let a = set.inertia.centre();
        let j_e = set.inertia.tensor() + shift(&a) * m_e;
        let j_p = parts.inertia + shift(&parts.centre) * parts.mass;
        let m_b = m_e - parts.mass;
        if m_b <= 0.0 {
            return Err(format!(
                "the moving parts ({} kg) outweigh the engine ({m_e} kg)",
                parts.mass
            ));
        }
        let c_b = (a * m_e - parts.centre * parts.mass) / m_b;
        let i_b = j_e - j_p - shift(&c_b) * m_b;
        let i_b = 0.5 * (i_b + i_b.transpose());
        let eig = i_b.symmetric_eigen().eigenvalues;
        let (e0, e1, e2) = (eig[0], eig[1], eig[2]);
        if eig.min() <= 0.0 || e0 + e1 < e2 || e1 + e2 < e0 || e0 + e2 < e1 {
            return Err(format!(
                "the block's inertia (principal {e0:.3}, {e1:.3}, {e2:.3} kg m²) left by the moving parts is not a mass distribution"
            ));
        }
        Ok(MassProperties {
            mass: m_b,
            centre: c_b,
            inertia: i_b,
        })
    }

    /// The crankshaft's mass properties for `variant`: the segments (rigid, on the axis)
    /// and, imperfect, Table 5's point masses; global axes at crank angle 0.
    fn crank_properties(&self, ct: &CrankTrain, variant: Variant) -> MassProperties {
        let (m, xc, inertia_shaft) = ct.shaft_mass_properties();
        // Shaft frame (z along +x) to global.
        let base = crate::engine::shaft_axes();
        let r = base.matrix();
        let mut bodies = vec![
            Body::new("shaft", m, *r * inertia_shaft * r.transpose()).at(Vec3::new(xc, 0.0, 0.0)),
        ];
        if variant == Variant::Imperfect {
            for (k, pm) in self.imperfections.point_masses.iter().enumerate() {
                bodies
                    .push(Body::new(format!("point{k}"), pm.mass, Mat3::zeros()).at(pm.position()));
            }
        }
        MassProperties::of_bodies(&bodies)
    }

    /// The crank train on `block`: the rigid crankshaft (flywheel, damper, and for the
    /// imperfect engine Table 5's point masses) in a revolute main bearing at x = 0 (fixed
    /// when quiescent), and the cylinder units (imperfect: Table 5's piston masses); running,
    /// the gas forces of `traces` and the dynamometer on the flywheel.
    fn add_crank_train(
        &self,
        mb: &mut ModelBuilder,
        block: Block,
        variant: Variant,
        drive: &Drive,
    ) -> Result<MountedParts, String> {
        let n = self.n_cylinders();
        let omega = match drive {
            Drive::Running { point, .. } => point.omega(),
            Drive::Quiescent => 0.0,
        };
        let ct = self.crank_train(block, omega);
        let cp = self.crank_properties(&ct, variant);
        let base = crate::engine::shaft_axes();
        let r = base.matrix();
        let crank = mb.add_body(
            Body::new("crankshaft", cp.mass, r.transpose() * cp.inertia * r)
                .at(cp.centre)
                .oriented(base)
                .with_angular_velocity(Vec3::new(omega, 0.0, 0.0)),
        );
        let frame_at = |x: f64| Frame {
            origin: Vec3::new(x, 0.0, 0.0),
            rotation: base,
        };
        let main_bearing = "main_bearing".to_string();
        let (block_axis, shaft_axis) = match drive {
            Drive::Running { .. } => ct.main_bearing(mb, &main_bearing, crank, 0.0),
            Drive::Quiescent => {
                let bm = block.marker(mb, "block.main_bearing", frame_at(0.0));
                let sm = mb.add_marker_global(
                    "crankshaft.main_bearing",
                    BodyRef::Body(crank),
                    frame_at(0.0),
                );
                mb.add_constraint(Joint::new(&main_bearing, JointKind::Fixed, bm, sm));
                (bm, sm)
            }
        };
        let mut parts = CrankTrainParts {
            shaft: vec![crank],
            pistons: vec![],
            conrods: vec![],
            crank_axis_block: block_axis,
            crank_axis: shaft_axis,
            elastic: vec![],
            cylinders: vec![],
        };
        let quiet: Arc<dyn PressureTrace> = Arc::new(crate::gas::GaussianPressure {
            base: ct.crankcase_pressure,
            peak: 0.0,
            peak_angle: 0.0,
            width: 1.0,
        });
        let mut cylinders = Vec::new();
        for k in 0..n {
            let scale = match variant {
                Variant::Perfect => 1.0,
                Variant::Imperfect => 1.0 + 0.01 * self.imperfections.piston_mass_percent[k],
            };
            let ck = CrankTrain {
                piston_mass: ct.piston_mass * scale,
                piston_inertia: ct.piston_inertia * scale,
                ..ct.clone()
            };
            let trace = match drive {
                Drive::Running { traces, .. } => traces
                    .get(k)
                    .cloned()
                    .ok_or(format!("{} traces for {n} cylinders", traces.len()))?,
                Drive::Quiescent => quiet.clone(),
            };
            ck.add_cylinder(
                mb,
                k,
                crank,
                block_axis,
                shaft_axis,
                &trace,
                &|g| g,
                &mut parts,
            );
            cylinders.push((format!("cylinder{}", k + 1), format!("gas{}", k + 1)));
        }
        if let Drive::Running { point, .. } = drive {
            let (t_set, w_set, g) = (point.torque, point.omega(), self.dynamometer.speed_gain);
            let fm = mb.add_marker_global(
                "crankshaft.dynamometer",
                BodyRef::Body(crank),
                frame_at(self.flywheel.x),
            );
            mb.add_force(Applied::torque(
                "dynamometer",
                fm,
                Direction::Global,
                move |_, mk| Vec3::new(-(t_set + g * (mk.body.omega().x - w_set)), 0.0, 0.0),
            ));
        }
        Ok(MountedParts {
            block: None,
            crank,
            crank_train: parts,
            mounts: vec![],
            mount_specs: vec![],
            main_bearing,
            cylinders,
        })
    }

    /// Build the engine into `mb`: with `mounted`, the block body (what Table 1 of `params`
    /// leaves after the moving parts, [`MountedEngineSpec::block_properties`]) on the mounts
    /// of `params`, preloaded with the static load of `drive` (module docs), and the crank
    /// train on it (the FCM); without, the crank train on a fixed block (the first half of
    /// the OWCM).
    pub fn build(
        &self,
        mb: &mut ModelBuilder,
        params: Params,
        variant: Variant,
        mounted: bool,
        drive: &Drive,
    ) -> Result<MountedParts, String> {
        if !mounted {
            return self.add_crank_train(mb, Block::Ground, variant, drive);
        }
        let b = self.block_properties(params)?;
        // At rest (given, not left to the consistent initialization, which could share the
        // crank train's start-up velocities with the block).
        let block = mb.add_body(
            Body::new("block", b.mass, b.inertia)
                .at(b.centre)
                .with_velocity(Vec3::zeros())
                .with_angular_velocity(Vec3::zeros()),
        );
        let mut parts = self.add_crank_train(mb, Block::Body(block), variant, drive)?;
        let static_torque = match drive {
            Drive::Running { point, .. } => -point.torque,
            Drive::Quiescent => 0.0,
        };
        let mounts = preloaded(
            &self.params(params).mounts,
            Vec3::zeros(),
            Vec3::new(static_torque, 0.0, 0.0),
        )?;
        parts.mounts = add_mounts(mb, block, &mounts)?;
        parts.mount_specs = mounts;
        parts.block = Some(block);
        Ok(parts)
    }

    /// The quiescent engine for modal analysis: piston 1 at TDC, no gas, no load, the crank
    /// locked to the block, the block on the mounts of `params` (Table 1 of `params`).
    /// Returns the model and the mounts' bushing names (`mount_rl`, `mount_rr`,
    /// `mount_front` for the bundled engine; channels `NAME.fx .. NAME.fz`: the force on the
    /// block, global axes).
    pub fn quiescent_model(&self, params: Params) -> Result<(Model, Vec<String>), String> {
        let mut mb = ModelBuilder::new();
        let parts = self.build(&mut mb, params, Variant::Perfect, true, &Drive::Quiescent)?;
        let model = mb.build().map_err(|e| e.to_string())?;
        Ok((model, parts.mounts))
    }

    /// The single-zone cylinder model at `point` with `fuel_mass` kg per cylinder and cycle.
    pub fn combustion_model(
        &self,
        point: &OperatingPoint,
        fuel_mass: f64,
    ) -> Result<crate::combustion::SingleZoneModel, String> {
        use crate::combustion::{
            AIR_GAS_CONSTANT, HeatTransfer, SingleZoneModel, SingleZoneParameters, Wiebe,
        };
        let c = &self.combustion;
        SingleZoneModel::new(SingleZoneParameters {
            bore: self.bore,
            stroke: self.stroke,
            conrod: self.conrod_length,
            compression_ratio: c.compression_ratio,
            intake_pressure: point.intake_pressure,
            intake_temperature: point.intake_temperature,
            exhaust_pressure: point.exhaust_pressure,
            wall_temperature: c.wall_temperature,
            fuel_mass,
            lower_heating_value: c.lower_heating_value,
            wiebe: Wiebe {
                a: c.wiebe_a,
                m: c.wiebe_m,
                start: c.start_deg.to_radians(),
                duration: c.duration_deg.to_radians(),
            },
            speed: point.omega(),
            gamma: c.gamma,
            gas_constant: AIR_GAS_CONSTANT,
            ivc: c.ivc_deg.to_radians(),
            evo: c.evo_deg.to_radians(),
            heat_transfer: HeatTransfer::Woschni,
            steps_per_degree: 10,
        })
        .map_err(|e| e.to_string())
    }

    /// The cycle-mean torque of one cylinder on `trace`, N m: `(1/4π) ∮ (p − p_cc) A ds/dφ dφ`
    /// with `s` the piston's travel from TDC (the work the gas force does on the crank train
    /// per cycle over 4π), midpoint sums over 0.05° (14 400 points: the periodic integrand
    /// converges far faster than the 1e-6 the calibration needs).
    pub fn cylinder_torque(&self, trace: &dyn PressureTrace) -> f64 {
        let (r, l) = (0.5 * self.stroke, self.conrod_length);
        let area = 0.25 * PI * self.bore * self.bore;
        let n = 14_400;
        let h = 4.0 * PI / n as f64;
        let mut w = 0.0;
        for m in 0..n {
            let phi = -2.0 * PI + (m as f64 + 0.5) * h;
            let (s, c) = phi.sin_cos();
            let ds = r * s * (1.0 + r * c / (l * l - r * r * s * s).sqrt());
            w += (trace.pressure(phi) - 1.0e5) * area * ds;
        }
        w * h / (4.0 * PI)
    }

    /// The calibrated cylinders at `point` (module docs of the RON): the fuel mass per
    /// cylinder and cycle solved (secant on the cycle-mean torque, which is close to linear
    /// in it) so that the engine's cycle-mean indicated torque, `Σ_j s_j T_cyl`, equals the
    /// operating point's torque, with `s_j` the variant's pressure scales; the model has no
    /// friction, so indicated torque = load torque. Returns the traces (scaled) and the
    /// calibration.
    pub fn calibrate(
        &self,
        point: &OperatingPoint,
        variant: Variant,
    ) -> Result<Calibration, String> {
        let n = self.n_cylinders();
        let scales = match variant {
            Variant::Perfect => vec![1.0; n],
            Variant::Imperfect => self.imperfections.pressure_scale.clone(),
        };
        let sum: f64 = scales.iter().sum();
        let target = point.torque / sum;
        let torque_of = |fuel: f64| -> Result<(f64, crate::gas::TracePressure), String> {
            let m = self.combustion_model(point, fuel)?;
            let t = m.pressure_trace().map_err(|e| e.to_string())?;
            Ok((self.cylinder_torque(&t), t))
        };
        let (mut f0, mut f1) = (0.05e-3, 0.25e-3);
        let (mut t0, _) = torque_of(f0)?;
        let (mut t1, mut trace) = torque_of(f1)?;
        let mut iterations = 0;
        while (t1 - target).abs() > 1e-9 * target {
            iterations += 1;
            if iterations > 30 || t1 == t0 {
                return Err(format!(
                    "the fuel calibration at {} rpm did not converge (torque {t1} N m per cylinder, target {target})",
                    point.rpm
                ));
            }
            let f2 = f1 + (target - t1) * (f1 - f0) / (t1 - t0);
            if !(f2.is_finite() && f2 > 0.0) {
                return Err(format!("no fuel mass gives {target} N m per cylinder"));
            }
            (f0, t0) = (f1, t1);
            f1 = f2;
            let (t, tr) = torque_of(f1)?;
            t1 = t;
            trace = tr;
        }
        let cycle = self
            .combustion_model(point, f1)?
            .run()
            .map_err(|e| e.to_string())?;
        let trace: Arc<dyn PressureTrace> = Arc::new(trace);
        let traces = scales
            .iter()
            .map(|&s| -> Arc<dyn PressureTrace> {
                if s == 1.0 {
                    trace.clone()
                } else {
                    Arc::new(ScaledTrace(trace.clone(), s))
                }
            })
            .collect();
        Ok(Calibration {
            fuel_mass: f1,
            cylinder_torque: t1,
            peak_pressure: cycle.peak_pressure,
            peak_angle_deg: cycle.peak_angle.to_degrees(),
            scales,
            traces,
        })
    }
}

/// The result of [`MountedEngineSpec::calibrate`].
#[derive(Clone)]
pub struct Calibration {
    /// Fuel per cylinder and cycle, kg.
    pub fuel_mass: f64,
    /// Cycle-mean torque of one unscaled cylinder, N m.
    pub cylinder_torque: f64,
    /// Peak pressure of the unscaled trace, Pa.
    pub peak_pressure: f64,
    /// Its crank angle, degrees after firing TDC.
    pub peak_angle_deg: f64,
    /// The pressure scales, by cylinder.
    pub scales: Vec<f64>,
    /// The scaled traces, by cylinder.
    pub traces: Vec<Arc<dyn PressureTrace>>,
}

/// `s · p`.
struct ScaledTrace(Arc<dyn PressureTrace>, f64);

impl PressureTrace for ScaledTrace {
    fn pressure(&self, a: f64) -> f64 {
        self.1 * self.0.pressure(a)
    }
    fn derivative(&self, a: f64) -> f64 {
        self.1 * self.0.derivative(a)
    }
}

/// The 6×6 stiffness of a rigid body on `mounts` for small displacements `(u, θ)` about the
/// reference point: a mount at `r` deflects by `u + θ × r = u − [r]ₓ θ`, so
/// `K = Σ Gᵀ diag(k) G` with `G = [1, −[r]ₓ]`.
pub fn mount_stiffness(mounts: &[MountSpec]) -> nalgebra::SMatrix<f64, 6, 6> {
    let mut k = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    for m in mounts {
        let r = Vec3::from(m.position);
        let mut g = nalgebra::SMatrix::<f64, 3, 6>::zeros();
        g.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
        g.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-r.cross_matrix()));
        let d = nalgebra::SMatrix::<f64, 3, 3>::from_diagonal(&Vec3::from(m.stiffness));
        k += g.transpose() * d * g;
    }
    k
}

/// The static deflection `(u, θ)` (m, rad; about the reference point) of a rigid body on
/// `mounts` under the force `f` and the torque `t` about the reference point: `K q = (f, t)`.
pub fn static_deflection(mounts: &[MountSpec], f: Vec3, t: Vec3) -> Result<(Vec3, Vec3), String> {
    let k = mount_stiffness(mounts);
    let rhs = nalgebra::SVector::<f64, 6>::from_column_slice(&[f.x, f.y, f.z, t.x, t.y, t.z]);
    let q = k
        .lu()
        .solve(&rhs)
        .ok_or("the mounts do not hold the block in every direction (singular stiffness)")?;
    Ok((Vec3::new(q[0], q[1], q[2]), Vec3::new(q[3], q[4], q[5])))
}

/// `mounts` with the preload of the static load `(f, t)` on the block: each one's force on
/// the block at its static deflection, `−k ∘ (u + θ × r)`.
pub fn preloaded(mounts: &[MountSpec], f: Vec3, t: Vec3) -> Result<Vec<MountSpec>, String> {
    let (u, th) = static_deflection(mounts, f, t)?;
    Ok(mounts
        .iter()
        .map(|m| {
            let d = u + th.cross(&Vec3::from(m.position));
            let f0 = -Vec3::from(m.stiffness).component_mul(&d);
            MountSpec {
                preload: [f0.x, f0.y, f0.z],
                ..m.clone()
            }
        })
        .collect())
}

/// The marker on the crank at the flywheel, for reading its speed.
pub fn crank_marker(parts: &MountedParts) -> MarkerId {
    parts.crank_train.crank_axis
}
