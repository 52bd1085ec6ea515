//! The clutch release system as a multibody subsystem: diaphragm spring, fingers, release
//! bearing, release fork and lever, cable and pedal (seed 002, section 3.6, Fig 14: clutch
//! "whoop").
//!
//! **Why.** Whoop is a 250–300 Hz pedal vibration during clutch actuation, excited by the
//! flywheel's axial ("nodding") motion, itself driven by the half-order torsion-deflection
//! content of the crankshaft; it appears when a multiple of the half engine order meets the
//! natural frequency of the release lever, 250–270 Hz in the seed. The palliative of the seed
//! (a "Diehl fix") adds a mass and a rubber damper to the lever, moving that frequency to
//! 450–520 Hz. This module builds the release system on any flywheel body and reports the
//! lever mode, the contact force between release bearing and fingers, and the lever response.
//!
//! # Conventions
//!
//! The caller gives the flywheel body and the **face frame** `F`: a global frame at the
//! initial configuration, origin at the centre of the flywheel's friction face, **z axis along
//! the crank axis pointing away from the engine** (towards the gearbox: global +x for the
//! crank trains of [`crate::crank_train`], flywheel at the rear end), **x axis the radial
//! direction in which the release lever lies** (its pivot and cable end are on the +x side).
//! Every position below is in `F` (`X`, `Y`, `Z`, m). The lever pivot axis is `a = x_F × z_F`
//! (= −y_F): a positive rotation about `a` turns the x axis towards +z.
//!
//! The **release travel** `s` (m) is positive *towards the flywheel* (−z_F), the direction in
//! which the bearing pushes the fingers to release the clutch. The **release angle** `ρ` of
//! the fork and of the lever (rad) is their rotation about `a`; positive `ρ` moves the fork
//! tip towards the flywheel and the cable end away from it (a lever of the first kind).
//!
//! # The parts (design pose: every `s` and `ρ` zero)
//!
//! | body | joint | position in `F` |
//! |---|---|---|
//! | `fingers`: diaphragm finger tips | translational on the flywheel along z_F (turns with it) | `(0, 0, Z_t)` |
//! | `diaphragm`: Belleville annulus and pressure plate, reduced to the release point | translational on the flywheel along z_F | `(0, 0, Z_t − 0.01)` |
//! | `bearing`: release bearing (non-rotating race and sleeve) | translational to ground along z_F (guide tube) | front face `(0, 0, Z_t)`, rear face `(0, 0, Z_t + L_b)` |
//! | `fork`: inner arm of the release lever, tip on the bearing's rear face | revolute to ground about `a` at the pivot `(a_b, 0, Z_t + L_b)`, tip in the rear-face plane (in-plane primitive) | tip `(0, 0, Z_t + L_b)` |
//! | `lever`: outer arm, cable end | revolute to ground about `a` at the same pivot | cable end `(a_b + a_c, 0, Z_t + L_b)` |
//! | `pedal_end`: the cable's pedal end | translational to ground along z_F, travel prescribed ([`PedalProfile`]) | `(a_b + a_c, 0, Z_t + L_b + L_c)` |
//!
//! Force elements, all between markers on the axis or at the pivot:
//!
//! ```text
//! release_contact   Impact, bearing front face (I) on finger tips (J, z_J = +z_F):
//!                   gap x = s_f − s_b, N = k_c (−x)^e (+ damping) for x < 0      (seed Fig 14)
//! fingers           TranslationalSpringDamper fingers–diaphragm: N = k_f (s_f − s_d) + c_f ṡ
//! diaphragm         TranslationalSpringDamper diaphragm–cover, table: P(s_d) = F_B(δ_0 + s_d/i)/i
//! driven_plate      Impact diaphragm on cover (z_J = −z_F): C = (k_cu/i²)(−s_d)    for s_d < 0
//! pivot             RotationalSpringDamper lever (I) on fork (J) about a: T = −k_p (ρ_l − ρ_f) − c_p ρ̇
//! cable             TranslationalSpringDamper cable end–pedal end: T = k_ca (l − l_0) + c_ca l̇
//! fix_rubber        (with the fix) RotationalSpringDamper in parallel with the pivot
//! ```
//!
//! **Diaphragm in release coordinates.** The diaphragm spring is a Belleville annulus between
//! the cover fulcrum and the pressure-plate rim, with fingers inside: pushing the finger tips
//! towards the flywheel by `s` lifts the rim by `s/i` (`i` the diaphragm lever ratio, tip-to-
//! fulcrum over fulcrum-to-rim) and deflects the Belleville further, past its installed point,
//! onto the falling branch of its characteristic `F_B(δ)`. By virtual work the spring acts at
//! the release point as `P(s) = F_B(δ_0 + s/i)/i` (`δ_0`, the rim deflection at lift-off) and
//! the pressure plate and annulus as the mass `(m_pp + m_B/3)/i²` (the annulus moves from zero
//! at the fulcrum to `s/i` at the rim: a third of its mass). The `diaphragm` body carries that
//! reduced mass along the release coordinate. Limitation: the reduction is exact for motion
//! relative to the cover; under an axial acceleration of the flywheel the real pressure plate
//! loads the fingers with `m_pp a / i`, the reduced body with `m_pp a / i²`.
//!
//! **Driven plate.** Lumped into its cushion spring, a one-sided contact that holds the rim
//! (reduced: the diaphragm body) while the clutch is engaged, `s_d < 0`; once the plate is
//! released (`s_d > 0`) it carries nothing, and its mass is on the gearbox input shaft, which
//! takes no part in the axial dynamics of the release system. So it is no body here.
//!
//! **Pivot stiffness.** The fork (bearing side) and the lever (cable side) turn on one pivot
//! and are joined there by a torsional spring: the compliance of the pivot mounting and of the
//! lever's own bending, lumped at the pivot. Both arms rotate together through the release
//! travel; the spring only twists by the transmitted torque over its stiffness (80 N m over
//! 786 N m/rad, 0.10 rad, at full release in the default). That is what lets the pivot
//! stiffness set the lever's rocking frequency without opposing the pedal. The stiffness is tuned from a target
//! frequency ([`PivotStiffness::Tuned`], [`ClutchSpec::pivot_stiffness`]).
//!
//! **The fix.** The seed gives the effect of the palliative (lever frequency from 250–270 Hz to
//! 450–520 Hz), not its construction. Modelled here as a mass clamped on the lever
//! ([`LeverFix::added_mass`] at [`LeverFix::mass_arm`] from the pivot) and a rubber block
//! bridging lever and fork at the pivot, in parallel with the pivot stiffness: stiffness tuned
//! so that the lever mode is at [`LeverFix::frequency`], damping from the rubber's loss factor,
//! `c = η k / ω` (the equivalent viscous damper at that frequency).
//!
//! **Statics.** [`ClutchSpec::add`] places every body at the static equilibrium for the pedal
//! travel at `t = 0` ([`ClutchSpec::statics`]), so a simulation starts at rest. The planar
//! chain is solved exactly (trigonometric lever kinematics, cable direction included):
//! parametrized by the diaphragm travel `s_d`, the chain gives `N`, `s_f`, `s_b`, `ρ_f`, the
//! pivot torque, `ρ_l`, the cable tension and finally the pedal travel, which is inverted by
//! bisection. The cable's free length is chosen so that the pedal-up state (`p = 0`) carries
//! the bearing preload [`ClutchSpec::bearing_preload`]. Gravity is neglected in the statics
//! (the lever's weight moment, 0.2 N m, against 80 N m at release).
//!
//! **Lever frequency, closed form.** Linearized about the equilibrium, the chain has four
//! freedoms `q = (ρ_l, ρ_f, s_f, s_d)`, mass matrix
//! `M = diag(J_l, J_f + m_b a_b² cos² ρ_f, m_f, m_d)` and stiffness `K(k_p) = K_0 + k_p v vᵀ`,
//! `v = e_l − e_f`. `det(K − ω² M)` is linear in `k_p` (a rank-one update), so the pivot
//! stiffness that puts an eigenvalue at `ω` is
//!
//! ```text
//! k_p = −det(K_0 − ω² M) / (det(K_0 + v vᵀ − ω² M) − det(K_0 − ω² M))
//! ```
//!
//! iterated with the statics (the pivot twist moves the operating point slightly; the
//! fixed point is iterated to a relative change below 1e-12). The tuning then checks that
//! the mode at `ω` is the one
//! with most of its kinetic energy in the lever. The full model's modal analysis
//! ([`mbd_core::linear::modes`], with [`lever_mode`]) verifies it (`tests/tests/clutch.rs`).

use mbd_beams::{
    ElementError, Impact, ImpactProperties, RotationalSpringDamper, TranslationalSpringDamper,
};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::function::{Extrapolation, PiecewiseLinear, ScalarFunction, Step5};
use mbd_core::linear::{ModalAnalysis, Mode};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, MarkerId, ModelBuilder};
use mbd_joints::{DisplacementMotion, Joint, JointKind, Primitive};
use std::f64::consts::PI;

