//! Joint primitives: scalar equations between a marker I and a marker J.
//!
//! With `p_i`, `p_j` the marker origins, `d = p_j − p_i`, and `x_i, y_i, z_i` / `x_j, y_j, z_j`
//! their axes (global):
//!
//! | primitive | equations | `Φ` |
//! |---|---|---|
//! | [`Primitive::AtPoint`] | 3 | `p_j − p_i` |
//! | [`Primitive::InLine`] | 2 | `x_i·d`, `y_i·d` (J on the z axis of I) |
//! | [`Primitive::InPlane`] | 1 | `z_i·d` (J in the xy plane of I) |
//! | [`Primitive::Perpendicular`] | 1 | `a_i·b_j` |
//!
//! Gradients follow from `∂(A s')/∂e = −A [s']ₓ B` (see `mbd_core::kinematics`), and every
//! `γ` from the second derivative of `Φ`, e.g. for a product `a·b`:
//! `(a·b)'' = a''·b + 2 a'·b' + a·b''`, the `q''`-free part of `a''` being its bias.
//! The Hessians (for the iteration matrix) apply the product rule of the crate's `curvature`
//! module to the same products: `a_i·b_j` for a perpendicularity, `a_i·p_j − a_i·p_i` for a
//! separation, `±e_r·p` for a coincident point.

use crate::curvature::{self, MarkerVectors, PairHessian};
use mbd_core::kinematics::MarkerKin;
use mbd_core::math::Vec3;

/// A marker axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// The marker's x axis.
    X = 0,
    /// The marker's y axis.
    Y = 1,
    /// The marker's z axis.
    Z = 2,
}

/// One joint primitive between markers I (slot 0) and J (slot 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    /// The origins coincide (3 equations).
    AtPoint,
    /// The origin of J stays on the z axis of I (2 equations).
    InLine,
    /// The origin of J stays in the xy plane of I (1 equation).
    InPlane,
    /// Axis `a` of I stays perpendicular to axis `b` of J (1 equation).
    Perpendicular(Axis, Axis),
}

/// Gradients of one equation with respect to the coordinates of the bodies of I and J.
pub type PairGradient = ([f64; 6], [f64; 6]);

fn sub(a: [f64; 6], b: [f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| a[k] - b[k])
}

impl Primitive {
    /// Number of scalar equations.
    pub fn n_equations(self) -> usize {
        match self {
            Primitive::AtPoint => 3,
            Primitive::InLine => 2,
            Primitive::InPlane | Primitive::Perpendicular(..) => 1,
        }
    }

