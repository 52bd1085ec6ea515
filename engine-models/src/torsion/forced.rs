//! Critical speeds, phase-vector sums and forced response (seed 001 §4.3 C-E).
//!
//! **Excitation.** Cylinder `j` (throw at station `s_j`, firing `φ_j` after cylinder 1) with
//! the torque harmonic `c_q` of order `q` ([`super::excitation`]) puts the complex torque
//! `F_{s_j} = w_j c_q e^(−i q φ_j)` on its station (`w_j` a per-cylinder scale, 1 for a
//! healthy engine); a response phasor `x` means the motion `Re[x e^(i q α)]`, `α` the crank
//! angle of cylinder 1 (at constant speed `α = Ω_e t`, so the forcing frequency is `q Ω_e`).
//!
//! **Phase-vector sum** of mode `s` at order `q`: `Σ_j θ_{s_j} e^(−i q φ_j)` with the mode's
//! relative amplitudes `θ` (free end = 1, as the Holzer table). A critical is *major* when
//! the order is a multiple of `n_cyl / 2` (every cylinder in phase; orders 3, 6, 9, 12 of the
//! four-stroke six), *minor* otherwise.
//!
//! **Damping.** The model's dampers (`C` of [`TorsionModel::damping_matrix`]) plus the modal
//! damping of the crank modes, `ζ = 1/(2 M)` with the dynamic magnifier `M` of
//! [`EngineLayout::crank_mode_magnifier`]: `C_modal = M_mass Φ_c diag(2 ζ ω) Φ_cᵀ M_mass` over
//! the mass-normalized crank modes `Φ_c` (those from [`EngineLayout::first_crank_mode`]),
//! which damps exactly those modes and leaves the others' modal damping unchanged.
//!
//! **Forced response two ways.** (a) The thesis's equilibrium-amplitude method: the modal
//! static deflection `θ_e = |Σ θ F| / (ω_s² Σ J θ²)` of mode `s` (free-end amplitude), times
//! the dynamic magnifier at resonance; over speed, each mode's `θ_e` times its magnification
//! `1 / (1 − r² + 2 i ζ_s r)`, `r = Ω / ω_s`, summed over the modes (modal superposition with
//! each mode's own `ζ_s = φ_sᵀ C φ_s / 2ω_s`, the coupling between modes through a
//! non-proportional `C` neglected). (b) The full damped harmonic solution
//! `(K − Ω² M + i Ω C) x = F`. Shaft `i`'s nominal stress is `16 |T_i| / (π d³)` with the
//! elastic torque `T_i = k_i (x_i − x_{i+1})`.

use super::{EngineLayout, Mode, TorsionModel};
use crate::orders::Phasor;
use faer::Mat;
use faer::linalg::solvers::Solve;

/// Whether order `q` is a major order of a four-stroke engine of `cylinders` evenly firing
/// cylinders (a multiple of `cylinders / 2`).
pub fn is_major_order(order: f64, cylinders: usize) -> bool {
    let step = cylinders as f64 / 2.0;
    let m = order / step;
    (m - m.round()).abs() < 1e-9 && m.round() >= 1.0
}

/// `e^(−i q φ)`.
fn delay(order: f64, phi: f64) -> Phasor {
    Phasor::from_polar(1.0, -order * phi)
}

/// The phase-vector sum `Σ_j θ_{s_j} e^(−i q φ_j)` of the station amplitudes `shape` at the
/// cylinders of `layout` at order `q`.
pub fn vector_sum(shape: &[f64], layout: &EngineLayout, order: f64) -> Phasor {
    layout
        .cylinder_station
        .iter()
        .zip(&layout.firing)
        .fold(Phasor::ZERO, |acc, (&s, &phi)| {
            acc + delay(order, phi) * shape[s]
        })
}

/// The forcing of order `q` with the cylinder harmonic `c` (N m) and per-cylinder scales
/// `weights`: the complex torque at every station, N m.
pub fn order_forcing(
    model: &TorsionModel,
    layout: &EngineLayout,
    order: f64,
    c: Phasor,
    weights: &[f64],
) -> Vec<Phasor> {
    let mut f = vec![Phasor::ZERO; model.len()];
    for ((&s, &phi), &w) in layout
        .cylinder_station
        .iter()
        .zip(&layout.firing)
        .zip(weights)
    {
        f[s] += c * delay(order, phi) * w;
    }
    f
}

