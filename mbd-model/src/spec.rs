//! The RON schema: what a model file says, by name, before anything is resolved.
//!
//! Every struct here maps one-to-one onto the text of a model file (see
//! `docs/model-format.md`). Units are SI (m, kg, kg m², s, N, N m, rad/s) except where a type
//! says otherwise: angles are always typed ([`Angle::Deg`] or [`Angle::Rad`]) and prescribed
//! speeds are typed ([`AngularSpeed::Rpm`], ...). Nothing here has a default for a physical
//! quantity; the few defaults (`rtol`, `output_step`, empty lists, marker axes parallel to the
//! body axes) are documented on their fields.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A 3-vector written `(x, y, z)`.
pub type Triple = [f64; 3];

/// A whole model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// Version of the format; must be 1.
    pub format: u32,
    /// Gravitational acceleration, global frame, m/s² (write `(0.0, 0.0, 0.0)` for none).
    pub gravity: Triple,
    /// The rigid bodies.
    pub bodies: Vec<BodySpec>,
    /// Frames on bodies (or ground) where joints and forces act; none if omitted.
    #[serde(default)]
    pub markers: Vec<MarkerSpec>,
    /// Joints and user constraints between markers; none if omitted.
    #[serde(default)]
    pub joints: Vec<JointSpec>,
    /// Prescribed joint coordinates; none if omitted.
    #[serde(default)]
    pub motions: Vec<MotionSpec>,
    /// Applied forces and torques; none if omitted.
    #[serde(default)]
    pub forces: Vec<ForceSpec>,
    /// Linear relations between joint coordinates (gears); none if omitted.
    #[serde(default)]
    pub couplers: Vec<CouplerSpec>,
    /// Elastic and contact elements between two markers (beams, bushings, springs,
    /// impacts); none if omitted.
    #[serde(default)]
    pub elements: Vec<ElementSpec>,
    /// How to integrate.
    pub solver: SolverSpec,
    /// What to write; the command line's defaults if omitted.
    #[serde(default)]
    pub output: Option<OutputSpec>,
}

/// An angle, typed by its unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Angle {
    /// Degrees.
    Deg(f64),
    /// Radians.
    Rad(f64),
}

impl Angle {
    /// The angle in radians.
    pub fn radians(self) -> f64 {
        match self {
            Angle::Deg(d) => d.to_radians(),
            Angle::Rad(r) => r,
        }
    }
}

/// An angular speed, typed by its unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum AngularSpeed {
    /// Revolutions per minute.
    Rpm(f64),
    /// Radians per second.
    RadPerS(f64),
    /// Degrees per second.
    DegPerS(f64),
}

impl AngularSpeed {
    /// The speed in rad/s.
    pub fn rad_per_s(self) -> f64 {
        match self {
            AngularSpeed::Rpm(n) => n * std::f64::consts::TAU / 60.0,
            AngularSpeed::RadPerS(w) => w,
            AngularSpeed::DegPerS(d) => d.to_radians(),
        }
    }
}

/// A rigid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Unique name; `"ground"` is reserved.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia tensor about the centre of mass in the body frame, kg m².
    pub inertia: InertiaSpec,
    /// Initial position of the centre of mass, global frame, m.
    pub position: Triple,
    /// Initial orientation of the body frame.
    pub orientation: OrientationSpec,
    /// Initial velocity of the centre of mass, global frame, m/s; stated components are kept
    /// by the velocity projection, the others are free (the projection computes them).
    #[serde(default)]
    pub velocity: Option<ComponentsSpec>,
    /// Initial angular velocity, global frame, rad/s; stated components are kept.
    #[serde(default)]
    pub angular_velocity: Option<ComponentsSpec>,
    /// Global position components `(x, y, z)` the assembly must not move; none if omitted.
    #[serde(default)]
    pub fixed_position: Option<[bool; 3]>,
    /// Keep the initial orientation exactly during assembly; `false` if omitted.
    #[serde(default)]
    pub fixed_orientation: Option<bool>,
}

/// Inertia tensor about the centre of mass, body frame, kg m².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum InertiaSpec {
    /// Principal moments `(Ixx, Iyy, Izz)` along the body axes.
    Diagonal(f64, f64, f64),
    /// The full symmetric tensor by rows, products of inertia with the tensor's sign
    /// (`Jxy = −∫ x y dm`).
    Full(Triple, Triple, Triple),
    /// A point mass: no inertia of its own. The body gets the isotropic inertia `m ρ²` with
    /// `ρ` = 1e-3 of the model's size (physically negligible, numerically well conditioned)
    /// and nothing may turn it: its markers are at its centre of mass and no `Torque` acts
    /// on it.
    PointMass,
}

