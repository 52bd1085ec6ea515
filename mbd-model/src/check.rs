//! What `mbd check` reports about a loaded model, as data ([`CheckReport`]) and as the text
//! the command prints ([`CheckReport::text`]): bodies, constraints and forces with their
//! markers, degrees of freedom, redundant equations, the assembly residual, and whether
//! consistent initial conditions were found. The Python package returns the same report.

use crate::cli::name_column_width;
use crate::loader::LoadedModel;
use crate::spec::{CouplerSpec, ForceSpec, JointSpec, MotionSpec};
use serde::Serialize;
use std::fmt::Write;

/// One body of the model.
#[derive(Debug, Clone, Serialize)]
pub struct CheckedBody {
    /// Its name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Initial centre of mass, global, m.
    pub position: [f64; 3],
}

/// One constraint or force element of the model.
#[derive(Debug, Clone, Serialize)]
pub struct CheckedElement {
    /// Its name.
    pub name: String,
    /// What it is (`revolute`, `angle motion`, `gear coupler`, `force`, `bushing`, ...).
    pub kind: String,
    /// Constraint equations (0 for a force element).
    pub equations: usize,
    /// The markers it connects, in order.
    pub markers: Vec<String>,
}

/// What `mbd check` reports.
#[derive(Debug, Clone, Serialize)]
pub struct CheckReport {
    /// The model file.
    pub model: String,
    /// Every body.
    pub bodies: Vec<CheckedBody>,
    /// Every constraint (joints, then motions, then couplers, as the file lists them).
    pub constraints: Vec<CheckedElement>,
    /// Scalar constraint equations in all.
    pub n_equations: usize,
    /// Every force element (forces and torques, then elements).
    pub forces: Vec<CheckedElement>,
    /// Degrees of freedom from the rank of the constraint Jacobian.
    pub dof: usize,
    /// The Grübler count `6 n_bodies − n_equations` (negative when over-constrained on
    /// paper).
    pub gruebler_dof: i64,
    /// The dependent equations, as `"constraint" (equation k)`, if any.
    pub redundant_equations: Vec<String>,
    /// Largest `|Φ|` after position assembly.
    pub assembly_residual: f64,
    /// Whether consistent initial conditions (positions, velocities, accelerations) were
    /// found.
    pub consistent: bool,
    /// Why they were not, if they were not.
    pub error: Option<String>,
    /// What to do about it, if something can be said (redundant equations).
    pub help: Option<String>,
}

fn joint_label(j: &JointSpec) -> String {
    match j {
        JointSpec::Spherical(_) => "spherical".into(),
        JointSpec::Universal(_) => "universal".into(),
        JointSpec::Revolute(_) => "revolute".into(),
        JointSpec::Cylindrical(_) => "cylindrical".into(),
        JointSpec::Translational(_) => "translational".into(),
        JointSpec::Planar(_) => "planar".into(),
        JointSpec::Fixed(_) => "fixed".into(),
        JointSpec::InLine(_) => "in-line".into(),
        JointSpec::InPlane(_) => "in-plane".into(),
        JointSpec::Distance { .. } => "distance".into(),
        JointSpec::Orientation(_) => "orientation".into(),
        JointSpec::ParallelAxes(_) => "parallel axes".into(),
        JointSpec::Custom { .. } => "custom".into(),
        JointSpec::User { type_name, .. } => format!("user \"{type_name}\""),
    }
}

