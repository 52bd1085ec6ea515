//! Lumped torsional models (seed 001, the thesis chapter's mass-elastic system): discs on a
//! chain of shafts, with absolute dampers and springs to ground, read from RON, and their
//! undamped natural frequencies two ways: the generalized symmetric eigenproblem
//! `K x = ω² M x` ([`TorsionModel::natural_modes`]) and the Holzer tabulation
//! ([`TorsionModel::holzer`], module [`holzer`]).
//!
//! **The model.** Stations `0..n` are rigid discs (polar inertia `J`, kg m²) numbered from the
//! free end (the pulley); shaft `i` joins stations `i` and `i + 1` (stiffness `k`, N m/rad,
//! optional viscous damping `c`, N m s/rad, optional diameter `d`, m, for the nominal shear
//! stress `τ = 16 T / (π d³)`). Absolute dampers (N m s/rad) and springs to ground (N m/rad)
//! act on named stations. The coordinate of a station is its rotation angle, rad.
//!
//! **Gear ratios.** A shaft may carry a gear at its crank-side end: `gear_ratio = n` is the
//! speed of station `i + 1` over that of station `i` (its sign, a reversal, does not matter).
//! The shaft itself turns at station `i + 1`'s speed. Everything is *referred to the crank
//! side* (station 0's speed): with `r_j` the product of the ratios between station 0 and
//! station `j`, inertias, springs and dampers to ground at station `j` are multiplied by
//! `r_j²`, and shaft `i`'s stiffness and damping by `r_{i+1}²`; a referred angle is the actual
//! one divided by `r_j`, a referred shaft torque the actual one times `r_{i+1}`. The gear
//! wheels' own inertias belong to the stations either side, given at their own speeds. All
//! the matrices, frequencies, mode shapes and Holzer tables of this module are referred.
//!
//! **Frequencies** are given both as circular frequencies `ω` in rad/s (`omega_rad_s`) and as
//! `f = ω / 2π` in Hz (`frequency_hz`). The thesis labels its circular frequencies "Hz"
//! (`../shared/genset.md`); [`critical_speed_rpm`] shows the correction.

pub mod excitation;
pub mod forced;
pub mod holzer;
pub mod time_domain;

pub use holzer::{HolzerError, HolzerMode, HolzerRow};

use faer::{Mat, Side};
use mbd_model::LoadError;
use mbd_model::locate::SpecPath;
use serde::Deserialize;
use std::f64::consts::PI;

/// The six-cylinder genset of `../shared/genset.md`, bundled:
/// `engine-models/models/genset_6cyl.ron`.
pub const GENSET_RON: &str = include_str!("../../models/genset_6cyl.ron");

/// A disc.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationSpec {
    /// Name, unique in the model.
    pub name: String,
    /// Polar moment of inertia at the station's own speed, kg m² (positive).
    pub inertia: f64,
}

/// The shaft from station `i` to station `i + 1` (the `i`-th of `shafts`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftSpec {
    /// Optional name (default: "station i – station i+1").
    #[serde(default)]
    pub name: Option<String>,
    /// Torsional stiffness, N m/rad (positive).
    pub stiffness: f64,
    /// Viscous damping across the shaft, N m s/rad (non-negative; default none).
    #[serde(default)]
    pub damping: Option<f64>,
    /// Diameter for the nominal stress `16 T / (π d³)`, m (positive; default none).
    #[serde(default)]
    pub diameter: Option<f64>,
    /// Speed of station `i + 1` over that of station `i` (module docs; default 1).
    #[serde(default)]
    pub gear_ratio: Option<f64>,
}

/// A viscous damper from a station to ground.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamperSpec {
    /// The station's name.
    pub station: String,
    /// Damping coefficient, N m s/rad (non-negative).
    pub damping: f64,
}

/// A torsional spring from a station to ground (e.g. a generator's synchronising torque).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundSpringSpec {
    /// The station's name.
    pub station: String,
    /// Stiffness, N m/rad (positive).
    pub stiffness: f64,
}

/// A lumped torsional model as written in RON (module docs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorsionSpec {
    /// Name.
    pub name: String,
    /// Discs from the free end.
    pub stations: Vec<StationSpec>,
    /// One shaft fewer than stations, in station order.
    pub shafts: Vec<ShaftSpec>,
    /// Absolute dampers.
    #[serde(default)]
    pub dampers: Vec<DamperSpec>,
    /// Springs to ground.
    #[serde(default)]
    pub ground_springs: Vec<GroundSpringSpec>,
    /// The engine on the chain (cylinders, firing, speed pickup), for critical speeds,
    /// forced response and misfire detection (optional).
    #[serde(default)]
    pub engine: Option<EngineSpec>,
}

