//! Small 3-D math: every nalgebra use in the framework goes through these aliases.

mod euler313;

pub use euler313::{Euler313, Observability};

/// A 3-vector, f64.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 3x3 matrix, f64.
pub type Mat3 = nalgebra::Matrix3<f64>;
/// A proper rotation (orthonormal, det +1), f64.
pub type Rot3 = nalgebra::Rotation3<f64>;

/// Cross-product matrix: `skew(a) * b == a.cross(&b)`.
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// A rigid frame: `origin` and `rotation` map local coordinates to the parent's,
/// `p_parent = origin + rotation * p_local`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Origin of the frame in the parent frame, m.
    pub origin: Vec3,
    /// Rotation mapping local vectors to parent vectors.
    pub rotation: Rot3,
}

impl Frame {
    /// The identity frame.
    pub fn identity() -> Self {
        Frame {
            origin: Vec3::zeros(),
            rotation: Rot3::identity(),
        }
    }

    /// A frame at `origin` with the parent's orientation.
    pub fn at(origin: Vec3) -> Self {
        Frame {
            origin,
            rotation: Rot3::identity(),
        }
    }

    /// A frame at `origin` whose z axis is `z_axis` (need not be unit length); the x axis is
    /// chosen perpendicular to it, as close as possible to the parent's x axis (else y axis).
    /// Returns `None` for a zero or non-finite axis.
    pub fn with_z_axis(origin: Vec3, z_axis: Vec3) -> Option<Self> {
        let n = z_axis.norm();
        if !(n.is_finite() && n > 1e-12) {
            return None;
        }
        let z = z_axis / n;
        let seed = if z.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let x = (seed - z * z.dot(&seed)).normalize();
        let y = z.cross(&x);
        let m = Mat3::from_columns(&[x, y, z]);
        Some(Frame {
            origin,
            rotation: Rot3::from_matrix_unchecked(m),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn skew_is_cross_product() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.7, 0.4, 1.1);
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
    }

    #[test]
    fn frame_with_z_axis_is_orthonormal_and_keeps_axis() {
        for axis in [
            Vec3::x(),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(1.0, -1.0, 0.5),
        ] {
            let f = Frame::with_z_axis(Vec3::zeros(), axis).unwrap();
            let m = f.rotation.matrix();
            assert_relative_eq!(m.transpose() * m, Mat3::identity(), epsilon = 1e-14);
            assert_relative_eq!(m.determinant(), 1.0, epsilon = 1e-14);
            assert_relative_eq!(m.column(2).into_owned(), axis.normalize(), epsilon = 1e-14);
        }
        assert!(Frame::with_z_axis(Vec3::zeros(), Vec3::zeros()).is_none());
        assert!(Frame::with_z_axis(Vec3::zeros(), Vec3::new(f64::NAN, 0.0, 1.0)).is_none());
    }
}