impl CheckReport {
    /// Check `loaded` (`model_name` names it in the report): assemble its initial
    /// configuration at `solver.t_start` and analyse the constraint rank.
    pub fn new(loaded: &LoadedModel, model_name: &str) -> CheckReport {
        let model = &loaded.model;
        let spec = &loaded.spec;
        let marker_names = |ids: &[mbd_core::body::MarkerId]| -> Vec<String> {
            ids.iter()
                .map(|m| model.markers()[m.0].name.clone())
                .collect()
        };
        let labels = spec
            .joints
            .iter()
            .map(joint_label)
            .chain(spec.motions.iter().map(|m| {
                match m {
                    MotionSpec::Angle { .. } => "angle motion",
                    MotionSpec::Displacement { .. } => "displacement",
                    MotionSpec::AngleTable { .. } => "angle table motion",
                    MotionSpec::DisplacementTable { .. } => "displacement table",
                }
                .to_string()
            }))
            .chain(spec.couplers.iter().map(|c| {
                match c {
                    CouplerSpec::Gear { .. } => "gear coupler",
                    CouplerSpec::Linear { .. } => "coupler",
                }
                .to_string()
            }));
        let constraints = model
            .constraints()
            .iter()
            .zip(labels)
            .map(|(c, kind)| CheckedElement {
                name: c.name().to_string(),
                kind,
                equations: c.n_equations(),
                markers: marker_names(c.markers()),
            })
            .collect();
        let kinds = spec
            .forces
            .iter()
            .map(|f| match f {
                ForceSpec::Force(_) => "force",
                ForceSpec::Torque(_) => "torque",
            })
            .chain(spec.elements.iter().map(|e| e.kind()));
        let forces = model
            .forces()
            .iter()
            .zip(kinds)
            .map(|(f, kind)| CheckedElement {
                name: f.name().to_string(),
                kind: kind.to_string(),
                equations: 0,
                markers: marker_names(f.markers()),
            })
            .collect();
        let r = mbd_core::assembly::check(model, loaded.options.t_start);
        let help = (r.outcome.is_err() && !r.redundant_equations.is_empty()).then(|| {
            "remove the redundant equations: replace a joint in each closed loop by one with \
             fewer equations (e.g. a revolute by an InLine primitive), see docs/model-format.md"
                .to_string()
        });
        CheckReport {
            model: model_name.to_string(),
            bodies: model
                .bodies()
                .iter()
                .map(|b| CheckedBody {
                    name: b.name.clone(),
                    mass: b.mass,
                    position: b.position.into(),
                })
                .collect(),
            constraints,
            n_equations: r.n_equations,
            forces,
            dof: r.dof,
            gruebler_dof: r.gruebler_dof,
            redundant_equations: r.redundant_equations.clone(),
            assembly_residual: r.position_residual,
            consistent: r.outcome.is_ok(),
            error: r.outcome.err().map(|e| e.to_string()),
            help,
        }
    }

    /// The report as `mbd check` prints it (without the error message that follows a
    /// failed assembly, which the command reports on stderr).
    pub fn text(&self) -> String {
        let width = name_column_width(
            self.bodies
                .iter()
                .map(|b| b.name.as_str())
                .chain(self.constraints.iter().map(|c| c.name.as_str()))
                .chain(self.forces.iter().map(|f| f.name.as_str())),
        );
        let mut s = String::new();
        // Writing into a String cannot fail.
        let _ = writeln!(s, "model {}", self.model);
        let _ = writeln!(s, "bodies: {}", self.bodies.len());
        for b in &self.bodies {
            let p = b.position;
            let _ = writeln!(
                s,
                "  {:width$}  mass {} kg  at ({}, {}, {}) m",
                b.name, b.mass, p[0], p[1], p[2]
            );
        }
        let _ = writeln!(
            s,
            "constraints: {} ({} equations)",
            self.constraints.len(),
            self.n_equations
        );
        for c in &self.constraints {
            let _ = writeln!(
                s,
                "  {:width$}  {:14} {} equation{}  {}",
                c.name,
                c.kind,
                c.equations,
                if c.equations == 1 { " " } else { "s" },
                c.markers.join(" -> ")
            );
        }
        let _ = writeln!(s, "forces: {}", self.forces.len());
        for f in &self.forces {
            let _ = writeln!(
                s,
                "  {:width$}  {:14} {}",
                f.name,
                f.kind,
                f.markers.join(" -> ")
            );
        }
        let _ = writeln!(
            s,
            "degrees of freedom: {} (Grübler count 6 × {} − {} = {})",
            self.dof,
            self.bodies.len(),
            self.n_equations,
            self.gruebler_dof
        );
        if self.redundant_equations.is_empty() {
            let _ = writeln!(s, "redundant constraints: none");
        } else {
            let _ = writeln!(
                s,
                "redundant constraints: {}",
                self.redundant_equations.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "assembly residual: {:.3e} (largest |Φ| after position assembly)",
            self.assembly_residual
        );
        let _ = writeln!(
            s,
            "initial conditions: {}",
            if self.consistent {
                "consistent"
            } else {
                "FAILED"
            }
        );
        s
    }
}
