//! User constraints reachable from RON by name.
//!
//! A crate that implements its own [`Constraint`] registers a constructor under a type name;
//! a model file then writes
//!
//! ```ron
//! User(type: "height", name: "hover", i: "puck.centre", j: "ground.floor", params: {"height": 0.25})
//! ```
//!
//! and the loader calls the constructor with the resolved markers and the parameters.
//!
//! ```
//! use mbd_model::{Registry, UserConstraintArgs};
//! use mbd_core::constraint::{Constraint, JacobianBlocks};
//! use mbd_core::kinematics::Kinematics;
//! use mbd_core::body::MarkerId;
//! use mbd_core::math::Vec3;
//!
//! /// Marker I held `h` (m) above marker J along global z: `Φ = (p_i − p_j)·e_z − h`.
//! struct Height { name: String, markers: [MarkerId; 2], h: f64 }
//!
//! impl Constraint for Height {
//!     fn name(&self) -> &str { &self.name }
//!     fn n_equations(&self) -> usize { 1 }
//!     fn markers(&self) -> &[MarkerId] { &self.markers }
//!     fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
//!         let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
//!         phi[0] = (i.origin() - j.origin()).z - self.h;
//!     }
//!     fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
//!         let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
//!         jac.add(0, 0, &i.origin_gradient(&Vec3::z()));
//!         jac.sub(1, 0, &j.origin_gradient(&Vec3::z()));
//!     }
//!     fn analytic_jacobian(&self) -> bool { true }
//!     fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
//!         let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
//!         gamma[0] = -(i.origin_bias() - j.origin_bias()).z;
//!     }
//! }
//!
//! let mut registry = Registry::new();
//! registry.register("height", |args: &UserConstraintArgs| {
//!     args.only_params(&["height"])?;
//!     Ok(Box::new(Height {
//!         name: args.name.to_string(),
//!         markers: [args.i()?, args.j()?],
//!         h: args.param("height")?, // m
//!     }))
//! });
//! assert!(registry.contains("height"));
//! ```

use mbd_core::MarkerId;
use mbd_core::body::BodyRef;
use mbd_core::constraint::Constraint;
use mbd_core::math::Frame;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::fmt;

/// A marker as the model file states it, for a constructor that needs its geometry (a circle
/// centred on a marker, a rack along a marker's axis).
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerFrame {
    /// The marker's name.
    pub name: String,
    /// The body it is on (or ground).
    pub body: BodyRef,
    /// The marker frame in its body's frame (origin relative to the centre of mass, m), or
    /// global for a ground marker: fixed for the whole run.
    pub local: Frame,
    /// The marker frame in the global frame at the bodies' stated initial positions and
    /// orientations, m (before the assembly moves them onto the constraints).
    pub initial: Frame,
}

/// A joint named in a user constraint's `joints` list: its markers I and J, for a
/// constraint on that joint's coordinate (with [`mbd_joints::RotationAngle`] or
/// [`mbd_joints::Translation`] between them).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UserJoint {
    /// The joint's name.
    pub name: String,
    /// Its RON type (`"Revolute"`, `"Translational"`, `"User"`, …).
    pub kind: &'static str,
    /// Marker I.
    pub i: MarkerId,
    /// Marker J.
    pub j: MarkerId,
}

/// Which entry of a user constraint a constructor's error is about (see
/// [`UserConstraintArgs::param_error`]); the load error then points at it in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum UserField {
    /// Marker `i`.
    I,
    /// Marker `j`.
    J,
    /// The `markers` list, or entry `Some(k)` of it.
    Markers(Option<usize>),
    /// The `joints` list, or entry `Some(k)` of it.
    Joints(Option<usize>),
    /// The `params` map, or the parameter `Some(key)`.
    Params(Option<String>),
}