/// Why a clutch cannot be built; every variant names the spec field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ClutchError {
    /// A parameter outside its physical range.
    #[error("clutch \"{clutch}\": {field} must be {requirement}, got {value}")]
    InvalidParameter {
        /// The clutch's name.
        clutch: String,
        /// The field, with its unit.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A characteristic table that cannot be used.
    #[error("clutch \"{clutch}\": {field}: {reason}")]
    InvalidTable {
        /// The clutch's name.
        clutch: String,
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The release chain has no (or no unique) static equilibrium.
    #[error(
        "clutch \"{clutch}\": no static equilibrium at pedal travel {pedal_travel} m: {reason}"
    )]
    NoEquilibrium {
        /// The clutch's name.
        clutch: String,
        /// The pedal travel asked for, m.
        pedal_travel: f64,
        /// Why.
        reason: String,
    },
    /// A stiffness could not be tuned to its target frequency.
    #[error("clutch \"{clutch}\": {field}: cannot reach {target_hz} Hz: {reason}")]
    Tuning {
        /// The clutch's name.
        clutch: String,
        /// The field holding the target.
        field: &'static str,
        /// The target frequency, Hz.
        target_hz: f64,
        /// Why.
        reason: String,
    },
    /// A force element refused its parameters.
    #[error(transparent)]
    Element(#[from] ElementError),
}

/// The Almen–László load–deflection formula of a Belleville (disc) spring loaded at its edges:
///
/// ```text
/// F(δ) = 4E/(1 − ν²) · t⁴/(K₁ D_e²) · (δ/t) · [(h₀/t − δ/t)(h₀/t − δ/(2t)) + 1]
/// K₁   = (1/π) ((d − 1)/d)² / ((d + 1)/(d − 1) − 2/ln d),     d = D_e/D_i
/// ```
///
/// with `δ` the deflection from the free cone (m), `F` the load (N). With `h₀/t > √2` the
/// characteristic has a falling branch between its maximum and minimum, which is what a
/// diaphragm clutch uses: the clamp load holds as the facings wear, and the release load falls
/// as the pedal goes down.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlmenLaszlo {
    /// Young's modulus `E`, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio `ν`.
    pub poisson_ratio: f64,
    /// Sheet thickness `t`, m.
    pub thickness: f64,
    /// Free cone height of the annulus `h₀`, m.
    pub cone_height: f64,
    /// Outer load diameter `D_e` (the pressure-plate rim contact), m.
    pub outer_diameter: f64,
    /// Inner load diameter `D_i` (the cover fulcrum ring), m.
    pub inner_diameter: f64,
}

impl AlmenLaszlo {
    /// A diaphragm spring for a 220 mm clutch: spring steel (E = 206 GPa, ν = 0.3), t = 2.5 mm,
    /// h₀ = 4.2 mm (h₀/t = 1.68: a falling branch, from a maximum of 5.15 kN at 2.9 mm to a
    /// minimum of 4.35 kN at 5.5 mm), rim contact on 205 mm, cover fulcrum on 170 mm.
    pub fn seed_default() -> Self {
        AlmenLaszlo {
            youngs_modulus: 206e9,
            poisson_ratio: 0.3,
            thickness: 2.5e-3,
            cone_height: 4.2e-3,
            outer_diameter: 0.205,
            inner_diameter: 0.170,
        }
    }

    /// `K₁` of the formula (dimensionless).
    pub fn k1(&self) -> f64 {
        let d = self.outer_diameter / self.inner_diameter;
        ((d - 1.0) / d).powi(2) / PI / ((d + 1.0) / (d - 1.0) - 2.0 / d.ln())
    }

    /// Load `F` (N) at deflection `δ` (m) from the free cone.
    pub fn load(&self, deflection: f64) -> f64 {
        let (t, h) = (self.thickness, self.cone_height);
        let c = 4.0 * self.youngs_modulus / (1.0 - self.poisson_ratio.powi(2)) * t.powi(4)
            / (self.k1() * self.outer_diameter.powi(2));
        let (x, hr) = (deflection / t, h / t);
        c * x * ((hr - x) * (hr - x / 2.0) + 1.0)
    }

    /// The diaphragm lever ratio `i = (D_i − d_r)/(D_e − D_i)` for finger tips loaded on the
    /// diameter `release_diameter` (m): tip travel over rim travel about the cover fulcrum.
    pub fn lever_ratio(&self, release_diameter: f64) -> f64 {
        (self.inner_diameter - release_diameter) / (self.outer_diameter - self.inner_diameter)
    }

    /// `n + 1` equally spaced points `(δ, F(δ))` from 0 to `max_deflection` (m, N).
    pub fn table(&self, max_deflection: f64, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(1);
        (0..=n)
            .map(|k| {
                let d = max_deflection * k as f64 / n as f64;
                (d, self.load(d))
            })
            .collect()
    }
}

/// Clutch pedal travel against time: depress, hold, release, each a quintic step
/// ([`Step5`], C2, zero speed and acceleration at both ends):
///
/// ```text
/// p(t) = STEP5(t, t₀, 0, t₀ + T_d, p_max) − STEP5(t, t₁, 0, t₁ + T_r, p_max),  t₁ = t₀ + T_d + T_h
/// ```
///
/// `p` is the travel of the cable's pedal end (m, positive pulling the cable: releasing the
/// clutch), i.e. the foot-pad travel divided by the pedal ratio (about 6 for a 140 mm pedal
/// stroke). An infinite hold time keeps the pedal down.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PedalProfile {
    /// Start of the depression `t₀`, s.
    pub depress_start: f64,
    /// Duration of the depression `T_d`, s (> 0).
    pub depress_time: f64,
    /// Time held down `T_h`, s (≥ 0, may be infinite).
    pub hold_time: f64,
    /// Duration of the release `T_r`, s (> 0).
    pub release_time: f64,
    /// Full travel `p_max` of the cable's pedal end, m (≥ 0).
    pub travel: f64,
}

impl PedalProfile {
    /// The seed's actuation, paced like a driver's: depress from 0.05 s over 0.3 s, hold 0.4 s,
    /// release over 0.4 s; 30 mm of cable travel (the full release of [`ClutchSpec::seed_default`]).
    pub fn seed_default() -> Self {
        PedalProfile {
            depress_start: 0.05,
            depress_time: 0.3,
            hold_time: 0.4,
            release_time: 0.4,
            travel: 0.03,
        }
    }

    /// The pedal held at `travel` (m) for all `t ≥ 0` (depressed before the start).
    pub fn held(travel: f64) -> Self {
        PedalProfile {
            depress_start: -2.0,
            depress_time: 1.0,
            hold_time: f64::INFINITY,
            release_time: 1.0,
            travel,
        }
    }

    fn steps(&self) -> Result<(Step5, Option<Step5>), mbd_core::function::FunctionError> {
        let t0 = self.depress_start;
        let down = Step5::new(t0, 0.0, t0 + self.depress_time, self.travel)?;
        let t1 = t0 + self.depress_time + self.hold_time;
        let up = if t1.is_finite() {
            Some(Step5::new(t1, 0.0, t1 + self.release_time, self.travel)?)
        } else {
            None
        };
        Ok((down, up))
    }

    /// `[p, ṗ, p̈]` at time `t` (m, m/s, m/s²); zero for an invalid profile (which
    /// [`ClutchSpec::add`] refuses).
    pub fn travel_at(&self, t: f64) -> [f64; 3] {
        let Ok((down, up)) = self.steps() else {
            return [0.0; 3];
        };
        let mut p = [down.value(t), down.derivative(t), down.second_derivative(t)];
        if let Some(up) = up {
            p[0] -= up.value(t);
            p[1] -= up.derivative(t);
            p[2] -= up.second_derivative(t);
        }
        p
    }

    fn check(&self, clutch: &str) -> Result<(), ClutchError> {
        let c = Checker(clutch);
        c.finite("pedal depress_start (s)", self.depress_start)?;
        c.positive("pedal depress_time (s)", self.depress_time)?;
        if self.hold_time.is_nan() || self.hold_time < 0.0 {
            return Err(ClutchError::InvalidParameter {
                clutch: clutch.into(),
                field: "pedal hold_time (s)",
                requirement: "non-negative (infinite: held)",
                value: self.hold_time,
            });
        }
        c.positive("pedal release_time (s)", self.release_time)?;
        c.non_negative("pedal travel (m)", self.travel)?;
        self.steps().map_err(|e| ClutchError::InvalidTable {
            clutch: clutch.into(),
            field: "pedal",
            reason: e.to_string(),
        })?;
        Ok(())
    }
}

/// How the pivot stiffness `k_p` (N m/rad) is given.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PivotStiffness {
    /// Directly, N m/rad.
    Given(f64),
    /// From the lever's natural frequency at full pedal travel, Hz (closed form, module docs).
    Tuned {
        /// Target lever frequency, Hz.
        frequency_hz: f64,
    },
}

/// The palliative of the seed: a mass on the lever and a rubber block across the pivot
/// (module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeverFix {
    /// Added mass, kg (a point mass on the lever).
    pub added_mass: f64,
    /// Its distance from the pivot along the lever, m.
    pub mass_arm: f64,
    /// Lever frequency with the fix at full pedal travel, Hz: sets the rubber's stiffness.
    pub frequency: f64,
    /// Loss factor of the rubber `η` (c = η k / ω).
    pub loss_factor: f64,
}

impl LeverFix {
    /// 0.05 kg at 80 mm from the pivot (under a third of the lever's mass), lever moved to 485 Hz
    /// (the middle of the seed's 450–520 Hz), rubber loss factor 0.25 (a filled damping
    /// rubber; natural rubber is nearer 0.1).
    pub fn seed_default() -> Self {
        LeverFix {
            added_mass: 0.05,
            mass_arm: 0.08,
            frequency: 485.0,
            loss_factor: 0.25,
        }
    }
}

