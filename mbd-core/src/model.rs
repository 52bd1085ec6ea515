//! The immutable model: bodies, markers, constraints and forces, validated once by
//! [`ModelBuilder::build`].

use crate::body::{Body, BodyId, BodyRef, Marker, MarkerId, body_defect};
use crate::constraint::Constraint;
use crate::force::ForceElement;
use crate::math::{Frame, Vec3};
use std::collections::HashMap;
use std::ops::Range;

/// A model that cannot be built, in the model's own terms.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A body with impossible mass properties or orientation.
    #[error("body \"{name}\" is not physically possible: {reason}")]
    InvalidBody {
        /// The body.
        name: String,
        /// Why.
        reason: String,
    },
    /// Two entities of one kind share a name.
    #[error("{kind} name \"{name}\" is used twice")]
    DuplicateName {
        /// "body", "marker", "constraint" or "force".
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A name that refers to no marker.
    #[error("{element} refers to unknown marker \"{name}\"{}", suggestion_text(.suggestion))]
    UnknownMarker {
        /// The element that refers to it.
        element: String,
        /// The missing name.
        name: String,
        /// The closest existing name, if any is close.
        suggestion: Option<String>,
    },
    /// A name that refers to no body.
    #[error("{element} refers to unknown body \"{name}\"{}", suggestion_text(.suggestion))]
    UnknownBody {
        /// The element that refers to it.
        element: String,
        /// The missing name.
        name: String,
        /// The closest existing name, if any is close.
        suggestion: Option<String>,
    },
    /// A marker id out of range (a marker from another model).
    #[error("{element} uses marker #{index}, but the model has {count} markers")]
    MarkerOutOfRange {
        /// The element.
        element: String,
        /// The id.
        index: usize,
        /// Number of markers.
        count: usize,
    },
    /// A constraint whose markers are all on one body.
    #[error("constraint \"{name}\" constrains nothing: all its markers are on {body}")]
    SelfConstraint {
        /// The constraint.
        name: String,
        /// The body (or "ground").
        body: String,
    },
    /// A constraint that reads no marker.
    #[error("constraint \"{name}\" reads no marker: it must act on at least one body")]
    NoMarkers {
        /// The constraint.
        name: String,
    },
    /// A non-finite value somewhere in the model.
    #[error("{element}: {what} is not finite")]
    NotFinite {
        /// The element.
        element: String,
        /// The quantity.
        what: String,
    },
}

fn suggestion_text(s: &Option<String>) -> String {
    match s {
        Some(s) => format!(" (did you mean \"{s}\"?)"),
        None => String::new(),
    }
}

/// The closest of `names` to `name` by Jaro-Winkler similarity, if similar enough.
pub(crate) fn closest<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<String> {
    names
        .map(|n| (strsim::jaro_winkler(name, n), n))
        .filter(|(s, _)| *s > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n.to_string())
}

/// Collects bodies, markers, constraints and forces; [`ModelBuilder::build`] validates them.
#[derive(Default)]
pub struct ModelBuilder {
    bodies: Vec<Body>,
    markers: Vec<Marker>,
    constraints: Vec<Box<dyn Constraint>>,
    forces: Vec<Box<dyn ForceElement>>,
    gravity: Vec3,
}

impl ModelBuilder {
    /// An empty model without gravity.
    pub fn new() -> Self {
        Self::default()
    }

    /// Set the gravitational acceleration (global, m/s²), e.g. `(0, 0, -9.81)`.
    pub fn gravity(&mut self, g: Vec3) -> &mut Self {
        self.gravity = g;
        self
    }

    /// Add a body; it is validated in [`ModelBuilder::build`].
    pub fn add_body(&mut self, body: Body) -> BodyId {
        self.bodies.push(body);
        BodyId(self.bodies.len() - 1)
    }

    /// Add a marker with `frame` given in the body frame of `body` (global for ground).
    pub fn add_marker(&mut self, name: impl Into<String>, body: BodyRef, frame: Frame) -> MarkerId {
        self.markers.push(Marker {
            name: name.into(),
            body,
            frame,
        });
        MarkerId(self.markers.len() - 1)
    }

    /// Add a marker at a global point with global axes, converted into the body frame of
    /// `body` at its initial configuration.
    pub fn add_marker_global(
        &mut self,
        name: impl Into<String>,
        body: BodyRef,
        global: Frame,
    ) -> MarkerId {
        let local = match body {
            BodyRef::Ground => global,
            BodyRef::Body(id) => {
                let b = &self.bodies[id.0];
                let inv = b.orientation.inverse();
                Frame {
                    origin: inv * (global.origin - b.position),
                    rotation: inv * global.rotation,
                }
            }
        };
        self.add_marker(name, body, local)
    }

    /// Add a constraint (a joint, a motion, a user's primitive).
    pub fn add_constraint(&mut self, c: impl Constraint + 'static) -> &mut Self {
        self.constraints.push(Box::new(c));
        self
    }

    /// Add a force element.
    pub fn add_force(&mut self, f: impl ForceElement + 'static) -> &mut Self {
        self.forces.push(Box::new(f));
        self
    }

