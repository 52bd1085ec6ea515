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
//!         markers: [args.i, args.j()?],
//!         h: args.param("height")?, // m
//!     }))
//! });
//! assert!(registry.contains("height"));
//! ```

use mbd_core::MarkerId;
use mbd_core::constraint::Constraint;
use std::collections::BTreeMap;
use std::fmt;

/// What a user constructor is given.
#[derive(Debug, Clone, Copy)]
pub struct UserConstraintArgs<'a> {
    /// The constraint's name (unique among constraints).
    pub name: &'a str,
    /// The type name it was registered under.
    pub type_name: &'a str,
    /// Marker I, resolved.
    pub i: MarkerId,
    /// Marker J, resolved, if the file gave one.
    pub j: Option<MarkerId>,
    /// The file's `params`, by name, in the units the type documents.
    pub params: &'a BTreeMap<String, f64>,
}

impl UserConstraintArgs<'_> {
    /// The parameter `key`, or a message naming what is there.
    pub fn param(&self, key: &str) -> Result<f64, String> {
        self.params.get(key).copied().ok_or_else(|| {
            let have: Vec<String> = self.params.keys().map(|k| format!("\"{k}\"")).collect();
            if have.is_empty() {
                format!("needs parameter \"{key}\" (params is empty)")
            } else {
                format!("needs parameter \"{key}\" (given: {})", have.join(", "))
            }
        })
    }

    /// Marker J, or a message saying the type needs one.
    pub fn j(&self) -> Result<MarkerId, String> {
        self.j
            .ok_or_else(|| format!("type \"{}\" needs a second marker `j`", self.type_name))
    }

    /// Refuse parameters other than `known` (catches a mistyped name).
    pub fn only_params(&self, known: &[&str]) -> Result<(), String> {
        match self.params.keys().find(|k| !known.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(format!(
                "unknown parameter \"{k}\" (type \"{}\" takes {})",
                self.type_name,
                known
                    .iter()
                    .map(|k| format!("\"{k}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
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