/// What a user constructor is given: the RON entry's name, resolved markers and joints,
/// parameters, and read access to every marker's frame.
///
/// ```ron
/// User(type: "rack", name: "mesh", joints: ["pinion_bearing", "rack_slide"],
///      params: {"radius": 0.04})
/// User(type: "on_circle", name: "bead_on_wire", i: "wire.centre", j: "bead.centre",
///      markers: [], params: {"radius": 0.3})
/// ```
///
/// Every field but `type` and `name` may be left out. The getters return `Err(String)`
/// messages ready to be returned from the constructor with `?`; each records which entry it
/// is about, so the load error points at that entry (a missing parameter at `params`, a
/// bad value at that parameter's value).
#[derive(Debug, Clone)]
pub struct UserConstraintArgs<'a> {
    /// The constraint's name (unique among constraints).
    pub name: &'a str,
    /// The type name it was registered under.
    pub type_name: &'a str,
    /// Marker I, resolved, if the file gave one (`i: "…"`).
    pub i: Option<MarkerId>,
    /// Marker J, resolved, if the file gave one (`j: "…"`).
    pub j: Option<MarkerId>,
    /// The file's `markers: [...]` list, resolved, in order (empty if omitted).
    pub markers: &'a [MarkerId],
    /// The file's `joints: [...]` list, resolved to their markers, in order (empty if
    /// omitted).
    pub joints: &'a [UserJoint],
    /// The file's `params`, by name, in the units the type documents.
    pub params: &'a BTreeMap<String, f64>,
    /// Every marker of the model, indexed by [`MarkerId`].
    pub frames: &'a [MarkerFrame],
    blame: RefCell<Option<UserField>>,
}

