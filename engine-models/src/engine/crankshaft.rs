//! The crankshaft part of [`EngineSpec::build`]: one rigid body in one revolute main bearing,
//! or the elastic shaft of the module docs (journals, webs on web beams, crank pins on pin
//! beams, the flywheel on the flange beam); its main bearings are the bearing set's
//! ([`super::bearings`]).

use super::{EngineSpec, ShaftGeometry, part_inertia, shaft_axes};
use crate::crank_train::{CrankTrain, CrankTrainParts};
use mbd_beams::{Beam, BeamSection};
use mbd_core::body::{Body, BodyRef};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, ModelBuilder};
use std::f64::consts::PI;

/// The shaft bodies the crankshaft part added.
pub(super) struct ShaftBodies {
    /// Journal bodies (one, the whole shaft, when rigid).
    pub journals: Vec<BodyId>,
    /// Crank-pin bodies (empty when rigid).
    pub pins: Vec<BodyId>,
    /// The flywheel body (the shaft itself when rigid).
    pub flywheel: BodyId,
    /// The body that carries each cylinder's crank pin.
    pub pin_body: Vec<BodyId>,
}

impl EngineSpec {
    /// The rigid crankshaft (journals, webs, pins and flywheel lumped,
    /// [`CrankTrain::shaft_mass_properties`]) in one revolute main bearing on the block.
    pub(super) fn add_rigid_crankshaft(
        &self,
        mb: &mut ModelBuilder,
        ct: &CrankTrain,
        parts: &mut CrankTrainParts,
    ) -> ShaftBodies {
        let n = self.n_cylinders();
        let (m, xc, inertia) = ct.shaft_mass_properties();
        let body = ct.shaft_body(mb, "crankshaft".into(), m, xc, inertia);
        let (block, sm) = ct.main_bearing(mb, "main_bearing", body, 0.0);
        parts.crank_axis_block = block;
        parts.crank_axis = sm;
        ShaftBodies {
            journals: vec![body],
            pins: vec![],
            flywheel: body,
            pin_body: vec![body; n],
        }
    }

    /// The elastic crankshaft of the module docs, without its bearings.
    pub(super) fn add_elastic_crankshaft(
        &self,
        mb: &mut ModelBuilder,
        ct: &CrankTrain,
        parts: &mut CrankTrainParts,
    ) -> Result<ShaftBodies, String> {
        let n = self.n_cylinders();
        let base = shaft_axes();
        let spin = Vec3::new(ct.initial_speed, 0.0, 0.0);
        let fly_x = self.flywheel_x();
        let s = &self.shaft;
        let r = 0.5 * self.stroke;
        let d_web = 0.5 * (s.pin_length + s.web_thickness);
        let webs = s.web_width.map(|b| web_section(s, b));
        let mut js = Vec::new();
        for k in 0..=n {
            // Journal k with the rear web of pin k−1 and the front web of pin k
            // (unless the webs are bodies of their own).
            let xj = self.journal_x(k);
            let mut members = vec![(xj, part_inertia(&self.journal, 0.0), self.journal.mass)];
            if k > 0 && webs.is_none() {
                let th = ct.throw[k - 1] - 0.5 * PI;
                members.push((
                    self.pin_x(k - 1) + d_web,
                    part_inertia(&self.web, th),
                    self.web.mass,
                ));
            }
            if k < n && webs.is_none() {
                let th = ct.throw[k] - 0.5 * PI;
                members.push((
                    self.pin_x(k) - d_web,
                    part_inertia(&self.web, th),
                    self.web.mass,
                ));
            }
            let (m, xc, inertia) = combine(&members);
            js.push(ct.shaft_body(mb, format!("journal{}", k + 1), m, xc, inertia));
        }
        let mut ps = Vec::new();
        let section = BeamSection::circular(s.youngs_modulus, s.shear_modulus, s.pin_diameter)
            .with_shear_area_ratios(10.0 / 9.0, 10.0 / 9.0)
            .with_c_ratio(s.c_ratio);
        for k in 0..n {
            let a = ct.throw[k];
            let pin = Vec3::new(self.pin_x(k), -r * a.sin(), r * a.cos());
            let body = mb.add_body(
                Body::new(
                    format!("pin{}", k + 1),
                    self.crankpin.mass,
                    part_inertia(&self.crankpin, 0.0),
                )
                .at(pin)
                .oriented(base)
                .with_angular_velocity(spin),
            );
            // Beams along +x: front web → pin, pin → rear web.
            let beam_frame = |o: Vec3| Frame {
                origin: o,
                rotation: Rot3::identity(),
            };
            let front = pin - Vec3::new(d_web, 0.0, 0.0);
            let rear = pin + Vec3::new(d_web, 0.0, 0.0);
            // The pin beams' roots: on the journals (rigid webs) or on the webs.
            let (root_f, root_r) = match webs {
                None => (js[k], js[k + 1]),
                Some(ws) => (
                    self.add_web(mb, ct, js[k], k, front.x, "front", ws)?,
                    self.add_web(mb, ct, js[k + 1], k, rear.x, "rear", ws)?,
                ),
            };
            let jf = mb.add_marker_global(
                format!("{}.web_front{}", mb.body(root_f).name.clone(), k + 1),
                BodyRef::Body(root_f),
                beam_frame(front),
            );
            let pf = mb.add_marker_global(
                format!("pin{}.front", k + 1),
                BodyRef::Body(body),
                beam_frame(pin),
            );
            let pr = mb.add_marker_global(
                format!("pin{}.rear", k + 1),
                BodyRef::Body(body),
                beam_frame(pin),
            );
            let jr = mb.add_marker_global(
                format!("{}.web_rear{}", mb.body(root_r).name.clone(), k + 1),
                BodyRef::Body(root_r),
                beam_frame(rear),
            );
            mb.add_force(
                Beam::new(format!("crankpin{}.front", k + 1), pf, jf, d_web, section)
                    .map_err(|e| e.to_string())?,
            );
            mb.add_force(
                Beam::new(format!("crankpin{}.rear", k + 1), jr, pr, d_web, section)
                    .map_err(|e| e.to_string())?,
            );
            parts.elastic.push((root_f, body));
            parts.elastic.push((body, root_r));
            if webs.is_some() {
                parts.elastic.push((js[k], root_f));
                parts.elastic.push((root_r, js[k + 1]));
            }
            ps.push(body);
        }
        // The flywheel on the flange.
        let fw = mb.add_body(
            Body::new(
                "flywheel",
                self.flywheel.mass,
                part_inertia(&self.flywheel, 0.0),
            )
            .at(Vec3::new(fly_x, 0.0, 0.0))
            .oriented(base)
            .with_angular_velocity(spin),
        );
        let root = self.journal_x(n) + 0.5 * s.journal_width;
        let flange = BeamSection::circular(s.youngs_modulus, s.shear_modulus, s.flange_diameter)
            .with_shear_area_ratios(10.0 / 9.0, 10.0 / 9.0)
            .with_c_ratio(s.c_ratio);
        let fr = |o: f64| Frame {
            origin: Vec3::new(o, 0.0, 0.0),
            rotation: Rot3::identity(),
        };
        let jm = mb.add_marker_global(
            format!("journal{}.flange", n + 1),
            BodyRef::Body(js[n]),
            fr(root),
        );
        let fm = mb.add_marker_global("flywheel.flange", BodyRef::Body(fw), fr(fly_x));
        mb.add_force(Beam::new("flange", fm, jm, fly_x - root, flange).map_err(|e| e.to_string())?);
        parts.elastic.push((js[n], fw));
        Ok(ShaftBodies {
            journals: js,
            pin_body: ps.clone(),
            pins: ps,
            flywheel: fw,
        })
    }