/// How the diaphragm spring is described (in a clutch file: `diaphragm: AlmenLaszlo(..)` or
/// `diaphragm: Table(..)`); [`ClutchSpec::diaphragm_table`] and
/// [`ClutchSpec::diaphragm_ratio`] are made from it.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DiaphragmSpec {
    /// A Belleville annulus by the Almén-László formula, tabulated.
    AlmenLaszlo {
        /// The annulus.
        spring: AlmenLaszlo,
        /// Diameter on which the release bearing loads the finger tips, m (sets the lever
        /// ratio, [`AlmenLaszlo::lever_ratio`]).
        release_diameter: f64,
        /// The table runs from the free cone to this rim deflection, m.
        tabulated_to: f64,
        /// Equal intervals of the table (at least 1).
        intervals: usize,
    },
    /// A measured characteristic.
    Table {
        /// `(rim deflection from the free cone (m), rim load (N))`, increasing deflections.
        points: Vec<(f64, f64)>,
        /// Lever ratio `i` (finger-tip travel over rim travel).
        ratio: f64,
    },
}

impl DiaphragmSpec {
    /// The rim characteristic table and the lever ratio.
    pub fn table_and_ratio(&self) -> (Vec<(f64, f64)>, f64) {
        match self {
            DiaphragmSpec::AlmenLaszlo {
                spring,
                release_diameter,
                tabulated_to,
                intervals,
            } => (
                spring.table(*tabulated_to, *intervals),
                spring.lever_ratio(*release_diameter),
            ),
            DiaphragmSpec::Table { points, ratio } => (points.clone(), *ratio),
        }
    }
}

/// The most intervals a tabulated Almén-László diaphragm may have (the table is built in
/// memory; the seed's has 32, and 10 000 resolve the curve far beyond its accuracy).
pub const MAX_DIAPHRAGM_INTERVALS: usize = 10_000;

/// The seed's clutch as a description file ([`ClutchSpec::from_ron`]): `engine-models/models/clutch_220mm.ron`.
pub const SEED_CLUTCH_RON: &str = include_str!("../models/clutch_220mm.ron");

/// The whole release system, SI units (module docs for the geometry and the equations).
///
/// Read from RON ([`ClutchSpec::from_ron`], [`SEED_CLUTCH_RON`]) with every field below
/// except the two the diaphragm description makes, `diaphragm_table` and `diaphragm_ratio`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClutchSpec {
    /// Prefix of every body, marker and element name (`"{name}.lever"`, ...).
    pub name: String,
    /// The diaphragm spring as described; `diaphragm_table` and `diaphragm_ratio` are made
    /// from it when the description is read (code that changes it afterwards calls
    /// [`ClutchSpec::tabulate_diaphragm`]).
    pub diaphragm: DiaphragmSpec,
    /// Diaphragm characteristic: `(rim deflection δ from the free cone (m), rim load (N))`,
    /// strictly increasing deflections, at least 2 points.
    #[serde(skip)]
    pub diaphragm_table: Vec<(f64, f64)>,
    /// Diaphragm lever ratio `i` (finger-tip travel over rim travel).
    #[serde(skip)]
    pub diaphragm_ratio: f64,
    /// Rim deflection `δ_0` at lift-off (the cushion spring just unloaded), m.
    pub lift_off_deflection: f64,
    /// Damping of the diaphragm in release coordinates (spring hysteresis as viscous), N s/m.
    pub diaphragm_damping: f64,
    /// Pressure-plate mass, kg.
    pub pressure_plate_mass: f64,
    /// Mass of the diaphragm's Belleville annulus (fulcrum to rim), kg.
    pub annulus_mass: f64,
    /// Cushion-spring (driven plate) stiffness at the rim, N/m.
    pub cushion_stiffness: f64,
    /// Cushion damping at the rim, N s/m.
    pub cushion_damping: f64,
    /// Effective axial mass of the finger tips, kg.
    pub finger_mass: f64,
    /// Finger stiffness at the tips (all fingers, bending), N/m.
    pub finger_stiffness: f64,
    /// Finger damping, N s/m.
    pub finger_damping: f64,
    /// Axial distance `Z_t` of the finger tips from the friction face, m.
    pub finger_tip_offset: f64,
    /// Release-bearing mass (non-rotating race, rotating race, sleeve), kg.
    pub bearing_mass: f64,
    /// Axial length `L_b` of the bearing from its front (finger) face to its rear (fork) face, m.
    pub bearing_length: f64,
    /// Bearing–finger contact: stiffness `k` (N/m^e), exponent `e`, damping (N s/m) and the
    /// penetration at which the damping is full (m); the trigger gap is 0.
    pub contact_stiffness: f64,
    /// Contact force exponent `e` (≥ 1).
    pub contact_exponent: f64,
    /// Contact damping `c_max`, N s/m.
    pub contact_damping: f64,
    /// Contact penetration at full damping, m.
    pub contact_penetration: f64,
    /// Fork arm `a_b`: pivot to the bearing contact (the pivot is at radius `a_b`), m.
    pub fork_arm: f64,
    /// Fork mass (a uniform arm of length `a_b`), kg.
    pub fork_mass: f64,
    /// Lever arm `a_c`: pivot to the cable end, m.
    pub lever_arm: f64,
    /// Lever mass (a uniform arm of length `a_c`), kg.
    pub lever_mass: f64,
    /// Pivot stiffness between fork and lever.
    pub pivot: PivotStiffness,
    /// Pivot damping as a ratio of critical for the lever on the pivot, `c_p = 2ζ sqrt(k_p J_l)`.
    pub pivot_damping_ratio: f64,
    /// Cable stiffness (cable and sheath), N/m.
    pub cable_stiffness: f64,
    /// Cable damping, N s/m.
    pub cable_damping: f64,
    /// Cable length from the lever to the pedal end (straight, along z_F), m.
    pub cable_length: f64,
    /// Bearing force on the fingers with the pedal up (self-adjuster preload), N.
    pub bearing_preload: f64,
    /// Pedal travel against time.
    pub pedal: PedalProfile,
    /// The palliative, if fitted.
    pub fix: Option<LeverFix>,
}

/// The path in a clutch file of the value a [`ClutchError`] names (its field's first words:
/// `"pedal hold_time (s)"` is `pedal.hold_time`; a table field is the diaphragm).
fn error_path(e: &ClutchError) -> mbd_model::locate::SpecPath {
    let field = match e {
        ClutchError::InvalidParameter { field, .. }
        | ClutchError::InvalidTable { field, .. }
        | ClutchError::Tuning { field, .. } => *field,
        _ => "",
    };
    let words: Vec<&str> = field.split(" (").next().unwrap_or("").split(' ').collect();
    let root = mbd_model::locate::SpecPath::root();
    match words.as_slice() {
        ["diaphragm_table" | "diaphragm_ratio"] => root.field("diaphragm"),
        [group @ ("pedal" | "fix"), name] => root.field(group).field(name),
        ["pivot", ..] => root.field("pivot"),
        ["pedal"] => root.field("pedal"),
        [name] if !name.is_empty() => root.field(name),
        _ => root,
    }
}

/// Section of the lever and fork arms, m: 8 mm (along the axis) by 25 mm (along the pivot).
const ARM_SECTION: (f64, f64) = (0.008, 0.025);
/// Axial distance of the diaphragm body's reference point in front of the finger tips, m.
const DIAPHRAGM_OFFSET: f64 = 0.01;
/// Free length of the diaphragm characteristic element (cover point to diaphragm), m.
const DIAPHRAGM_SPRING_LENGTH: f64 = 0.03;

impl ClutchSpec {
    /// A cable-operated 220 mm diaphragm clutch, the seed's whoop case. Values and reasons:
    ///
    /// - diaphragm: [`AlmenLaszlo::seed_default`] tabulated every 0.25 mm to 8 mm; finger
    ///   tips on 44 mm (the release bearing's contact diameter), ratio
    ///   `i = (170 − 44)/(205 − 170) = 3.6`; lift-off at δ₀ = 3.2 mm, so the engaged clamp
    ///   load (cushion compressed 0.64 mm) is 5.1 kN near the maximum, and full release
    ///   (rim lift 0.92 mm) lies on the falling branch at 4.79 kN; hysteresis 10 N s/m;
    /// - pressure plate 2.6 kg, annulus 0.45 kg; cushion 8 MN/m (0.64 mm under the clamp
    ///   load), 400 N s/m;
    /// - fingers: 18 fingers, 40 mm free, 13 mm wide, 2.5 mm steel, `3EI/L³` each: 2.95 MN/m
    ///   in all; effective tip mass 0.045 kg (a quarter of the 0.18 kg of fingers); 20 N s/m;
    ///   tips 45 mm behind the face;
    /// - release bearing 30 mm long; contact `k = 1.5e9 N/m^1.5`, `e = 1.5` (20 MN/m
    ///   tangent at 1 kN), 200 N s/m full at 10 µm;
    /// - fork arm 60 mm, 0.12 kg; lever arm 110 mm, 0.17 kg (a 25 × 8 mm steel arm; release
    ///   ratio 1.83); bearing and sleeve 0.40 kg;
    /// - pivot tuned to 260 Hz (the seed's 250–270 Hz): 786 N m/rad; 4 % of critical damping;
    /// - cable 80 kN/m with its sheath (8.9 mm stretch at the 735 N of full release),
    ///   2 N s/m (a steel cable's losses are friction, not viscous), 0.4 m; preload 80 N at
    ///   the bearing;
    /// - [`PedalProfile::seed_default`] (30 mm: rim lift 0.92 mm, release load 1.33 kN on the
    ///   falling branch); no fix.
    ///
    /// The same values are in [`SEED_CLUTCH_RON`] (a test keeps the two equal).
    pub fn seed_default() -> Self {
        let spring = AlmenLaszlo::seed_default();
        let diaphragm = DiaphragmSpec::AlmenLaszlo {
            spring,
            release_diameter: 0.044,
            tabulated_to: 8e-3,
            intervals: 32,
        };
        let (diaphragm_table, diaphragm_ratio) = diaphragm.table_and_ratio();
        ClutchSpec {
            name: "clutch".into(),
            diaphragm,
            diaphragm_table,
            diaphragm_ratio,
            lift_off_deflection: 3.2e-3,
            diaphragm_damping: 10.0,
            pressure_plate_mass: 2.6,
            annulus_mass: 0.45,
            cushion_stiffness: 8e6,
            cushion_damping: 400.0,
            finger_mass: 0.045,
            finger_stiffness: 2.95e6,
            finger_damping: 20.0,
            finger_tip_offset: 0.045,
            bearing_mass: 0.40,
            bearing_length: 0.03,
            contact_stiffness: 1.5e9,
            contact_exponent: 1.5,
            contact_damping: 200.0,
            contact_penetration: 1e-5,
            fork_arm: 0.06,
            fork_mass: 0.12,
            lever_arm: 0.11,
            lever_mass: 0.17,
            pivot: PivotStiffness::Tuned {
                frequency_hz: 260.0,
            },
            pivot_damping_ratio: 0.04,
            cable_stiffness: 8e4,
            cable_damping: 2.0,
            cable_length: 0.4,
            bearing_preload: 80.0,
            pedal: PedalProfile::seed_default(),
            fix: None,
        }
    }