/// Orientation of a body frame (or marker frame) relative to the global frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum OrientationSpec {
    /// Axes parallel to the global axes.
    Global,
    /// Body-fixed 3-1-3 Euler angles: `A = Rz(psi) Rx(theta) Rz(phi)`.
    Euler313 {
        /// First rotation, about global z.
        psi: Angle,
        /// Second rotation, about the line of nodes.
        theta: Angle,
        /// Third rotation, about body z.
        phi: Angle,
    },
    /// The body x and z axes in the global frame (need not be unit length; `x` is made
    /// perpendicular to `z` by removing its component along `z`).
    Axes {
        /// A direction in the body's xz plane, not parallel to `z`.
        x: Triple,
        /// The body z axis.
        z: Triple,
    },
}

/// Per-component initial values, global frame; a component left out is free.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentsSpec {
    /// Global x component.
    #[serde(default)]
    pub x: Option<f64>,
    /// Global y component.
    #[serde(default)]
    pub y: Option<f64>,
    /// Global z component.
    #[serde(default)]
    pub z: Option<f64>,
}

/// A marker: a frame fixed to a body or to ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerSpec {
    /// Unique name, by convention `"body.what"`.
    pub name: String,
    /// The body it is fixed to, or `"ground"`.
    pub body: String,
    /// Origin in the body frame (relative to the centre of mass), m; in the global frame if
    /// `global` is true.
    pub origin: Triple,
    /// The marker z axis in the same frame as `origin`; parallel to the body z axis if omitted.
    #[serde(default)]
    pub z_axis: Option<Triple>,
    /// A direction in the marker's xz plane (needs `z_axis`); chosen automatically if omitted.
    #[serde(default)]
    pub x_axis: Option<Triple>,
    /// Give `origin` and the axes in the global frame at the initial configuration;
    /// `false` if omitted.
    #[serde(default)]
    pub global: Option<bool>,
}

/// A marker axis, for [`PrimitiveSpec::Perpendicular`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AxisSpec {
    /// x axis.
    X,
    /// y axis.
    Y,
    /// z axis.
    Z,
}

/// One joint primitive, for [`JointSpec::Custom`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PrimitiveSpec {
    /// Origins coincide (3 equations).
    AtPoint,
    /// Origin of J on the z axis of I (2 equations).
    InLine,
    /// Origin of J in the xy plane of I (1 equation).
    InPlane,
    /// Axis of I perpendicular to axis of J (1 equation).
    Perpendicular(AxisSpec, AxisSpec),
}

/// The two markers of a joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointMarkers {
    /// Unique constraint name.
    pub name: String,
    /// Marker I.
    pub i: String,
    /// Marker J.
    pub j: String,
}

/// A joint, a bare primitive, a custom primitive list, or a user constraint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum JointSpec {
    /// Coincident origins (3 equations).
    Spherical(JointMarkers),
    /// Coincident origins, `z_i ⟂ z_j` (4).
    Universal(JointMarkers),
    /// Coincident origins, parallel z axes (5).
    Revolute(JointMarkers),
    /// J on the z axis of I, parallel z axes (4).
    Cylindrical(JointMarkers),
    /// J on the z axis of I, parallel z axes, no rotation about z (5).
    Translational(JointMarkers),
    /// J in the xy plane of I, parallel z axes (3).
    Planar(JointMarkers),
    /// No relative motion (6).
    Fixed(JointMarkers),
    /// The in-line primitive alone: J on the z axis of I (2).
    InLine(JointMarkers),
    /// The in-plane primitive alone: J in the xy plane of I (1).
    InPlane(JointMarkers),
    /// The origins of I and J a fixed distance apart (1): `|p_j − p_i| = distance`.
    Distance {
        /// Unique constraint name.
        name: String,
        /// Marker I.
        i: String,
        /// Marker J.
        j: String,
        /// The distance, m, positive.
        distance: f64,
    },
    /// The orientation primitive: I's axes parallel to J's (3).
    Orientation(JointMarkers),
    /// The parallel-axes primitive: `z_i` parallel to `z_j` (2).
    ParallelAxes(JointMarkers),
    /// A joint from an explicit primitive list.
    Custom {
        /// Unique constraint name.
        name: String,
        /// Marker I.
        i: String,
        /// Marker J.
        j: String,
        /// The primitives, in the order of their equations.
        primitives: Vec<PrimitiveSpec>,
    },
    /// A constraint from the [`crate::Registry`], by its type name.
    User {
        /// The registered type name.
        #[serde(rename = "type")]
        type_name: String,
        /// Unique constraint name.
        name: String,
        /// Marker I, if the type needs one.
        #[serde(default)]
        i: Option<String>,
        /// Marker J, if the type needs one.
        #[serde(default)]
        j: Option<String>,
        /// Further markers, in the order the type documents; none if omitted.
        #[serde(default)]
        markers: Vec<String>,
        /// Joints by name (any entry of `joints` with markers I and J), for a constraint on
        /// their coordinates; none if omitted.
        #[serde(default)]
        joints: Vec<String>,
        /// Numeric parameters by name, in the units the type documents; none if omitted.
        #[serde(default)]
        params: BTreeMap<String, f64>,
    },
}

