//! Worked example of the extension path: a joint primitive written outside the framework's
//! crates, with only its residual. `docs/extending.md` walks through this file.
//!
//! The primitive holds the origins of two markers at a fixed distance `L` (a massless rigid
//! link with ball joints at both ends, one equation instead of a body and two spherical
//! joints):
//!
//! ```text
//! Φ = (d·d − L²) / (2L),   d = p_j − p_i          (m; zero when |d| = L)
//! ```
//!
//! Written as `(d·d − L²)/(2L)` rather than `|d| − L` so that it stays smooth (and its
//! gradient `dᵀ/L (∂p_j − ∂p_i)` well defined) even if the markers should meet.

use mbd_core::MarkerId;
use mbd_core::constraint::Constraint;
use mbd_core::kinematics::Kinematics;

/// Two marker origins at a fixed distance.
pub struct FixedDistance {
    name: String,
    markers: [MarkerId; 2],
    /// The distance, m.
    length: f64,
}

impl FixedDistance {
    /// Markers `i` and `j` held `length` metres apart. Returns an error for a length that is
    /// not positive and finite.
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        length: f64,
    ) -> Result<Self, String> {
        if !(length.is_finite() && length > 0.0) {
            return Err(format!(
                "fixed distance must be positive and finite, got {length} m"
            ));
        }
        Ok(FixedDistance {
            name: name.into(),
            markers: [i, j],
            length,
        })
    }
}

impl Constraint for FixedDistance {
    fn name(&self) -> &str {
        &self.name
    }

    fn n_equations(&self) -> usize {
        1
    }

    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }

    /// The residual: all a user must write. `Φ_q`, `Φ_t` and `γ` come from
    /// `mbd_core::constraint::numeric` by default.
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let d = kin.marker(self.markers[1]).origin() - kin.marker(self.markers[0]).origin();
        phi[0] = (d.dot(&d) - self.length * self.length) / (2.0 * self.length);
    }

    /// Time-independent: say so, and skip two residual evaluations per call.
    fn phi_t(&self, _kin: &Kinematics, phi_t: &mut [f64]) {
        phi_t.fill(0.0);
    }
}