    /// Read and check a clutch description (RON, the fields of [`ClutchSpec`]); errors give
    /// the file, line and column of the value at fault.
    pub fn from_ron(src: &str, file: &str) -> Result<Self, mbd_model::LoadError> {
        let mut spec: ClutchSpec = mbd_model::parse_ron(src, file)?;
        let locate = |e: ClutchError| {
            mbd_model::LoadError::invalid_value(
                src,
                file,
                error_path(&e),
                e.to_string(),
                "out of range",
            )
        };
        if let DiaphragmSpec::AlmenLaszlo { intervals, .. } = spec.diaphragm
            && !(1..=MAX_DIAPHRAGM_INTERVALS).contains(&intervals)
        {
            let path = mbd_model::locate::SpecPath::root()
                .field("diaphragm")
                .field("intervals");
            return Err(mbd_model::LoadError::invalid_value(
                src,
                file,
                path,
                format!(
                    "clutch \"{}\": diaphragm intervals must be in 1..={MAX_DIAPHRAGM_INTERVALS}, got {intervals}",
                    spec.name
                ),
                "out of range",
            ));
        }
        spec.tabulate_diaphragm();
        spec.validate().map_err(locate)?;
        Ok(spec)
    }

    /// Remake `diaphragm_table` and `diaphragm_ratio` from `diaphragm`.
    pub fn tabulate_diaphragm(&mut self) {
        (self.diaphragm_table, self.diaphragm_ratio) = self.diaphragm.table_and_ratio();
    }

    /// The same clutch with the palliative [`LeverFix::seed_default`].
    pub fn with_fix(mut self) -> Self {
        self.fix = Some(LeverFix::seed_default());
        self
    }

    /// The same clutch with the pedal profile `pedal`.
    pub fn with_pedal(mut self, pedal: PedalProfile) -> Self {
        self.pedal = pedal;
        self
    }

    /// Check every field; the error names the first one at fault.
    pub fn validate(&self) -> Result<(), ClutchError> {
        let c = Checker(&self.name);
        if self.diaphragm_table.len() < 2 {
            return Err(ClutchError::InvalidTable {
                clutch: self.name.clone(),
                field: "diaphragm_table",
                reason: format!(
                    "needs at least 2 (deflection, load) points, got {}",
                    self.diaphragm_table.len()
                ),
            });
        }
        self.diaphragm()?;
        c.range(
            "diaphragm_ratio",
            "greater than 1 and finite",
            self.diaphragm_ratio,
            self.diaphragm_ratio.is_finite() && self.diaphragm_ratio > 1.0,
        )?;
        c.non_negative("lift_off_deflection (m)", self.lift_off_deflection)?;
        c.non_negative("diaphragm_damping (N s/m)", self.diaphragm_damping)?;
        c.positive("pressure_plate_mass (kg)", self.pressure_plate_mass)?;
        c.non_negative("annulus_mass (kg)", self.annulus_mass)?;
        c.positive("cushion_stiffness (N/m)", self.cushion_stiffness)?;
        c.non_negative("cushion_damping (N s/m)", self.cushion_damping)?;
        c.positive("finger_mass (kg)", self.finger_mass)?;
        c.positive("finger_stiffness (N/m)", self.finger_stiffness)?;
        c.non_negative("finger_damping (N s/m)", self.finger_damping)?;
        c.positive("finger_tip_offset (m)", self.finger_tip_offset)?;
        c.positive("bearing_mass (kg)", self.bearing_mass)?;
        c.positive("bearing_length (m)", self.bearing_length)?;
        c.positive("contact_stiffness (N/m^e)", self.contact_stiffness)?;
        c.range(
            "contact_exponent",
            "at least 1 and finite",
            self.contact_exponent,
            self.contact_exponent.is_finite() && self.contact_exponent >= 1.0,
        )?;
        c.non_negative("contact_damping (N s/m)", self.contact_damping)?;
        c.positive("contact_penetration (m)", self.contact_penetration)?;
        c.positive("fork_arm (m)", self.fork_arm)?;
        c.positive("fork_mass (kg)", self.fork_mass)?;
        c.positive("lever_arm (m)", self.lever_arm)?;
        c.positive("lever_mass (kg)", self.lever_mass)?;
        match self.pivot {
            PivotStiffness::Given(k) => c.positive("pivot stiffness (N m/rad)", k)?,
            PivotStiffness::Tuned { frequency_hz } => {
                c.positive("pivot target frequency (Hz)", frequency_hz)?
            }
        };
        c.non_negative("pivot_damping_ratio", self.pivot_damping_ratio)?;
        c.positive("cable_stiffness (N/m)", self.cable_stiffness)?;
        c.non_negative("cable_damping (N s/m)", self.cable_damping)?;
        c.positive("cable_length (m)", self.cable_length)?;
        c.positive("bearing_preload (N)", self.bearing_preload)?;
        self.pedal.check(&self.name)?;
        if let Some(fix) = &self.fix {
            c.positive("fix added_mass (kg)", fix.added_mass)?;
            c.range(
                "fix mass_arm (m)",
                "in (0, lever_arm]",
                fix.mass_arm,
                fix.mass_arm > 0.0 && fix.mass_arm <= self.lever_arm,
            )?;
            c.positive("fix frequency (Hz)", fix.frequency)?;
            c.non_negative("fix loss_factor", fix.loss_factor)?;
        }
        let p0 = self.release_load(0.0);
        if self.bearing_preload >= p0 || p0.is_nan() {
            return Err(ClutchError::InvalidParameter {
                clutch: self.name.clone(),
                field: "bearing_preload (N)",
                requirement: "below the release load at lift-off, F_B(δ_0)/i",
                value: self.bearing_preload,
            });
        }
        Ok(())
    }

    /// The diaphragm characteristic as a table function (rim deflection m → rim load N).
    fn diaphragm(&self) -> Result<PiecewiseLinear, ClutchError> {
        let (x, y): (Vec<f64>, Vec<f64>) = self.diaphragm_table.iter().copied().unzip();
        PiecewiseLinear::new(x, y, Extrapolation::Linear).map_err(|e| ClutchError::InvalidTable {
            clutch: self.name.clone(),
            field: "diaphragm_table",
            reason: e.to_string(),
        })
    }

    /// The release-load characteristic at the finger tips, `(s, P(s))` with
    /// `P(s) = F_B(δ_0 + s/i)/i` (m, N), at every node of the diaphragm table: what the
    /// `diaphragm` element uses.
    pub fn release_characteristic(&self) -> Vec<(f64, f64)> {
        let i = self.diaphragm_ratio;
        self.diaphragm_table
            .iter()
            .map(|&(d, f)| ((d - self.lift_off_deflection) * i, f / i))
            .collect()
    }

    /// `P(s)`, N, at release travel `s` (m) of the diaphragm (0 for an invalid table).
    pub fn release_load(&self, s: f64) -> f64 {
        self.diaphragm()
            .map(|t| t.value(self.lift_off_deflection + s / self.diaphragm_ratio))
            .unwrap_or(0.0)
            / self.diaphragm_ratio
    }

    /// Reduced mass of the diaphragm body, `(m_pp + m_B/3)/i²`, kg.
    pub fn diaphragm_mass(&self) -> f64 {
        (self.pressure_plate_mass + self.annulus_mass / 3.0) / self.diaphragm_ratio.powi(2)
    }

    /// The lever's mass, centre distance from the pivot (m) and inertia about the pivot
    /// (kg m²), the fix's mass included.
    fn lever_mass_properties(&self) -> (f64, f64, f64) {
        let (m, a) = (self.lever_mass, self.lever_arm);
        let j_rod = m * a * a / 3.0 + m * ARM_SECTION.0.powi(2) / 12.0;
        match &self.fix {
            None => (m, 0.5 * a, j_rod),
            Some(f) => {
                let mt = m + f.added_mass;
                let xc = (m * 0.5 * a + f.added_mass * f.mass_arm) / mt;
                (mt, xc, j_rod + f.added_mass * f.mass_arm.powi(2))
            }
        }
    }

    /// The fork's inertia about the pivot, kg m².
    fn fork_inertia(&self) -> f64 {
        let (m, a) = (self.fork_mass, self.fork_arm);
        m * a * a / 3.0 + m * ARM_SECTION.0.powi(2) / 12.0
    }