    /// Axes of I whose component of `d` the primitive holds at zero.
    fn separation_axes(self) -> &'static [usize] {
        match self {
            Primitive::InLine => &[0, 1],
            Primitive::InPlane => &[2],
            _ => &[],
        }
    }

    /// `Φ` into `phi` (length [`Primitive::n_equations`]).
    pub fn position(self, i: &MarkerKin, j: &MarkerKin, phi: &mut [f64]) {
        let d = j.origin() - i.origin();
        match self {
            Primitive::AtPoint => phi.copy_from_slice(d.as_slice()),
            Primitive::InLine | Primitive::InPlane => {
                for (p, &k) in phi.iter_mut().zip(self.separation_axes()) {
                    *p = i.axis(k).dot(&d);
                }
            }
            Primitive::Perpendicular(a, b) => phi[0] = i.axis(a as usize).dot(&j.axis(b as usize)),
        }
    }

    /// Gradient of equation `row` with respect to the coordinates of the bodies of I and J.
    pub fn gradient(self, i: &MarkerKin, j: &MarkerKin, row: usize) -> PairGradient {
        match self {
            Primitive::AtPoint => {
                let c = Vec3::ith(row, 1.0);
                (i.origin_gradient(&-c), j.origin_gradient(&c))
            }
            Primitive::InLine | Primitive::InPlane => {
                // Φ = a_i · (p_j − p_i): product rule, each factor's gradient at the other fixed.
                let k = self.separation_axes()[row];
                let a = i.axis(k);
                let d = j.origin() - i.origin();
                (
                    sub(i.axis_gradient(k, &d), i.origin_gradient(&a)),
                    j.origin_gradient(&a),
                )
            }
            Primitive::Perpendicular(a, b) => {
                let (a, b) = (a as usize, b as usize);
                (
                    i.axis_gradient(a, &j.axis(b)),
                    j.axis_gradient(b, &i.axis(a)),
                )
            }
        }
    }

    /// The marker vectors (origin, x, y, z) of I and of J that the primitive reads: pass
    /// them to [`MarkerVectors::used`] to build only those for [`Primitive::hessian`].
    pub fn vectors_used(self) -> ([bool; 4], [bool; 4]) {
        match self {
            Primitive::AtPoint => ([true, false, false, false], [true, false, false, false]),
            Primitive::InLine | Primitive::InPlane => {
                let mut i = [true, false, false, false];
                for &k in self.separation_axes() {
                    i[k + 1] = true;
                }
                (i, [true, false, false, false])
            }
            Primitive::Perpendicular(a, b) => {
                let (mut i, mut j) = ([false; 4], [false; 4]);
                i[a as usize + 1] = true;
                j[b as usize + 1] = true;
                (i, j)
            }
        }
    }

    /// Second derivatives of equation `row` with respect to the coordinates of the bodies
    /// of I (slot 0) and J (slot 1), from the vectors of the two markers
    /// ([`MarkerVectors::new`], or [`MarkerVectors::used`] with [`Primitive::vectors_used`]).
    /// Write them into a constraint's blocks with [`curvature::add_pair`].
    pub fn hessian(self, i: &MarkerVectors, j: &MarkerVectors, row: usize) -> PairHessian {
        let mut h = curvature::ZERO;
        match self {
            Primitive::AtPoint => {
                let c = Vec3::ith(row, 1.0);
                curvature::add_linear(&mut h, 1, &j.origin, &c, 1.0);
                curvature::add_linear(&mut h, 0, &i.origin, &c, -1.0);
            }
            Primitive::InLine | Primitive::InPlane => {
                let a = &i.axes[self.separation_axes()[row]];
                curvature::add_dot(&mut h, (0, a), (1, &j.origin), 1.0);
                curvature::add_dot(&mut h, (0, a), (0, &i.origin), -1.0);
            }
            Primitive::Perpendicular(a, b) => {
                let (a, b) = (&i.axes[a as usize], &j.axes[b as usize]);
                curvature::add_dot(&mut h, (0, a), (1, b), 1.0);
            }
        }
        h
    }

    /// `∂Φ/∂q · u` of equation `row`, the velocity-level value (for checks).
    pub fn velocity(self, i: &MarkerKin, j: &MarkerKin, row: usize) -> f64 {
        let d = j.origin() - i.origin();
        let d_dot = j.velocity() - i.velocity();
        match self {
            Primitive::AtPoint => d_dot[row],
            Primitive::InLine | Primitive::InPlane => {
                let k = self.separation_axes()[row];
                i.axis_rate(k).dot(&d) + i.axis(k).dot(&d_dot)
            }
            Primitive::Perpendicular(a, b) => {
                let (a, b) = (a as usize, b as usize);
                i.axis_rate(a).dot(&j.axis(b)) + i.axis(a).dot(&j.axis_rate(b))
            }
        }
    }

    /// `γ` into `gamma`: minus the `q''`-free part of `Φ''`.
    pub fn acceleration_rhs(self, i: &MarkerKin, j: &MarkerKin, gamma: &mut [f64]) {
        let d_bias = j.origin_bias() - i.origin_bias();
        match self {
            Primitive::AtPoint => {
                for (g, v) in gamma.iter_mut().zip(d_bias.iter()) {
                    *g = -v;
                }
            }
            Primitive::InLine | Primitive::InPlane => {
                let d = j.origin() - i.origin();
                let d_dot = j.velocity() - i.velocity();
                for (g, &k) in gamma.iter_mut().zip(self.separation_axes()) {
                    *g = -(i.axis_bias(k).dot(&d)
                        + 2.0 * i.axis_rate(k).dot(&d_dot)
                        + i.axis(k).dot(&d_bias));
                }
            }
            Primitive::Perpendicular(a, b) => {
                let (a, b) = (a as usize, b as usize);
                gamma[0] = -(i.axis_bias(a).dot(&j.axis(b))
                    + 2.0 * i.axis_rate(a).dot(&j.axis_rate(b))
                    + i.axis(a).dot(&j.axis_bias(b)));
            }
        }
    }
}
