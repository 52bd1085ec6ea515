//! Second derivatives of scalar products of marker vectors, for `Constraint::hessian`: the
//! product-rule helpers the built-in joints are written with, public for a user's own
//! primitive.
//!
//! Every built-in equation is a sum of products `u · v` of marker vectors (origins `p` and
//! axes `a`), each a function of the six coordinates `q = (x, y, z, ψ, θ, φ)` of its marker's
//! body. With `∂u` the 3×6 partials and `∂²u` the second partials (non-zero only in the angle
//! block, see `BodyKin::rotated_second_derivatives`), the product rule gives, for `u` on slot
//! `s` and `v` on slot `t`,
//!
//! ```text
//! H_ss += v·∂²u     H_tt += u·∂²v     H_st += (∂u)ᵀ ∂v     H_ts += (∂v)ᵀ ∂u
//! ```
//!
//! (with `s = t` both mixed terms land in one block, making it symmetric).
//!
//! Units: those of the product per unit of the two coordinates (m or rad each).
//!
//! A residual between two markers I (slot 0) and J (slot 1) builds its [`PairHessian`] from
//! [`MarkerVector`]s with [`add_dot`] (a product of two marker vectors) and [`add_linear`]
//! (a constant vector times a marker vector), then writes it into the constraint's blocks
//! with [`add_pair`]. For `Φ = (p_j − p_i)·(p_j − p_i)/2`:
//!
//! ```
//! use mbd_core::constraint::HessianBlocks;
//! use mbd_core::kinematics::Kinematics;
//! use mbd_joints::curvature::{self, MarkerVector};
//! # fn hessian(kin: &Kinematics, i: mbd_core::MarkerId, j: mbd_core::MarkerId,
//! #            h: &mut HessianBlocks) {
//! let (pi, pj) = (
//!     MarkerVector::origin(&kin.marker(i)),
//!     MarkerVector::origin(&kin.marker(j)),
//! );
//! let mut pair = curvature::ZERO;
//! // d·d/2 = p_j·p_j/2 − p_i·p_j + p_i·p_i/2, one product per call, each with its factor.
//! curvature::add_dot(&mut pair, (1, &pj), (1, &pj), 0.5);
//! curvature::add_dot(&mut pair, (0, &pi), (1, &pj), -1.0);
//! curvature::add_dot(&mut pair, (0, &pi), (0, &pi), 0.5);
//! curvature::add_pair(h, 0, [0, 1], &pair, 1.0); // row 0, slots 0 and 1
//! # }
//! ```

use mbd_core::constraint::HessianBlocks;
use mbd_core::kinematics::MarkerKin;
use mbd_core::math::Vec3;

/// Second derivatives of one equation between markers I (slot 0) and J (slot 1):
/// `h[k][l][i][c] = ∂²Φ/∂q_k,i ∂q_l,c`.
pub type PairHessian = [[[[f64; 6]; 6]; 2]; 2];

/// The zero pair Hessian.
pub const ZERO: PairHessian = [[[[0.0; 6]; 6]; 2]; 2];

/// A marker vector (an origin or an axis, global) with its first and second partials in the
/// six coordinates `(x, y, z, ψ, θ, φ)` of its marker's body.
pub struct MarkerVector {
    /// The vector, global.
    pub value: Vec3,
    /// `∂v/∂q_c`, one column per coordinate.
    pub d: [Vec3; 6],
    /// `∂²v/∂e_k∂e_l` over the three angles (the translations enter linearly).
    pub dd: [[Vec3; 3]; 3],
}

impl MarkerVector {
    /// A vector no primitive reads (left unevaluated).
    const UNUSED: MarkerVector = MarkerVector {
        value: Vec3::new(0.0, 0.0, 0.0),
        d: [Vec3::new(0.0, 0.0, 0.0); 6],
        dd: [[Vec3::new(0.0, 0.0, 0.0); 3]; 3],
    };

