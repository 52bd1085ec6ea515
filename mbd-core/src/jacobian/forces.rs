//! The force-element contributions to the iteration matrix: `−∂(F, Q_e)/∂(q, u)` of every
//! element, by forward differences local to the element.

use super::{Sink, fd_magnitude};
use crate::dae::Dae;
use crate::force::ForceSink;
use crate::kinematics::{BodyKin, Kinematics};
use crate::math::Vec3;

impl Dae<'_> {
    pub(super) fn assemble_forces(&mut self, t: f64, sink: &mut dyn Sink) {
        let l = self.layout;
        let model = self.model;
        let mut s = self.jac_scratch.take().unwrap_or_else(|| self.scratch());
        for (fi, element) in model.forces().iter().enumerate() {
            let unique = &s.force_bodies[fi];
            if unique.is_empty() {
                continue;
            }
            // Forward differences from the element's load at the state itself.
            let kin = Kinematics::new(t, model, &self.ws.bodies, &self.ws.ground);
            generalized_load(
                element.as_ref(),
                &kin,
                unique,
                None,
                &self.ws.bodies,
                &mut s.force,
                &mut s.torque,
                &mut s.base,
            );
            for &b_in in unique {
                let k0 = self.ws.bodies[b_in];
                let (q0, u0) = (k0.coordinates(), k0.velocities());
                for col in 0..12 {
                    let x = if col < 6 { q0[col] } else { u0[col - 6] };
                    let h = 3e-8 * (1.0 + fd_magnitude(col, x));
                    let kp = k0.perturbed(col, h);
                    let kin = Kinematics::new(t, model, &self.ws.bodies, &self.ws.ground)
                        .replacing(b_in, &kp);
                    generalized_load(
                        element.as_ref(),
                        &kin,
                        unique,
                        Some((b_in, &kp)),
                        &self.ws.bodies,
                        &mut s.force,
                        &mut s.torque,
                        &mut s.dq,
                    );
                    let ycol = if col < 6 {
                        l.q(b_in).start + col
                    } else {
                        l.u(b_in).start + col - 6
                    };
                    for (slot, &b_out) in unique.iter().enumerate() {
                        let df = (s.dq[2 * slot] - s.base[2 * slot]) / h;
                        let dqe = (s.dq[2 * slot + 1] - s.base[2 * slot + 1]) / h;
                        for i in 0..3 {
                            sink.add(l.u(b_out).start + i, ycol, -df[i]);
                            sink.add(l.gamma(b_out).start + i, ycol, -dqe[i]);
                        }
                    }
                }
            }
        }
        self.jac_scratch = Some(s);
    }
}

/// The load of one force element as generalized forces `(F, Q_e)` per distinct body, into
/// `out[2 slot]` and `out[2 slot + 1]`; `replaced` is the body whose kinematics in `kin`
/// differ from `bodies`.
#[allow(clippy::too_many_arguments)]
fn generalized_load(
    element: &dyn crate::force::ForceElement,
    kin: &Kinematics,
    unique: &[usize],
    replaced: Option<(usize, &BodyKin)>,
    bodies: &[BodyKin],
    force: &mut [Vec3],
    torque: &mut [Vec3],
    out: &mut [Vec3],
) {
    for &b in unique {
        force[b] = Vec3::zeros();
        torque[b] = Vec3::zeros();
    }
    element.load(kin, &mut ForceSink::new(force, torque));
    for (slot, &b) in unique.iter().enumerate() {
        let kb = match replaced {
            Some((r, k)) if r == b => k,
            _ => &bodies[b],
        };
        out[2 * slot] = force[b];
        out[2 * slot + 1] = kb.b.transpose() * (kb.a.transpose() * torque[b]);
    }
}
