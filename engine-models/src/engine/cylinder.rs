//! The cylinder units of [`EngineSpec::build`]: per cylinder the conrod, the piston, their
//! joints and the gas force ([`CrankTrain::add_cylinder`]), the crank-angle reference of its
//! own pin, the combustion's pressure (scaled per cylinder, motored before ignition, under
//! the governor if any) and the ring friction (seed eq 21).

use super::{Combustion, EngineSpec, scaled, shaft_axes};
use crate::block::Block;
use crate::crank_train::{CrankTrain, CrankTrainParts};
use crate::gas::PressureTrace;
use mbd_core::body::BodyRef;
use mbd_core::math::{Frame, Vec3};
use mbd_core::{BodyId, ModelBuilder};
use std::f64::consts::PI;
use std::sync::Arc;

impl EngineSpec {
    /// Cylinder `k` on the shaft body `pin_body[k]` for every `k`, the block side on `on`.
    pub(super) fn add_cylinders(
        &self,
        mb: &mut ModelBuilder,
        on: Block,
        ct: &CrankTrain,
        combustion: &Combustion,
        pin_body: &[BodyId],
        parts: &mut CrankTrainParts,
    ) -> Result<(), String> {
        let frame_at = |x: f64| Frame {
            origin: Vec3::new(x, 0.0, 0.0),
            rotation: shaft_axes(),
        };
        // Each pressure's crank angle from its own pin.
        let governor = self
            .governor
            .map(|g| {
                crate::gas::Governor::new(g.full_fuel_rpm * PI / 30.0, g.no_fuel_rpm * PI / 30.0)
            })
            .transpose()?;
        for (k, &body) in pin_body.iter().enumerate() {
            let axis = on.marker(mb, format!("block.angle{}", k + 1), frame_at(self.pin_x(k)));
            let pointer = mb.add_marker_global(
                format!("{}.angle{}", mb.body(body).name.clone(), k + 1),
                BodyRef::Body(body),
                frame_at(self.pin_x(k)),
            );
            let fired: Arc<dyn PressureTrace> = scaled(&combustion.fired, combustion.scale[k]);
            let decorate = |g: crate::gas::GasForce| {
                let g = g.with_ignition(self.ignition_time, combustion.motored.clone());
                match governor {
                    Some(gov) => g.with_governor(gov),
                    None => g,
                }
            };
            ct.add_cylinder(mb, k, body, axis, pointer, &fired, &decorate, parts);
            let (skirt, cylinder) = parts.cylinders[k];
            let friction = crate::friction::RingFriction::new(
                format!("ring_friction{}", k + 1),
                axis,
                pointer,
                skirt,
                cylinder,
                self.bore,
                Arc::new(crate::friction::piston_assembly_fmep()),
            )
            .map_err(|e| e.to_string())?;
            mb.add_force(friction);
        }
        Ok(())
    }
}