/// One cylinder of [`EngineSpec`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// The station its throw sits at.
    pub station: String,
    /// Its firing TDC after cylinder 1's, degrees of crank angle in [0, 720).
    pub firing_deg: f64,
}

/// The engine on a torsional chain.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Cylinders, numbered from 1 in the order given (the first is cylinder 1, whose firing
    /// TDC is the phase reference: its `firing_deg` must be 0).
    pub cylinders: Vec<CylinderSpec>,
    /// Operating speed, rpm (positive).
    pub speed_rpm: f64,
    /// Dynamic magnifier `M = 1/(2ζ)` of the crank modes (modal damping, positive).
    pub crank_mode_magnifier: f64,
    /// Index (from 0, ascending frequency, of the model as given) of the lowest crank mode:
    /// modes from it up get the modal damping; the ones below are damped by the dampers.
    pub first_crank_mode: usize,
    /// The station carrying the toothed wheel of the speed pickup.
    pub speed_pickup: String,
}

/// [`EngineSpec`] resolved to station indices, angles in rad.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineLayout {
    /// Station of cylinder `j` (index 0 is cylinder 1).
    pub cylinder_station: Vec<usize>,
    /// Firing TDC of cylinder `j` after cylinder 1's, rad.
    pub firing: Vec<f64>,
    /// Operating speed, rad/s.
    pub speed: f64,
    /// Dynamic magnifier of the crank modes.
    pub crank_mode_magnifier: f64,
    /// First crank mode (see [`EngineSpec::first_crank_mode`]).
    pub first_crank_mode: usize,
    /// Station of the speed pickup.
    pub pickup: usize,
}

fn check(ok: bool, path: SpecPath, msg: impl FnOnce() -> String) -> Result<(), (SpecPath, String)> {
    if ok { Ok(()) } else { Err((path, msg())) }
}

impl TorsionSpec {
    /// Read and check a description; errors give the file, line and column, the field and
    /// what was expected.
    pub fn from_ron(src: &str, file: &str) -> Result<Self, LoadError> {
        let spec: TorsionSpec = mbd_model::parse_ron(src, file)?;
        spec.validate().map_err(|(path, msg)| {
            LoadError::invalid_value(src, file, path, msg, "out of range")
        })?;
        Ok(spec)
    }