impl JointSpec {
    /// The RON type name and markers I and J of the entry, if it has both (a user
    /// constraint may not).
    pub fn kind_and_markers(&self) -> (&'static str, Option<(&str, &str)>) {
        fn pair(m: &JointMarkers) -> Option<(&str, &str)> {
            Some((m.i.as_str(), m.j.as_str()))
        }
        match self {
            JointSpec::Spherical(m) => ("Spherical", pair(m)),
            JointSpec::Universal(m) => ("Universal", pair(m)),
            JointSpec::Revolute(m) => ("Revolute", pair(m)),
            JointSpec::Cylindrical(m) => ("Cylindrical", pair(m)),
            JointSpec::Translational(m) => ("Translational", pair(m)),
            JointSpec::Planar(m) => ("Planar", pair(m)),
            JointSpec::Fixed(m) => ("Fixed", pair(m)),
            JointSpec::InLine(m) => ("InLine", pair(m)),
            JointSpec::InPlane(m) => ("InPlane", pair(m)),
            JointSpec::Orientation(m) => ("Orientation", pair(m)),
            JointSpec::ParallelAxes(m) => ("ParallelAxes", pair(m)),
            JointSpec::Distance { i, j, .. } => ("Distance", Some((i.as_str(), j.as_str()))),
            JointSpec::Custom { i, j, .. } => ("Custom", Some((i.as_str(), j.as_str()))),
            JointSpec::User { i, j, .. } => ("User", i.as_deref().zip(j.as_deref())),
        }
    }

    /// The constraint name.
    pub fn name(&self) -> &str {
        match self {
            JointSpec::Spherical(m)
            | JointSpec::Universal(m)
            | JointSpec::Revolute(m)
            | JointSpec::Cylindrical(m)
            | JointSpec::Translational(m)
            | JointSpec::Planar(m)
            | JointSpec::Fixed(m)
            | JointSpec::InLine(m)
            | JointSpec::InPlane(m)
            | JointSpec::Orientation(m)
            | JointSpec::ParallelAxes(m) => &m.name,
            JointSpec::Custom { name, .. }
            | JointSpec::User { name, .. }
            | JointSpec::Distance { name, .. } => name,
        }
    }
}

/// One harmonic term of a prescribed angle: `amplitude · sin(2π frequency t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HarmonicSpec {
    /// Amplitude.
    pub amplitude: Angle,
    /// Frequency, Hz.
    pub frequency: f64,
    /// Phase at t = 0.
    pub phase: Angle,
}

/// One harmonic term of a prescribed displacement: `amplitude · sin(2π frequency t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisplacementHarmonicSpec {
    /// Amplitude, m.
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency: f64,
    /// Phase at t = 0.
    pub phase: Angle,
}

