//! The weak-cylinder detector (seed 001 §4.3, "Method for detecting misfuel"): the phases
//! (and amplitudes) of the speed's orders ½, 1 and 1½ against the signature each cylinder
//! would leave, from the mass-elastic model's transfer function.
//!
//! **Signatures.** A weak cylinder `k` (gauge pressure times `1 − r`) changes its torque by
//! `−r T_gas` (the gas torque is linear in the gauge pressure), so at order `q` the speed at
//! the pickup changes by `r u_{k,q}` with
//! `u_{k,q} = i q Ω · H_{p,s_k}(q Ω) · (−λ g_q e^(−i q φ_k))`: `H` the damped receptance of the
//! chain from cylinder `k`'s station to the pickup (rad per N m,
//! [`crate::torsion::forced::harmonic_response`]), `g_q` one cylinder's gas-torque harmonic
//! (the calibrated cylinder of [`crate::torsion::excitation`]) and `λ` the load scale,
//! fitted to the measured order 3 (the first major order: seed 001, "the amplitude of the
//! lowest major harmonic order always reflects the average IMEP"). At 1500 rpm the coupling
//! mode (186 rad/s) lies between orders 1 (157 rad/s) and 1½ (236 rad/s), which turns the
//! order-1 and order-1½ signatures by tens of degrees from a rigid crank's `−i q φ_k`.
//!
//! **Measurement.** `S_q` from [`super::teeth::speed_orders`], less the healthy engine's
//! own content at that order (the model's response to six equal cylinders: nearly zero at
//! the three orders, the crank being stiff).
//!
//! **Noise** (`../shared/genset.md`), as a covariance of the six real components of
//! `(S_½, S_1, S_1½)`: the fixed cylinder imbalance `σ_i² Σ_j U_j U_jᵀ` (every cylinder slightly
//! weak or strong: `U_j` the stacked `u_j`); the cycle-to-cycle variation and the trigger
//! jitter from the record itself (the scatter of the per-cycle phasors over the cycles,
//! divided by their number); and at order 1 only, the wheel's fixed errors (run-out `a` and
//! tooth pitch errors `σ_p`: `Ω² (a²/2 + 2σ_p²/Z)` per component; whole cycles keep them out
//! of the half orders). The signature itself is uncertain by a fraction `δ` (the pressure
//! shape and the transfer function): `(δ r |u_{k,q}|)²/2` per component.
//!
//! **Decision.** A Bayesian choice between "healthy" (prior ½) and "cylinder `k` weak" (prior
//! 1/12 each, `r` uniform on (0, 1]): the evidence of `k` is `∫ N(S; r U_k, Σ + Σ_δ(r)) dr`
//! (on a grid of `r`), that of "healthy" `N(S; 0, Σ)`. The decision is the most probable
//! hypothesis when its posterior reaches [`Detector::decide_at`]; below it the detector
//! refuses (`weak_cylinder: None`), since the noise allows more than one reading. The
//! thesis's own rule (per order, the cylinders whose marks lie nearest the measured vector;
//! the cylinder named at all three orders) is reported beside it as a vote.

use super::synth::ToothNoise;
use super::teeth::{ToothRecord, speed_orders};
use crate::orders::Phasor;
use crate::torsion::excitation::CylinderTorque;
use crate::torsion::forced::{damping_with_crank_modes, harmonic_response, order_forcing};
use crate::torsion::{EngineLayout, TorsionModel};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::f64::consts::PI;

/// The orders the detector reads.
pub const ORDERS: [f64; 3] = [0.5, 1.0, 1.5];

/// The first major order of a six-cylinder four-stroke, used for the load scale.
pub const LOAD_ORDER: f64 = 3.0;

