//! The hydrodynamic journal bearing: the short-bearing (Ocvirk) oil film with half-Sommerfeld
//! (Gümbel) cavitation between a journal marker I and a bearing-shell marker J (z along the
//! bearing axis), its friction torque from the same film, and a stiff asperity contact where
//! the film would vanish.
//!
//! **Kinematics.** Everything is read in the shell's frame J ([`RelativeMotion`]): the
//! eccentricity `e = (d_x, d_y)` is the radial offset of the journal centre (I's origin) from
//! the shell centre (J's origin), `ė = (d'_x, d'_y)` its exact rate in J's (rotating) frame,
//! and `ω = ω_z` the journal's spin relative to the shell about J's z axis. In the shell's
//! frame the shell's surface is at rest and the journal's moves at `U = R ω`; seen from an
//! inertial frame in which the journal spins at `ω_j`, the shell at `ω_b` and the line of
//! centres turns at `φ̇`, the wedge term below, `ω e − 2 ė_t = 2 e ((ω_j + ω_b)/2 − φ̇)`, is the
//! classical `(ω_j + ω_b)/2` form. The journal's axial position and its tilt in the shell do
//! not enter (an aligned short bearing: no misalignment moments, no axial force).
//!
//! **Film.** With `θ` the angle from J's x axis, the film thickness is `h = c − e_x cos θ −
//! e_y sin θ` (radial clearance `c`). The short-bearing Reynolds equation (axial pressure flow
//! only; `p = 0` at the bearing ends `z = ±L/2`), `∂/∂z (h³ ∂p/∂z) = 6 η (ω ∂h/∂θ + 2 ∂h/∂t)`,
//! gives
//!
//! ```text
//! p(θ, z) = (3 η / h³) (z² − L²/4) G(θ),     G = a sin θ − b cos θ,
//! a = ω e_x − 2 ė_y,   b = ω e_y + 2 ė_x
//! ```
//!
//! (wedge `ω ∂h/∂θ`, squeeze `2 ∂h/∂t`). Half-Sommerfeld: the pressure is kept where it is
//! positive, `G < 0`, the π-arc `θ ∈ (γ + π, γ + 2π)` with `γ = atan2(b, a)`; the arc moves
//! with the squeeze velocity (a π-film with a moving line of centres). The force on the
//! journal is `F = −R ∫∫ p (cos θ, sin θ) dθ dz = (η L³ R / 2) ∫_arc G (cos θ, sin θ) / h³ dθ`.
//!
//! **Closed forms.** In the frame of the line of centres (`ψ = θ − φ`, `h = c (1 − ε cos ψ)`,
//! `ε = |e|/c`) every integral is `∫ cosᵐψ sinⁿψ / (1 − ε cos ψ)ᵏ dψ` with `m + n = k − 1`,
//! which Sommerfeld's substitution `1 − ε cos ψ = (1 − ε²)/(1 + ε cos χ)` turns into the
//! trigonometric polynomial `(1 − ε²)^((n + 1 − 2k)/2) ∫ (cos χ + ε)ᵐ sinⁿχ dχ`, integrated
//! exactly between the arc's ends. The steady film (`ė = 0`) gives Hamrock's (Fundamentals of
//! Fluid Film Lubrication, ch. 10) `W_r = (η U L³/c²) ε²/(1 − ε²)²` along the line of centres,
//! `W_t = (η U L³/(4 c²)) π ε/(1 − ε²)^{3/2}` across it, `tan φ = π √(1 − ε²)/(4 ε)`, to
//! rounding (`tests/journal_bearing.rs`).
//!
//! **Friction.** The shear stress on the journal, `−(η U/h + (h/2R) ∂p/∂θ)`, gives the torque on
//! the journal about J's z axis
//!
//! ```text
//! T = −T_c − ½ (e × F)_z,        T_c = f 2π η ω R³ L / (c √(1 − ε²))
//! ```
//!
//! (the pressure-flow part integrated by parts over the arc, where the pressure vanishes at
//! both ends). `T_c` is the Couette torque of the sheared arc: `f = ½` (the default,
//! [`ShearArc::Half`]) shears the π-film, which is seed 002's Petroff π-film torque
//! `π η ω R³ L / c` (eq 19) at `ε = 0` and the exact Couette integral of the steady
//! half-Sommerfeld arc at every `ε`; with squeeze motion the arc turns and the element keeps
//! the steady arc's value (smooth in the state). `f = 1` ([`ShearArc::Full`]) shears the whole
//! circumference (cavitated striations carrying shear). The element is the whole film: do not
//! add a Petroff element on the same journal. The shell receives `−F` through the journal
//! centre and `−T` ([`crate::relative::apply_pair`]), which is the film's torque on the shell
//! `T_c − ½ (e × F)_z` plus the moment of the journal's pressure about the shell centre.
//!
//! **Near and beyond contact.** The film is evaluated at `ε ≤ ε_f = 0.99` (`h_min ≥ 0.01 c`:
//! 0.4 µm at c = 40 µm, the composite roughness of a ground journal in a bearing lining):
//! beyond, at the same direction with `ε = ε_f`, so the film force stays finite (its radial
//! stiffness is zero there). From the asperity onset `ε_a` (default 0.95, `h_min = 0.05 c` = 2
//! µm at c = 40 µm: a film parameter `h_min/σ` ≈ 3-5 for `σ` = 0.4-0.6 µm, where mixed
//! lubrication begins, Hamrock ch. 1) a radial contact force `g(δ)`, `δ = e − ε_a c`, pushes the
//! journal back towards the centre:
//!
//! ```text
//! g = k_a δ² / (2 δ₀)   (0 ≤ δ < δ₀),      g = k_a (δ − δ₀/2)   (δ ≥ δ₀),      δ₀ = 0.01 c
//! ```
//!
//! continuous with its slope (C¹). The default `k_a` = 1e10 N/m is an order stiffer than a
//! main bearing's housing (1e8-1e9 N/m), so the housing governs the load path once the journal
//! touches. The contact carries no friction (documented limitation). No NaN, no infinite force:
//! `e = 0` and any finite state give finite loads.
//!
//! **Jacobian.** Analytic: at the ends of the arc `G = 0`, so the moving ends add nothing to the
//! derivatives of `F`; the derivatives under the integral are the same family of closed forms
//! (`k = 3, 4`). `T_c` depends on `ε` and `ω` only.