    /// The pivot stiffness `k_p` (N m/rad): given, or tuned to the target (module docs).
    pub fn pivot_stiffness(&self) -> Result<f64, ClutchError> {
        match self.pivot {
            PivotStiffness::Given(k) => Ok(k),
            PivotStiffness::Tuned { frequency_hz } => {
                let base = ClutchSpec {
                    fix: None,
                    ..self.clone()
                };
                base.tune(frequency_hz, 0.0, "pivot")
            }
        }
    }

    /// The rubber block's stiffness (N m/rad) and damping (N m s/rad) with the fix, else
    /// `None`.
    pub fn rubber(&self) -> Result<Option<(f64, f64)>, ClutchError> {
        let Some(fix) = &self.fix else {
            return Ok(None);
        };
        let kp = self.pivot_stiffness()?;
        let total = self.tune(fix.frequency, 0.0, "fix frequency")?;
        let k = total - kp;
        if k < 0.0 {
            return Err(ClutchError::Tuning {
                clutch: self.name.clone(),
                field: "fix frequency",
                target_hz: fix.frequency,
                reason: format!(
                    "the pivot alone ({kp:.1} N m/rad) already puts the lever with the added \
                     mass above it (needs {total:.1} N m/rad): a rubber of negative stiffness"
                ),
            });
        }
        Ok(Some((k, fix.loss_factor * k / (2.0 * PI * fix.frequency))))
    }