/// The detector: the mass-elastic model and the noise it expects.
#[derive(Debug, Clone)]
pub struct Detector {
    /// The chain (as given, with the grid spring).
    pub model: TorsionModel,
    /// Its engine.
    pub layout: EngineLayout,
    /// Damping with the crank modes' modal damping.
    pub damping: Mat<f64>,
    /// One healthy cylinder's torque (gas and inertia) at the rated speed.
    pub torque: CylinderTorque,
    /// The noise of the data.
    pub noise: ToothNoise,
    /// Relative uncertainty `δ` of a signature (0.2: two plausible burn laws calibrated to
    /// the same power differ by 3 % in amplitude and 4-8° (7-14 % as a vector) in the gas
    /// harmonics of orders ½-1½, `docs/genset-torsion.md`; the rest allows for the transfer
    /// function).
    pub model_error: f64,
    /// Posterior probability a decision needs (0.99).
    pub decide_at: f64,
    /// The least reduction the "weak" hypotheses hold (0.05): a weak cylinder's prior is
    /// uniform on `[min_reduction, 1]`; below it a cylinder is within the spread of a healthy
    /// engine (three times genset.md's 1.5 % imbalance).
    pub min_reduction: f64,
}

/// One order's reading.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OrderReading {
    /// Order.
    pub order: f64,
    /// Measured speed amplitude, rad/s.
    pub amplitude_rad_s: f64,
    /// Measured phase, degrees (`ω ≈ ω̄ + Σ a cos(q α + ψ)`, α from cylinder 1's firing TDC).
    pub phase_deg: f64,
    /// After removing the healthy engine's content: amplitude, rad/s.
    pub residual_amplitude_rad_s: f64,
    /// ... and phase, degrees.
    pub residual_phase_deg: f64,
    /// Expected phase of each cylinder's weak signature (cylinder 1 first), degrees.
    pub expected_phase_deg: Vec<f64>,
    /// Expected amplitude per unit reduction of each cylinder, rad/s.
    pub expected_amplitude_rad_s: Vec<f64>,
    /// The cylinders (1-based) whose marks lie nearest the measured vector (within 1° of the
    /// nearest, so coinciding marks are named together).
    pub nearest: Vec<usize>,
    /// Angle from the measured vector to the nearest mark, degrees.
    pub miss_deg: f64,
    /// The noise standard deviation of one component of this order, rad/s.
    pub noise_rad_s: f64,
}

/// The detector's answer for one record.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// 0 for a healthy engine, `k` for cylinder `k` weak; None when the noise does not allow
    /// a decision.
    pub weak_cylinder: Option<usize>,
    /// The posterior probability of the decision (of the most probable hypothesis when
    /// refusing).
    pub confidence: f64,
    /// The most probable hypothesis (0 healthy, `k` cylinder `k`), also when refusing.
    pub most_probable: usize,
    /// Posterior probabilities: healthy, then cylinders 1..n.
    pub posterior: Vec<f64>,
    /// Least-squares reduction of each cylinder (cylinder 1 first).
    pub reduction_estimate: Vec<f64>,
    /// Its standard deviation from the noise alone.
    pub reduction_sigma: Vec<f64>,
    /// The load scale `λ` fitted at order 3.
    pub load_scale: f64,
    /// Mean speed, rpm.
    pub mean_speed_rpm: f64,
    /// Whole cycles analysed.
    pub cycles: usize,
    /// The three orders.
    pub orders: Vec<OrderReading>,
    /// The thesis's vote: how many of the three orders name each cylinder (cylinder 1 first).
    pub votes: Vec<usize>,
    /// The cylinder named at all three orders, if exactly one is.
    pub vote_winner: Option<usize>,
}

fn stack(v: &[Phasor]) -> [f64; 6] {
    [v[0].re, v[0].im, v[1].re, v[1].im, v[2].re, v[2].im]
}

fn deg(a: f64) -> f64 {
    a.to_degrees()
}

/// Wrap an angle to (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w == -PI { PI } else { w }
}