/// A prescribed motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MotionSpec {
    /// The angle of J about `z_i`, from `x_i` to `x_j`:
    /// `θ(t) = start + speed · t + Σ amplitude · sin(2π f t + phase)`.
    Angle {
        /// Unique constraint name.
        name: String,
        /// Marker I (usually the I marker of a revolute joint).
        i: String,
        /// Marker J.
        j: String,
        /// Angle at t = 0 (before the harmonic terms).
        start: Angle,
        /// Constant speed.
        speed: AngularSpeed,
        /// Harmonic terms added to the ramp; none if omitted.
        #[serde(default)]
        harmonics: Vec<HarmonicSpec>,
    },
    /// The displacement of J's origin along `z_i`, `s = z_i·(p_j − p_i)`:
    /// `s(t) = start + speed · t + Σ amplitude · sin(2π f t + phase)`.
    Displacement {
        /// Unique constraint name.
        name: String,
        /// Marker I (usually the I marker of a translational joint).
        i: String,
        /// Marker J.
        j: String,
        /// Displacement at t = 0 (before the harmonic terms), m.
        start: f64,
        /// Constant speed, m/s.
        speed: f64,
        /// Harmonic terms added to the ramp; none if omitted.
        #[serde(default)]
        harmonics: Vec<DisplacementHarmonicSpec>,
    },
    /// The angle of J about `z_i` following a table of time: the natural cubic spline
    /// through `(t, angle)` points (s; strictly increasing times, at least 2 points),
    /// continued outside them along its end slopes; speed and acceleration are the spline's
    /// derivatives.
    AngleTable {
        /// Unique constraint name.
        name: String,
        /// Marker I (usually the I marker of a revolute joint).
        i: String,
        /// Marker J.
        j: String,
        /// `(time s, angle)` points.
        points: Vec<(f64, Angle)>,
    },
    /// The displacement of J's origin along `z_i` following a table of time: the natural
    /// cubic spline through `(t, s)` points (s, m), as [`MotionSpec::AngleTable`].
    DisplacementTable {
        /// Unique constraint name.
        name: String,
        /// Marker I (usually the I marker of a translational joint).
        i: String,
        /// Marker J.
        j: String,
        /// `(time s, displacement m)` points.
        points: Vec<(f64, f64)>,
    },
}

impl MotionSpec {
    /// The constraint name.
    pub fn name(&self) -> &str {
        match self {
            MotionSpec::Angle { name, .. }
            | MotionSpec::Displacement { name, .. }
            | MotionSpec::AngleTable { name, .. }
            | MotionSpec::DisplacementTable { name, .. } => name,
        }
    }
}

/// Two markers whose joint coordinate a coupler reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerPair {
    /// Marker I (the coordinate is measured in its frame).
    pub i: String,
    /// Marker J.
    pub j: String,
}

/// Which coordinate of a joint a coupler term reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CoordinateSpec {
    /// The angle from `x_i` to `x_j` about `z_i`, rad (revolute, cylindrical joints);
    /// continuous over many turns.
    Rotation,
    /// The displacement of J's origin along `z_i`, m (translational, cylindrical joints).
    Translation,
}

/// One term `ratio · s` of a [`CouplerSpec::Linear`] coupler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplerTermSpec {
    /// Marker I of the joint.
    pub i: String,
    /// Marker J of the joint.
    pub j: String,
    /// Which coordinate `s` of the joint.
    pub coordinate: CoordinateSpec,
    /// The factor `r` of `s` (non-zero; units so that `r s` has the units of `constant`).
    pub ratio: f64,
}

/// A coupler: one equation relating two or three joint coordinates linearly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CouplerSpec {
    /// A gear pair: `θ_driven = ratio · θ_driver + offset`, both rotations.
    Gear {
        /// Unique constraint name.
        name: String,
        /// The driver's joint markers (a revolute joint's I and J, say).
        driver: MarkerPair,
        /// The driven joint's markers.
        driven: MarkerPair,
        /// Speed ratio driven/driver, non-zero (negative for an external pair: `−z1/z2`).
        ratio: f64,
        /// Driven angle when the driver is at 0; 0 if omitted.
        #[serde(default)]
        offset: Option<Angle>,
    },
    /// The general linear coupler `Σ ratio_k s_k = constant` over 2 or 3 terms.
    Linear {
        /// Unique constraint name.
        name: String,
        /// The terms (2 or 3).
        terms: Vec<CouplerTermSpec>,
        /// The right-hand side, in the units of `ratio · s` (rad or m); 0 if omitted.
        #[serde(default)]
        constant: Option<f64>,
    },
}

impl CouplerSpec {
    /// The constraint name.
    pub fn name(&self) -> &str {
        match self {
            CouplerSpec::Gear { name, .. } | CouplerSpec::Linear { name, .. } => name,
        }
    }
}

