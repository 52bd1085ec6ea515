//! The loads a crank train puts on a fixed block: what the one-way coupled model records in
//! its first step and applies to the mounted block in its second (`super::run`).
//!
//! The block (ground) carries the reactions of the constraints that join the crank train to
//! it, the main bearing (`main_bearing`) and each cylinder's piston guide (`cylinder{c}`),
//! and the gas force of each cylinder on its head, `+F ẑ` along the bore at the piston (the
//! piston gets `−F ẑ` on the same line, so the pair adds no moment; channel `gas{c}.force`,
//! N). One force and one moment about the reference point (the origin), global axes. With
//! no gas the sum is `−Σ m a` of the moving parts by Newton's laws, and with gas too, the
//! gas forces being internal to the engine (`engine-models/tests/free_forces.rs` checks it
//! against the closed-form slider-crank kinematics).

use mbd_core::math::Vec3;
use mbd_core::{BodyId, BodyRef, Model, Simulation};

/// The loads on a fixed block of a model built by [`super::MountedEngineSpec::build`] on
/// ground (module docs).
#[derive(Debug, Clone)]
pub struct FixedBlockLoads {
    /// Per cylinder: the piston, its cylinder constraint, the origin of that constraint's
    /// marker I (on the block), and its gas force channel.
    cylinders: Vec<(BodyId, usize, Vec3, usize)>,
    /// The main bearing's constraint and its marker I's origin.
    main_bearing: (usize, Vec3),
    /// The constraints whose reactions are read: the main bearing, then the cylinders.
    constraints: Vec<usize>,
}

impl FixedBlockLoads {
    /// The loads of `model` with `pistons` by cylinder: an error names a constraint or a gas
    /// channel the model lacks, or a constraint whose marker I is not on the block.
    pub fn new(model: &Model, pistons: &[BodyId]) -> Result<Self, String> {
        let on_block = |name: &str| -> Result<(usize, Vec3), String> {
            let c = model
                .constraints()
                .iter()
                .position(|c| c.name() == name)
                .ok_or_else(|| format!("the crank train has no constraint {name}"))?;
            let i = model.constraints()[c].markers()[0];
            let marker = &model.markers()[i.0];
            match marker.body {
                BodyRef::Ground => Ok((c, marker.frame.origin)),
                BodyRef::Body(_) => Err(format!(
                    "{name}: its marker I ({}) is not on the fixed block",
                    marker.name
                )),
            }
        };
        let channels = model.force_channel_names();
        let mut cylinders = Vec::with_capacity(pistons.len());
        for (k, &piston) in pistons.iter().enumerate() {
            let c = k + 1;
            let (constraint, at) = on_block(&format!("cylinder{c}"))?;
            let gas_name = format!("gas{c}.force");
            let gas = channels
                .iter()
                .position(|n| *n == gas_name)
                .ok_or_else(|| format!("the crank train has no channel {gas_name}"))?;
            cylinders.push((piston, constraint, at, gas));
        }
        let main_bearing = on_block("main_bearing")?;
        let constraints = std::iter::once(main_bearing.0)
            .chain(cylinders.iter().map(|c| c.1))
            .collect();
        Ok(FixedBlockLoads {
            cylinders,
            main_bearing,
            constraints,
        })
    }

    /// `[fx fy fz mx my mz]` on the block at the current state of `sim`, N and N m, global
    /// axes, the moment about the origin; `channels` the force elements' channel values at
    /// that state ([`Simulation::force_channel_values`]).
    pub fn wrench(&self, sim: &mut Simulation, channels: &[f64]) -> [f64; 6] {
        let reactions = sim.reactions(&self.constraints);
        let mut wrench = [0.0; 6];
        let mut add = |force: Vec3, moment: Vec3| {
            for i in 0..3 {
                wrench[i] += force[i];
                wrench[3 + i] += moment[i];
            }
        };
        for (k, &(piston, _, at, gas)) in self.cylinders.iter().enumerate() {
            // The head's reaction +F ẑ at the piston, then the cylinder joint's reaction.
            let head = Vec3::z() * channels[gas];
            add(head, sim.body(piston).position.cross(&head));
            let w = &reactions[1 + k];
            add(w.force, w.torque + at.cross(&w.force));
        }
        let (w, at) = (&reactions[0], self.main_bearing.1);
        add(w.force, w.torque + at.cross(&w.force));
        wrench
    }
}