    /// Read a description file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, LoadError> {
        let src = mbd_model::read_model(path)?;
        Self::from_ron(&src, &path.display().to_string())
    }

    /// The bundled genset ([`GENSET_RON`]).
    pub fn genset() -> Self {
        Self::from_ron(GENSET_RON, "genset_6cyl.ron").expect("the bundled genset is valid")
    }

    fn station_index(&self, name: &str) -> Option<usize> {
        self.stations.iter().position(|s| s.name == name)
    }

    fn validate(&self) -> Result<(), (SpecPath, String)> {
        let root = SpecPath::root();
        let n = self.stations.len();
        check(n > 0, root.field("stations"), || {
            "the model has no stations (expected at least one disc)".into()
        })?;
        for (i, s) in self.stations.iter().enumerate() {
            let p = root.field("stations").index(i);
            check(!s.name.is_empty(), p.field("name"), || {
                format!("station {i} has an empty name")
            })?;
            check(
                self.stations[..i].iter().all(|o| o.name != s.name),
                p.field("name"),
                || format!("station name \"{}\" is used twice", s.name),
            )?;
            check(
                s.inertia.is_finite() && s.inertia > 0.0,
                p.field("inertia"),
                || {
                    format!(
                        "station \"{}\": inertia must be positive and finite (kg m²), got {}",
                        s.name, s.inertia
                    )
                },
            )?;
        }
        check(self.shafts.len() + 1 == n, root.field("shafts"), || {
            format!(
                "{n} stations need {} shafts (one between each consecutive pair), got {}",
                n - 1,
                self.shafts.len()
            )
        })?;
        for (i, s) in self.shafts.iter().enumerate() {
            let p = root.field("shafts").index(i);
            let what = self.shaft_name(i);
            check(
                s.stiffness.is_finite() && s.stiffness > 0.0,
                p.field("stiffness"),
                || {
                    format!(
                        "shaft \"{what}\": stiffness must be positive and finite (N m/rad), got {}",
                        s.stiffness
                    )
                },
            )?;
            if let Some(c) = s.damping {
                check(c.is_finite() && c >= 0.0, p.field("damping"), || {
                    format!(
                        "shaft \"{what}\": damping must be non-negative and finite (N m s/rad), got {c}"
                    )
                })?;
            }
            if let Some(d) = s.diameter {
                check(d.is_finite() && d > 0.0, p.field("diameter"), || {
                    format!("shaft \"{what}\": diameter must be positive and finite (m), got {d}")
                })?;
            }
            if let Some(g) = s.gear_ratio {
                check(g.is_finite() && g != 0.0, p.field("gear_ratio"), || {
                    format!(
                        "shaft \"{what}\": gear_ratio must be a finite non-zero speed ratio, got {g}"
                    )
                })?;
            }
        }
        for (i, d) in self.dampers.iter().enumerate() {
            let p = root.field("dampers").index(i);
            check(
                self.station_index(&d.station).is_some(),
                p.field("station"),
                || format!("damper {i}: no station named \"{}\"", d.station),
            )?;
            check(
                d.damping.is_finite() && d.damping >= 0.0,
                p.field("damping"),
                || {
                    format!(
                        "damper on \"{}\": damping must be non-negative and finite (N m s/rad), got {}",
                        d.station, d.damping
                    )
                },
            )?;
        }
        for (i, g) in self.ground_springs.iter().enumerate() {
            let p = root.field("ground_springs").index(i);
            check(
                self.station_index(&g.station).is_some(),
                p.field("station"),
                || format!("spring to ground {i}: no station named \"{}\"", g.station),
            )?;
            check(
                g.stiffness.is_finite() && g.stiffness > 0.0,
                p.field("stiffness"),
                || {
                    format!(
                        "spring to ground on \"{}\": stiffness must be positive and finite (N m/rad), got {}",
                        g.station, g.stiffness
                    )
                },
            )?;
        }
        if let Some(e) = &self.engine {
            self.validate_engine(e)?;
        }
        Ok(())
    }

    fn validate_engine(&self, e: &EngineSpec) -> Result<(), (SpecPath, String)> {
        let p = SpecPath::root().field("engine");
        check(!e.cylinders.is_empty(), p.field("cylinders"), || {
            "the engine has no cylinders".into()
        })?;
        for (i, c) in e.cylinders.iter().enumerate() {
            let q = p.field("cylinders").index(i);
            check(
                self.station_index(&c.station).is_some(),
                q.field("station"),
                || format!("cylinder {}: no station named \"{}\"", i + 1, c.station),
            )?;
            check(
                c.firing_deg.is_finite() && (0.0..720.0).contains(&c.firing_deg),
                q.field("firing_deg"),
                || {
                    format!(
                        "cylinder {}: firing_deg must lie in [0, 720) degrees, got {}",
                        i + 1,
                        c.firing_deg
                    )
                },
            )?;
        }
        check(
            e.cylinders[0].firing_deg == 0.0,
            p.field("cylinders").index(0).field("firing_deg"),
            || {
                format!(
                    "cylinder 1 is the phase reference: its firing_deg must be 0, got {}",
                    e.cylinders[0].firing_deg
                )
            },
        )?;
        check(
            e.speed_rpm.is_finite() && e.speed_rpm > 0.0,
            p.field("speed_rpm"),
            || format!("speed_rpm must be positive and finite, got {}", e.speed_rpm),
        )?;
        check(
            e.crank_mode_magnifier.is_finite() && e.crank_mode_magnifier > 0.0,
            p.field("crank_mode_magnifier"),
            || {
                format!(
                    "crank_mode_magnifier must be positive and finite, got {}",
                    e.crank_mode_magnifier
                )
            },
        )?;
        check(
            e.first_crank_mode < self.stations.len(),
            p.field("first_crank_mode"),
            || {
                format!(
                    "first_crank_mode must be below the {} modes, got {}",
                    self.stations.len(),
                    e.first_crank_mode
                )
            },
        )?;
        check(
            self.station_index(&e.speed_pickup).is_some(),
            p.field("speed_pickup"),
            || format!("speed_pickup: no station named \"{}\"", e.speed_pickup),
        )?;
        Ok(())
    }

    /// The engine resolved to station indices (None without an `engine` section).
    pub fn engine_layout(&self) -> Option<EngineLayout> {
        let e = self.engine.as_ref()?;
        Some(EngineLayout {
            cylinder_station: e
                .cylinders
                .iter()
                .map(|c| self.station_index(&c.station).expect("validated"))
                .collect(),
            firing: e
                .cylinders
                .iter()
                .map(|c| c.firing_deg.to_radians())
                .collect(),
            speed: e.speed_rpm * PI / 30.0,
            crank_mode_magnifier: e.crank_mode_magnifier,
            first_crank_mode: e.first_crank_mode,
            pickup: self.station_index(&e.speed_pickup).expect("validated"),
        })
    }

    fn shaft_name(&self, i: usize) -> String {
        match &self.shafts[i].name {
            Some(name) => name.clone(),
            None => format!(
                "{} – {}",
                self.stations.get(i).map_or("?", |s| s.name.as_str()),
                self.stations.get(i + 1).map_or("?", |s| s.name.as_str())
            ),
        }
    }

    /// The model referred to the crank side (module docs). The spec must be valid (as
    /// [`TorsionSpec::from_ron`] returns it).
    pub fn model(&self) -> TorsionModel {
        let n = self.stations.len();
        let mut speed = vec![1.0; n];
        for i in 1..n {
            speed[i] = speed[i - 1] * self.shafts[i - 1].gear_ratio.unwrap_or(1.0).abs();
        }
        let r2 = |j: usize| speed[j] * speed[j];
        let mut ground_stiffness = vec![0.0; n];
        for g in &self.ground_springs {
            let j = self.station_index(&g.station).expect("validated");
            ground_stiffness[j] += g.stiffness * r2(j);
        }
        let mut ground_damping = vec![0.0; n];
        for d in &self.dampers {
            let j = self.station_index(&d.station).expect("validated");
            ground_damping[j] += d.damping * r2(j);
        }
        TorsionModel {
            name: self.name.clone(),
            station_names: self.stations.iter().map(|s| s.name.clone()).collect(),
            shaft_names: (0..n - 1).map(|i| self.shaft_name(i)).collect(),
            inertia: (0..n).map(|j| self.stations[j].inertia * r2(j)).collect(),
            shaft_stiffness: (0..n - 1)
                .map(|i| self.shafts[i].stiffness * r2(i + 1))
                .collect(),
            shaft_damping: (0..n - 1)
                .map(|i| self.shafts[i].damping.unwrap_or(0.0) * r2(i + 1))
                .collect(),
            shaft_diameter: self.shafts.iter().map(|s| s.diameter).collect(),
            speed_ratio: speed,
            ground_stiffness,
            ground_damping,
        }
    }
}