fn c_div(a: Phasor, b: Phasor) -> Phasor {
    let d = b.re * b.re + b.im * b.im;
    Phasor::new(
        (a.re * b.re + a.im * b.im) / d,
        (a.im * b.re - a.re * b.im) / d,
    )
}

/// A mode's relative amplitudes with the free end (station 0) at 1.
pub fn relative_amplitudes(mode: &Mode) -> Vec<f64> {
    let lead = mode.shape[0];
    mode.shape.iter().map(|v| v / lead).collect()
}

/// One critical speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CriticalSpeed {
    /// Mode index (ascending, of the model as given).
    pub mode: usize,
    /// The mode's circular frequency, rad/s.
    pub omega_rad_s: f64,
    /// The mode's frequency, Hz.
    pub frequency_hz: f64,
    /// Order (excitations per crank revolution).
    pub order: f64,
    /// Engine speed, rpm: `60 ω / (2π q)`.
    pub rpm: f64,
    /// "major" or "minor".
    pub kind: &'static str,
    /// `|Σ θ e^(−i q φ)|` of the relative amplitudes (free end 1).
    pub vector_sum: f64,
}

/// The critical speeds of the elastic modes at orders 0.5, 1, ..., `max_order` inside
/// `[rpm_min, rpm_max]`, by rpm.
pub fn critical_speeds(
    modes: &[Mode],
    layout: &EngineLayout,
    max_order: f64,
    rpm_min: f64,
    rpm_max: f64,
) -> Vec<CriticalSpeed> {
    let mut out = Vec::new();
    let n_cyl = layout.firing.len();
    for (s, mode) in modes.iter().enumerate().filter(|(_, m)| !m.rigid) {
        let rel = relative_amplitudes(mode);
        let k_max = (2.0 * max_order).round() as usize;
        for k in 1..=k_max {
            let q = k as f64 / 2.0;
            let rpm = super::critical_speed_rpm(mode.omega_rad_s, q);
            if rpm < rpm_min || rpm > rpm_max {
                continue;
            }
            out.push(CriticalSpeed {
                mode: s,
                omega_rad_s: mode.omega_rad_s,
                frequency_hz: mode.frequency_hz,
                order: q,
                rpm,
                kind: if is_major_order(q, n_cyl) {
                    "major"
                } else {
                    "minor"
                },
                vector_sum: vector_sum(&rel, layout, q).amplitude(),
            });
        }
    }
    out.sort_by(|a, b| a.rpm.total_cmp(&b.rpm));
    out
}

/// The damping matrix with the crank modes' modal damping (module docs), N m s/rad.
pub fn damping_with_crank_modes(
    model: &TorsionModel,
    modes: &[Mode],
    layout: &EngineLayout,
) -> Mat<f64> {
    let n = model.len();
    let mut c = model.damping_matrix();
    let zeta = 0.5 / layout.crank_mode_magnifier;
    for mode in modes.iter().skip(layout.first_crank_mode) {
        let g = 2.0 * zeta * mode.omega_rad_s;
        for i in 0..n {
            for j in 0..n {
                c[(i, j)] +=
                    g * model.inertia[i] * mode.shape[i] * mode.shape[j] * model.inertia[j];
            }
        }
    }
    c
}

/// Each mode's damping ratio `ζ_s = φ_sᵀ C φ_s / (2 ω_s)` (mass-normalized `φ`; 0 for a
/// rigid-body mode).
pub fn modal_damping_ratios(modes: &[Mode], c: &Mat<f64>) -> Vec<f64> {
    modes
        .iter()
        .map(|m| {
            if m.rigid || m.omega_rad_s == 0.0 {
                return 0.0;
            }
            let n = m.shape.len();
            let mut q = 0.0;
            for i in 0..n {
                for j in 0..n {
                    q += m.shape[i] * c[(i, j)] * m.shape[j];
                }
            }
            q / (2.0 * m.omega_rad_s)
        })
        .collect()
}

