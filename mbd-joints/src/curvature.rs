//! Second derivatives of the primitives' scalar products, for `Constraint::hessian`.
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

use mbd_core::constraint::HessianBlocks;
use mbd_core::kinematics::MarkerKin;
use mbd_core::math::Vec3;

/// Second derivatives of one equation between markers I (slot 0) and J (slot 1):
/// `h[k][l][i][c] = ∂²Φ/∂q_k,i ∂q_l,c`.
pub(crate) type PairHessian = [[[[f64; 6]; 6]; 2]; 2];

/// The zero pair Hessian.
pub(crate) const ZERO: PairHessian = [[[[0.0; 6]; 6]; 2]; 2];

/// A marker vector with its first and second partials in its body's coordinates.
pub(crate) struct MarkerVector {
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
pub(crate) struct MarkerVectors {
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
// The indices are those of the formulas (and index two arrays each).
#[allow(clippy::needless_range_loop)]
pub(crate) fn add_dot(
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

/// Adds `scale · ∂²(c · u)` for a constant vector `c` and a marker vector `u` on slot `s`.
pub(crate) fn add_linear(h: &mut PairHessian, s: usize, u: &MarkerVector, c: &Vec3, scale: f64) {
    for (k, row) in u.dd.iter().enumerate() {
        for (l, w) in row.iter().enumerate() {
            h[s][s][3 + k][3 + l] += scale * c.dot(w);
        }
    }
}

/// Adds `scale · h` to row `row` of `blocks`, slot 0 of `h` going to slot `slots[0]` and
/// slot 1 to `slots[1]`.
pub(crate) fn add_pair(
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