/// Material and cross-section of a [`ElementSpec::Beam`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SectionSpec {
    /// Every section property given.
    General {
        /// Young's modulus `E`, Pa.
        e: f64,
        /// Shear modulus `G`, Pa.
        g: f64,
        /// Cross-section area, m².
        area: f64,
        /// Torsion constant (polar moment for a circle), m⁴.
        ixx: f64,
        /// Second moment of area about the section's y axis (bending in J's xz plane), m⁴.
        iyy: f64,
        /// Second moment of area about the section's z axis (bending in J's xy plane), m⁴.
        izz: f64,
    },
    /// A solid circle: `A = πd²/4`, `Iyy = Izz = πd⁴/64`, `Ixx = πd⁴/32`.
    Circular {
        /// Young's modulus `E`, Pa.
        e: f64,
        /// Shear modulus `G`, Pa.
        g: f64,
        /// Diameter, m.
        diameter: f64,
    },
    /// A tube (hollow circle).
    Tube {
        /// Young's modulus `E`, Pa.
        e: f64,
        /// Shear modulus `G`, Pa.
        g: f64,
        /// Outer diameter, m.
        outer_diameter: f64,
        /// Inner diameter, m (below the outer one).
        inner_diameter: f64,
    },
}

/// An elastic or contact element between markers I and J (see `mbd-beams`): the force and
/// torque act on I, and J receives the equal and opposite load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ElementSpec {
    /// The Euler-Bernoulli beam field from J (root, x axis along the beam) to I (tip).
    Beam {
        /// Unique force-element name.
        name: String,
        /// Marker I, the tip.
        i: String,
        /// Marker J, the root; its x axis points along the beam towards I.
        j: String,
        /// Undeformed length, m.
        length: f64,
        /// Material and cross-section.
        section: SectionSpec,
        /// Stiffness-proportional damping `c_ratio` (`D = c_ratio K`), s; a mode of circular
        /// frequency ω gets the damping ratio `c_ratio ω / 2`.
        damping: f64,
        /// Shear-area ratios `(ASY, ASZ)` for the Timoshenko correction; `(0, 0)`
        /// (Euler-Bernoulli) if omitted.
        #[serde(default)]
        shear_area_ratios: Option<(f64, f64)>,
    },
    /// The six-component linear bushing, J's frame, componentwise.
    Bushing {
        /// Unique force-element name.
        name: String,
        /// Marker I (loaded).
        i: String,
        /// Marker J (deformation measured in its frame).
        j: String,
        /// Translational stiffness along J's x, y, z, N/m.
        stiffness: Triple,
        /// Rotational stiffness about J's x, y, z, N m/rad.
        torsional_stiffness: Triple,
        /// Translational damping, N s/m.
        damping: Triple,
        /// Rotational damping, N m s/rad.
        torsional_damping: Triple,
        /// Force on I when undeformed, J's frame, N; none if omitted.
        #[serde(default)]
        preload_force: Option<Triple>,
        /// Torque on I when undeformed, J's frame, N m; none if omitted.
        #[serde(default)]
        preload_torque: Option<Triple>,
    },
    /// A translational spring-damper along the line between the marker origins.
    SpringDamper {
        /// Unique force-element name.
        name: String,
        /// Marker I.
        i: String,
        /// Marker J.
        j: String,
        /// Linear stiffness `k`, N/m; give it or `table`, not both.
        #[serde(default)]
        stiffness: Option<f64>,
        /// Damping `c`, N s/m.
        damping: f64,
        /// Free length `l0`, m.
        free_length: f64,
        /// Force pushing the markers apart at any length, N; 0 if omitted.
        #[serde(default)]
        preload: Option<f64>,
        /// Spring force (N, positive in tension) against deflection `l − l0` (m), at least
        /// two points with strictly increasing deflections, extended linearly; replaces
        /// `stiffness`.
        #[serde(default)]
        table: Option<Vec<(f64, f64)>>,
    },
    /// A torsional spring-damper about the common z axis of I and J.
    TorsionSpring {
        /// Unique force-element name.
        name: String,
        /// Marker I.
        i: String,
        /// Marker J (the angle of `x_i` is measured about `z_j` from `x_j`).
        j: String,
        /// Stiffness `k`, N m/rad.
        stiffness: f64,
        /// Damping `c`, N m s/rad.
        damping: f64,
        /// Angle at which the spring is relaxed.
        free_angle: Angle,
        /// Torque on I about `z_j` at any angle, N m; 0 if omitted.
        #[serde(default)]
        preload: Option<f64>,
    },
    /// A one-sided contact along J's z axis: `F = k (x1 − x)^e − STEP(..) x'` for gap
    /// `x < x1`.
    Impact {
        /// Unique force-element name.
        name: String,
        /// Marker I (pushed along `z_j`).
        i: String,
        /// Marker J (the gap is the z of I's origin in J's frame).
        j: String,
        /// Stiffness `k`, N/m^e.
        stiffness: f64,
        /// Force exponent `e`, at least 1 (1.5 for Hertzian point contact).
        exponent: f64,
        /// Largest damping `c_max`, N s/m, reached at `penetration`.
        damping: f64,
        /// Penetration depth `d` at which the damping reaches `damping`, m (positive).
        penetration: f64,
        /// Trigger gap `x1`: contact while the gap is below it, m.
        trigger: f64,
    },
    /// The hydrodynamic short journal bearing (Ocvirk film, half-Sommerfeld cavitation, its
    /// friction torque and an asperity contact near ε = 1; `mbd_beams::journal_bearing`)
    /// between the journal marker I and the shell marker J, z along the bearing axis.
    JournalBearing {
        /// Unique force-element name.
        name: String,
        /// Marker I, at the journal's centre on its axis.
        i: String,
        /// Marker J, at the shell's centre, z along the bearing axis.
        j: String,
        /// Journal radius `R`, m.
        radius: f64,
        /// Bearing length `L` along the axis, m.
        length: f64,
        /// Radial clearance `c`, m.
        clearance: f64,
        /// Oil dynamic viscosity `η`, Pa s.
        viscosity: f64,
        /// The arc the friction torque shears: `Half` (the π-film, default) or `Full`.
        #[serde(default)]
        shear_arc: Option<ShearArcSpec>,
        /// Eccentricity ratio where the asperity contact begins (0 < ε_a < 0.99); 0.95 if
        /// omitted.
        #[serde(default)]
        asperity_onset: Option<f64>,
        /// Asperity contact stiffness, N/m; 1e10 if omitted.
        #[serde(default)]
        asperity_stiffness: Option<f64>,
    },
}