/// The full damped harmonic solution `(K − Ω² M + i Ω C) x = F` at the forcing frequency
/// `omega` (rad/s), by faer's partial-pivoting LU of the real `2n × 2n` form
/// `[[K − Ω²M, −ΩC], [ΩC, K − Ω²M]] [xr; xi] = [Fr; Fi]`. Angles in rad.
pub fn harmonic_response(
    model: &TorsionModel,
    c: &Mat<f64>,
    omega: f64,
    force: &[Phasor],
) -> Vec<Phasor> {
    let n = model.len();
    let k = model.stiffness_matrix();
    let w2 = omega * omega;
    let a = Mat::from_fn(2 * n, 2 * n, |r, s| {
        let (i, j) = (r % n, s % n);
        let real = k[(i, j)] - if i == j { w2 * model.inertia[i] } else { 0.0 };
        let imag = omega * c[(i, j)];
        match (r < n, s < n) {
            (true, true) | (false, false) => real,
            (true, false) => -imag,
            (false, true) => imag,
        }
    });
    let mut rhs = Mat::from_fn(
        2 * n,
        1,
        |r, _| {
            if r < n { force[r].re } else { force[r - n].im }
        },
    );
    a.partial_piv_lu().solve_in_place(rhs.as_mut());
    (0..n)
        .map(|i| Phasor::new(rhs[(i, 0)], rhs[(i + n, 0)]))
        .collect()
}

/// Modal superposition with each mode's dynamic magnification (module docs, method (a) over
/// speed): `x = Σ_s φ_s (φ_sᵀ F) / (ω_s² − Ω² + 2 i ζ_s ω_s Ω)` over the mass-normalized
/// modes; a rigid-body mode (ω = 0) enters undamped, `φ (φᵀF) / (−Ω²)` (use it with Ω > 0).
/// `zeta` from [`modal_damping_ratios`].
pub fn modal_response(modes: &[Mode], zeta: &[f64], omega: f64, force: &[Phasor]) -> Vec<Phasor> {
    let n = force.len();
    let mut x = vec![Phasor::ZERO; n];
    for (m, &z) in modes.iter().zip(zeta) {
        let f = (0..n).fold(Phasor::ZERO, |a, i| a + force[i] * m.shape[i]);
        let den = Phasor::new(
            m.omega_rad_s * m.omega_rad_s - omega * omega,
            2.0 * z * m.omega_rad_s * omega,
        );
        let q = c_div(f, den);
        for (xi, si) in x.iter_mut().zip(&m.shape) {
            *xi += q * *si;
        }
    }
    x
}

/// Elastic shaft torques `k_i (x_i − x_{i+1})`, N m (referred), of a response.
pub fn shaft_torques(model: &TorsionModel, x: &[Phasor]) -> Vec<Phasor> {
    model
        .shaft_stiffness
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let d = x[i] + x[i + 1] * -1.0;
            d * k
        })
        .collect()
}

/// Nominal stress amplitudes `16 |T| / (π d³)` of each shaft, Pa (None without a diameter).
pub fn shaft_stresses(model: &TorsionModel, x: &[Phasor]) -> Vec<Option<f64>> {
    shaft_torques(model, x)
        .iter()
        .enumerate()
        .map(|(i, t)| model.nominal_stress_pa(i, t.amplitude()))
        .collect()
}

/// The thesis's equilibrium-amplitude estimate at one critical speed (Table 4.10).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EquilibriumAmplitude {
    /// Mode index.
    pub mode: usize,
    /// Order.
    pub order: f64,
    /// Critical speed, rpm.
    pub rpm: f64,
    /// Cylinder harmonic amplitude `|c_q|` at that speed, N m.
    pub cylinder_torque: f64,
    /// `|Σ θ e^(−iqφ)|`, relative amplitudes (free end 1).
    pub vector_sum: f64,
    /// `Σ J θ²` of the relative amplitudes, kg m².
    pub modal_inertia: f64,
    /// Equilibrium amplitude at the free end `θ_e = |c_q| ΣA / (ω² Σ J θ²)`, rad.
    pub equilibrium_rad: f64,
    /// Dynamic magnifier used, `1/(2ζ_s)`.
    pub magnifier: f64,
    /// Resonant amplitude at the free end, `M θ_e`, rad.
    pub resonant_rad: f64,
    /// Nominal stress amplitude at resonance per shaft, Pa (None without a diameter).
    pub stress_pa: Vec<Option<f64>>,
}

