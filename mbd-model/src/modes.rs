//! Modal analysis of a loaded model, as `mbd modes` runs it: the operating point (static
//! equilibrium, or the running state at a time), the damped modes about it
//! ([`mbd_core::linear`]), and the JSON report `mbd modes --json` writes.

use crate::loader::LoadedModel;
use mbd_core::body::BodyRef;
use mbd_core::kinematics::BodyKin;
use mbd_core::layout::Layout;
use mbd_core::linear::{self, LinearError, ModalAnalysis, OperatingPoint};
use mbd_core::math::Vec3;
use mbd_core::{Simulation, SimulationError};
use mbd_joints::check::BodyMotion;
use serde::Serialize;

/// Where to linearize.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum At {
    /// The static equilibrium at t = 0 (velocities zero), found by Newton from the assembled
    /// initial configuration.
    Equilibrium,
    /// The state of a run of the model at time `t` (s): a frozen-time linearization of the
    /// running state, gyroscopic terms included. If a body moves there, the report carries
    /// a warning saying so: the frozen-time modes are not those of a relative equilibrium
    /// (a steadily spinning part), which this does not compute.
    Time(f64),
}

/// Why no modes were computed.
#[derive(Debug, thiserror::Error)]
pub enum ModesError {
    /// `--spin` names no joint or motion with a marker I on ground.
    #[error("{0}")]
    Spin(String),
    /// The run to the requested time failed.
    #[error("the run to the operating point failed: {0}")]
    Simulation(#[from] SimulationError),
    /// No equilibrium, no freedom, or the eigenproblem failed.
    #[error(transparent)]
    Linear(#[from] LinearError),
}

/// A complex eigenvalue `s`, 1/s.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Eigenvalue {
    /// Real part (negative: decaying).
    pub re: f64,
    /// Imaginary part, the damped circular frequency, rad/s.
    pub im: f64,
}

/// One body in one mode.
#[derive(Debug, Clone, Serialize)]
pub struct BodyInMode {
    /// The body.
    pub name: String,
    /// Mode-shape translation of the centre of mass, global, m (real part, normalized so
    /// the largest entry of the mode is 1).
    pub translation: [f64; 3],
    /// Mode-shape rotation vector, global, rad.
    pub rotation: [f64; 3],
    /// Fraction of the mode's kinetic energy in this body.
    pub energy_fraction: f64,
    /// Fractions in translation along global x, y, z.
    pub energy_translation: [f64; 3],
    /// Fractions in rotation about the body axes.
    pub energy_rotation: [f64; 3],
}

/// The body holding the largest share of a mode's kinetic energy.
#[derive(Debug, Clone, Serialize)]
pub struct Dominant {
    /// The body.
    pub body: String,
    /// Its fraction of the mode's kinetic energy.
    pub fraction: f64,
}

/// One mode.
#[derive(Debug, Clone, Serialize)]
pub struct ModeReport {
    /// 1-based, by increasing natural frequency.
    pub number: usize,
    /// The eigenvalue (one of each conjugate pair, `im >= 0`).
    pub eigenvalue: Eigenvalue,
    /// Undamped natural frequency `|s| / 2π`, Hz.
    pub frequency_hz: f64,
    /// Damped frequency `Im s / 2π`, Hz (0 for a non-oscillating mode).
    pub damped_frequency_hz: f64,
    /// Damping ratio `−Re s / |s|` (1 or more for a non-oscillating mode; 0 for a rigid-body
    /// mode).
    pub damping_ratio: f64,
    /// A rigid-body freedom (nothing resists it): frequency and eigenvalue exactly 0, one
    /// mode per freedom.
    pub rigid_body: bool,
    /// The body with the largest kinetic-energy share.
    pub largest_energy: Option<Dominant>,
    /// Shape and energy per body, in the order of the model's bodies.
    pub bodies: Vec<BodyInMode>,
}

/// One body at the operating point.
#[derive(Debug, Clone, Serialize)]
pub struct BodyAtPoint {
    /// The body.
    pub name: String,
    /// Centre of mass, global, m.
    pub position: [f64; 3],
    /// Velocity of the centre of mass, global, m/s.
    pub velocity: [f64; 3],
}

/// The steady rotation a relative equilibrium is linearized in (`mbd modes --spin`).
#[derive(Debug, Clone, Serialize)]
pub struct SpinReport {
    /// The joint or motion that names it.
    pub name: String,
    /// Rate about the axis at the operating point, rad/s.
    pub rate_rad_s: f64,
    /// The axis (z of the joint's marker I, on ground), global.
    pub axis: [f64; 3],
    /// A point of the axis (the origin of marker I), global, m.
    pub point: [f64; 3],
}

/// The operating point the modes are about.
#[derive(Debug, Clone, Serialize)]
pub struct PointReport {
    /// `"static equilibrium"`, `"running state"` or `"relative equilibrium"` (linearized
    /// in the frame of `spin`).
    pub kind: &'static str,
    /// Time, s.
    pub t_s: f64,
    /// True when a body moves there (a speed above [`MOVING_SPEED`] or an angular rate
    /// above [`MOVING_RATE`]): the modes are then those of the frozen-time linearization.
    pub moving: bool,
    /// The steady rotation of a relative equilibrium, if the modes are about one.
    pub spin: Option<SpinReport>,
    /// Every body's position and velocity there.
    pub bodies: Vec<BodyAtPoint>,
}

/// A body faster than this (m/s) makes the operating point a moving state.
pub const MOVING_SPEED: f64 = 1e-8;
/// A body turning faster than this (rad/s) makes the operating point a moving state.
pub const MOVING_RATE: f64 = 1e-8;

/// The fastest body at `point`: its name, speed (m/s) and angular rate (rad/s), the body
/// with the largest `max(|v| / MOVING_SPEED, |ω| / MOVING_RATE)`; `None` for a model
/// without bodies.
fn fastest_body(model: &mbd_core::Model, point: &OperatingPoint) -> Option<(String, f64, f64)> {
    BodyMotion::from_operating_point(model, point)
        .iter()
        .zip(model.bodies())
        .map(|(m, body)| {
            let kin = BodyKin::new(&m.reference, &m.q, &m.u[..3], &m.u[3..]);
            (body.name.clone(), kin.v.norm(), kin.omega().norm())
        })
        .max_by(|a, b| {
            let score = |x: &(String, f64, f64)| (x.1 / MOVING_SPEED).max(x.2 / MOVING_RATE);
            score(a).total_cmp(&score(b))
        })
}

/// The warning for modes about a moving state: what they are (frozen-time), and what they
/// are not (the small oscillations about a steady rotation).
fn frozen_time_warning(t: f64, body: &str, speed: f64, rate: f64, candidates: &str) -> String {
    format!(
        "the state at t = {t} s is moving (fastest body \"{body}\": {speed:.4e} m/s, \
         {rate:.4e} rad/s): these are frozen-time modes, the linearization at that instant \
         with the velocities held (gyroscopic terms included). They are exact for a linear \
         system, but they are not the small oscillations about a steady rotation (a relative \
         equilibrium): a bead on a hoop spun at 10 rad/s gets the spin rate 1.5915 Hz here \
         instead of its 1.3869 Hz. For a part turning steadily about a fixed axis, name the \
         joint or motion that turns it with --spin NAME to linearize in its co-rotating frame \
         (joints and motions with marker I on ground: {candidates})"
    )
}

/// What `mbd modes --json` writes.
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// The model file.
    pub model: String,
    /// Warnings about what the modes are (a frozen-time linearization of a moving state);
    /// `mbd modes` prints them on stderr.
    pub warnings: Vec<String>,
    /// Where the model was linearized.
    pub operating_point: PointReport,
    /// Degrees of freedom (independent coordinates).
    pub dof: usize,
    /// Every mode: rigid-body modes first (once per freedom), then by increasing natural
    /// frequency (oscillating modes once per conjugate pair, real modes once each). Each
    /// gives its shape per body: translation of the centre of mass and rotation vector.
    pub modes: Vec<ModeReport>,
}