    /// The `side` ("front" or "rear") web of crank pin `k` (0-based) as a body at `x` on the
    /// axis (its centre of mass, counterweighted), joined to `journal` by the web beam from
    /// the axis out to the pin's radius along the throw (J's x along the throw, z along the
    /// crank axis, length the crank radius; module docs).
    #[allow(clippy::too_many_arguments)]
    fn add_web(
        &self,
        mb: &mut ModelBuilder,
        ct: &CrankTrain,
        journal: BodyId,
        k: usize,
        x: f64,
        side: &str,
        section: BeamSection,
    ) -> Result<BodyId, String> {
        let a = ct.throw[k];
        let r = 0.5 * self.stroke;
        let name = format!("web{}_{side}", k + 1);
        let th = a - 0.5 * PI;
        let body = ct.shaft_body(
            mb,
            name.clone(),
            self.web.mass,
            x,
            part_inertia(&self.web, th),
        );
        let out = Vec3::new(0.0, -a.sin(), a.cos());
        let axes = Rot3::from_matrix_unchecked(Mat3::from_columns(&[
            out,
            Vec3::x().cross(&out),
            Vec3::x(),
        ]));
        let root = Vec3::new(x, 0.0, 0.0);
        let jm = mb.add_marker_global(
            format!("{}.{name}", mb.body(journal).name.clone()),
            BodyRef::Body(journal),
            Frame {
                origin: root,
                rotation: axes,
            },
        );
        let wm = mb.add_marker_global(
            format!("{name}.root"),
            BodyRef::Body(body),
            Frame {
                origin: root + out * r,
                rotation: axes,
            },
        );
        mb.add_force(Beam::new(name, wm, jm, r, section).map_err(|e| e.to_string())?);
        Ok(body)
    }
}

/// The web beam's section (module docs): width `b` across the throw (J's y), the web's
/// thickness `t` along the crank axis (J's z): `A = b t`, `Iyy = b t³/12` (the web bending
/// that spreads the webs, the pin moving along the axis), `Izz = t b³/12`, the torsion
/// constant `β b t³` with Roark's `β = 1/3 − 0.21 (t/b)(1 − (t/b)⁴/12)`, shear-area ratios
/// 6/5 (a rectangle), the shaft's `c_ratio`.
fn web_section(s: &ShaftGeometry, b: f64) -> BeamSection {
    let t = s.web_thickness;
    let q = t / b;
    let beta = 1.0 / 3.0 - 0.21 * q * (1.0 - q.powi(4) / 12.0);
    BeamSection {
        e: s.youngs_modulus,
        g: s.shear_modulus,
        area: b * t,
        ixx: beta * b * t.powi(3),
        iyy: b * t.powi(3) / 12.0,
        izz: t * b.powi(3) / 12.0,
        c_ratio: s.c_ratio,
        shear_area_y: 1.2,
        shear_area_z: 1.2,
    }
}

/// Mass, axial centre and inertia (shaft body frame, about the centre) of parts centred on
/// the axis at `x` with inertia `I`.
fn combine(members: &[(f64, Mat3, f64)]) -> (f64, f64, Mat3) {
    let m: f64 = members.iter().map(|p| p.2).sum();
    let xc = members.iter().map(|p| p.2 * p.0).sum::<f64>() / m;
    let mut i = Mat3::zeros();
    for (x, ii, mm) in members {
        // Offset along the body z axis (the crank axis).
        let d = (x - xc).powi(2) * mm;
        i += ii + Mat3::from_diagonal(&Vec3::new(d, d, 0.0));
    }
    (m, xc, i)
}