/// The arc whose Couette shear gives a journal bearing's friction torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShearArcSpec {
    /// The π-film (seed 002 eq 19 at ε = 0).
    Half,
    /// The whole circumference.
    Full,
}

impl ElementSpec {
    /// The element's name.
    pub fn name(&self) -> &str {
        match self {
            ElementSpec::Beam { name, .. }
            | ElementSpec::Bushing { name, .. }
            | ElementSpec::SpringDamper { name, .. }
            | ElementSpec::TorsionSpring { name, .. }
            | ElementSpec::Impact { name, .. }
            | ElementSpec::JournalBearing { name, .. } => name,
        }
    }

    /// The element's kind in words ("beam", "bushing", ...), as messages name it.
    pub fn kind(&self) -> &'static str {
        match self {
            ElementSpec::Beam { .. } => "beam",
            ElementSpec::Bushing { .. } => "bushing",
            ElementSpec::SpringDamper { .. } => "spring-damper",
            ElementSpec::TorsionSpring { .. } => "torsion spring",
            ElementSpec::Impact { .. } => "impact",
            ElementSpec::JournalBearing { .. } => "journal bearing",
        }
    }

    /// Markers I and J by name.
    pub fn markers(&self) -> (&str, &str) {
        match self {
            ElementSpec::Beam { i, j, .. }
            | ElementSpec::Bushing { i, j, .. }
            | ElementSpec::SpringDamper { i, j, .. }
            | ElementSpec::TorsionSpring { i, j, .. }
            | ElementSpec::Impact { i, j, .. }
            | ElementSpec::JournalBearing { i, j, .. } => (i, j),
        }
    }
}

/// The frame a load vector is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DirectionSpec {
    /// Global axes.
    Global,
    /// The axes of the marker where the load acts (they turn with its body).
    Marker,
}