    /// The total stiffness across the pivot (pivot + rubber, N m/rad) that puts the
    /// lever-dominated mode of the chain at `target_hz` at full pedal travel; `start` is a
    /// first guess (0: `J_l ω²`).
    fn tune(&self, target_hz: f64, start: f64, field: &'static str) -> Result<f64, ClutchError> {
        let fail = |reason: String| ClutchError::Tuning {
            clutch: self.name.clone(),
            field,
            target_hz,
            reason,
        };
        if !(target_hz.is_finite() && target_hz > 0.0) {
            return Err(ClutchError::InvalidParameter {
                clutch: self.name.clone(),
                field,
                requirement: "a positive and finite frequency (Hz)",
                value: target_hz,
            });
        }
        let w2 = (2.0 * PI * target_hz).powi(2);
        let mut k = if start > 0.0 {
            start
        } else {
            self.lever_mass_properties().2 * w2
        };
        let p = self.pedal.travel;
        for _ in 0..20 {
            let st = self.statics_with(p, k)?;
            let (m, k0) = self.chain_matrices(&st, 0.0);
            let (_, k1) = self.chain_matrices(&st, 1.0);
            let a0: [[f64; 4]; 4] = std::array::from_fn(|r| {
                std::array::from_fn(|c| k0[r][c] - if r == c { w2 * m[r] } else { 0.0 })
            });
            let a1: [[f64; 4]; 4] = std::array::from_fn(|r| {
                std::array::from_fn(|c| k1[r][c] - if r == c { w2 * m[r] } else { 0.0 })
            });
            let (d0, d1) = (det4(a0), det4(a1));
            let next = -d0 / (d1 - d0);
            if !(next.is_finite() && next > 0.0) {
                return Err(fail(format!(
                    "no positive stiffness across the pivot gives a mode there (closed form: {next:.3e} N m/rad)"
                )));
            }
            let done = ((next - k) / next).abs() < 1e-12;
            k = next;
            if done {
                break;
            }
        }
        // The mode at the target must be the lever's.
        let st = self.statics_with(p, k)?;
        let modes = self.chain_modes_of(&st, k);
        let at = modes
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - target_hz)
                    .abs()
                    .total_cmp(&(b.frequency_hz - target_hz).abs())
            })
            .copied();
        let lever = modes
            .iter()
            .max_by(|a, b| a.lever_share.total_cmp(&b.lever_share))
            .copied();
        match (at, lever) {
            (Some(a), Some(l)) if a == l => Ok(k),
            (a, l) => Err(fail(format!(
                "the chain mode at the target ({a:?}) is not the lever-dominated one ({l:?})"
            ))),
        }
    }

    /// Modes of the linearized planar chain (module docs) at pedal travel `p` (m), with the
    /// stiffnesses of the spec: frequency and the lever's share of the kinetic energy.
    pub fn chain_modes(&self, p: f64) -> Result<Vec<ChainMode>, ClutchError> {
        let kp = self.pivot_stiffness()?;
        let kr = self.rubber()?.map_or(0.0, |r| r.0);
        let st = self.statics_with(p, kp + kr)?;
        Ok(self.chain_modes_of(&st, kp + kr))
    }

    fn chain_modes_of(&self, st: &ClutchStatics, k_pivot: f64) -> Vec<ChainMode> {
        let (m, k) = self.chain_matrices(st, k_pivot);
        // Symmetric form M^-1/2 K M^-1/2 (K symmetrized: it is a Hessian up to the
        // finite-difference error).
        let a: [[f64; 4]; 4] = std::array::from_fn(|r| {
            std::array::from_fn(|c| 0.5 * (k[r][c] + k[c][r]) / (m[r] * m[c]).sqrt())
        });
        let (lambda, v) = jacobi4(a);
        let mut modes: Vec<ChainMode> = (0..4)
            .map(|j| {
                let e: Vec<f64> = (0..4).map(|r| v[r][j] * v[r][j]).collect();
                let total: f64 = e.iter().sum();
                ChainMode {
                    frequency_hz: lambda[j].max(0.0).sqrt() / (2.0 * PI),
                    lever_share: e[0] / total,
                }
            })
            .collect();
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        modes
    }

    /// Mass diagonal and stiffness matrix of the chain `(ρ_l, ρ_f, s_f, s_d)` about `st`, with
    /// `k_pivot` across the pivot: `K = −∂Q/∂q` by central differences of the exact planar
    /// generalized forces.
    fn chain_matrices(&self, st: &ClutchStatics, k_pivot: f64) -> ([f64; 4], [[f64; 4]; 4]) {
        let q0 = [
            st.lever_angle,
            st.fork_angle,
            st.finger_travel,
            st.diaphragm_travel,
        ];
        let mut k = [[0.0; 4]; 4];
        let h = [1e-7, 1e-7, 1e-9, 1e-9];
        for c in 0..4 {
            let (mut qp, mut qm) = (q0, q0);
            qp[c] += h[c];
            qm[c] -= h[c];
            let (fp, fm) = (
                self.chain_forces(&qp, st, k_pivot),
                self.chain_forces(&qm, st, k_pivot),
            );
            for r in 0..4 {
                k[r][c] = -(fp[r] - fm[r]) / (2.0 * h[c]);
            }
        }
        let (_, _, j_l) = self.lever_mass_properties();
        let a_b = self.fork_arm;
        let m = [
            j_l,
            self.fork_inertia() + self.bearing_mass * (a_b * st.fork_angle.cos()).powi(2),
            self.finger_mass,
            self.diaphragm_mass(),
        ];
        (m, k)
    }

    /// Generalized forces `Q` on `(ρ_l, ρ_f, s_f, s_d)` (N m, N m, N, N) with the pedal at
    /// `st.pedal_travel` and the cable's free length `st.cable_free_length`.
    fn chain_forces(&self, q: &[f64; 4], st: &ClutchStatics, k_pivot: f64) -> [f64; 4] {
        let [rl, rf, sf, sd] = *q;
        let (a_b, a_c) = (self.fork_arm, self.lever_arm);
        // Cable: from the cable end to the pedal end, (X, Z) relative to the pivot.
        let (cx, cz) = (a_c * rl.cos(), a_c * rl.sin());
        let (dx, dz) = (a_c - cx, self.cable_length + st.pedal_travel - cz);
        let l = dx.hypot(dz);
        let tension = self.cable_stiffness * (l - st.cable_free_length);
        let (ux, uz) = (dx / l, dz / l);
        let m_cable = tension * (cx * uz - cz * ux);
        let twist = k_pivot * (rl - rf);
        let sb = a_b * rf.sin();
        let n = self.contact_force(sb - sf);
        let nf = self.finger_stiffness * (sf - sd);
        [
            m_cable - twist,
            twist - a_b * rf.cos() * n,
            n - nf,
            nf - self.release_load(sd) + self.cushion_force(sd),
        ]
    }

    /// Elastic contact force (N) at penetration `d` (m) of the bearing into the fingers.
    fn contact_force(&self, d: f64) -> f64 {
        if d > 0.0 {
            self.contact_stiffness * d.powf(self.contact_exponent)
        } else {
            0.0
        }
    }

    /// Cushion force in release coordinates (N) at diaphragm travel `s` (m).
    fn cushion_force(&self, s: f64) -> f64 {
        if s < 0.0 {
            -s * self.cushion_stiffness / self.diaphragm_ratio.powi(2)
        } else {
            0.0
        }
    }

    /// The chain from the diaphragm travel `s_d` with `k_pivot` across the pivot: every
    /// coordinate, the bearing force, the pivot torque, the cable tension and, given the
    /// cable's free length `l0` (m), the pedal travel.
    fn chain(&self, sd: f64, k_pivot: f64, l0: Option<f64>) -> ClutchStatics {
        let (a_b, a_c) = (self.fork_arm, self.lever_arm);
        let n = self.release_load(sd) - self.cushion_force(sd);
        let sf = sd + n / self.finger_stiffness;
        let pen = (n.max(0.0) / self.contact_stiffness).powf(1.0 / self.contact_exponent);
        let sb = sf + pen;
        let rf = (sb / a_b).clamp(-1.0, 1.0).asin();
        let torque = a_b * rf.cos() * n;
        let rl = rf + torque / k_pivot;
        let (cx, cz) = (a_c * rl.cos(), a_c * rl.sin());
        let dx = a_c - cx;
        let arm = |ux: f64, uz: f64| cx * uz - cz * ux;
        let (pedal, free, tension) = match l0 {
            Some(l0) => {
                // Tension and cable direction together (the direction hardly moves).
                let (mut ux, mut uz) = (0.0, 1.0);
                let mut tension = torque / arm(ux, uz);
                let mut dz = 0.0;
                for _ in 0..50 {
                    let l = l0 + tension / self.cable_stiffness;
                    dz = (l * l - dx * dx).max(0.0).sqrt();
                    (ux, uz) = (dx / l, dz / l);
                    let next = torque / arm(ux, uz);
                    let done = (next - tension).abs() <= 1e-13 * tension.abs().max(1.0);
                    tension = next;
                    if done {
                        break;
                    }
                }
                (cz + dz - self.cable_length, l0, tension)
            }
            None => {
                // Pedal up: the cable length is geometric, the free length follows.
                let dz = self.cable_length - cz;
                let l = dx.hypot(dz);
                let tension = torque / arm(dx / l, dz / l);
                (0.0, l - tension / self.cable_stiffness, tension)
            }
        };
        ClutchStatics {
            pedal_travel: pedal,
            lever_angle: rl,
            fork_angle: rf,
            bearing_travel: sb,
            finger_travel: sf,
            diaphragm_travel: sd,
            bearing_force: n,
            pivot_torque: torque,
            cable_tension: tension,
            cable_free_length: free,
            clamp_load: self.cushion_force(sd) * self.diaphragm_ratio,
        }
    }

    /// Range of diaphragm travel the statics search: from zero bearing force in the cushion
    /// to the end of the diaphragm table.
    fn search_range(&self) -> (f64, f64) {
        let i = self.diaphragm_ratio;
        let k_red = self.cushion_stiffness / (i * i);
        let lo = -self.release_load(0.0) / k_red * 1.5;
        let d_max = self.diaphragm_table.last().map_or(0.0, |p| p.0);
        (lo, (d_max - self.lift_off_deflection) * i)
    }

    /// Bisection for the `s_d` at which `value(s_d) = target`, `value` increasing.
    fn bisect(
        &self,
        value: impl Fn(f64) -> f64,
        target: f64,
        pedal_travel: f64,
        what: &str,
    ) -> Result<f64, ClutchError> {
        let (mut lo, mut hi) = self.search_range();
        let (vlo, vhi) = (value(lo), value(hi));
        if !(vlo <= target && target <= vhi) {
            return Err(ClutchError::NoEquilibrium {
                clutch: self.name.clone(),
                pedal_travel,
                reason: format!(
                    "{what} {target} outside the range [{vlo:.6e}, {vhi:.6e}] reached over the \
                     diaphragm table"
                ),
            });
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if value(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-15 {
                break;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// The static equilibrium of the release system (flywheel at rest) at pedal travel `p`
    /// (m), with the spec's pivot (and rubber) stiffness.
    pub fn statics(&self, p: f64) -> Result<ClutchStatics, ClutchError> {
        self.validate()?;
        let kp = self.pivot_stiffness()?;
        let kr = self.rubber()?.map_or(0.0, |r| r.0);
        self.statics_with(p, kp + kr)
    }

    fn statics_with(&self, p: f64, k_pivot: f64) -> Result<ClutchStatics, ClutchError> {
        // Pedal up: the preload fixes s_d in the cushion, and the cable's free length.
        let up = self.bisect(
            |s| self.release_load(s) - self.cushion_force(s),
            self.bearing_preload,
            0.0,
            "bearing preload",
        )?;
        let l0 = self.chain(up, k_pivot, None).cable_free_length;
        // The pedal travel must rise with s_d over the whole range, or the actuation is
        // softer than the falling branch of the diaphragm (an over-centre pedal).
        let (lo, hi) = self.search_range();
        let mut last = f64::NEG_INFINITY;
        for k in 0..=200 {
            let s = up.max(lo) + (hi - up.max(lo)) * k as f64 / 200.0;
            let pk = self.chain(s, k_pivot, Some(l0)).pedal_travel;
            if pk <= last {
                return Err(ClutchError::NoEquilibrium {
                    clutch: self.name.clone(),
                    pedal_travel: p,
                    reason: format!(
                        "the pedal travel falls as the release proceeds (at diaphragm travel \
                         {s:.4e} m): the cable and lever are softer than the diaphragm's \
                         falling branch"
                    ),
                });
            }
            last = pk;
        }
        let sd = self.bisect(
            |s| {
                if s < up {
                    f64::NEG_INFINITY
                } else {
                    self.chain(s, k_pivot, Some(l0)).pedal_travel
                }
            },
            p,
            p,
            "pedal travel (m)",
        )?;
        Ok(self.chain(sd, k_pivot, Some(l0)))
    }

    /// Add the release system to `mb` on `flywheel`, whose clutch face is `face` (global, at
    /// the initial configuration; conventions in the module docs). Every body starts at the
    /// static equilibrium for the pedal travel at `t = 0`, at rest.
    pub fn add(
        &self,
        mb: &mut ModelBuilder,
        flywheel: BodyId,
        face: Frame,
    ) -> Result<ClutchParts, ClutchError> {
        self.validate()?;
        let c = Checker(&self.name);
        let m = face.rotation.matrix();
        if !face.origin.iter().chain(m.iter()).all(|v| v.is_finite())
            || (m.transpose() * m - Mat3::identity()).abs().max() > 1e-9
        {
            return Err(ClutchError::InvalidParameter {
                clutch: self.name.clone(),
                field: "face frame",
                requirement: "finite with an orthonormal rotation",
                value: f64::NAN,
            });
        }
        c.range(
            "flywheel body id",
            "a body already added to the model",
            flywheel.0 as f64,
            flywheel.0 < mb.n_bodies(),
        )?;
        let kp = self.pivot_stiffness()?;
        let rubber = self.rubber()?;
        let kr = rubber.map_or(0.0, |r| r.0);
        let st = self.statics_with(self.pedal.travel_at(0.0)[0], kp + kr)?;
        let n = &self.name;
        let rf = face.rotation;
        let at = |x: f64, z: f64| face.origin + rf * Vec3::new(x, 0.0, z);
        let (ex, ez) = (rf * Vec3::x(), rf * Vec3::z());
        let axis = ex.cross(&ez);
        let zt = self.finger_tip_offset;
        let zp = zt + self.bearing_length;
        let (a_b, a_c) = (self.fork_arm, self.lever_arm);
        let fw = BodyRef::Body(flywheel);
        let axial = |p: Vec3| Frame {
            origin: p,
            rotation: rf,
        };
        let flipped = |p: Vec3| Frame {
            origin: p,
            rotation: rf * Rot3::from_axis_angle(&Vec3::x_axis(), PI),
        };
        // Pivot frame: x along the lever (x_F), y = z_F, z = a.
        let pivot_rot = Rot3::from_matrix_unchecked(Mat3::from_columns(&[ex, ez, axis]));

        // Translating bodies: design pose shifted by the release travel (−z_F).
        let ring =
            |mass: f64, r: f64| Mat3::from_diagonal(&Vec3::new(0.5, 0.5, 1.0)) * mass * r * r;
        let add_slider =
            |mb: &mut ModelBuilder, name: &str, mass: f64, inertia, z0: f64, s: f64| {
                let design = at(0.0, z0);
                let body = mb.add_body(
                    Body::new(format!("{n}.{name}"), mass, inertia)
                        .at(design - ez * s)
                        .oriented(rf),
                );
                (body, design)
            };
        let (fingers, tip0) = add_slider(
            mb,
            "fingers",
            self.finger_mass,
            ring(self.finger_mass, 0.035),
            zt,
            st.finger_travel,
        );
        let zd = zt - DIAPHRAGM_OFFSET;
        let md = self.diaphragm_mass();
        let (diaphragm, d0) =
            add_slider(mb, "diaphragm", md, ring(md, 0.09), zd, st.diaphragm_travel);
        let zb = zt + 0.5 * self.bearing_length;
        let (bearing, b0) = add_slider(
            mb,
            "bearing",
            self.bearing_mass,
            ring(self.bearing_mass, 0.03),
            zb,
            st.bearing_travel,
        );
        // Markers on the sliders, given at the design pose in their body frames.
        let local = |design_cm: Vec3, g: Frame| Frame {
            origin: rf.inverse() * (g.origin - design_cm),
            rotation: rf.inverse() * g.rotation,
        };
        let bf = BodyRef::Body(fingers);
        let bd = BodyRef::Body(diaphragm);
        let bb = BodyRef::Body(bearing);
        let fw_fingers = mb.add_marker_global(format!("{n}.cover.fingers"), fw, axial(tip0));
        let fingers_slide =
            mb.add_marker(format!("{n}.fingers.slide"), bf, local(tip0, axial(tip0)));
        let finger_tip = fingers_slide;
        let fw_diaphragm = mb.add_marker_global(format!("{n}.cover.diaphragm"), fw, axial(d0));
        let diaphragm_slide =
            mb.add_marker(format!("{n}.diaphragm.slide"), bd, local(d0, axial(d0)));
        let spring_seat = mb.add_marker_global(
            format!("{n}.cover.spring_seat"),
            fw,
            axial(d0 - ez * DIAPHRAGM_SPRING_LENGTH),
        );
        let cushion_seat = mb.add_marker_global(format!("{n}.cover.cushion_seat"), fw, flipped(d0));
        let ground_guide = mb.add_marker(format!("{n}.guide_tube"), BodyRef::Ground, axial(b0));
        let bearing_slide = mb.add_marker(format!("{n}.bearing.slide"), bb, local(b0, axial(b0)));
        let bearing_front = mb.add_marker(
            format!("{n}.bearing.front"),
            bb,
            local(b0, axial(at(0.0, zt))),
        );
        let bearing_rear = mb.add_marker(
            format!("{n}.bearing.rear"),
            bb,
            local(b0, axial(at(0.0, zp))),
        );
        mb.add_constraint(Joint::translational(
            format!("{n}.fingers_guide"),
            fw_fingers,
            fingers_slide,
        ));
        mb.add_constraint(Joint::translational(
            format!("{n}.diaphragm_guide"),
            fw_diaphragm,
            diaphragm_slide,
        ));
        mb.add_constraint(Joint::translational(
            format!("{n}.bearing_guide"),
            ground_guide,
            bearing_slide,
        ));

        // Rotating arms: design pose (ρ = 0) turned by ρ about the pivot axis.
        let pivot = at(a_b, zp);
        let add_arm =
            |mb: &mut ModelBuilder, name: &str, mass: f64, arm_cm: f64, inertia: Mat3, rho: f64| {
                let turn = turn_of(axis, rho);
                let cm0 = pivot + ex * arm_cm;
                let body = mb.add_body(
                    Body::new(format!("{n}.{name}"), mass, inertia)
                        .at(pivot + turn * (cm0 - pivot))
                        .oriented(turn * pivot_rot),
                );
                (body, cm0)
            };
        let arm_inertia =
            |mass: f64, length: f64| cuboid_inertia(mass, length, ARM_SECTION.0, ARM_SECTION.1);
        let (fork, fork_cm0) = add_arm(
            mb,
            "fork",
            self.fork_mass,
            -0.5 * a_b,
            arm_inertia(self.fork_mass, a_b),
            st.fork_angle,
        );
        let (lm, lxc, _) = self.lever_mass_properties();
        let mut lever_inertia = arm_inertia(self.lever_mass, a_c);
        let shift = |m: f64, d: f64| Mat3::from_diagonal(&Vec3::new(0.0, 1.0, 1.0)) * m * d * d;
        lever_inertia += shift(self.lever_mass, 0.5 * a_c - lxc);
        if let Some(fix) = &self.fix {
            lever_inertia += shift(fix.added_mass, fix.mass_arm - lxc);
            // A point mass has no inertia of its own; keep the tensor a real distribution.
            lever_inertia += Mat3::identity() * fix.added_mass * 1e-6;
        }
        let (lever, lever_cm0) = add_arm(mb, "lever", lm, lxc, lever_inertia, st.lever_angle);
        let arm_local = |cm0: Vec3, g: Vec3| Frame {
            origin: pivot_rot.inverse() * (g - cm0),
            rotation: Rot3::identity(),
        };
        let (bk, bl) = (BodyRef::Body(fork), BodyRef::Body(lever));
        let ground_pivot_fork = mb.add_marker(
            format!("{n}.housing.fork_pivot"),
            BodyRef::Ground,
            Frame {
                origin: pivot,
                rotation: pivot_rot,
            },
        );
        let ground_pivot_lever = mb.add_marker(
            format!("{n}.housing.lever_pivot"),
            BodyRef::Ground,
            Frame {
                origin: pivot,
                rotation: pivot_rot,
            },
        );
        let fork_pivot = mb.add_marker(format!("{n}.fork.pivot"), bk, arm_local(fork_cm0, pivot));
        let fork_tip = mb.add_marker(
            format!("{n}.fork.tip"),
            bk,
            arm_local(fork_cm0, at(0.0, zp)),
        );
        let lever_pivot =
            mb.add_marker(format!("{n}.lever.pivot"), bl, arm_local(lever_cm0, pivot));
        let cable_end = mb.add_marker(
            format!("{n}.lever.cable_end"),
            bl,
            arm_local(lever_cm0, at(a_b + a_c, zp)),
        );
        mb.add_constraint(Joint::revolute(
            format!("{n}.fork_pivot"),
            ground_pivot_fork,
            fork_pivot,
        ));
        mb.add_constraint(Joint::revolute(
            format!("{n}.lever_pivot"),
            ground_pivot_lever,
            lever_pivot,
        ));
        mb.add_constraint(Joint::from_primitives(
            format!("{n}.fork_on_bearing"),
            JointKind::Planar,
            bearing_rear,
            fork_tip,
            vec![Primitive::InPlane],
        ));

        // Pedal end of the cable: prescribed travel along z_F.
        let pedal0 = at(a_b + a_c, zp + self.cable_length);
        let pedal_end = mb.add_body(
            Body::new(format!("{n}.pedal_end"), 0.05, Mat3::identity() * 1e-5)
                .at(pedal0 + ez * st.pedal_travel)
                .oriented(rf),
        );
        let ground_pedal =
            mb.add_marker(format!("{n}.pedal_guide"), BodyRef::Ground, axial(pedal0));
        let pedal_marker = mb.add_marker(
            format!("{n}.pedal_end.cable"),
            BodyRef::Body(pedal_end),
            Frame::identity(),
        );
        mb.add_constraint(Joint::translational(
            format!("{n}.pedal_guide"),
            ground_pedal,
            pedal_marker,
        ));
        let profile = self.pedal;
        mb.add_constraint(DisplacementMotion::new(
            format!("{n}.pedal_travel"),
            ground_pedal,
            pedal_marker,
            move |t| profile.travel_at(t),
        ));

        // Force elements.
        let i = self.diaphragm_ratio;
        let contact_name = format!("{n}.release_contact");
        mb.add_force(Impact::new(
            contact_name.clone(),
            bearing_front,
            finger_tip,
            ImpactProperties {
                stiffness: self.contact_stiffness,
                exponent: self.contact_exponent,
                damping: self.contact_damping,
                penetration: self.contact_penetration,
                trigger: 0.0,
            },
        )?);
        mb.add_force(TranslationalSpringDamper::new(
            format!("{n}.fingers"),
            fingers_slide,
            diaphragm_slide,
            self.finger_stiffness,
            self.finger_damping,
            DIAPHRAGM_OFFSET,
        )?);
        // Force on the diaphragm along +z_F is P(s_d) at deflection x = l − l0 = −s_d, so the
        // table is s(x) = −P(−x).
        let mut table: Vec<(f64, f64)> = self
            .release_characteristic()
            .iter()
            .map(|&(s, p)| (-s, -p))
            .collect();
        table.reverse();
        mb.add_force(
            TranslationalSpringDamper::new(
                format!("{n}.diaphragm"),
                diaphragm_slide,
                spring_seat,
                0.0,
                self.diaphragm_damping,
                DIAPHRAGM_SPRING_LENGTH,
            )?
            .with_force_table(&table)?,
        );
        mb.add_force(Impact::new(
            format!("{n}.driven_plate"),
            diaphragm_slide,
            cushion_seat,
            ImpactProperties {
                stiffness: self.cushion_stiffness / (i * i),
                exponent: 1.0,
                damping: self.cushion_damping / (i * i),
                penetration: 1e-5,
                trigger: 0.0,
            },
        )?);
        let (_, _, j_l) = self.lever_mass_properties();
        let c_p = 2.0 * self.pivot_damping_ratio * (kp * j_l).sqrt();
        let pivot_name = format!("{n}.pivot");
        mb.add_force(RotationalSpringDamper::new(
            pivot_name.clone(),
            lever_pivot,
            fork_pivot,
            kp,
            c_p,
            0.0,
        )?);
        if let Some((k, c)) = rubber {
            mb.add_force(RotationalSpringDamper::new(
                format!("{n}.fix_rubber"),
                lever_pivot,
                fork_pivot,
                k,
                c,
                0.0,
            )?);
        }
        let cable_name = format!("{n}.cable");
        mb.add_force(TranslationalSpringDamper::new(
            cable_name.clone(),
            cable_end,
            pedal_marker,
            self.cable_stiffness,
            self.cable_damping,
            st.cable_free_length,
        )?);
        Ok(ClutchParts {
            fingers,
            diaphragm,
            bearing,
            fork,
            lever,
            pedal_end,
            bearing_front,
            finger_tip,
            lever_pivot,
            fork_pivot,
            cable_end,
            contact: contact_name,
            pivot: pivot_name,
            cable: cable_name,
            pivot_axis: axis,
            pivot_point: pivot,
            lever_orientation: turn_of(axis, st.lever_angle) * pivot_rot,
            pivot_stiffness: kp,
            rubber,
            initial: st,
        })
    }
}

fn turn_of(axis: Vec3, angle: f64) -> Rot3 {
    Rot3::from_scaled_axis(axis.normalize() * angle)
}

/// One mode of the planar chain model (closed form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainMode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Share of the mode's kinetic energy in the lever.
    pub lever_share: f64,
}

/// The static state of the release chain (module docs for the coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClutchStatics {
    /// Pedal (cable pedal end) travel `p`, m.
    pub pedal_travel: f64,
    /// Lever release angle `ρ_l`, rad.
    pub lever_angle: f64,
    /// Fork release angle `ρ_f`, rad.
    pub fork_angle: f64,
    /// Bearing travel `s_b`, m.
    pub bearing_travel: f64,
    /// Finger-tip travel `s_f`, m.
    pub finger_travel: f64,
    /// Diaphragm travel `s_d`, m (negative: clutch engaged, cushion compressed).
    pub diaphragm_travel: f64,
    /// Bearing–finger contact force `N`, N.
    pub bearing_force: f64,
    /// Torque through the pivot `a_b cos ρ_f N`, N m.
    pub pivot_torque: f64,
    /// Cable tension, N.
    pub cable_tension: f64,
    /// Cable free length, m.
    pub cable_free_length: f64,
    /// Clamp load on the driven plate, N (0 once released).
    pub clamp_load: f64,
}

/// What [`ClutchSpec::add`] built: bodies, markers and element names for channels, modes and
/// measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct ClutchParts {
    /// Diaphragm finger tips.
    pub fingers: BodyId,
    /// Diaphragm and pressure plate, reduced to the release point.
    pub diaphragm: BodyId,
    /// Release bearing.
    pub bearing: BodyId,
    /// Release fork (inner arm).
    pub fork: BodyId,
    /// Release lever (outer arm, cable end): the body of the whoop mode.
    pub lever: BodyId,
    /// Cable pedal end (prescribed).
    pub pedal_end: BodyId,
    /// Bearing front face (marker I of the contact).
    pub bearing_front: MarkerId,
    /// Finger-tip contact point (marker J of the contact, z along z_F).
    pub finger_tip: MarkerId,
    /// Lever marker at the pivot (z = pivot axis).
    pub lever_pivot: MarkerId,
    /// Fork marker at the pivot.
    pub fork_pivot: MarkerId,
    /// Lever marker at the cable end.
    pub cable_end: MarkerId,
    /// Name of the bearing–finger impact element; its channels are `"{contact}.gap"`,
    /// `".rate"`, `".force"` (m, m/s, N).
    pub contact: String,
    /// Name of the pivot spring-damper.
    pub pivot: String,
    /// Name of the cable spring-damper.
    pub cable: String,
    /// Pivot axis `a` (global unit vector).
    pub pivot_axis: Vec3,
    /// Pivot point (global), m.
    pub pivot_point: Vec3,
    /// The lever's initial orientation.
    pub lever_orientation: Rot3,
    /// Pivot stiffness used, N m/rad.
    pub pivot_stiffness: f64,
    /// Rubber stiffness (N m/rad) and damping (N m s/rad) with the fix.
    pub rubber: Option<(f64, f64)>,
    /// The static state the bodies started in.
    pub initial: ClutchStatics,
}

