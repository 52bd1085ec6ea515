//! Joint coordinates measured between two markers, for couplers, motions and force elements
//! that need them (a crank angle for a cylinder-pressure trace), and for a user's constraint
//! on joint coordinates (a rack, a cam, a variable gear; see `docs/extending.md`).
//!
//! | measure | value `s` | unit |
//! |---|---|---|
//! | [`RotationAngle`] | angle from `x_i` to `x_j` about `z_i` (a revolute's angle) | rad |
//! | [`Translation`] | `z_i·(p_j − p_i)`, the slide of J along `z_i` (a translational's travel) | m |
//!
//! Each gives the value, its rate `s'`, its gradient with respect to the coordinates
//! `(x, y, z, ψ, θ, φ)` of the bodies of I (slot 0) and J (slot 1) and its second
//! derivatives as a [`PairHessian`], to be placed on the constraint's marker slots with
//! [`curvature::add_pair`]. [`Translation::bias`] gives the `q''`-free part of `s''` for an
//! analytic `γ`; the rotation angle has none here (leave `γ` numeric, as the couplers do).

use crate::Primitive;
use crate::curvature::{self, MarkerVector, MarkerVectors, PairHessian};
use mbd_core::MarkerId;
use mbd_core::kinematics::Kinematics;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicU64, Ordering};

/// The rotation angle from `x_i` to `x_j` about `z_i` (rad), continuous over many turns.
///
/// `atan2` gives the angle modulo 2π; the measure keeps the last value it returned and
/// unwraps the next one to within π of it. That is exact as long as two successive
/// evaluations differ by less than half a turn, which holds for any integration step that
/// resolves the motion (at 6000 rpm, steps under 5 ms). The remembered angle is updated
/// through an atomic so that the measure stays `Sync`.
#[derive(Debug)]
pub struct RotationAngle {
    /// Marker I (its z axis is the axis of rotation, its x axis the zero).
    pub i: MarkerId,
    /// Marker J (its x axis is the pointer).
    pub j: MarkerId,
    last: AtomicU64,
}

impl Clone for RotationAngle {
    /// A measure on the same markers that continues from the last value returned.
    fn clone(&self) -> Self {
        RotationAngle {
            i: self.i,
            j: self.j,
            last: AtomicU64::new(self.last.load(Ordering::Relaxed)),
        }
    }
}

impl RotationAngle {
    /// The angle of marker `j` about the z axis of marker `i`.
    pub fn new(i: MarkerId, j: MarkerId) -> Self {
        RotationAngle {
            i,
            j,
            last: AtomicU64::new(f64::NAN.to_bits()),
        }
    }

    /// The same measure starting from the branch of `start` (rad): the first value is
    /// unwrapped to within π of it.
    pub fn starting_near(i: MarkerId, j: MarkerId, start: f64) -> Self {
        RotationAngle {
            i,
            j,
            last: AtomicU64::new(start.to_bits()),
        }
    }

    /// The angle at `kin`, rad, unwrapped against the last value returned.
    pub fn value(&self, kin: &Kinematics) -> f64 {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        let xj = mj.axis(0);
        let raw = mi.axis(1).dot(&xj).atan2(mi.axis(0).dot(&xj));
        let last = f64::from_bits(self.last.load(Ordering::Relaxed));
        let angle = if last.is_nan() {
            raw
        } else {
            raw + 2.0 * PI * ((last - raw) / (2.0 * PI)).round()
        };
        self.last.store(angle.to_bits(), Ordering::Relaxed);
        angle
    }

    /// The angular rate about `z_i`, rad/s: `(ω_j − ω_i)·z_i`. This is `θ'` when `z_j` stays
    /// parallel to `z_i` (a revolute or cylindrical joint holds it); in general `θ'` is the
    /// [`RotationAngle::gradient`] times the velocities.
    pub fn rate(&self, kin: &Kinematics) -> f64 {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        (mj.body.omega() - mi.body.omega()).dot(&mi.axis(2))
    }

    /// Gradient with respect to the coordinates of the bodies of I (first) and J (second):
    /// with `c = x_i·x_j`, `s = y_i·x_j`, `θ = atan2(s, c)`, `dθ = (c ds − s dc) / (c² + s²)`.
    pub fn gradient(&self, kin: &Kinematics) -> ([f64; 6], [f64; 6]) {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        let (xi, yi, xj) = (mi.axis(0), mi.axis(1), mj.axis(0));
        let (c, s) = (xi.dot(&xj), yi.dot(&xj));
        let n = c * c + s * s;
        let (a, b) = (c / n, -s / n);
        let (gsi, gci) = (mi.axis_gradient(1, &xj), mi.axis_gradient(0, &xj));
        let gi = std::array::from_fn(|k| a * gsi[k] + b * gci[k]);
        let gj = mj.axis_gradient(0, &(yi * a + xi * b));
        (gi, gj)
    }

    /// The part of `θ''` that does not multiply `q''`, rad/s² (a term `r θ` of a constraint
    /// contributes `−r · bias` to `γ`). With `c = x_i·x_j`, `s = y_i·x_j`, `n = c² + s²`:
    /// `θ' = (c s' − s c')/n` and
    /// `θ''_bias = (c s_b − s c_b)/n − 2 (c s' − s c')(c c' + s s')/n²`, where
    /// `s_b = y_i,b·x_j + 2 y_i'·x_j' + y_i·x_j,b` (and `c_b` likewise with `x_i`) are the
    /// `q''`-free parts of `s''`, `c''`.
    pub fn bias(&self, kin: &Kinematics) -> f64 {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        let (xi, yi, xj) = (mi.axis(0), mi.axis(1), mj.axis(0));
        let (dxi, dyi, dxj) = (mi.axis_rate(0), mi.axis_rate(1), mj.axis_rate(0));
        let (bxi, byi, bxj) = (mi.axis_bias(0), mi.axis_bias(1), mj.axis_bias(0));
        let (c, s) = (xi.dot(&xj), yi.dot(&xj));
        let (dc, ds) = (dxi.dot(&xj) + xi.dot(&dxj), dyi.dot(&xj) + yi.dot(&dxj));
        let cb = bxi.dot(&xj) + 2.0 * dxi.dot(&dxj) + xi.dot(&bxj);
        let sb = byi.dot(&xj) + 2.0 * dyi.dot(&dxj) + yi.dot(&bxj);
        let n = c * c + s * s;
        (c * sb - s * cb) / n - 2.0 * (c * ds - s * dc) * (c * dc + s * ds) / (n * n)
    }