/// The operating point `at` of `loaded`.
pub fn operating_point(loaded: &LoadedModel, at: At) -> Result<OperatingPoint, ModesError> {
    match at {
        At::Equilibrium => Ok(linear::static_equilibrium(
            &loaded.model,
            loaded.options.t_start,
        )?),
        At::Time(t) => {
            let mut sim = Simulation::new(&loaded.model, &loaded.options)?;
            if t > sim.t() {
                sim.advance_to(t)?;
            }
            Ok(sim.operating_point())
        }
    }
}

/// Linearize `loaded` at `at` and report its modes; `model_name` goes into the report.
pub fn analyse(loaded: &LoadedModel, model_name: &str, at: At) -> Result<ModesReport, ModesError> {
    analyse_spinning(loaded, model_name, at, None)
}

/// The joints and motions `--spin` can name (marker I on ground, a second marker), quoted.
fn spin_candidates(model: &mbd_core::Model) -> String {
    let names: Vec<String> = model
        .constraints()
        .iter()
        .filter(|c| {
            c.markers()
                .first()
                .is_some_and(|m| model.markers()[m.0].body == BodyRef::Ground)
                && c.markers().len() >= 2
        })
        .map(|c| format!("\"{}\"", c.name()))
        .collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// The steady rotation named by the joint or motion `name`: the z axis of its marker I
/// (which must be on ground) through that marker's origin, at the rate of the body of its
/// marker J about that axis at `point`.
fn spin_of(
    loaded: &LoadedModel,
    point: &OperatingPoint,
    name: &str,
) -> Result<(linear::Spin, SpinReport), ModesError> {
    let model = &loaded.model;
    let candidates = || spin_candidates(model);
    let Some(c) = model.constraints().iter().find(|c| c.name() == name) else {
        return Err(ModesError::Spin(format!(
            "--spin: no joint or motion \"{name}\" (joints and motions with marker I on ground: {})",
            candidates()
        )));
    };
    let (i, j) = match c.markers() {
        [i, j, ..] if model.markers()[i.0].body == BodyRef::Ground => (*i, *j),
        _ => {
            return Err(ModesError::Spin(format!(
                "--spin: \"{name}\" needs markers I on ground and J on the spinning body, \
                 as a revolute joint or an angle motion to ground has (candidates: {})",
                candidates()
            )));
        }
    };
    let frame = model.markers()[i.0].frame;
    let axis = frame.rotation * Vec3::z();
    let omega = match model.markers()[j.0].body {
        BodyRef::Body(b) => {
            let m = BodyMotion::from_operating_point(model, point)[b.0];
            BodyKin::new(&m.reference, &m.q, &m.u[..3], &m.u[3..]).omega()
        }
        BodyRef::Ground => Vec3::zeros(),
    };
    let rate = omega.dot(&axis);
    let spin = linear::Spin {
        axis,
        point: frame.origin,
        rate,
    };
    let report = SpinReport {
        name: name.to_string(),
        rate_rad_s: rate,
        axis: axis.into(),
        point: frame.origin.into(),
    };
    Ok((spin, report))
}

/// [`analyse`], about a relative equilibrium when `spin` names the joint or motion that
/// turns the model steadily (`mbd modes --at-time T --spin NAME`): linearized in the frame
/// turning with it ([`linear::linearize_rotating`]), refused if the state at `at` does not
/// turn rigidly with it.
pub fn analyse_spinning(
    loaded: &LoadedModel,
    model_name: &str,
    at: At,
    spin: Option<&str>,
) -> Result<ModesReport, ModesError> {
    let point = operating_point(loaded, at)?;
    match spin {
        None => {
            let analysis = linear::modes(&loaded.model, &point)?;
            Ok(report(loaded, model_name, at, &point, &analysis, None))
        }
        Some(name) => {
            let (spin, spin_report) = spin_of(loaded, &point, name)?;
            let analysis =
                linear::linearize_rotating(&loaded.model, &point, &spin)?.modes(&loaded.model)?;
            Ok(report(
                loaded,
                model_name,
                at,
                &point,
                &analysis,
                Some(spin_report),
            ))
        }
    }
}

fn report(
    loaded: &LoadedModel,
    model_name: &str,
    at: At,
    point: &OperatingPoint,
    analysis: &ModalAnalysis,
    spin: Option<SpinReport>,
) -> ModesReport {
    let model = &loaded.model;
    let layout = Layout {
        n_bodies: model.bodies().len(),
        n_rows: model.n_constraint_rows(),
    };
    let triple = |s: &[f64]| [s[0], s[1], s[2]];
    let bodies = model
        .bodies()
        .iter()
        .enumerate()
        .map(|(b, body)| BodyAtPoint {
            name: body.name.clone(),
            position: triple(&point.y[layout.q(b)]),
            velocity: triple(&point.y[layout.u(b)]),
        })
        .collect();
    let modes = analysis
        .modes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let bodies: Vec<BodyInMode> = model
                .bodies()
                .iter()
                .zip(m.shape.iter().zip(&m.energy))
                .map(|(body, (s, e))| BodyInMode {
                    name: body.name.clone(),
                    translation: s.translation.into(),
                    rotation: s.rotation.into(),
                    energy_fraction: e.fraction,
                    energy_translation: e.translation,
                    energy_rotation: e.rotation,
                })
                .collect();
            let largest_energy = bodies
                .iter()
                .max_by(|a, b| a.energy_fraction.total_cmp(&b.energy_fraction))
                .map(|b| Dominant {
                    body: b.name.clone(),
                    fraction: b.energy_fraction,
                });
            ModeReport {
                number: k + 1,
                eigenvalue: Eigenvalue {
                    re: m.eigenvalue.0,
                    im: m.eigenvalue.1,
                },
                frequency_hz: m.frequency_hz,
                damped_frequency_hz: m.damped_frequency_hz,
                // + 0.0: an undamped mode's −0 shows as 0.
                damping_ratio: m.damping_ratio + 0.0,
                rigid_body: m.rigid_body,
                largest_energy,
                bodies,
            }
        })
        .collect();
    let fastest = fastest_body(model, point);
    let moving = fastest
        .as_ref()
        .is_some_and(|(_, v, w)| *v > MOVING_SPEED || *w > MOVING_RATE);
    let warnings = match (&fastest, moving, &spin) {
        (Some((body, v, w)), true, None) => vec![frozen_time_warning(
            point.t,
            body,
            *v,
            *w,
            &spin_candidates(model),
        )],
        _ => Vec::new(),
    };
    ModesReport {
        model: model_name.to_string(),
        warnings,
        operating_point: PointReport {
            kind: match (at, &spin) {
                (_, Some(_)) => "relative equilibrium",
                (At::Equilibrium, None) => "static equilibrium",
                (At::Time(_), None) => "running state",
            },
            t_s: point.t,
            moving,
            spin,
            bodies,
        },
        dof: analysis.dof,
        modes,
    }
}

impl ModesReport {
    /// The table `mbd modes` prints: one line per mode.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let width = crate::cli::name_column_width(
            self.modes
                .iter()
                .filter_map(|m| m.largest_energy.as_ref().map(|d| d.body.as_str())),
        )
        .max(4);
        out.push_str(&format!(
            "{:>4}  {:>16}  {:>16}  {:>13}  {:width$}  {:>7}\n",
            "mode", "frequency (Hz)", "damped (Hz)", "damping ratio", "body", "KE share"
        ));
        for m in &self.modes {
            let (body, share) = match &m.largest_energy {
                Some(d) => (d.body.as_str(), format!("{:6.2} %", 100.0 * d.fraction)),
                None => ("-", "-".to_string()),
            };
            out.push_str(&format!(
                "{:>4}  {:>16.9}  {:>16.9}  {:>13.6}  {:width$}  {:>7}\n",
                m.number, m.frequency_hz, m.damped_frequency_hz, m.damping_ratio, body, share
            ));
        }
        out
    }
}