/// A torsional chain referred to the crank side (module docs): station `j`'s values are
/// at index `j`, shaft `i` joins stations `i` and `i + 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct TorsionModel {
    /// Model name.
    pub name: String,
    /// Station names, from the free end.
    pub station_names: Vec<String>,
    /// Shaft names.
    pub shaft_names: Vec<String>,
    /// Referred inertias, kg m².
    pub inertia: Vec<f64>,
    /// Referred shaft stiffnesses, N m/rad.
    pub shaft_stiffness: Vec<f64>,
    /// Referred shaft damping, N m s/rad.
    pub shaft_damping: Vec<f64>,
    /// Shaft diameters for the nominal stress, m.
    pub shaft_diameter: Vec<Option<f64>>,
    /// Each station's speed over station 0's, `r_j` (1 without gears).
    pub speed_ratio: Vec<f64>,
    /// Referred springs to ground per station, N m/rad (0: none).
    pub ground_stiffness: Vec<f64>,
    /// Referred absolute dampers per station, N m s/rad (0: none).
    pub ground_damping: Vec<f64>,
}

/// One undamped mode of [`TorsionModel::natural_modes`].
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Circular natural frequency ω, rad/s (0 for the rigid-body mode).
    pub omega_rad_s: f64,
    /// Natural frequency f = ω / 2π, Hz.
    pub frequency_hz: f64,
    /// The rigid-body rotation of an island (no springs to ground).
    pub rigid: bool,
    /// Referred station angles, mass-normalized (`xᵀ M x = 1`, kg m² times rad²), signed so
    /// that the first non-negligible entry from the free end is positive.
    pub shape: Vec<f64>,
}

/// Why [`TorsionModel::natural_modes`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// faer's self-adjoint eigensolver did not converge.
    #[error("the symmetric eigensolver did not converge on the {0}-station model")]
    NoConvergence(usize),
}

impl TorsionModel {
    /// Number of stations (degrees of freedom).
    pub fn len(&self) -> usize {
        self.inertia.len()
    }

    /// Never true for a validated model (at least one station).
    pub fn is_empty(&self) -> bool {
        self.inertia.is_empty()
    }

    /// The free-free model: the same chain without its springs to ground (absolute dampers
    /// kept). Its lowest mode is the rigid-body rotation.
    pub fn island(&self) -> TorsionModel {
        TorsionModel {
            ground_stiffness: vec![0.0; self.len()],
            ..self.clone()
        }
    }

