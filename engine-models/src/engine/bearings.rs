//! The bearing set of [`EngineSpec::build`]: the main bearing of every journal of the
//! elastic shaft (hydrodynamic film on a housing, or the linear support; module docs), the
//! thrust faces, and the Petroff friction of every main bearing where no film gives it.

use super::{EngineSpec, shaft_axes};
use crate::bearing::{BearingSupport, HydrodynamicSupport, MainBearing, SupportSpec};
use crate::block::Block;
use crate::crank_train::CrankTrainParts;
use crate::drive::{Film, JournalBearing, PetroffBearing};
use mbd_beams::{Bushing, BushingProperties, Impact, ImpactProperties};
use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, MarkerId, ModelBuilder};
use mbd_joints::{Axis, Joint, Primitive};
use std::f64::consts::PI;

/// A frame on the crank axis at `x` with the shaft axes.
fn frame_at(x: f64) -> Frame {
    Frame {
        origin: Vec3::new(x, 0.0, 0.0),
        rotation: shaft_axes(),
    }
}

impl EngineSpec {
    /// The main bearing of every journal `js` of the elastic shaft on `block`
    /// (`bearings.support`); the first one's markers become the crank-angle reference
    /// (`parts.crank_axis_block`, `parts.crank_axis`).
    pub(super) fn add_main_bearings(
        &self,
        mb: &mut ModelBuilder,
        on: Block,
        js: &[BodyId],
        parts: &mut CrankTrainParts,
    ) -> Result<(), String> {
        let b = &self.bearings;
        for (k, &body) in js.iter().enumerate() {
            let x = self.journal_x(k);
            let block = on.marker(mb, format!("block.main_bearing{}", k + 1), frame_at(x));
            let jm = mb.add_marker_global(
                format!("journal{}.centre", k + 1),
                BodyRef::Body(body),
                frame_at(x),
            );
            match b.support {
                SupportSpec::Linear {
                    radial_stiffness,
                    radial_damping,
                } => {
                    let mut support = BearingSupport {
                        radial_stiffness,
                        radial_damping,
                        axial_stiffness: 0.0,
                        axial_damping: 0.0,
                    };
                    if k + 1 == b.thrust_journal {
                        support.axial_stiffness = b.thrust_stiffness;
                        support.axial_damping = b.thrust_damping;
                    }
                    mb.add_force(MainBearing::new(
                        format!("main_bearing{}", k + 1),
                        jm,
                        block,
                        support,
                    )?);
                }
                SupportSpec::Hydrodynamic(h) => {
                    self.add_hydrodynamic_bearing(mb, on, k, jm, block, &h)?;
                }
            }
            if k == 0 {
                parts.crank_axis_block = block;
                parts.crank_axis = jm;
            }
        }
        Ok(())
    }

    /// Petroff friction (seed eq 19, half film) in every main bearing of `journals` (one
    /// body: the rigid shaft in all of them), on `block`.
    pub(super) fn add_petroff_friction(
        &self,
        mb: &mut ModelBuilder,
        on: Block,
        journals: &[BodyId],
    ) -> Result<(), String> {
        let jb = JournalBearing {
            viscosity: self.bearings.viscosity,
            radius: 0.5 * self.shaft.journal_diameter,
            width: self.shaft.journal_width,
            clearance: self.bearings.clearance,
            film: Film::Half,
        };
        for k in 0..=self.n_cylinders() {
            let body = if journals.len() == 1 {
                journals[0]
            } else {
                journals[k]
            };
            let x = self.journal_x(k);
            let block = on.marker(mb, format!("block.journal{}", k + 1), frame_at(x));
            let sm = mb.add_marker_global(
                format!("{}.petroff{}", mb.body(body).name.clone(), k + 1),
                BodyRef::Body(body),
                frame_at(x),
            );
            mb.add_force(PetroffBearing::new(
                format!("petroff{}", k + 1),
                sm,
                block,
                &jb,
            )?);
        }
        Ok(())
    }

    /// The hydrodynamic main bearing of journal `k` (0-based; module docs): a shell node
    /// guided in the bearing's plane without rotation, on the housing bushing to `block`, the
    /// film between the journal marker `journal` and the node, and at the thrust journal the
    /// two thrust faces (one-sided contacts along the axis, `end_float` apart) on `on`.
    fn add_hydrodynamic_bearing(
        &self,
        mb: &mut ModelBuilder,
        on: Block,
        k: usize,
        journal: MarkerId,
        block: MarkerId,
        h: &HydrodynamicSupport,
    ) -> Result<(), String> {
        let b = &self.bearings;
        let frame = Frame {
            origin: Vec3::new(self.journal_x(k), 0.0, 0.0),
            rotation: shaft_axes(),
        };
        let name = format!("main_bearing{}", k + 1);
        // The node: a ring of the journal's bore radius (inertia only for its rotations, which
        // the guide holds).
        let r = 0.5 * self.shaft.journal_diameter;
        let node = mb.add_body(
            Body::new(
                format!("{name}.shell"),
                h.node_mass,
                Mat3::from_diagonal(&Vec3::new(0.5, 0.5, 1.0)) * (h.node_mass * r * r),
            )
            .at(frame.origin)
            .oriented(shaft_axes()),
        );
        let nm = mb.add_marker_global(format!("{name}.shell.centre"), BodyRef::Body(node), frame);
        mb.add_constraint(Joint::from_primitives(
            format!("{name}.guide"),
            mbd_joints::JointKind::Planar,
            block,
            nm,
            vec![
                Primitive::InPlane,
                Primitive::Perpendicular(Axis::Z, Axis::X),
                Primitive::Perpendicular(Axis::Z, Axis::Y),
                Primitive::Perpendicular(Axis::X, Axis::Y),
            ],
        ));
        let housing = BushingProperties::new(
            Vec3::new(h.housing_stiffness, h.housing_stiffness, 0.0),
            Vec3::zeros(),
        )
        .with_damping(
            Vec3::new(h.housing_damping, h.housing_damping, 0.0),
            Vec3::zeros(),
        );
        mb.add_force(
            Bushing::new(format!("{name}.housing"), nm, block, housing)
                .map_err(|e| e.to_string())?,
        );
        mb.add_force(
            mbd_beams::JournalBearing::new(name.clone(), journal, nm, b.film(&self.shaft))
                .map_err(|e| e.to_string())?,
        );
        if k + 1 == b.thrust_journal {
            // Thrust faces on the block: contact when the journal has moved half the end
            // float forward (front face, z along +axis) or back (rear face, z along −axis).
            let half = 0.5 * b.end_float.unwrap_or(0.0);
            let contact = ImpactProperties {
                stiffness: b.thrust_stiffness,
                exponent: 1.0,
                damping: b.thrust_damping,
                penetration: 1e-5,
                trigger: -half,
            };
            let flip = Rot3::from_axis_angle(&Vec3::x_axis(), PI);
            for (face, rotation) in [("front", shaft_axes()), ("rear", shaft_axes() * flip)] {
                let m = on.marker(
                    mb,
                    format!("block.thrust_{face}"),
                    Frame {
                        origin: frame.origin,
                        rotation,
                    },
                );
                mb.add_force(
                    Impact::new(format!("thrust_{face}"), journal, m, contact)
                        .map_err(|e| e.to_string())?,
                );
            }
        }
        Ok(())
    }
}