/// `log N(s; 0, Σ)` of a 6-vector, or None if Σ is not positive definite.
fn log_normal(s: &[f64; 6], cov: &Mat<f64>) -> Option<f64> {
    let llt = cov.llt(faer::Side::Lower).ok()?;
    let l = llt.L();
    let logdet: f64 = (0..6).map(|i| 2.0 * l[(i, i)].ln()).sum();
    let mut x = Mat::from_fn(6, 1, |i, _| s[i]);
    llt.solve_in_place(x.as_mut());
    let q: f64 = (0..6).map(|i| s[i] * x[(i, 0)]).sum();
    Some(-0.5 * (q + logdet + 6.0 * (2.0 * PI).ln()))
}

impl Detector {
    /// A detector for `model` with its engine `layout`, the healthy cylinder `torque` and the
    /// expected `noise`; `model_error` 0.2 and `decide_at` 0.99.
    pub fn new(
        model: &TorsionModel,
        layout: &EngineLayout,
        torque: CylinderTorque,
        noise: ToothNoise,
    ) -> Result<Self, String> {
        let modes = model
            .natural_modes()
            .map_err(|e| format!("modal analysis of the model: {e}"))?;
        Ok(Detector {
            damping: damping_with_crank_modes(model, &modes, layout),
            model: model.clone(),
            layout: layout.clone(),
            torque,
            noise,
            model_error: 0.2,
            decide_at: 0.99,
            min_reduction: 0.05,
        })
    }

    /// The speed phasor at the pickup (rad/s) for the station torques `f` at order `q` and
    /// engine speed `omega_e`.
    fn pickup_speed(&self, q: f64, omega_e: f64, f: &[Phasor]) -> Phasor {
        let w = q * omega_e;
        let x = harmonic_response(&self.model, &self.damping, w, f);
        x[self.layout.pickup] * Phasor::new(0.0, w)
    }

    /// The gas-only harmonic of one cylinder at order `q`, N m.
    fn gas(&self, q: f64) -> Phasor {
        let k = (2.0 * q).round() as usize;
        self.torque.gas_harmonics[k - 1]
    }

    /// Signatures `u_{k,q}` per unit reduction and unit load scale, `[cylinder][order]`, at
    /// engine speed `omega_e`.
    pub fn signatures(&self, omega_e: f64) -> Vec<Vec<Phasor>> {
        let n = self.layout.firing.len();
        (0..n)
            .map(|k| {
                ORDERS
                    .iter()
                    .map(|&q| {
                        let mut w = vec![0.0; n];
                        w[k] = 1.0;
                        let f = order_forcing(&self.model, &self.layout, q, self.gas(q) * -1.0, &w);
                        self.pickup_speed(q, omega_e, &f)
                    })
                    .collect()
            })
            .collect()
    }

    /// The healthy engine's speed phasor at order `q` with the gas scaled by `lambda`.
    fn healthy(&self, q: f64, omega_e: f64, lambda: f64) -> Phasor {
        let n = self.layout.firing.len();
        let total = self.torque.harmonic_at_speed(q, omega_e);
        let gas = self.gas(q);
        let c = total + gas * (lambda - 1.0);
        let f = order_forcing(&self.model, &self.layout, q, c, &vec![1.0; n]);
        self.pickup_speed(q, omega_e, &f)
    }

    /// The load scale `λ` from the measured order-3 phasor `s3`: least squares of
    /// `s3 = λ G + I` (G the gas part, I the inertia part of the healthy model), clamped to
    /// [0.2, 3].
    fn load_scale(&self, s3: Phasor, omega_e: f64) -> f64 {
        let g =
            self.healthy(LOAD_ORDER, omega_e, 1.0) + self.healthy(LOAD_ORDER, omega_e, 0.0) * -1.0;
        let i = self.healthy(LOAD_ORDER, omega_e, 0.0);
        let d = s3 + i * -1.0;
        let lam = (g.re * d.re + g.im * d.im) / (g.re * g.re + g.im * g.im);
        if lam.is_finite() {
            lam.clamp(0.2, 3.0)
        } else {
            1.0
        }
    }

