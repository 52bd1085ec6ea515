//! The engine block as a part of the engine builders: either ground (the four-cylinder engine
//! of seed 002, the crank train of a one-way coupled model) or a rigid body that sits on N
//! elastic mounts (the six-cylinder engine of seed 000).
//!
//! Every block-side marker of a crank train (main bearings, cylinder bores, crank-angle
//! references, thrust faces) is made by [`Block::marker`], so the same crank-train parts
//! serve a fixed and a mounted block.
//!
//! **Mounts.** A mount is a three-axis linear bushing ([`mbd_beams::Bushing`]) between a
//! block marker at the mount's position and a ground marker at the same point, both with the
//! block's axes at the build configuration: stiffness `k` (N/m) and damping `c` (N s/m) per
//! axis, no rotational stiffness (a rubber mount's rotational stiffness is negligible against
//! the lever arms of the mount layout). The bushing channels `NAME.fx .. NAME.fz` are the
//! force on the block; the force the mount transmits to the supporting structure (what the
//! seed's load cells measure) is its negative ([`mount_force_on_structure`]).

use mbd_beams::{Bushing, BushingProperties};
use mbd_core::body::BodyRef;
use mbd_core::math::{Frame, Vec3};
use mbd_core::{BodyId, MarkerId, ModelBuilder};
use serde::{Deserialize, Serialize};

/// Where the block-side markers of a crank train go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// The block is ground (fixed).
    Ground,
    /// The block is this body.
    Body(BodyId),
}

impl Block {
    /// The block as a marker owner.
    pub fn body_ref(self) -> BodyRef {
        match self {
            Block::Ground => BodyRef::Ground,
            Block::Body(b) => BodyRef::Body(b),
        }
    }

    /// A block marker at the global frame `global` (the build configuration). On ground the
    /// frame is stored as given ([`ModelBuilder::add_marker`]); on a body it is converted
    /// into the body's frame ([`ModelBuilder::add_marker_global`]).
    pub fn marker(self, mb: &mut ModelBuilder, name: impl Into<String>, global: Frame) -> MarkerId {
        match self {
            Block::Ground => mb.add_marker(name, BodyRef::Ground, global),
            Block::Body(b) => mb.add_marker_global(name, BodyRef::Body(b), global),
        }
    }
}

impl From<Block> for BodyRef {
    fn from(b: Block) -> BodyRef {
        b.body_ref()
    }
}

/// One elastic mount: a three-axis bushing at `position` (global at the build
/// configuration, the block's axes), stiffness and damping per axis.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MountSpec {
    /// Element name (e.g. `mount_rl`).
    pub name: String,
    /// Position, m, in the engine's reference axes (origin at the reference point).
    pub position: [f64; 3],
    /// Stiffness along x, y, z, N/m.
    pub stiffness: [f64; 3],
    /// Damping along x, y, z, N s/m.
    pub damping: [f64; 3],
    /// Force on the block at zero deflection, N (a static preload; 0 if omitted).
    #[serde(default)]
    pub preload: [f64; 3],
}

impl MountSpec {
    /// `Err(message)` unless the stiffnesses are positive and finite and the damping and the
    /// position finite (damping not negative).
    pub fn check(&self) -> Result<(), String> {
        for (k, axis) in self.stiffness.iter().zip(["x", "y", "z"]) {
            if !(k.is_finite() && *k > 0.0) {
                return Err(format!(
                    "mount {}: stiffness along {axis} must be positive and finite, got {k}",
                    self.name
                ));
            }
        }
        for (c, axis) in self.damping.iter().zip(["x", "y", "z"]) {
            if !(c.is_finite() && *c >= 0.0) {
                return Err(format!(
                    "mount {}: damping along {axis} must be finite and not negative, got {c}",
                    self.name
                ));
            }
        }
        if self
            .position
            .iter()
            .chain(&self.preload)
            .any(|p| !p.is_finite())
        {
            return Err(format!(
                "mount {}: the position and preload must be finite",
                self.name
            ));
        }
        Ok(())
    }

    /// Properties of the bushing (no rotational stiffness).
    pub fn properties(&self) -> BushingProperties {
        BushingProperties::new(Vec3::from(self.stiffness), Vec3::zeros())
            .with_damping(Vec3::from(self.damping), Vec3::zeros())
            .with_preload(Vec3::from(self.preload), Vec3::zeros())
    }
}

/// Add the mounts of `block` (a body) to `mb`: per mount a block marker `BLOCK.NAME` and a
/// ground marker `ground.NAME` at the mount's position (global axes), and the bushing `NAME`
/// with I on the block and J on ground. Returns the bushings' element names, in order.
pub fn add_mounts(
    mb: &mut ModelBuilder,
    block: BodyId,
    mounts: &[MountSpec],
) -> Result<Vec<String>, String> {
    let block_name = mb.body(block).name.clone();
    let mut names = Vec::with_capacity(mounts.len());
    for m in mounts {
        m.check()?;
        let frame = Frame::at(Vec3::from(m.position));
        let i = mb.add_marker_global(
            format!("{block_name}.{}", m.name),
            BodyRef::Body(block),
            frame,
        );
        let j = mb.add_marker(format!("ground.{}", m.name), BodyRef::Ground, frame);
        mb.add_force(
            Bushing::new(m.name.clone(), i, j, m.properties()).map_err(|e| e.to_string())?,
        );
        names.push(m.name.clone());
    }
    Ok(names)
}

/// The force a mount transmits to the supporting structure, N (global axes at small block
/// rotations): the negative of the bushing's force on the block (channels `NAME.fx .. fz`).
pub fn mount_force_on_structure(force_on_block: Vec3) -> Vec3 {
    -force_on_block
}