    /// The origin `p = r + A s'` of marker `m`.
    pub fn origin(m: &MarkerKin) -> Self {
        MarkerVector {
            value: m.origin(),
            d: m.origin_jacobian(),
            dd: m.body.rotated_second_derivatives(&m.s_body),
        }
    }

    /// Axis `k` of marker `m`.
    pub fn axis(m: &MarkerKin, k: usize) -> Self {
        MarkerVector {
            value: m.axis(k),
            d: m.axis_jacobian(k),
            dd: m
                .body
                .rotated_second_derivatives(&m.axes_body.column(k).into_owned()),
        }
    }
}

/// A marker's origin and its three axes, as [`MarkerVector`]s: what the primitives between
/// two markers read, evaluated once per constraint.
pub struct MarkerVectors {
    /// The origin.
    pub origin: MarkerVector,
    /// The axes x, y, z.
    pub axes: [MarkerVector; 3],
}

impl MarkerVectors {
    /// The vectors of marker `m`.
    pub fn new(m: &MarkerKin) -> Self {
        Self::used(m, [true; 4])
    }

    /// The vectors of marker `m` that `used` (origin, x, y, z) marks; the others are zero
    /// and must not be read.
    pub fn used(m: &MarkerKin, used: [bool; 4]) -> Self {
        MarkerVectors {
            origin: if used[0] {
                MarkerVector::origin(m)
            } else {
                MarkerVector::UNUSED
            },
            axes: std::array::from_fn(|k| {
                if used[k + 1] {
                    MarkerVector::axis(m, k)
                } else {
                    MarkerVector::UNUSED
                }
            }),
        }
    }
}

/// Adds `scale · ∂²(u · v)` to `h`, with `u` on slot `su` and `v` on slot `sv` (0 or 1).
/// With `su = sv` and `u`, `v` the same vector it adds `scale · ∂²(u·u)`.
// The indices are those of the formulas (and index two arrays each).
#[allow(clippy::needless_range_loop)]
pub fn add_dot(
    h: &mut PairHessian,
    (su, u): (usize, &MarkerVector),
    (sv, v): (usize, &MarkerVector),
    scale: f64,
) {
    for k in 0..3 {
        for l in 0..3 {
            h[su][su][3 + k][3 + l] += scale * v.value.dot(&u.dd[k][l]);
            h[sv][sv][3 + k][3 + l] += scale * u.value.dot(&v.dd[k][l]);
        }
    }
    for i in 0..6 {
        for c in 0..6 {
            h[su][sv][i][c] += scale * u.d[i].dot(&v.d[c]);
            h[sv][su][i][c] += scale * v.d[i].dot(&u.d[c]);
        }
    }
}

/// Adds `scale · ∂²(c · u)` for a constant vector `c` (global) and a marker vector `u` on
/// slot `s` (0 or 1). Only the angle block is nonzero: `u` is linear in the translations.
pub fn add_linear(h: &mut PairHessian, s: usize, u: &MarkerVector, c: &Vec3, scale: f64) {
    for (k, row) in u.dd.iter().enumerate() {
        for (l, w) in row.iter().enumerate() {
            h[s][s][3 + k][3 + l] += scale * c.dot(w);
        }
    }
}

/// Adds `scale · h` to row `row` of `blocks`, slot 0 of `h` going to slot `slots[0]` and
/// slot 1 to `slots[1]` (slots of the constraint's [`markers`]; a term on markers 2 and 3
/// of a four-marker constraint takes `[2, 3]`). All four blocks are written, both mixed ones
/// included, as `Constraint::hessian` requires.
///
/// [`markers`]: mbd_core::constraint::Constraint::markers
pub fn add_pair(
    blocks: &mut HessianBlocks,
    row: usize,
    slots: [usize; 2],
    h: &PairHessian,
    scale: f64,
) {
    for (k, hk) in h.iter().enumerate() {
        for (l, hkl) in hk.iter().enumerate() {
            blocks.add_scaled(row, slots[k], slots[l], hkl, scale);
        }
    }
}