use crate::error::{Check, ElementError};
use crate::relative::{LocalWrench, RelativeMotion, apply_relative_load};
use crate::relative_jacobian::{RelativeJacobian, apply_pair_jacobian};
use mbd_core::MarkerId;
use mbd_core::force::{ForceElement, ForceJacobian, ForceSink};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::{Mat3, Vec3};
use std::f64::consts::PI;

/// The eccentricity ratio beyond which the film is evaluated at this ratio (module docs).
pub const FILM_LIMIT: f64 = 0.99;
/// The asperity ramp width `δ₀` as a fraction of the clearance (module docs).
pub const ASPERITY_RAMP: f64 = 0.01;

/// The arc whose Couette shear gives the friction torque (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShearArc {
    /// The π-film (half-Sommerfeld): `T_c = π η ω R³ L / (c √(1 − ε²))`.
    #[default]
    Half,
    /// The whole circumference: `T_c = 2π η ω R³ L / (c √(1 − ε²))`.
    Full,
}

/// Geometry and lubricant of a journal bearing, SI (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JournalBearingProperties {
    /// Journal radius `R`, m.
    pub radius: f64,
    /// Bearing length `L` along the axis, m.
    pub length: f64,
    /// Radial clearance `c`, m.
    pub clearance: f64,
    /// Dynamic viscosity `η`, Pa s.
    pub viscosity: f64,
    /// The arc the friction torque shears.
    pub shear_arc: ShearArc,
    /// Eccentricity ratio `ε_a` where the asperity contact begins (0 < ε_a < 0.99).
    pub asperity_onset: f64,
    /// Asperity contact stiffness `k_a`, N/m.
    pub asperity_stiffness: f64,
}