/// A dimensionless factor multiplying a load: a function of time, of a joint angle or of a
/// relative angular speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ScaleSpec {
    /// Piecewise linear through `(time s, factor)` points with strictly increasing times,
    /// held at the end values outside them.
    Table(Vec<(f64, f64)>),
    /// A function of time; the shape's abscissa is in s.
    Time(ShapeSpec<f64>),
    /// A function of the rotation angle of marker `j` about the z axis of marker `i`
    /// (unwrapped over many turns); the shape's abscissae are typed angles.
    Angle {
        /// Marker I: its z axis is the axis, its x axis the zero.
        i: String,
        /// Marker J: its x axis is the pointer.
        j: String,
        /// The function.
        shape: ShapeSpec<Angle>,
    },
    /// A function of the angular speed of marker `j` relative to marker `i` about the z axis
    /// of `i`; the shape's abscissa is in rad/s.
    Speed {
        /// Marker I: its z axis is the axis.
        i: String,
        /// Marker J.
        j: String,
        /// The function.
        shape: ShapeSpec<f64>,
    },
}

/// The older name of [`ScaleSpec`].
pub type TimeFunctionSpec = ScaleSpec;

/// The form of a dimensionless function `f(x)`; `X` is the abscissa: a number (s or rad/s)
/// or a typed [`Angle`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ShapeSpec<X> {
    /// Piecewise linear through `(x, f)` points, strictly increasing x, at least 2 points,
    /// held at the end values outside them.
    Table(Vec<(X, f64)>),
    /// Natural cubic spline through `(x, f)` points, strictly increasing x, at least 2
    /// points, held at the end values outside them.
    Spline(Vec<(X, f64)>),
    /// Periodic cubic spline through one period of `(x, f)` points (all before
    /// `x[0] + period`; the closing point is added).
    PeriodicSpline {
        /// The period, in the unit of x.
        period: X,
        /// One period of points, strictly increasing x.
        points: Vec<(X, f64)>,
    },
    /// ADAMS `STEP`: `h0` up to `x0`, a cubic to `h1` at `x1 > x0`, `h1` after.
    Step {
        /// Start of the transition.
        x0: X,
        /// Value before it.
        h0: f64,
        /// End of the transition.
        x1: X,
        /// Value after it.
        h1: f64,
    },
    /// `amplitude · sin(omega · x + phase) + offset`.
    Harmonic {
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency, rad per unit of x: rad/s for a function of time, the order
        /// (per rad, 0.5 for a 720° cycle) for an angle, per rad/s for a speed.
        omega: f64,
        /// Phase.
        phase: Angle,
        /// Mean value.
        offset: f64,
    },
}

/// The parts of a force or torque.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Unique force name.
    pub name: String,
    /// The marker where it acts.
    pub marker: String,
    /// The frame `value` is given in.
    pub direction: DirectionSpec,
    /// The load vector: N for a force, N m for a torque.
    pub value: Triple,
    /// A factor multiplying `value` (of time, of a joint angle or of a speed); 1 if omitted.
    #[serde(default)]
    pub scale: Option<ScaleSpec>,
}

/// An applied load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ForceSpec {
    /// A force at the marker origin, N.
    Force(LoadSpec),
    /// A pure torque on the marker's body, N m.
    Torque(LoadSpec),
}

impl ForceSpec {
    /// The load's parts.
    pub fn load(&self) -> &LoadSpec {
        match self {
            ForceSpec::Force(l) | ForceSpec::Torque(l) => l,
        }
    }
}

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Simulated time, s (the run starts at 0).
    pub end_time: f64,
    /// Interval between output rows, s; `end_time / 1000` if omitted.
    #[serde(default)]
    pub output_step: Option<f64>,
    /// Relative tolerance of the integrator; 1e-6 if omitted.
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Largest integrator step, s; unlimited if omitted.
    #[serde(default)]
    pub max_step: Option<f64>,
    /// Largest BDF order, 1 to 5; 5 if omitted.
    #[serde(default)]
    pub max_order: Option<usize>,
    /// Angle and Euler-rate tolerances of the bodies; `Model` if omitted.
    #[serde(default)]
    pub rotation_tolerance: Option<RotationToleranceSpec>,
}

/// `solver.rotation_tolerance` (see `mbd_core::RotationTolerance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RotationToleranceSpec {
    /// The same angle and rate tolerances for every body.
    Model,
    /// Each body's scaled by the model's size over the body's.
    BodySize,
}

/// What to write.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// CSV file, relative to the working directory of `mbd run`.
    #[serde(default)]
    pub csv: Option<String>,
    /// Channels to write (`time` is always first); exact names or a prefix ending in `*`
    /// (`"crank.*"`); every channel if omitted.
    #[serde(default)]
    pub channels: Option<Vec<String>>,
}