impl<'a> UserConstraintArgs<'a> {
    /// Arguments for a constructor (the loader builds them; a test of a constructor may
    /// too). `frames` must hold every marker the ids refer to.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &'a str,
        type_name: &'a str,
        i: Option<MarkerId>,
        j: Option<MarkerId>,
        markers: &'a [MarkerId],
        joints: &'a [UserJoint],
        params: &'a BTreeMap<String, f64>,
        frames: &'a [MarkerFrame],
    ) -> Self {
        UserConstraintArgs {
            name,
            type_name,
            i,
            j,
            markers,
            joints,
            params,
            frames,
            blame: RefCell::new(None),
        }
    }

    /// The entry the last error was about, if a getter or [`UserConstraintArgs::blame`]
    /// recorded one.
    pub fn blamed(&self) -> Option<UserField> {
        self.blame.borrow().clone()
    }

    /// Record that the error about to be returned is about `field`, and pass `message`
    /// through: `return Err(args.blame(UserField::Markers(Some(2)), "…"))`.
    pub fn blame(&self, field: UserField, message: impl Into<String>) -> String {
        *self.blame.borrow_mut() = Some(field);
        message.into()
    }

    /// `message` about parameter `key` (the load error points at its value):
    /// `return Err(args.param_error("radius", "must exceed the bead's size"))`.
    pub fn param_error(&self, key: &str, message: impl fmt::Display) -> String {
        self.blame(
            UserField::Params(Some(key.to_string())),
            format!("parameter \"{key}\" {message}"),
        )
    }

    /// The parameter `key`, or a message naming what is there.
    pub fn param(&self, key: &str) -> Result<f64, String> {
        self.params.get(key).copied().ok_or_else(|| {
            let have: Vec<String> = self.params.keys().map(|k| format!("\"{k}\"")).collect();
            let message = if have.is_empty() {
                format!("needs parameter \"{key}\" (params is empty)")
            } else {
                format!("needs parameter \"{key}\" (given: {})", have.join(", "))
            };
            self.blame(UserField::Params(None), message)
        })
    }

    /// The parameter `key`, or `default` when the file leaves it out.
    pub fn param_or(&self, key: &str, default: f64) -> f64 {
        self.params.get(key).copied().unwrap_or(default)
    }

    /// The parameter `key` (or `default` if given as `Some` and `key` is absent), refused
    /// unless it is positive: the error points at the value.
    pub fn positive_param(&self, key: &str, default: Option<f64>) -> Result<f64, String> {
        let v = match default {
            Some(d) => self.param_or(key, d),
            None => self.param(key)?,
        };
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.param_error(key, format_args!("must be positive, got {v}")))
        }
    }

    /// Marker I, or a message saying the type needs one.
    pub fn i(&self) -> Result<MarkerId, String> {
        self.i.ok_or_else(|| {
            self.blame(
                UserField::I,
                format!("type \"{}\" needs a marker `i`", self.type_name),
            )
        })
    }

    /// Marker J, or a message saying the type needs one.
    pub fn j(&self) -> Result<MarkerId, String> {
        self.j.ok_or_else(|| {
            self.blame(
                UserField::J,
                format!("type \"{}\" needs a second marker `j`", self.type_name),
            )
        })
    }

    /// Entry `k` (from 0) of the `markers` list, or a message saying how many the type needs.
    pub fn marker(&self, k: usize) -> Result<MarkerId, String> {
        self.markers.get(k).copied().ok_or_else(|| {
            self.blame(
                UserField::Markers(None),
                format!(
                    "type \"{}\" needs at least {} entries in `markers`, got {}",
                    self.type_name,
                    k + 1,
                    self.markers.len()
                ),
            )
        })
    }

    /// Entry `k` (from 0) of the `joints` list, or a message saying how many the type needs.
    pub fn joint(&self, k: usize) -> Result<&'a UserJoint, String> {
        self.joints.get(k).ok_or_else(|| {
            self.blame(
                UserField::Joints(None),
                format!(
                    "type \"{}\" needs at least {} entries in `joints`, got {}",
                    self.type_name,
                    k + 1,
                    self.joints.len()
                ),
            )
        })
    }

    /// The frame of marker `id` as the file states it.
    pub fn frame(&self, id: MarkerId) -> &'a MarkerFrame {
        &self.frames[id.0]
    }

    /// Refuse parameters other than `known` (catches a mistyped name); the error points at
    /// the unknown one.
    pub fn only_params(&self, known: &[&str]) -> Result<(), String> {
        match self.params.keys().find(|k| !known.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(self.blame(
                UserField::Params(Some(k.clone())),
                format!(
                    "unknown parameter \"{k}\" (type \"{}\" takes {})",
                    self.type_name,
                    known
                        .iter()
                        .map(|k| format!("\"{k}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }
}

/// A constructor of a user constraint: the error is a message for the model's author.
pub type UserConstructor =
    Box<dyn Fn(&UserConstraintArgs) -> Result<Box<dyn Constraint>, String> + Send + Sync>;

/// Type names → constructors of user constraints.
#[derive(Default)]
pub struct Registry {
    constructors: BTreeMap<String, UserConstructor>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.constructors.keys()).finish()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Register `constructor` under `type_name`, replacing any earlier one of that name.
    pub fn register(
        &mut self,
        type_name: impl Into<String>,
        constructor: impl Fn(&UserConstraintArgs) -> Result<Box<dyn Constraint>, String>
        + Send
        + Sync
        + 'static,
    ) -> &mut Self {
        self.constructors
            .insert(type_name.into(), Box::new(constructor));
        self
    }

    /// The registry with `constructor` added (builder style).
    pub fn with(
        mut self,
        type_name: impl Into<String>,
        constructor: impl Fn(&UserConstraintArgs) -> Result<Box<dyn Constraint>, String>
        + Send
        + Sync
        + 'static,
    ) -> Self {
        self.register(type_name, constructor);
        self
    }

    /// Whether `type_name` is registered.
    pub fn contains(&self, type_name: &str) -> bool {
        self.constructors.contains_key(type_name)
    }

    /// The registered type names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.constructors.keys().map(String::as_str)
    }

    /// The constructor registered under `type_name`.
    pub fn get(&self, type_name: &str) -> Option<&UserConstructor> {
        self.constructors.get(type_name)
    }
}