impl JournalBearingProperties {
    /// A bearing of radius `radius`, length `length`, radial clearance `clearance` (m) and
    /// viscosity `viscosity` (Pa s), with the π-film friction and the default asperity
    /// contact (onset ε = 0.95, 1e10 N/m).
    pub fn new(radius: f64, length: f64, clearance: f64, viscosity: f64) -> Self {
        JournalBearingProperties {
            radius,
            length,
            clearance,
            viscosity,
            shear_arc: ShearArc::Half,
            asperity_onset: 0.95,
            asperity_stiffness: 1e10,
        }
    }

    /// `η L³ R / 2`, N s m² (the film's scale: force = this × velocity / c³ · integral).
    fn film_scale(&self) -> f64 {
        0.5 * self.viscosity * self.length.powi(3) * self.radius
    }
}

/// The film and contact loads on the journal and their derivatives, J's frame, for a given
/// eccentricity `e`, rate `ė` (x, y components; z is ignored) and relative spin `ω`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilmLoad {
    /// Film force on the journal (z component 0), N.
    pub film_force: Vec3,
    /// Asperity contact force on the journal, N.
    pub contact_force: Vec3,
    /// Torque on the journal about z (negative for ω > 0: friction), N m.
    pub torque: f64,
    /// `∂F/∂e` of the total force (film + contact), N/m (rows and columns x, y, z; z zero).
    pub d_position: Mat3,
    /// `∂F/∂ė`, N s/m.
    pub d_velocity: Mat3,
    /// `∂F/∂ω`, N s/rad.
    pub d_spin: Vec3,
    /// `∂T/∂e`, N m/m.
    pub torque_d_position: Vec3,
    /// `∂T/∂ė`, N m s/m.
    pub torque_d_velocity: Vec3,
    /// `∂T/∂ω`, N m s/rad.
    pub torque_d_spin: f64,
}

impl FilmLoad {
    /// Film plus contact force on the journal, N.
    pub fn force(&self) -> Vec3 {
        self.film_force + self.contact_force
    }
}

/// `∫ cosᵐψ sinⁿψ / (1 − ε cos ψ)ᵏ dψ` over `(ψ₁, ψ₁ + π)` for `m + n = k − 1`, `k ∈ {3, 4}`,
/// in closed form (module docs): `three[n]` is `(m, n) = (2 − n, n)` with `k = 3`, `four[n]`
/// is `(3 − n, n)` with `k = 4`.
#[derive(Debug, Clone, Copy)]
struct ArcIntegrals {
    three: [f64; 3],
    four: [f64; 4],
}

impl ArcIntegrals {
    fn of(eps: f64, psi1: f64) -> Self {
        let s2 = (1.0 - eps) * (1.0 + eps);
        let s = s2.sqrt();
        let k = ((1.0 + eps) / (1.0 - eps)).sqrt();
        // ψ₁ in [−π, π), ψ₂ = ψ₁ + π in [0, 2π): χ(ψ) = 2 atan2(k sin(ψ/2), cos(ψ/2)) is
        // continuous and increasing on (−2π, 2π).
        let p1 = (psi1 + PI).rem_euclid(2.0 * PI) - PI;
        let p2 = p1 + PI;
        let chi = |p: f64| 2.0 * (k * (0.5 * p).sin()).atan2((0.5 * p).cos());
        let d_chi = chi(p2) - chi(p1);
        let cs = |p: f64| {
            let (sp, cp) = p.sin_cos();
            let q = 1.0 - eps * cp;
            ((cp - eps) / q, s * sp / q)
        };
        let ends = [cs(p1), cs(p2)];
        // ∫ cosᵖχ sinᵠχ dχ between the ends, p + q ≤ 3.
        let t = |p: usize, q: usize| -> f64 {
            let prim = |(c, s): (f64, f64)| match (p, q) {
                (0, 0) => 0.0,
                (1, 0) => s,
                (0, 1) => -c,
                (2, 0) => 0.5 * s * c,
                (0, 2) => -0.5 * s * c,
                (1, 1) => 0.5 * s * s,
                (3, 0) => s - s * s * s / 3.0,
                (0, 3) => -c + c * c * c / 3.0,
                (2, 1) => -c * c * c / 3.0,
                (1, 2) => s * s * s / 3.0,
                _ => unreachable!("degree above 3"),
            };
            let linear = match (p, q) {
                (0, 0) => 1.0,
                (2, 0) | (0, 2) => 0.5,
                _ => 0.0,
            };
            prim(ends[1]) - prim(ends[0]) + linear * d_chi
        };
        // s^(n+1−2k) Σ_j C(m, j) ε^(m−j) T(j, n).
        let m_int = |m: usize, n: usize, kk: i32| -> f64 {
            let binom = [
                [1.0, 0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0, 0.0],
                [1.0, 2.0, 1.0, 0.0],
                [1.0, 3.0, 3.0, 1.0],
            ];
            let sum: f64 = binom[m][..=m]
                .iter()
                .enumerate()
                .map(|(j, c)| c * eps.powi((m - j) as i32) * t(j, n))
                .sum();
            sum * s.powi(n as i32 + 1 - 2 * kk)
        };
        ArcIntegrals {
            three: [m_int(2, 0, 3), m_int(1, 1, 3), m_int(0, 2, 3)],
            four: [
                m_int(3, 0, 4),
                m_int(2, 1, 4),
                m_int(1, 2, 4),
                m_int(0, 3, 4),
            ],
        }
    }
}

