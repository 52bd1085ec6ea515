//! Shared test helpers: a small user constraint and a registry holding it.
#![allow(dead_code)]

use mbd_core::body::MarkerId;
use mbd_core::constraint::{Constraint, JacobianBlocks};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::Vec3;
use mbd_model::{Registry, UserConstraintArgs};
use std::path::PathBuf;

/// Marker I held at height `h` (m) above marker J, along global z: `Φ = (p_i − p_j)·e_z − h`
/// (the worked example of `mbd_core::constraint::Constraint`, relative to a second marker
/// because the core refuses constraints whose markers are all on one body).
pub struct Height {
    pub name: String,
    pub markers: [MarkerId; 2],
    pub h: f64,
}

impl Constraint for Height {
    fn name(&self) -> &str {
        &self.name
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        phi[0] = (i.origin() - j.origin()).z - self.h;
    }
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        jac.add(0, 0, &i.origin_gradient(&Vec3::z()));
        jac.sub(1, 0, &j.origin_gradient(&Vec3::z()));
    }
    fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        gamma[0] = -(i.origin_bias() - j.origin_bias()).z;
    }
}

/// A registry with `"height"` (markers `i` and `j`; param `height`, m).
pub fn registry() -> Registry {
    Registry::new().with("height", |args: &UserConstraintArgs| {
        args.only_params(&["height"])?;
        let h = args.param("height")?;
        Ok(Box::new(Height {
            name: args.name.to_string(),
            markers: [args.i()?, args.j()?],
            h,
        }))
    })
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The example model files, sorted.
pub fn example_models() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(workspace().join("examples/models"))
        .expect("examples/models exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    v
}

/// The values of the named channels of `sim` at its current time (panics naming a channel
/// that does not exist).
pub fn channel_values_named(sim: &mut mbd_core::Simulation, names: &[&str]) -> Vec<f64> {
    let all = sim.channel_names();
    let mut row = Vec::new();
    sim.channel_values(&mut row);
    assert_eq!(row.len(), all.len());
    names
        .iter()
        .map(|n| {
            let k = all
                .iter()
                .position(|a| a == n)
                .unwrap_or_else(|| panic!("no channel {n} in {all:?}"));
            row[k]
        })
        .collect()
}