    /// Whether a spring holds the chain to ground (otherwise it has a rigid-body mode).
    pub fn is_grounded(&self) -> bool {
        self.ground_stiffness.iter().any(|&k| k > 0.0)
    }

    /// The (diagonal) mass matrix, kg m².
    pub fn mass_matrix(&self) -> Mat<f64> {
        let n = self.len();
        Mat::from_fn(n, n, |i, j| if i == j { self.inertia[i] } else { 0.0 })
    }

    fn chain_matrix(&self, shaft: &[f64], ground: &[f64]) -> Mat<f64> {
        let n = self.len();
        let mut m = Mat::<f64>::zeros(n, n);
        for (i, &k) in shaft.iter().enumerate() {
            m[(i, i)] += k;
            m[(i + 1, i + 1)] += k;
            m[(i, i + 1)] -= k;
            m[(i + 1, i)] -= k;
        }
        for (j, &k) in ground.iter().enumerate() {
            m[(j, j)] += k;
        }
        m
    }

    /// The stiffness matrix (shafts and springs to ground), N m/rad.
    pub fn stiffness_matrix(&self) -> Mat<f64> {
        self.chain_matrix(&self.shaft_stiffness, &self.ground_stiffness)
    }

    /// The viscous damping matrix (shafts and absolute dampers), N m s/rad.
    pub fn damping_matrix(&self) -> Mat<f64> {
        self.chain_matrix(&self.shaft_damping, &self.ground_damping)
    }

    /// Undamped natural modes, ascending: `K x = ω² M x` solved as the standard symmetric
    /// problem `(M^-1/2 K M^-1/2) u = ω² u`, `x = M^-1/2 u` (M is diagonal), by faer's
    /// self-adjoint eigensolver. An island (no spring to ground) has exactly one rigid-body
    /// mode (the chain is connected, every shaft stiffness positive), reported at ω = 0; its
    /// eigenvalue, zero up to rounding, is not used.
    pub fn natural_modes(&self) -> Result<Vec<Mode>, EigenError> {
        let n = self.len();
        let s: Vec<f64> = self.inertia.iter().map(|j| 1.0 / j.sqrt()).collect();
        let k = self.stiffness_matrix();
        let a = Mat::from_fn(n, n, |i, j| s[i] * k[(i, j)] * s[j]);
        let eig = a
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| EigenError::NoConvergence(n))?;
        let lam = eig.S().column_vector();
        let u = eig.U();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&p, &q| lam[p].total_cmp(&lam[q]));
        let grounded = self.is_grounded();
        Ok(order
            .iter()
            .enumerate()
            .map(|(rank, &c)| {
                let rigid = !grounded && rank == 0;
                let omega = if rigid { 0.0 } else { lam[c].max(0.0).sqrt() };
                let mut shape: Vec<f64> = (0..n).map(|i| s[i] * u[(i, c)]).collect();
                normalize_mass(&mut shape, &self.inertia);
                Mode {
                    omega_rad_s: omega,
                    frequency_hz: omega / (2.0 * PI),
                    rigid,
                    shape,
                }
            })
            .collect())
    }

    /// The nominal shear stress `16 T / (π d³)`, Pa, in shaft `i` carrying the *referred*
    /// torque `t_referred` (N m): the actual torque is `t_referred / r_{i+1}`. None when the
    /// shaft has no diameter.
    pub fn nominal_stress_pa(&self, shaft: usize, t_referred: f64) -> Option<f64> {
        let d = self.shaft_diameter[shaft]?;
        let t = t_referred / self.speed_ratio[shaft + 1];
        Some(16.0 * t / (PI * d * d * d))
    }
}

/// Scale `x` to `xᵀ M x = 1` for the diagonal `m`, and sign it so that its first entry of
/// magnitude above 1e-9 of the largest is positive.
pub(crate) fn normalize_mass(x: &mut [f64], m: &[f64]) {
    let norm = x.iter().zip(m).map(|(v, j)| j * v * v).sum::<f64>().sqrt();
    let largest = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let lead = x
        .iter()
        .copied()
        .find(|v| v.abs() > 1e-9 * largest)
        .unwrap_or(1.0);
    let scale = lead.signum() / norm;
    for v in x.iter_mut() {
        *v *= scale;
    }
}

/// The engine speed, rpm, at which order `order` (excitations per revolution) of the engine
/// excites the circular natural frequency `omega_rad_s` (rad/s): `n = 60 ω / (2π q)`.
/// The thesis's "Hz" are rad/s: its 662.44 at order 6 gives its 1055 rpm only this way.
pub fn critical_speed_rpm(omega_rad_s: f64, order: f64) -> f64 {
    60.0 * omega_rad_s / (2.0 * PI * order)
}