/// The film force and its derivatives in the frame of the line of centres (`e = (e, 0)`),
/// 2-vectors and 2×2 matrices as `[x, y]`, `[[xx, xy], [yx, yy]]`.
struct LocalFilm {
    f: [f64; 2],
    d_e: [[f64; 2]; 2],
    d_edot: [[f64; 2]; 2],
    d_omega: [f64; 2],
}

fn local_film(p: &JournalBearingProperties, e: f64, edot: [f64; 2], omega: f64) -> LocalFilm {
    let c = p.clearance;
    let eps = e / c;
    let a = omega * e - 2.0 * edot[1];
    let b = 2.0 * edot[0];
    let gamma = b.atan2(a);
    let arc = ArcIntegrals::of(eps, gamma + PI);
    let k0 = p.film_scale();
    // H3(m, n) = three[n] / c³, H4(m, n) = four[n] / c⁴ (n the power of sin).
    let (c3, c4) = (c.powi(3), c.powi(4));
    let h3 = |n: usize| arc.three[n] / c3;
    let h4 = |n: usize| arc.four[n] / c4;
    // Indices by the power of sin: H3(2,0) = h3(0), H3(1,1) = h3(1), H3(0,2) = h3(2);
    // H4(3,0) = h4(0), H4(2,1) = h4(1), H4(1,2) = h4(2), H4(0,3) = h4(3).
    let f = [k0 * (a * h3(1) - b * h3(0)), k0 * (a * h3(2) - b * h3(1))];
    let d_e = [
        [
            k0 * (omega * h3(1) + 3.0 * (a * h4(1) - b * h4(0))),
            k0 * (-omega * h3(0) + 3.0 * (a * h4(2) - b * h4(1))),
        ],
        [
            k0 * (omega * h3(2) + 3.0 * (a * h4(2) - b * h4(1))),
            k0 * (-omega * h3(1) + 3.0 * (a * h4(3) - b * h4(2))),
        ],
    ];
    let d_edot = [
        [-2.0 * k0 * h3(0), -2.0 * k0 * h3(1)],
        [-2.0 * k0 * h3(1), -2.0 * k0 * h3(2)],
    ];
    let d_omega = [k0 * e * h3(1), k0 * e * h3(2)];
    LocalFilm {
        f,
        d_e,
        d_edot,
        d_omega,
    }
}

/// The hydrodynamic journal bearing between markers I (journal) and J (shell): module docs.
#[derive(Debug, Clone)]
pub struct JournalBearing {
    name: String,
    markers: [MarkerId; 2],
    p: JournalBearingProperties,
}