    /// Second derivatives with respect to the coordinates of the bodies of I (slot 0) and J
    /// (slot 1). With `n = c² + s²`, `g = ∇θ = (c∇s − s∇c)/n` and `a = (c∇c + s∇s)/n`
    /// (so that `∇c = c a − s g`, `∇s = s a + c g`):
    /// `∇²θ = (c ∇²s − s ∇²c)/n − g aᵀ − a gᵀ`.
    ///
    /// Units: rad per unit of the two coordinates (m or rad each).
    pub fn hessian(&self, kin: &Kinematics) -> PairHessian {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        let (xi, yi, xj) = (
            MarkerVector::axis(&mi, 0),
            MarkerVector::axis(&mi, 1),
            MarkerVector::axis(&mj, 0),
        );
        let (c, s) = (xi.value.dot(&xj.value), yi.value.dot(&xj.value));
        let n = c * c + s * s;
        let (mut h_c, mut h_s) = (curvature::ZERO, curvature::ZERO);
        curvature::add_dot(&mut h_c, (0, &xi), (1, &xj), 1.0);
        curvature::add_dot(&mut h_s, (0, &yi), (1, &xj), 1.0);
        // Gradients over the pair: slot 0 then slot 1, 6 coordinates each.
        let grad_c = [
            mi.axis_gradient(0, &xj.value),
            mj.axis_gradient(0, &xi.value),
        ];
        let grad_s = [
            mi.axis_gradient(1, &xj.value),
            mj.axis_gradient(0, &yi.value),
        ];
        let g = grad_s.map(|gs| gs.map(|v| c * v / n));
        let g: [[f64; 6]; 2] =
            std::array::from_fn(|k| std::array::from_fn(|i| g[k][i] - s * grad_c[k][i] / n));
        let a: [[f64; 6]; 2] = std::array::from_fn(|k| {
            std::array::from_fn(|i| (c * grad_c[k][i] + s * grad_s[k][i]) / n)
        });
        std::array::from_fn(|k| {
            std::array::from_fn(|l| {
                std::array::from_fn(|i| {
                    std::array::from_fn(|col| {
                        (c * h_s[k][l][i][col] - s * h_c[k][l][i][col]) / n
                            - g[k][i] * a[l][col]
                            - a[k][i] * g[l][col]
                    })
                })
            })
        })
    }
}

/// The translation of marker J along the z axis of marker I, `s = z_i·(p_j − p_i)` (m): the
/// travel of a translational (or cylindrical) joint between I and J, zero where the origins
/// lie in I's xy plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Translation {
    /// Marker I (its z axis is the direction of travel).
    pub i: MarkerId,
    /// Marker J (its origin is the point that travels).
    pub j: MarkerId,
}

impl Translation {
    /// The slide of the origin of `j` along the z axis of `i`.
    pub fn new(i: MarkerId, j: MarkerId) -> Self {
        Translation { i, j }
    }

    /// `s = z_i·(p_j − p_i)` at `kin`, m.
    pub fn value(&self, kin: &Kinematics) -> f64 {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        mi.axis(2).dot(&(mj.origin() - mi.origin()))
    }

    /// `s' = z_i'·d + z_i·d'`, m/s, with `d = p_j − p_i`.
    pub fn rate(&self, kin: &Kinematics) -> f64 {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        mi.axis_rate(2).dot(&(mj.origin() - mi.origin()))
            + mi.axis(2).dot(&(mj.velocity() - mi.velocity()))
    }

    /// Gradient with respect to the coordinates of the bodies of I (first) and J (second):
    /// `∇s = d·∇z_i + z_i·(∇p_j − ∇p_i)`, m per m or rad.
    pub fn gradient(&self, kin: &Kinematics) -> ([f64; 6], [f64; 6]) {
        Primitive::InPlane.gradient(&kin.marker(self.i), &kin.marker(self.j), 0)
    }

    /// The part of `s''` that does not multiply `q''`:
    /// `z_i,bias·d + 2 z_i'·d' + z_i·d_bias`, m/s² (so a term `r s` of a constraint
    /// contributes `−r · bias` to `γ`).
    pub fn bias(&self, kin: &Kinematics) -> f64 {
        let mut gamma = [0.0];
        Primitive::InPlane.acceleration_rhs(&kin.marker(self.i), &kin.marker(self.j), &mut gamma);
        -gamma[0]
    }

    /// Second derivatives with respect to the coordinates of the bodies of I (slot 0) and J
    /// (slot 1): those of the in-plane separation `z_i·d`, m per unit of the two coordinates.
    pub fn hessian(&self, kin: &Kinematics) -> PairHessian {
        let (mi, mj) = (kin.marker(self.i), kin.marker(self.j));
        let (ui, uj) = Primitive::InPlane.vectors_used();
        let (vi, vj) = (MarkerVectors::used(&mi, ui), MarkerVectors::used(&mj, uj));
        Primitive::InPlane.hessian(&vi, &vj, 0)
    }
}