impl ClutchParts {
    /// The lever's release angle `ρ_l` (rad) for its orientation `orientation`, from its
    /// initial angle and the rotation since then about the pivot axis.
    pub fn lever_angle(&self, orientation: &Rot3) -> f64 {
        let turn = orientation * self.lever_orientation.inverse();
        self.initial.lever_angle + turn.scaled_axis().dot(&self.pivot_axis)
    }
}

/// The lever mode of a modal analysis: among the oscillating modes (non-zero frequency), the
/// one with the largest share of its kinetic energy in the lever body; `None` if there is no
/// oscillating mode.
pub fn lever_mode<'a>(analysis: &'a ModalAnalysis, parts: &ClutchParts) -> Option<&'a Mode> {
    analysis
        .modes
        .iter()
        .filter(|m| m.frequency_hz > 1e-3 && m.damped_frequency_hz > 0.0)
        .max_by(|a, b| {
            let share = |m: &Mode| m.energy.get(parts.lever.0).map_or(0.0, |e| e.fraction);
            share(a).total_cmp(&share(b))
        })
}

/// Field checks naming the clutch.
struct Checker<'a>(&'a str);

impl Checker<'_> {
    fn range(
        &self,
        field: &'static str,
        requirement: &'static str,
        value: f64,
        ok: bool,
    ) -> Result<(), ClutchError> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(ClutchError::InvalidParameter {
                clutch: self.0.into(),
                field,
                requirement,
                value,
            })
        }
    }
    fn positive(&self, field: &'static str, v: f64) -> Result<(), ClutchError> {
        self.range(field, "positive and finite", v, v > 0.0)
    }
    fn non_negative(&self, field: &'static str, v: f64) -> Result<(), ClutchError> {
        self.range(field, "non-negative and finite", v, v >= 0.0)
    }
    fn finite(&self, field: &'static str, v: f64) -> Result<(), ClutchError> {
        self.range(field, "finite", v, true)
    }
}