impl JournalBearing {
    /// A film between the journal marker `i` and the shell marker `j` (z along the axis).
    /// Refuses non-positive or non-finite geometry and viscosity, an asperity onset outside
    /// `(0, 0.99)` and a negative contact stiffness.
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        properties: JournalBearingProperties,
    ) -> Result<Self, ElementError> {
        let name = name.into();
        let c = Check {
            kind: "journal bearing",
            name: &name,
        };
        let p = &properties;
        c.positive("radius R (m)", p.radius)?;
        c.positive("length L (m)", p.length)?;
        c.positive("radial clearance c (m)", p.clearance)?;
        c.positive("viscosity η (Pa s)", p.viscosity)?;
        c.non_negative("asperity stiffness (N/m)", p.asperity_stiffness)?;
        if !(p.asperity_onset > 0.0 && p.asperity_onset < FILM_LIMIT) {
            return Err(ElementError::InvalidParameter {
                kind: "journal bearing",
                name,
                parameter: "asperity onset ε_a",
                requirement: "between 0 and 0.99 (exclusive)",
                value: p.asperity_onset,
            });
        }
        Ok(JournalBearing {
            name,
            markers: [i, j],
            p: properties,
        })
    }

    /// The properties.
    pub fn properties(&self) -> &JournalBearingProperties {
        &self.p
    }

    /// Loads on the journal and their derivatives at eccentricity `e` (m), its rate `ė`
    /// (m/s) and relative spin `ω` (rad/s), J's frame (z components ignored).
    pub fn film(&self, e: &Vec3, e_dot: &Vec3, omega: f64) -> FilmLoad {
        let p = &self.p;
        let c = p.clearance;
        let r = (e.x * e.x + e.y * e.y).sqrt();
        let (cos_phi, sin_phi) = if r > 0.0 {
            (e.x / r, e.y / r)
        } else {
            (1.0, 0.0)
        };
        let u = Vec3::new(cos_phi, sin_phi, 0.0);
        // Film at e_f ≤ ε_f c along u.
        let r_f = r.min(FILM_LIMIT * c);
        let edot_l = [
            cos_phi * e_dot.x + sin_phi * e_dot.y,
            -sin_phi * e_dot.x + cos_phi * e_dot.y,
        ];
        let lf = local_film(p, r_f, edot_l, omega);
        // Back to J's frame: F = R F_ψ, D = R D_ψ Rᵀ.
        let rot = Mat3::new(cos_phi, -sin_phi, 0.0, sin_phi, cos_phi, 0.0, 0.0, 0.0, 0.0);
        let m2 = |m: [[f64; 2]; 2]| {
            Mat3::new(m[0][0], m[0][1], 0.0, m[1][0], m[1][1], 0.0, 0.0, 0.0, 0.0)
        };
        let rot_t = rot.transpose();
        let film_force = rot * Vec3::new(lf.f[0], lf.f[1], 0.0);
        let mut d_film_e = rot * m2(lf.d_e) * rot_t;
        let d_velocity = rot * m2(lf.d_edot) * rot_t;
        let d_spin = rot * Vec3::new(lf.d_omega[0], lf.d_omega[1], 0.0);
        // ∂e_f/∂e: the identity inside the limit, (e_f/e)(I − u uᵀ) beyond it.
        let uu = u * u.transpose();
        let plane = Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let clamp = if r > r_f {
            (plane - uu) * (r_f / r)
        } else {
            plane
        };
        d_film_e *= clamp;
        // Friction: T = −T_c − ½ (e_f × F)_z.
        let e_f = u * r_f;
        let eps_f = r_f / c;
        let s2 = (1.0 - eps_f) * (1.0 + eps_f);
        let arc = match p.shear_arc {
            ShearArc::Half => 1.0,
            ShearArc::Full => 2.0,
        };
        let couette = arc * PI * p.viscosity * p.radius.powi(3) * p.length / (c * s2.sqrt());
        let t_c = couette * omega;
        let cross = e_f.x * film_force.y - e_f.y * film_force.x;
        let torque = -t_c - 0.5 * cross;
        // ∂T_c/∂e_f = C ω e_f / (s² c²); ∂(e_f × F)/∂e_f = (F_y, −F_x) + e_x ∂F_y − e_y ∂F_x.
        let d_tc_ef = e_f * (couette * omega / (s2 * c * c));
        let d_film_ef = rot * m2(lf.d_e) * rot_t;
        let row = |m: &Mat3, k: usize| Vec3::new(m[(k, 0)], m[(k, 1)], m[(k, 2)]);
        let d_cross_ef = Vec3::new(film_force.y, -film_force.x, 0.0) + row(&d_film_ef, 1) * e_f.x
            - row(&d_film_ef, 0) * e_f.y;
        let torque_d_position = clamp.transpose() * (-d_tc_ef - 0.5 * d_cross_ef);
        let torque_d_velocity = -0.5 * (row(&d_velocity, 1) * e_f.x - row(&d_velocity, 0) * e_f.y);
        let torque_d_spin = -couette - 0.5 * (e_f.x * d_spin.y - e_f.y * d_spin.x);
        // Asperity contact.
        let delta = r - p.asperity_onset * c;
        let d0 = ASPERITY_RAMP * c;
        let ka = p.asperity_stiffness;
        let (g, g1) = if delta <= 0.0 {
            (0.0, 0.0)
        } else if delta < d0 {
            (ka * delta * delta / (2.0 * d0), ka * delta / d0)
        } else {
            (ka * (delta - 0.5 * d0), ka)
        };
        let contact_force = -u * g;
        let mut d_position = d_film_e;
        if g1 > 0.0 {
            d_position -= uu * g1 + (plane - uu) * (g / r);
        }
        FilmLoad {
            film_force,
            contact_force,
            torque,
            d_position,
            d_velocity,
            d_spin,
            torque_d_position,
            torque_d_velocity,
            torque_d_spin,
        }
    }

    /// The steady journal position: the eccentricity `e` (J's frame, m; z = 0) at which the
    /// film, the journal spinning at `omega` (rad/s) relative to the shell without squeeze
    /// (`ė = 0`), pushes on the journal with `force` (J's x, y, N; the load it carries is
    /// `−force`). Newton on the film's own force and analytic `∂F/∂e`, each step held inside
    /// the film limit (ε < 0.99) and halved until the residual falls; converged when the
    /// force residual is below 1e-10 of `|force|`. The force includes the asperity contact
    /// beyond its onset, as the element's load does. `None` for a non-finite input, zero
    /// spin with a load (no wedge film), or no convergence in 200 iterations (a load that
    /// film and contact cannot carry below ε = 0.99).
    pub fn steady_position(&self, force: &Vec3, omega: f64) -> Option<Vec3> {
        let target = Vec3::new(force.x, force.y, 0.0);
        let w = target.norm();
        if !(w.is_finite() && force.z.is_finite() && omega.is_finite()) {
            return None;
        }
        if w == 0.0 {
            return Some(Vec3::zeros());
        }
        if omega == 0.0 {
            return None;
        }
        let c = self.p.clearance;
        let still = Vec3::zeros();
        let residual = |e: &Vec3| self.film(e, &still, omega).force() - target;
        // Start at ε = 0.5 opposite the force, where the film's stiffness is well defined.
        let mut e = -target / w * (0.5 * c);
        let mut r = residual(&e);
        for _ in 0..200 {
            if r.norm() <= 1e-10 * w {
                return Some(e);
            }
            // ∂F/∂e in the plane, z held by an identity row.
            let mut j = self.film(&e, &still, omega).d_position;
            j[(2, 2)] = 1.0;
            let mut s = j.lu().solve(&Vec3::new(-r.x, -r.y, 0.0))?;
            s.z = 0.0;
            loop {
                let trial = e + s;
                if trial.norm() < FILM_LIMIT * c {
                    let rt = residual(&trial);
                    if rt.norm() < r.norm() {
                        (e, r) = (trial, rt);
                        break;
                    }
                }
                s *= 0.5;
                if s.norm() < 1e-16 * c {
                    return None;
                }
            }
        }
        None
    }

    fn relative(&self, kin: &Kinematics) -> RelativeMotion {
        RelativeMotion::of(&kin.marker(self.markers[0]), &kin.marker(self.markers[1]))
    }

    /// The loads at a relative motion.
    pub fn film_of(&self, rel: &RelativeMotion) -> FilmLoad {
        self.film(&rel.position, &rel.velocity, rel.angular_velocity.z)
    }

    /// Force and torque on I (J's frame).
    pub fn wrench_of(&self, rel: &RelativeMotion) -> LocalWrench {
        let l = self.film_of(rel);
        LocalWrench {
            force: l.force(),
            torque: Vec3::new(0.0, 0.0, l.torque),
        }
    }
}