/// [`EquilibriumAmplitude`] of mode `s` at order `q`, with the cylinder harmonic amplitude
/// `c_q` (N m) at the critical speed and the damping ratio `zeta` of the mode.
pub fn equilibrium_amplitude(
    model: &TorsionModel,
    modes: &[Mode],
    s: usize,
    layout: &EngineLayout,
    order: f64,
    c_q: f64,
    zeta: f64,
) -> EquilibriumAmplitude {
    let mode = &modes[s];
    let rel = relative_amplitudes(mode);
    let sum = vector_sum(&rel, layout, order).amplitude();
    let modal_inertia: f64 = rel.iter().zip(&model.inertia).map(|(t, j)| j * t * t).sum();
    let w2 = mode.omega_rad_s * mode.omega_rad_s;
    let theta_e = c_q * sum / (w2 * modal_inertia);
    let magnifier = 0.5 / zeta;
    let resonant = magnifier * theta_e;
    let x: Vec<Phasor> = rel.iter().map(|t| Phasor::new(resonant * t, 0.0)).collect();
    EquilibriumAmplitude {
        mode: s,
        order,
        rpm: super::critical_speed_rpm(mode.omega_rad_s, order),
        cylinder_torque: c_q,
        vector_sum: sum,
        modal_inertia,
        equilibrium_rad: theta_e,
        magnifier,
        resonant_rad: resonant,
        stress_pa: shaft_stresses(model, &x),
    }
}

/// The damped harmonic response of one order over a speed sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OrderResponse {
    /// Order.
    pub order: f64,
    /// Engine speeds, rpm.
    pub rpm: Vec<f64>,
    /// Cylinder harmonic amplitude `|c_q|` at each speed, N m.
    pub cylinder_torque: Vec<f64>,
    /// Angle amplitude at every station at each speed, rad (`[speed][station]`).
    pub amplitude_rad: Vec<Vec<f64>>,
    /// Largest nominal shaft stress amplitude at each speed, Pa.
    pub max_stress_pa: Vec<f64>,
    /// The shaft carrying it at each speed.
    pub max_stress_shaft: Vec<usize>,
}

impl OrderResponse {
    /// Index of the speed with the largest stress.
    pub fn peak(&self) -> usize {
        self.max_stress_pa
            .iter()
            .enumerate()
            .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b })
            .0
    }
}

/// The damped harmonic response ([`harmonic_response`]) of order `order` at the speeds
/// `rpm`, every cylinder driven by `torque`'s harmonic at that speed
/// ([`super::excitation::CylinderTorque::harmonic_at_speed`]) times its weight.
pub fn order_sweep(
    model: &TorsionModel,
    layout: &EngineLayout,
    c: &Mat<f64>,
    torque: &super::excitation::CylinderTorque,
    order: f64,
    rpm: &[f64],
    weights: &[f64],
) -> OrderResponse {
    let mut out = OrderResponse {
        order,
        rpm: rpm.to_vec(),
        cylinder_torque: Vec::with_capacity(rpm.len()),
        amplitude_rad: Vec::with_capacity(rpm.len()),
        max_stress_pa: Vec::with_capacity(rpm.len()),
        max_stress_shaft: Vec::with_capacity(rpm.len()),
    };
    for &n in rpm {
        let omega_e = n * std::f64::consts::PI / 30.0;
        let cq = torque.harmonic_at_speed(order, omega_e);
        let f = order_forcing(model, layout, order, cq, weights);
        let x = harmonic_response(model, c, order * omega_e, &f);
        let (shaft, stress) = shaft_stresses(model, &x)
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (i, s)))
            .fold((0, 0.0), |b, (i, s)| if s > b.1 { (i, s) } else { b });
        out.cylinder_torque.push(cq.amplitude());
        out.amplitude_rad
            .push(x.iter().map(|v| v.amplitude()).collect());
        out.max_stress_pa.push(stress);
        out.max_stress_shaft.push(shaft);
    }
    out
}
