//! The Holzer tabulation (seed 001 §4.3 A and its appendix A.1), on the referred chain of
//! [`TorsionModel`].
//!
//! At a trial circular frequency ω (rad/s) the free end turns by θ₁ = 1 rad; station `j`
//! contributes the torque `(J_j ω² − k_g,j) θ_j` (its inertia torque less its springs to
//! ground, `k_g` = 0 on most stations), the shaft after it carries the running sum
//! `T_j = Σ_{i≤j} (J_i ω² − k_g,i) θ_i` and twists by `T_j / k_j`, so
//! `θ_{j+1} = θ_j − T_j / k_j`. The far end is free, so ω is a natural frequency when the
//! residual torque `T_n` beyond the last station vanishes. `T_n(ω)` is a polynomial in ω²,
//! without poles, so each sign change on a grid brackets a root; a chain of positive
//! stiffnesses has simple, distinct roots (its `M^-1/2 K M^-1/2` is an irreducible
//! tridiagonal matrix), `n` of them with a spring to ground and `n − 1` positive ones plus
//! ω = 0 without. The scan uses a uniform grid in ω up to the Gershgorin bound of
//! `M⁻¹K` and is refined until it has found every root; bisection then narrows each bracket
//! until its midpoint is one of its ends (machine precision).

use super::{TorsionModel, normalize_mass};
use std::f64::consts::PI;
use std::fmt::Write as _;

/// One row of a Holzer table (units in the field docs; angles per 1 rad at the free end).
#[derive(Debug, Clone, PartialEq)]
pub struct HolzerRow {
    /// Station index from 0 (the table prints it from 1, as the thesis's "Mass No.").
    pub station: usize,
    /// Station name.
    pub name: String,
    /// Referred inertia J, kg m².
    pub inertia: f64,
    /// Torque per unit deflection `J ω² − k_g`, N m/rad (`k_g` the spring to ground).
    pub j_omega2: f64,
    /// Deflection in the plane of the station θ, rad.
    pub theta: f64,
    /// Torque in the plane of the station `(J ω² − k_g) θ`, N m.
    pub torque: f64,
    /// Total torque `Σ (J ω² − k_g) θ` up to and including this station, N m.
    pub total_torque: f64,
    /// Stiffness of the shaft to the next station, N m/rad (None on the last station).
    pub shaft_stiffness: Option<f64>,
    /// Change in deflection across that shaft `Σ / k`, rad (None on the last station).
    pub twist: Option<f64>,
}

/// A natural frequency found by the Holzer scan, with its table.
#[derive(Debug, Clone, PartialEq)]
pub struct HolzerMode {
    /// Circular natural frequency ω, rad/s.
    pub omega_rad_s: f64,
    /// Natural frequency f = ω / 2π, Hz.
    pub frequency_hz: f64,
    /// The rigid-body rotation of an island (ω = 0, every θ = 1).
    pub rigid: bool,
    /// The residual torque beyond the last station at ω, N m per rad at the free end.
    pub residual: f64,
    /// The table, one row per station.
    pub rows: Vec<HolzerRow>,
}

impl HolzerMode {
    /// The mode shape of the table, mass-normalized and signed as [`super::Mode::shape`].
    pub fn shape(&self, model: &TorsionModel) -> Vec<f64> {
        let mut x: Vec<f64> = self.rows.iter().map(|r| r.theta).collect();
        normalize_mass(&mut x, &model.inertia);
        x
    }

    /// The table as Markdown, in the thesis's column order (Tables 4.2-4.7): mass number,
    /// station, J, Jω², θ, Jω²θ, ΣJω²θ, K, change in deflection.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let kind = if self.rigid { " (rigid-body mode)" } else { "" };
        let _ = writeln!(
            s,
            "Natural frequency ω = {:.6} rad/s (f = {:.6} Hz){kind}; residual torque {:.3e} N m (θ₁ = 1 rad)\n",
            self.omega_rad_s, self.frequency_hz, self.residual
        );
        s.push_str(
            "| Mass No. | Station | J, kg m² | Jω² − k_g, N m/rad | θ, rad | Jω²θ, N m | ΣJω²θ, N m | K, N m/rad | Δθ = ΣJω²θ/K, rad |\n",
        );
        s.push_str("|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
        let opt = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |v| format!("{v:.6e}"));
        for r in &self.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {:.6} | {:.6e} | {:.6e} | {:.6e} | {:.6e} | {} | {} |",
                r.station + 1,
                r.name,
                r.inertia,
                r.j_omega2,
                r.theta,
                r.torque,
                r.total_torque,
                opt(r.shaft_stiffness),
                opt(r.twist)
            );
        }
        s
    }
}

/// Why [`TorsionModel::holzer`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HolzerError {
    /// The scan did not bracket every root even on its finest grid.
    #[error(
        "the Holzer scan found {found} of the {expected} natural frequencies below {omega_max:.6e} rad/s on a grid of {points} points"
    )]
    MissedRoots {
        /// Roots bracketed.
        found: usize,
        /// Roots expected (stations, less one for an island).
        expected: usize,
        /// Upper end of the scan, rad/s.
        omega_max: f64,
        /// Points of the finest grid.
        points: usize,
    },
}