    /// Add a boxed constraint (from a registry of constructors, say).
    pub fn add_boxed_constraint(&mut self, c: Box<dyn Constraint>) -> &mut Self {
        self.constraints.push(c);
        self
    }

    /// Add a boxed force element.
    pub fn add_boxed_force(&mut self, f: Box<dyn ForceElement>) -> &mut Self {
        self.forces.push(f);
        self
    }

    /// Body `b` as added so far.
    pub fn body(&self, b: BodyId) -> &Body {
        &self.bodies[b.0]
    }

    /// Marker `m` as added so far.
    pub fn marker(&self, m: MarkerId) -> &Marker {
        &self.markers[m.0]
    }

    /// Number of bodies added so far.
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }

    /// The body called `name`, or ground for `"ground"`.
    pub fn body_ref(&self, element: &str, name: &str) -> Result<BodyRef, ModelError> {
        if name == "ground" {
            return Ok(BodyRef::Ground);
        }
        match self.bodies.iter().position(|b| b.name == name) {
            Some(i) => Ok(BodyRef::Body(BodyId(i))),
            None => Err(ModelError::UnknownBody {
                element: element.into(),
                name: name.into(),
                suggestion: closest(name, self.bodies.iter().map(|b| b.name.as_str())),
            }),
        }
    }

    /// The marker called `name`, for an error naming `element` if there is none.
    pub fn marker_id(&self, element: &str, name: &str) -> Result<MarkerId, ModelError> {
        match self.markers.iter().position(|m| m.name == name) {
            Some(i) => Ok(MarkerId(i)),
            None => Err(ModelError::UnknownMarker {
                element: element.into(),
                name: name.into(),
                suggestion: closest(name, self.markers.iter().map(|m| m.name.as_str())),
            }),
        }
    }

    /// Validate everything and compile the index maps.
    pub fn build(self) -> Result<Model, ModelError> {
        unique("body", self.bodies.iter().map(|b| b.name.as_str()))?;
        unique("marker", self.markers.iter().map(|m| m.name.as_str()))?;
        unique("constraint", self.constraints.iter().map(|c| c.name()))?;
        unique("force", self.forces.iter().map(|f| f.name()))?;
        for b in &self.bodies {
            if let Some(reason) = body_defect(b) {
                return Err(ModelError::InvalidBody {
                    name: b.name.clone(),
                    reason,
                });
            }
            if !b.position.iter().all(|v| v.is_finite()) {
                return Err(ModelError::NotFinite {
                    element: format!("body \"{}\"", b.name),
                    what: "initial position".into(),
                });
            }
        }
        for m in &self.markers {
            if let BodyRef::Body(id) = m.body
                && id.0 >= self.bodies.len()
            {
                return Err(ModelError::UnknownBody {
                    element: format!("marker \"{}\"", m.name),
                    name: format!("#{}", id.0),
                    suggestion: None,
                });
            }
            let r = m.frame.rotation.matrix();
            if !m.frame.origin.iter().chain(r.iter()).all(|v| v.is_finite()) {
                return Err(ModelError::NotFinite {
                    element: format!("marker \"{}\"", m.name),
                    what: "frame".into(),
                });
            }
        }
        let check = |element: String, ids: &[MarkerId]| -> Result<(), ModelError> {
            for id in ids {
                if id.0 >= self.markers.len() {
                    return Err(ModelError::MarkerOutOfRange {
                        element: element.clone(),
                        index: id.0,
                        count: self.markers.len(),
                    });
                }
            }
            Ok(())
        };
        let mut constraint_rows = Vec::with_capacity(self.constraints.len());
        let mut n_rows = 0;
        for c in &self.constraints {
            check(format!("constraint \"{}\"", c.name()), c.markers())?;
            let bodies: Vec<BodyRef> = c.markers().iter().map(|m| self.markers[m.0].body).collect();
            let Some(&first) = bodies.first() else {
                return Err(ModelError::NoMarkers {
                    name: c.name().into(),
                });
            };
            // One marker on a moving body is fine (a point held at a height); several markers
            // all on one body, or only ground, constrain nothing.
            let one_body = bodies.iter().all(|b| *b == first);
            if one_body && (bodies.len() > 1 || first == BodyRef::Ground) {
                let body = match first {
                    BodyRef::Ground => "ground".to_string(),
                    BodyRef::Body(id) => format!("body \"{}\"", self.bodies[id.0].name),
                };
                return Err(ModelError::SelfConstraint {
                    name: c.name().into(),
                    body,
                });
            }
            constraint_rows.push(n_rows..n_rows + c.n_equations());
            n_rows += c.n_equations();
        }
        for f in &self.forces {
            check(format!("force \"{}\"", f.name()), f.markers())?;
        }
        let names = self
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| (b.name.clone(), BodyId(i)));
        Ok(Model {
            body_index: names.collect(),
            bodies: self.bodies,
            markers: self.markers,
            constraints: self.constraints,
            forces: self.forces,
            gravity: self.gravity,
            constraint_rows,
            n_constraint_rows: n_rows,
        })
    }
}

