//! A flexible shaft as rigid lumped masses joined by beam fields (the seed's elastic
//! crankpins between lumped webs; DESIGN.md §5).
//!
//! The shaft lies along the x axis of a global frame `frame`. Station `k` is a rigid body
//! whose centre of mass is at `frame.origin + x_k · frame.x`, with its body axes those of
//! `frame` (so its inertia is given with x along the shaft), and a marker at its centre with
//! the same axes. Segment `k` is a [`Beam`] of length `x_(k+1) − x_k` from station `k`
//! (marker J, x axis towards the next station) to station `k + 1` (marker I). Names:
//! bodies `"{shaft}.{station}"`, markers `"{shaft}.{station}.axis"`, beams
//! `"{shaft}.segment{k}"`.
//!
//! [`FlexibleShaft::uniform`] lumps a uniform shaft: each station gets half of the mass and
//! rotary inertia of each adjacent segment (density `ρ`: mass `ρ A λ`, polar inertia
//! `ρ Ixx λ`, transverse `ρ Iyy λ + m λ²/12` about y and `ρ Izz λ + m λ²/12` about z, over
//! the length `λ` it stands for). The polar
//! term treats `Ixx` as the polar second moment, true of circular sections.

use crate::beam::{Beam, BeamSection};
use crate::error::ElementError;
use mbd_core::body::Body;
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{BodyId, BodyRef, MarkerId, ModelBuilder};

/// A lumped mass of the shaft.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftStation {
    /// Name (unique within the shaft).
    pub name: String,
    /// Position along the shaft axis from `frame.origin`, m.
    pub position: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Inertia about the centre of mass, axes of the shaft frame (x along the shaft), kg m².
    pub inertia: Mat3,
}

/// A shaft of lumped masses joined by beams: module docs.
#[derive(Debug, Clone)]
pub struct FlexibleShaft {
    /// Name, the prefix of every body, marker and beam.
    pub name: String,
    /// The shaft frame, global: x along the shaft.
    pub frame: Frame,
    /// Stations, by increasing position.
    pub stations: Vec<ShaftStation>,
    /// One section per segment (`stations.len() − 1`).
    pub sections: Vec<BeamSection>,
    /// Initial spin of every station about the shaft axis, rad/s (`None` = free).
    pub spin: Option<f64>,
}

/// What [`FlexibleShaft::add_to`] added.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftIds {
    /// The station bodies, by station.
    pub bodies: Vec<BodyId>,
    /// The station markers (at the centre, shaft axes), by station.
    pub markers: Vec<MarkerId>,
    /// Copies of the segment beams added to the model, by segment (for their reports).
    pub beams: Vec<Beam>,
}

impl FlexibleShaft {
    /// A uniform shaft of length `length` (m) and section `section` with density `density`
    /// (kg/m³), split into `n_segments` equal segments, lumped as in the module docs.
    pub fn uniform(
        name: impl Into<String>,
        frame: Frame,
        length: f64,
        n_segments: usize,
        section: BeamSection,
        density: f64,
    ) -> Self {
        let n = n_segments.max(1);
        let h = length / n as f64;
        let stations = (0..=n)
            .map(|k| {
                let lambda = if k == 0 || k == n { 0.5 * h } else { h };
                let m = density * section.area * lambda;
                // Rotary inertia of the slice about y and z: ρ λ I_yy (or I_zz) + m λ²/12.
                let about = |i_area: f64| density * i_area * lambda + m * lambda * lambda / 12.0;
                ShaftStation {
                    name: format!("station{k}"),
                    position: k as f64 * h,
                    mass: m,
                    inertia: Mat3::from_diagonal(&Vec3::new(
                        density * section.ixx * lambda,
                        about(section.iyy),
                        about(section.izz),
                    )),
                }
            })
            .collect();
        FlexibleShaft {
            name: name.into(),
            frame,
            stations,
            sections: vec![section; n],
            spin: None,
        }
    }

    /// The same shaft with every station spinning at `omega` (rad/s) about the axis.
    pub fn with_spin(mut self, omega: f64) -> Self {
        self.spin = Some(omega);
        self
    }

    /// Add the stations, their markers and the beams to `mb`. Refuses fewer than two
    /// stations, a section count other than one per segment, positions that do not increase,
    /// and any invalid beam (bodies are validated by [`ModelBuilder::build`]).
    pub fn add_to(&self, mb: &mut ModelBuilder) -> Result<ShaftIds, ElementError> {
        let fail = |reason: String| ElementError::InvalidShaft {
            name: self.name.clone(),
            reason,
        };
        let n = self.stations.len();
        if n < 2 {
            return Err(fail(format!("needs at least 2 stations, got {n}")));
        }
        if self.sections.len() != n - 1 {
            return Err(fail(format!(
                "{n} stations need {} segment sections, got {}",
                n - 1,
                self.sections.len()
            )));
        }
        for w in self.stations.windows(2) {
            let increasing =
                w[1].position.partial_cmp(&w[0].position) == Some(std::cmp::Ordering::Greater);
            if !increasing {
                return Err(fail(format!(
                    "station \"{}\" at {} m does not follow \"{}\" at {} m",
                    w[1].name, w[1].position, w[0].name, w[0].position
                )));
            }
        }
        let mut beams = Vec::with_capacity(n - 1);
        let axis = self.frame.rotation * Vec3::x();
        let mut bodies = Vec::with_capacity(n);
        let mut markers = Vec::with_capacity(n);
        // Validate every beam (with placeholder markers) before touching the builder, so a bad
        // segment leaves it unchanged.
        for (k, s) in self.sections.iter().enumerate() {
            let l = self.stations[k + 1].position - self.stations[k].position;
            Beam::new(self.segment_name(k), MarkerId(0), MarkerId(0), l, *s)?;
        }
        for st in &self.stations {
            let mut body = Body::new(format!("{}.{}", self.name, st.name), st.mass, st.inertia)
                .at(self.frame.origin + axis * st.position)
                .oriented(self.frame.rotation);
            if let Some(w) = self.spin {
                body = body
                    .with_velocity(Vec3::zeros())
                    .with_angular_velocity(axis * w);
            }
            let b = mb.add_body(body);
            bodies.push(b);
            markers.push(mb.add_marker(
                format!("{}.{}.axis", self.name, st.name),
                BodyRef::Body(b),
                Frame::identity(),
            ));
        }
        for (k, s) in self.sections.iter().enumerate() {
            let l = self.stations[k + 1].position - self.stations[k].position;
            beams.push(Beam::new(
                self.segment_name(k),
                markers[k + 1],
                markers[k],
                l,
                *s,
            )?);
        }
        for b in &beams {
            mb.add_force(b.clone());
        }
        Ok(ShaftIds {
            bodies,
            markers,
            beams,
        })
    }

    fn segment_name(&self, k: usize) -> String {
        format!("{}.segment{k}", self.name)
    }
}