/// The first and the finest scan grids (intervals); the finest, 4096 · 4⁶ ≈ 1.7 × 10⁷
/// Holzer marches, is reached only if coarser grids miss a pair of close roots.
const FIRST_GRID: usize = 4096;
const FINEST_GRID: usize = FIRST_GRID << 12;

impl TorsionModel {
    /// The residual torque beyond the last station at ω (rad/s), N m per rad at the free end.
    pub fn holzer_residual(&self, omega_rad_s: f64) -> f64 {
        let w2 = omega_rad_s * omega_rad_s;
        let n = self.len();
        let mut theta = 1.0;
        let mut total = 0.0;
        for j in 0..n {
            total += (self.inertia[j] * w2 - self.ground_stiffness[j]) * theta;
            if j + 1 < n {
                theta -= total / self.shaft_stiffness[j];
            }
        }
        total
    }

    /// The Holzer table at ω (rad/s), θ₁ = 1.
    pub fn holzer_table(&self, omega_rad_s: f64) -> Vec<HolzerRow> {
        let w2 = omega_rad_s * omega_rad_s;
        let n = self.len();
        let mut theta = 1.0;
        let mut total = 0.0;
        let mut rows = Vec::with_capacity(n);
        for j in 0..n {
            let j_omega2 = self.inertia[j] * w2 - self.ground_stiffness[j];
            let torque = j_omega2 * theta;
            total += torque;
            let shaft_stiffness = self.shaft_stiffness.get(j).copied();
            let twist = shaft_stiffness.map(|k| total / k);
            rows.push(HolzerRow {
                station: j,
                name: self.station_names[j].clone(),
                inertia: self.inertia[j],
                j_omega2,
                theta,
                torque,
                total_torque: total,
                shaft_stiffness,
                twist,
            });
            if let Some(t) = twist {
                theta -= t;
            }
        }
        rows
    }

    /// The upper bound of `M⁻¹K`'s eigenvalues by Gershgorin's theorem, rad²/s².
    fn gershgorin_bound(&self) -> f64 {
        let n = self.len();
        (0..n)
            .map(|j| {
                let left = if j > 0 {
                    self.shaft_stiffness[j - 1]
                } else {
                    0.0
                };
                let right = self.shaft_stiffness.get(j).copied().unwrap_or(0.0);
                (2.0 * (left + right) + self.ground_stiffness[j]) / self.inertia[j]
            })
            .fold(0.0, f64::max)
    }

    /// The natural frequencies by the Holzer scan and bisection (module docs), ascending,
    /// with their tables; an island's first entry is its rigid-body mode at ω = 0.
    pub fn holzer(&self) -> Result<Vec<HolzerMode>, HolzerError> {
        let n = self.len();
        let grounded = self.is_grounded();
        let expected = if grounded { n } else { n - 1 };
        // 1 % above the bound so that no root sits on the last grid point.
        let omega_max = 1.01 * self.gershgorin_bound().sqrt();
        let mut points = FIRST_GRID;
        let roots = loop {
            let roots = self.scan(omega_max, points);
            if roots.len() >= expected || points >= FINEST_GRID {
                break roots;
            }
            points *= 4;
        };
        if roots.len() != expected {
            return Err(HolzerError::MissedRoots {
                found: roots.len(),
                expected,
                omega_max,
                points,
            });
        }
        let mut modes = Vec::with_capacity(n);
        if !grounded {
            modes.push(self.holzer_mode(0.0, true));
        }
        modes.extend(roots.into_iter().map(|w| self.holzer_mode(w, false)));
        Ok(modes)
    }

    fn holzer_mode(&self, omega: f64, rigid: bool) -> HolzerMode {
        HolzerMode {
            omega_rad_s: omega,
            frequency_hz: omega / (2.0 * PI),
            rigid,
            residual: self.holzer_residual(omega),
            rows: self.holzer_table(omega),
        }
    }

    /// Roots of the residual in (0, omega_max] bracketed on a uniform grid of `points`
    /// intervals and bisected to machine precision.
    fn scan(&self, omega_max: f64, points: usize) -> Vec<f64> {
        let h = omega_max / points as f64;
        let mut roots = Vec::new();
        let mut lo = h;
        let mut r_lo = self.holzer_residual(lo);
        for i in 2..=points {
            let hi = h * i as f64;
            let r_hi = self.holzer_residual(hi);
            if r_lo == 0.0 {
                roots.push(lo);
            } else if r_lo.signum() != r_hi.signum() && r_hi != 0.0 {
                roots.push(self.bisect(lo, hi, r_lo));
            }
            lo = hi;
            r_lo = r_hi;
        }
        roots
    }

    fn bisect(&self, mut lo: f64, mut hi: f64, r_lo: f64) -> f64 {
        let s_lo = r_lo.signum();
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                return mid;
            }
            let r = self.holzer_residual(mid);
            if r == 0.0 {
                return mid;
            }
            if r.signum() == s_lo {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
}