impl ForceElement for JournalBearing {
    fn name(&self) -> &str {
        &self.name
    }

    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }

    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        apply_relative_load(kin, &self.markers, sink, |rel| self.wrench_of(rel));
    }

    /// Analytic: `∂f = F_e ∂d + F_ė ∂d' + F_ω ∂ω_z`, `∂t = z (T_e·∂d + T_ė·∂d' + T_ω ∂ω_z)`
    /// from [`JournalBearing::film`], applied as a pair ([`crate::relative_jacobian`]).
    fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let rel = RelativeMotion::of(&i, &j);
        let l = self.film_of(&rel);
        let w = LocalWrench {
            force: l.force(),
            torque: Vec3::new(0.0, 0.0, l.torque),
        };
        let d = RelativeJacobian::of(&i, &j, &rel);
        let ez = Vec3::z();
        let f_w = l.d_spin * ez.transpose();
        let t_e = ez * l.torque_d_position.transpose();
        let t_v = ez * l.torque_d_velocity.transpose();
        let t_w = ez * ez.transpose() * l.torque_d_spin;
        let d_local = [0, 1].map(|s| {
            (
                l.d_position * d.position[s]
                    + l.d_velocity * d.velocity[s]
                    + f_w * d.angular_velocity[s],
                t_e * d.position[s] + t_v * d.velocity[s] + t_w * d.angular_velocity[s],
            )
        });
        apply_pair_jacobian(jac, &i, &j, &w, &d_local);
        true
    }

    fn channel_names(&self) -> Vec<String> {
        [
            "eccentricity_ratio",
            "attitude_angle",
            "min_film_thickness",
            "fx",
            "fy",
            "contact_force",
            "friction_torque",
        ]
        .iter()
        .map(|c| format!("{}.{c}", self.name))
        .collect()
    }

    /// Eccentricity ratio `|e|/c`; attitude angle (rad) from the load the film carries
    /// (`−F`) to the line of centres, about J's +z; minimum film thickness `c − |e|` (m;
    /// negative: asperity penetration); the force on the journal (J's x, y, N); the asperity
    /// contact force's magnitude (N); the torque on the journal about z (N m).
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let rel = self.relative(kin);
        let l = self.film_of(&rel);
        let e = Vec3::new(rel.position.x, rel.position.y, 0.0);
        let f = l.force();
        let load = -f;
        row.push(e.norm() / self.p.clearance);
        row.push(load.cross(&e).z.atan2(load.dot(&e)));
        row.push(self.p.clearance - e.norm());
        row.push(f.x);
        row.push(f.y);
        row.push(l.contact_force.norm());
        row.push(l.torque);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relative_jacobian::tests::{pair_state, two_bodies};
    use mbd_core::force::{MixedJacobian, check_jacobian};

    /// A 1 mm clearance bearing: the same dimensionless film as an engine's 40 µm one, on a
    /// length scale the differences of `check_jacobian` (steps ~1e-6 m) resolve.
    fn bearing() -> JournalBearing {
        let p = JournalBearingProperties {
            asperity_stiffness: 5e7,
            ..JournalBearingProperties::new(0.05, 0.03, 1e-3, 0.01)
        };
        JournalBearing::new("main", MarkerId(1), MarkerId(0), p).unwrap()
    }

    /// The analytic Jacobian against central differences of the load between two moving,
    /// spinning bodies: ε from 0 to beyond contact (film clamped at 0.99, asperity contact),
    /// steady and squeezing, the shell turning. Bound 1e-6 of the row scale away from ε = 0
    /// (measured ≤ 4e-8, at ε = 0.96): the film varies on the scale `c (1 − ε)` ≥ 10 µm at
    /// ε ≤ 0.99 with steps ~1e-6 m, the extrapolated truncation `(h/ℓ)⁴` ≤ 1e-4 of a
    /// derivative's own size there; 1e-5 in and near contact.
    #[test]
    fn jacobian_matches_differences_of_the_load() {
        let (model, mi, mj) = two_bodies();
        let b = JournalBearing::new("main", mi, mj, *bearing().properties()).unwrap();
        let c = 1e-3;
        let cases = [
            // Concentric and at rest relative to the shell: the π-arc flips to the opposite
            // half with the sign of the differencing step, so the film's second derivative
            // jumps there and the central difference errs by O(h/c) ~ 1e-3 (measured 5e-4);
            // the analytic derivative is the one-sided limit of both.
            (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.0), 2e-3),
            (
                Vec3::new(0.3 * c, 0.1 * c, 2e-3),
                Vec3::new(0.0, 0.0, 0.0),
                1e-6,
            ),
            (
                Vec3::new(-0.5 * c, 0.5 * c, -1e-3),
                Vec3::new(0.02, -0.03, 0.1),
                1e-6,
            ),
            (
                Vec3::new(0.1 * c, -0.85 * c, 0.0),
                Vec3::new(-0.05, 0.01, 0.0),
                1e-6,
            ),
            (
                Vec3::new(0.96 * c, 0.05 * c, 0.0),
                Vec3::new(0.001, 0.002, 0.0),
                1e-5,
            ),
            (
                Vec3::new(0.0, -1.02 * c, 0.0),
                Vec3::new(0.0, 0.01, 0.0),
                1e-5,
            ),
        ];
        let mut worst = 0.0f64;
        for (d, rate, bound) in cases {
            let rates = (rate, Vec3::new(1e-3, -2e-3, 150.0));
            let bodies = pair_state(
                &model,
                (mi, mj),
                d,
                Vec3::new(1e-3, -2e-3, 0.4),
                40.0,
                rates,
            );
            let check = check_jacobian(&b, &model, &bodies).expect("analytic");
            println!("d {d:?}, d' {rate:?}: {check}");
            assert!(check.worst < bound, "d {d:?}, d' {rate:?}: {check}");
            worst = worst.max(check.worst);
        }
        println!("journal bearing: worst relative difference {worst:.1e}");
        // Control: the Jacobian of a bearing with a 10 % larger clearance is caught.
        let other = JournalBearing::new(
            "main",
            mi,
            mj,
            JournalBearingProperties {
                clearance: 1.1e-3,
                ..*b.properties()
            },
        )
        .unwrap();
        let bodies = pair_state(
            &model,
            (mi, mj),
            Vec3::new(0.3 * c, 0.2 * c, 0.0),
            Vec3::zeros(),
            40.0,
            (Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.0, 0.0, 150.0)),
        );
        let bad = check_jacobian(&MixedJacobian::new(&b, &other), &model, &bodies).unwrap();
        assert!(bad.worst > 1e-2, "a wrong Jacobian passes: {bad}");
    }

    /// Parameters out of range are refused with the element's name.
    #[test]
    fn bad_parameters_are_refused() {
        let p = JournalBearingProperties::new(0.029, 0.024, 0.0, 0.01);
        let e = JournalBearing::new("mb1", MarkerId(0), MarkerId(1), p).unwrap_err();
        assert!(
            e.to_string()
                .contains("journal bearing \"mb1\": radial clearance"),
            "{e}"
        );
        let p = JournalBearingProperties {
            asperity_onset: 0.995,
            ..JournalBearingProperties::new(0.029, 0.024, 4e-5, 0.01)
        };
        assert!(JournalBearing::new("mb1", MarkerId(0), MarkerId(1), p).is_err());
        let p = JournalBearingProperties::new(0.029, f64::NAN, 4e-5, 0.01);
        assert!(JournalBearing::new("mb1", MarkerId(0), MarkerId(1), p).is_err());
    }
}