/// Determinant of a 4×4 matrix (Gaussian elimination, partial pivoting).
#[allow(clippy::needless_range_loop)]
fn det4(mut a: [[f64; 4]; 4]) -> f64 {
    let mut det = 1.0;
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap_or(c);
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            det = -det;
        }
        det *= a[c][c];
        for r in c + 1..4 {
            let f = a[r][c] / a[c][c];
            for k in c..4 {
                a[r][k] -= f * a[c][k];
            }
        }
    }
    det
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 4×4 matrix (cyclic Jacobi).
#[allow(clippy::needless_range_loop)]
fn jacobi4(mut a: [[f64; 4]; 4]) -> ([f64; 4], [[f64; 4]; 4]) {
    let mut v = [[0.0; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..100 {
        let off: f64 = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .filter(|(i, j)| i != j)
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..4).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * scale {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..4 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2], a[3][3]], v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bundled description is the seed clutch, field for field (the derived table too).
    #[test]
    fn the_bundled_clutch_file_is_the_seed_clutch() {
        let read = ClutchSpec::from_ron(SEED_CLUTCH_RON, "clutch_220mm.ron").unwrap();
        assert_eq!(read, ClutchSpec::seed_default());
    }

    /// A value out of range is located in the file; an unknown field is a located syntax
    /// error naming the fields.
    #[test]
    fn a_bad_clutch_value_is_located_in_the_file() {
        let src = SEED_CLUTCH_RON.replace("lever_mass: 0.17", "lever_mass: -0.17");
        let e = ClutchSpec::from_ron(&src, "c.ron").unwrap_err();
        assert!(e.message().contains("lever_mass"), "{e:?}");
        let line = SEED_CLUTCH_RON
            .lines()
            .position(|l| l.contains("lever_mass:"))
            .unwrap()
            + 1;
        assert_eq!(e.line(), Some(line), "{e:?}");
        let src = SEED_CLUTCH_RON.replace("hold_time: 0.4", "hold_time: -1.0");
        let e = ClutchSpec::from_ron(&src, "c.ron").unwrap_err();
        assert!(e.message().contains("hold_time"), "{e:?}");
        let line = SEED_CLUTCH_RON
            .lines()
            .position(|l| l.contains("hold_time:"))
            .unwrap()
            + 1;
        assert_eq!(e.line(), Some(line), "{e:?}");
        let src = SEED_CLUTCH_RON.replace("Tuned(frequency_hz:", "Tuned(frequencyhz:");
        let e = ClutchSpec::from_ron(&src, "c.ron").unwrap_err();
        assert!(e.message().contains("frequencyhz"), "{e:?}");
        let src = SEED_CLUTCH_RON.replace("intervals: 32", "intervals: 100000000");
        let e = ClutchSpec::from_ron(&src, "c.ron").unwrap_err();
        assert!(e.message().contains("1..=10000"), "{e:?}");
        let line = SEED_CLUTCH_RON
            .lines()
            .position(|l| l.contains("intervals:"))
            .unwrap()
            + 1;
        assert_eq!(e.line(), Some(line), "{e:?}");
        let src = SEED_CLUTCH_RON.replace("cable_length:", "cable_lenght:");
        let e = ClutchSpec::from_ron(&src, "c.ron").unwrap_err();
        assert!(
            e.message().contains("unknown field `cable_lenght`"),
            "{e:?}"
        );
        assert!(
            e.help_text()
                .unwrap()
                .contains("did you mean `cable_length`"),
            "{e:?}"
        );
    }

    #[test]
    fn det_and_jacobi_on_a_known_matrix() {
        let a = [
            [4.0, 1.0, 0.0, 0.0],
            [1.0, 3.0, 0.5, 0.0],
            [0.0, 0.5, 2.0, 0.2],
            [0.0, 0.0, 0.2, 1.0],
        ];
        let (l, v) = jacobi4(a);
        let prod: f64 = l.iter().product();
        assert!((prod - det4(a)).abs() < 1e-12 * prod.abs(), "{l:?}");
        for j in 0..4 {
            for r in 0..4 {
                let av: f64 = (0..4).map(|k| a[r][k] * v[k][j]).sum();
                assert!((av - l[j] * v[r][j]).abs() < 1e-12);
            }
        }
    }

    /// The seed clutch: engaged clamp load in 4-6 kN, released on the falling branch, the
    /// tuned chain mode at 260 Hz and the fix's at 485 Hz to the tuning's convergence.
    #[test]
    fn seed_default_statics_and_tuning() {
        let spec = ClutchSpec::seed_default();
        let up = spec.statics(0.0).unwrap();
        let down = spec.statics(spec.pedal.travel).unwrap();
        assert!((4000.0..6000.0).contains(&up.clamp_load), "{up:?}");
        assert!((up.bearing_force - spec.bearing_preload).abs() < 1e-6);
        assert!(
            down.clamp_load == 0.0 && down.diaphragm_travel > 0.0,
            "{down:?}"
        );
        let modes = spec.chain_modes(spec.pedal.travel).unwrap();
        let lever = modes
            .iter()
            .max_by(|a, b| a.lever_share.total_cmp(&b.lever_share))
            .unwrap();
        assert!((lever.frequency_hz / 260.0 - 1.0).abs() < 1e-6, "{modes:?}");
        let fix = spec.clone().with_fix();
        let (k, c) = fix.rubber().unwrap().unwrap();
        assert!(k > 0.0 && c > 0.0);
        let modes = fix.chain_modes(spec.pedal.travel).unwrap();
        assert!(
            modes
                .iter()
                .any(|m| (m.frequency_hz / 485.0 - 1.0).abs() < 1e-6 && m.lever_share > 0.5),
            "{modes:?}"
        );
    }
}