    /// Read a record. The detector refuses (`weak_cylinder: None`) when the order-3 load fit
    /// lands on its clamp (the record does not look like this engine at this load).
    pub fn detect(&self, rec: &ToothRecord) -> Verdict {
        let mut orders = ORDERS.to_vec();
        orders.push(LOAD_ORDER);
        let so = speed_orders(rec, &orders);
        let omega_e = so.mean;
        let lambda = self.load_scale(so.phasors[3], omega_e);
        let u: Vec<Vec<Phasor>> = self
            .signatures(omega_e)
            .into_iter()
            .map(|v| v.into_iter().map(|p| p * lambda).collect())
            .collect();
        let n_cyl = u.len();
        let measured: Vec<Phasor> = so.phasors[..3].to_vec();
        let baseline: Vec<Phasor> = ORDERS
            .iter()
            .map(|&q| self.healthy(q, omega_e, lambda))
            .collect();
        let residual: Vec<Phasor> = measured
            .iter()
            .zip(&baseline)
            .map(|(&s, &b)| s + b * -1.0)
            .collect();
        let s = stack(&residual);
        // Noise covariance.
        let us: Vec<[f64; 6]> = u.iter().map(|v| stack(v)).collect();
        let mut cov = Mat::<f64>::zeros(6, 6);
        let si2 = self.noise.imbalance.powi(2);
        for uj in &us {
            for a in 0..6 {
                for b in 0..6 {
                    cov[(a, b)] += si2 * uj[a] * uj[b];
                }
            }
        }
        let nc = so.per_cycle.len();
        if nc >= 4 {
            let per: Vec<[f64; 6]> = so.per_cycle.iter().map(|p| stack(&p[..3])).collect();
            let mean: Vec<f64> = (0..6)
                .map(|a| per.iter().map(|p| p[a]).sum::<f64>() / nc as f64)
                .collect();
            for p in &per {
                for a in 0..6 {
                    for b in 0..6 {
                        cov[(a, b)] +=
                            (p[a] - mean[a]) * (p[b] - mean[b]) / ((nc - 1) as f64 * nc as f64);
                    }
                }
            }
        } else {
            let sc2 = self.noise.cycle_variation.powi(2) / nc.max(1) as f64;
            for uj in &us {
                for a in 0..6 {
                    for b in 0..6 {
                        cov[(a, b)] += sc2 * uj[a] * uj[b];
                    }
                }
            }
        }
        let wheel = omega_e
            * omega_e
            * (0.5 * self.noise.runout.powi(2)
                + 2.0 * self.noise.pitch_error.powi(2) / rec.teeth as f64);
        cov[(2, 2)] += wheel;
        cov[(3, 3)] += wheel;
        // The healthy engine's own content is as uncertain as a signature (δ of it).
        for (o, b) in baseline.iter().enumerate() {
            let v = 0.5 * (self.model_error * b.amplitude()).powi(2);
            cov[(2 * o, 2 * o)] += v;
            cov[(2 * o + 1, 2 * o + 1)] += v;
        }
        // A floor against a singular covariance: 1e-9 of its largest diagonal entry.
        let big = (0..6).map(|a| cov[(a, a)]).fold(0.0, f64::max).max(1e-30);
        for a in 0..6 {
            cov[(a, a)] += 1e-9 * big;
        }
        // Least-squares reductions with the noise covariance.
        let llt = cov.llt(faer::Side::Lower).ok();
        let solve = |v: &[f64; 6]| -> [f64; 6] {
            let mut x = Mat::from_fn(6, 1, |i, _| v[i]);
            if let Some(l) = &llt {
                l.solve_in_place(x.as_mut());
            }
            std::array::from_fn(|i| x[(i, 0)])
        };
        let sw = solve(&s);
        let dot = |a: &[f64; 6], b: &[f64; 6]| (0..6).map(|i| a[i] * b[i]).sum::<f64>();
        let (mut r_hat, mut r_sig) = (vec![0.0; n_cyl], vec![0.0; n_cyl]);
        for k in 0..n_cyl {
            let uk = &us[k];
            let info = dot(uk, &solve(uk));
            r_hat[k] = dot(uk, &sw) / info;
            r_sig[k] = 1.0 / info.sqrt();
        }
        // Evidence of each hypothesis.
        let mut log_ev = vec![log_normal(&s, &cov).unwrap_or(f64::NEG_INFINITY) + (0.5f64).ln()];
        let grid = 400;
        for k in 0..n_cyl {
            let mut terms = Vec::with_capacity(grid);
            for g in 0..grid {
                let r0 = self.min_reduction;
                let r = r0 + (1.0 - r0) * (g as f64 + 0.5) / grid as f64;
                let mut c = cov.clone();
                for (o, p) in u[k].iter().enumerate() {
                    let v = 0.5
                        * (self.model_error * r * n_cyl as f64 / (n_cyl as f64 - r)
                            * p.amplitude())
                        .powi(2);
                    c[(2 * o, 2 * o)] += v;
                    c[(2 * o + 1, 2 * o + 1)] += v;
                }
                // The order-3 fit saw the weak cylinder too: its λ is (n − r)/n of the
                // healthy cylinders' load.
                let scale = r * n_cyl as f64 / (n_cyl as f64 - r);
                let d: [f64; 6] = std::array::from_fn(|i| s[i] - scale * us[k][i]);
                terms.push(log_normal(&d, &c).unwrap_or(f64::NEG_INFINITY));
            }
            let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let sum: f64 = terms.iter().map(|t| (t - m).exp()).sum::<f64>() / grid as f64;
            log_ev.push(m + sum.ln() + (0.5 / n_cyl as f64).ln());
        }
        let m = log_ev.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let total: f64 = log_ev.iter().map(|l| (l - m).exp()).sum();
        let posterior: Vec<f64> = log_ev.iter().map(|l| (l - m).exp() / total).collect();
        let (best, p_best) = posterior
            .iter()
            .copied()
            .enumerate()
            .fold((0, -1.0), |b, (i, p)| if p > b.1 { (i, p) } else { b });
        // Per-order readings and the thesis's vote.
        let mut votes = vec![0usize; n_cyl];
        let readings: Vec<OrderReading> = ORDERS
            .iter()
            .enumerate()
            .map(|(o, &q)| {
                let expected: Vec<f64> = u.iter().map(|v| v[o].phase()).collect();
                let miss: Vec<f64> = expected
                    .iter()
                    .map(|e| wrap(e - residual[o].phase()).abs())
                    .collect();
                let least = miss.iter().copied().fold(f64::MAX, f64::min);
                let nearest: Vec<usize> = (0..n_cyl)
                    .filter(|&k| miss[k] <= least + 1f64.to_radians())
                    .map(|k| k + 1)
                    .collect();
                for &k in &nearest {
                    votes[k - 1] += 1;
                }
                OrderReading {
                    order: q,
                    amplitude_rad_s: measured[o].amplitude(),
                    phase_deg: deg(measured[o].phase()),
                    residual_amplitude_rad_s: residual[o].amplitude(),
                    residual_phase_deg: deg(residual[o].phase()),
                    expected_phase_deg: expected.iter().map(|&e| deg(e)).collect(),
                    expected_amplitude_rad_s: u.iter().map(|v| v[o].amplitude()).collect(),
                    nearest,
                    miss_deg: deg(least),
                    noise_rad_s: (0.5 * (cov[(2 * o, 2 * o)] + cov[(2 * o + 1, 2 * o + 1)])).sqrt(),
                }
            })
            .collect();
        let winners: Vec<usize> = (0..n_cyl)
            .filter(|&k| votes[k] == 3)
            .map(|k| k + 1)
            .collect();
        let plausible = lambda > 0.2 && lambda < 3.0;
        Verdict {
            weak_cylinder: (p_best >= self.decide_at && plausible).then_some(best),
            confidence: p_best,
            most_probable: best,
            posterior,
            reduction_estimate: r_hat,
            reduction_sigma: r_sig,
            load_scale: lambda,
            mean_speed_rpm: omega_e * 30.0 / PI,
            cycles: rec.cycles(),
            orders: readings,
            votes,
            vote_winner: (winners.len() == 1).then(|| winners[0]),
        }
    }
}