fn unique<'a>(kind: &'static str, names: impl Iterator<Item = &'a str>) -> Result<(), ModelError> {
    let mut seen = std::collections::HashSet::new();
    for n in names {
        if n == "ground" && kind == "body" || !seen.insert(n) {
            return Err(ModelError::DuplicateName {
                kind,
                name: n.into(),
            });
        }
    }
    Ok(())
}

/// A validated model: read-only after [`ModelBuilder::build`].
pub struct Model {
    bodies: Vec<Body>,
    markers: Vec<Marker>,
    constraints: Vec<Box<dyn Constraint>>,
    forces: Vec<Box<dyn ForceElement>>,
    gravity: Vec3,
    /// Rows of each constraint in the stacked constraint vector, indexed by constraint.
    constraint_rows: Vec<Range<usize>>,
    n_constraint_rows: usize,
    body_index: HashMap<String, BodyId>,
}

impl Model {
    /// The bodies, indexed by `BodyId`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// The markers, indexed by `MarkerId`.
    pub fn markers(&self) -> &[Marker] {
        &self.markers
    }
    /// The constraints, in the order their rows are stacked.
    pub fn constraints(&self) -> &[Box<dyn Constraint>] {
        &self.constraints
    }
    /// The force elements.
    pub fn forces(&self) -> &[Box<dyn ForceElement>] {
        &self.forces
    }
    /// Gravitational acceleration, global, m/s².
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// Rows of constraint `c` in the stacked constraint vector.
    pub fn constraint_rows(&self, c: usize) -> Range<usize> {
        self.constraint_rows[c].clone()
    }
    /// Total number of scalar constraint equations.
    pub fn n_constraint_rows(&self) -> usize {
        self.n_constraint_rows
    }
    /// The body called `name`.
    pub fn body_id(&self, name: &str) -> Option<BodyId> {
        self.body_index.get(name).copied()
    }
    /// The marker called `name`.
    pub fn marker_id(&self, name: &str) -> Option<MarkerId> {
        self.markers
            .iter()
            .position(|m| m.name == name)
            .map(MarkerId)
    }
    /// The constraint (index) that owns stacked row `row`.
    pub fn constraint_of_row(&self, row: usize) -> usize {
        self.constraint_rows.partition_point(|r| r.end <= row)
    }
    /// Name of the body behind a reference ("ground" for ground).
    pub fn body_name(&self, b: BodyRef) -> &str {
        match b {
            BodyRef::Ground => "ground",
            BodyRef::Body(id) => &self.bodies[id.0].name,
        }
    }
    /// Names of the result channels of a run (see `Simulation::channel_names`): `time`; per
    /// body `x y z psi theta phi vx vy vz wx wy wz ax ay az alphax alphay alphaz`; per
    /// constraint `fx fy fz tx ty tz` (global axes) and `lfx lfy lfz ltx lty ltz` (marker I's
    /// axes); then each constraint's own read-outs ([`Constraint::channel_names`]); then each
    /// force element's own channels.
    pub fn channel_names(&self) -> Vec<String> {
        let mut names = vec!["time".to_string()];
        for b in &self.bodies {
            for c in [
                "x", "y", "z", "psi", "theta", "phi", "vx", "vy", "vz", "wx", "wy", "wz", "ax",
                "ay", "az", "alphax", "alphay", "alphaz",
            ] {
                names.push(format!("{}.{c}", b.name));
            }
        }
        for c in &self.constraints {
            for k in [
                "fx", "fy", "fz", "tx", "ty", "tz", "lfx", "lfy", "lfz", "ltx", "lty", "ltz",
            ] {
                names.push(format!("{}.{k}", c.name()));
            }
        }
        for c in &self.constraints {
            names.extend(c.channel_names());
        }
        names.extend(self.force_channel_names());
        names
    }

    /// Names of the force elements' channels, in the order of
    /// [`Simulation::force_channel_values`](crate::Simulation::force_channel_values) (the
    /// tail of [`Model::channel_names`]).
    pub fn force_channel_names(&self) -> Vec<String> {
        self.forces.iter().flat_map(|f| f.channel_names()).collect()
    }

    /// A length scale of the model, m: the larger of the diagonal of the box around every
    /// body's centre of mass and every marker's initial global position, and the largest
    /// marker offset from its body's centre of mass (at least 0.01 m).
    pub fn length_scale(&self) -> f64 {
        let (mut lo, mut hi) = (Vec3::repeat(f64::MAX), Vec3::repeat(f64::MIN));
        let mut include = |p: Vec3| {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        };
        let mut offset: f64 = 0.0;
        for b in &self.bodies {
            include(b.position);
        }
        for m in &self.markers {
            match m.body {
                BodyRef::Ground => include(m.frame.origin),
                BodyRef::Body(id) => {
                    let b = &self.bodies[id.0];
                    include(b.position + b.orientation * m.frame.origin);
                    offset = offset.max(m.frame.origin.norm());
                }
            }
        }
        let extent = if lo.x <= hi.x { (hi - lo).norm() } else { 0.0 };
        extent.max(offset).max(0.01)
    }
}
