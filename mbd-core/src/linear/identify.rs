//! Modal identification: model parameters fitted to measured natural frequencies.
//!
//! Given a model that depends on parameters `p` (mount positions, inertias, stiffnesses:
//! anything the caller builds the model from) and measured natural frequencies `f_i`,
//! [`fit_modal_frequencies`] finds the `p` within bounds that minimizes the weighted
//! least-squares fractional error
//!
//! ```text
//! S(p) = Σ_i ( w_i (f_i(p) − f_i,exp) / f_i,exp )²,      lower_k ≤ p_k ≤ upper_k
//! ```
//!
//! where `f_i(p)` is the undamped natural frequency of the `i`-th lowest oscillating mode of
//! the model linearized about its static equilibrium ([`super::static_equilibrium`],
//! [`super::modes`]); modes are paired with the measurements by their order in frequency, as
//! in a modal test that reports "mode 1, 2, …".
//!
//! **Solver.** Levenberg-Marquardt (the MINPACK algorithm, Moré 1978, through the
//! `levenberg-marquardt` crate) on unbounded internal variables `u` with
//! `p = lo + (hi − lo)(1 + sin u)/2`, the bound transformation of MINUIT (James, *MINUIT
//! Reference Manual*, CERN D506, §1.3): every trial point lies within the bounds, and a
//! parameter the data push out of its range comes to rest on the bound (reported by
//! [`FrequencyFit::on_bound`]). The Jacobian `∂r/∂u` is by central differences of the
//! frequencies (each evaluation is a static equilibrium and an eigenproblem: analytic
//! derivatives of eigenvalues with respect to a model parameter would need the model's
//! construction differentiated). The problem may be underdetermined (more parameters
//! than frequencies); the MINPACK trust region then returns one of the minimizers, near the
//! start: report it as *a* fit, not *the* installation.

use super::{LinearError, ModalAnalysis, modes, static_equilibrium};
use crate::model::Model;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra034::{DMatrix, DVector, Dyn, Owned};

/// One parameter to identify: its name, the value to start from and the bounds a real
/// installation allows (units are the caller's: what the model builder takes).
#[derive(Debug, Clone, PartialEq)]
pub struct FitParameter {
    /// Name, for reports (e.g. `"mount_front.x"`).
    pub name: String,
    /// Starting value; must lie within the bounds.
    pub initial: f64,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound (greater than `lower`).
    pub upper: f64,
}

impl FitParameter {
    /// A parameter `name` starting at `initial` within `[lower, upper]`.
    pub fn new(name: impl Into<String>, initial: f64, lower: f64, upper: f64) -> Self {
        FitParameter {
            name: name.into(),
            initial,
            lower,
            upper,
        }
    }
}

/// The result of a frequency fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyFit {
    /// Identified parameter values, in the order given.
    pub values: Vec<f64>,
    /// Whether each identified value sits on a bound (within 1e-6 of its range).
    pub on_bound: Vec<bool>,
    /// The model's frequencies at the identified values, Hz (as many as measured).
    pub frequencies_hz: Vec<f64>,
    /// The model's frequencies at the starting values, Hz.
    pub initial_frequencies_hz: Vec<f64>,
    /// [`rms_fractional_error`] at the identified values.
    pub rms_fractional_error: f64,
    /// [`rms_fractional_error`] at the starting values.
    pub initial_rms_fractional_error: f64,
    /// Model evaluations (static equilibrium plus eigenproblem) spent.
    pub evaluations: usize,
    /// Why the solver stopped (MINPACK's termination reason).
    pub termination: String,
}

/// Why a fit could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// A parameter, measurement or weight is unusable.
    #[error("modal fit: {0}")]
    Input(String),
    /// The model could not be built or analysed at the starting values.
    #[error("modal fit: the model at the starting values: {0}")]
    Start(String),
    /// The model could not be built or analysed at the values the solver ended at.
    #[error("modal fit: the model at the fitted values: {0}")]
    End(String),
}

/// The weighted fractional residual given to every measurement at a trial point where the
/// model cannot be built or analysed: far above any real misfit (a frequency off by a factor
/// of a thousand), so the trust region rejects the point and shrinks.
pub const PENALTY: f64 = 1e3;

/// The RMS fractional error of eq 1 of Hoffman and Dowling (2001, Part II):
/// `sqrt(Σ (Y_exp − Y)² / Σ Y_exp²)` over paired entries. `NaN` if the lengths differ or
/// the measurements are all zero.
pub fn rms_fractional_error(measured: &[f64], model: &[f64]) -> f64 {
    if measured.len() != model.len() {
        return f64::NAN;
    }
    let num: f64 = measured
        .iter()
        .zip(model)
        .map(|(e, y)| (e - y).powi(2))
        .sum();
    let den: f64 = measured.iter().map(|e| e * e).sum();
    if den == 0.0 {
        return f64::NAN;
    }
    (num / den).sqrt()
}

/// The lowest `n` oscillating (not rigid, damping ratio below 1) undamped natural
/// frequencies of a modal analysis, Hz, ascending; `None` if it has fewer.
pub fn lowest_frequencies(analysis: &ModalAnalysis, n: usize) -> Option<Vec<f64>> {
    let mut f: Vec<f64> = analysis
        .modes
        .iter()
        .filter(|m| !m.rigid_body && m.damping_ratio < 1.0)
        .map(|m| m.frequency_hz)
        .collect();
    f.sort_by(f64::total_cmp);
    (f.len() >= n).then(|| f[..n].to_vec())
}

/// The `n` lowest oscillating frequencies of `model` about its static equilibrium at t = 0.
pub fn equilibrium_frequencies(model: &Model, n: usize) -> Result<Vec<f64>, LinearError> {
    let point = static_equilibrium(model, 0.0)?;
    let analysis = modes(model, &point)?;
    lowest_frequencies(&analysis, n).ok_or_else(|| {
        LinearError::Eigen(format!(
            "the model has fewer than {n} oscillating modes ({} modes, {} degrees of freedom)",
            analysis.modes.len(),
            analysis.dof
        ))
    })
}

/// Fit `parameters` so that the model `build` makes has the measured frequencies (module
/// docs). `build` turns parameter values into a model; `weights` (one per measurement,
/// positive) say how much each frequency counts. A parameter set at which the model cannot
/// be built or analysed is a failed trial point: its residuals are [`PENALTY`] each, so the
/// solver rejects the step and shortens it; it is an error only at the start
/// ([`FitError::Start`]) or at the end ([`FitError::End`]).
pub fn fit_modal_frequencies<F>(
    build: F,
    parameters: &[FitParameter],
    measured_hz: &[f64],
    weights: &[f64],
) -> Result<FrequencyFit, FitError>
where
    F: Fn(&[f64]) -> Result<Model, String>,
{
    let n = measured_hz.len();
    fit_frequencies(
        |p| {
            let model = build(p)?;
            equilibrium_frequencies(&model, n).map_err(|e| e.to_string())
        },
        parameters,
        measured_hz,
        weights,
    )
}

/// [`fit_modal_frequencies`] for any `evaluate` that maps parameter values to the model's
/// frequencies, Hz (as many as measured, paired in order).
pub fn fit_frequencies<F>(
    evaluate: F,
    parameters: &[FitParameter],
    measured_hz: &[f64],
    weights: &[f64],
) -> Result<FrequencyFit, FitError>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, String>,
{
    check_input(parameters, measured_hz, weights)?;
    let bounds: Vec<(f64, f64)> = parameters.iter().map(|p| (p.lower, p.upper)).collect();
    let start: Vec<f64> = parameters.iter().map(|p| p.initial).collect();
    let initial = evaluate(&start).map_err(FitError::Start)?;
    if initial.len() != measured_hz.len() {
        return Err(FitError::Start(format!(
            "the model gave {} frequencies for {} measurements",
            initial.len(),
            measured_hz.len()
        )));
    }
    // A start on a bound sits where the sine transformation has zero slope, and the
    // difference quotient would freeze it there: start 1e-4 of the range inside instead.
    let u0 = DVector::from_iterator(
        start.len(),
        start.iter().zip(&bounds).map(|(&p, &(lo, hi))| {
            let margin = 1e-4 * (hi - lo);
            internal(p.clamp(lo + margin, hi - margin), (lo, hi))
        }),
    );
    let problem = Problem {
        evaluate: &evaluate,
        bounds: &bounds,
        measured: measured_hz,
        weights,
        u: u0,
        evaluations: std::cell::Cell::new(1),
    };
    let (problem, report) = LevenbergMarquardt::new().minimize(problem);
    let values: Vec<f64> = problem
        .u
        .iter()
        .zip(&bounds)
        .map(|(&u, &b)| external(u, b))
        .collect();
    let frequencies = evaluate(&values).map_err(FitError::End)?;
    let on_bound = values
        .iter()
        .zip(&bounds)
        .map(|(&v, &(lo, hi))| (v - lo).min(hi - v) <= 1e-6 * (hi - lo))
        .collect();
    Ok(FrequencyFit {
        rms_fractional_error: rms_fractional_error(measured_hz, &frequencies),
        initial_rms_fractional_error: rms_fractional_error(measured_hz, &initial),
        frequencies_hz: frequencies,
        initial_frequencies_hz: initial,
        on_bound,
        values,
        evaluations: problem.evaluations.get() + 1,
        termination: format!("{:?}", report.termination),
    })
}

fn check_input(p: &[FitParameter], measured: &[f64], weights: &[f64]) -> Result<(), FitError> {
    let bad = |m: String| Err(FitError::Input(m));
    if p.is_empty() {
        return bad("no parameters to fit".into());
    }
    if measured.is_empty() {
        return bad("no measured frequencies".into());
    }
    if weights.len() != measured.len() {
        return bad(format!(
            "{} weights for {} measured frequencies",
            weights.len(),
            measured.len()
        ));
    }
    for (i, (&f, &w)) in measured.iter().zip(weights).enumerate() {
        if !(f.is_finite() && f > 0.0) {
            return bad(format!(
                "measured frequency {} is {f} Hz; expected > 0",
                i + 1
            ));
        }
        if !(w.is_finite() && w > 0.0) {
            return bad(format!("weight {} is {w}; expected > 0", i + 1));
        }
    }
    for q in p {
        if !(q.lower.is_finite() && q.upper.is_finite() && q.lower < q.upper) {
            return bad(format!(
                "parameter \"{}\": bounds [{}, {}]; expected finite lower < upper",
                q.name, q.lower, q.upper
            ));
        }
        if !(q.initial >= q.lower && q.initial <= q.upper) {
            return bad(format!(
                "parameter \"{}\": starting value {} outside its bounds [{}, {}]",
                q.name, q.initial, q.lower, q.upper
            ));
        }
    }
    Ok(())
}

/// `u` with `external(u) = p` (MINUIT's transformation; the principal branch).
fn internal(p: f64, (lo, hi): (f64, f64)) -> f64 {
    (2.0 * (p - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0).asin()
}

/// `p = lo + (hi − lo)(1 + sin u)/2`.
fn external(u: f64, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * 0.5 * (1.0 + u.sin())
}

/// Central-difference step in the internal variables (rad of `u`): about the cube root of
/// the round-off of the frequencies, which come from an eigenproblem solved to ~1e-14.
const DU: f64 = 1e-5;

struct Problem<'a, F> {
    evaluate: &'a F,
    bounds: &'a [(f64, f64)],
    measured: &'a [f64],
    weights: &'a [f64],
    u: DVector<f64>,
    evaluations: std::cell::Cell<usize>,
}

impl<F> Problem<'_, F>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, String>,
{
    /// Weighted fractional residuals at internal variables `u` ([`PENALTY`] each where the
    /// model fails there).
    fn residuals_at(&self, u: &DVector<f64>) -> Option<DVector<f64>> {
        let p: Vec<f64> = u
            .iter()
            .zip(self.bounds)
            .map(|(&u, &b)| external(u, b))
            .collect();
        self.evaluations.set(self.evaluations.get() + 1);
        let failed = || Some(DVector::from_element(self.measured.len(), PENALTY));
        let Ok(f) = (self.evaluate)(&p) else {
            return failed();
        };
        if f.len() != self.measured.len() || f.iter().any(|v| !v.is_finite()) {
            return failed();
        }
        Some(DVector::from_iterator(
            f.len(),
            f.iter()
                .zip(self.measured)
                .zip(self.weights)
                .map(|((f, e), w)| w * (f - e) / e),
        ))
    }
}

impl<F> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, F>
where
    F: Fn(&[f64]) -> Result<Vec<f64>, String>,
{
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.u)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let (m, n) = (self.measured.len(), self.u.len());
        let mut j = DMatrix::zeros(m, n);
        for k in 0..n {
            let mut up = self.u.clone();
            let mut um = self.u.clone();
            up[k] += DU;
            um[k] -= DU;
            let (rp, rm) = (self.residuals_at(&up)?, self.residuals_at(&um)?);
            j.set_column(k, &((rp - rm) / (2.0 * DU)));
        }
        Some(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two masses in a chain on springs k1 (to ground) and k2: frequencies in closed form.
    fn chain_hz(k1: f64, k2: f64) -> Vec<f64> {
        let (m1, m2) = (2.0, 1.0);
        // det([k1+k2 − m1 w², −k2; −k2, k2 − m2 w²]) = 0
        let a = m1 * m2;
        let b = -((k1 + k2) * m2 + k2 * m1);
        let c = k1 * k2;
        let d = (b * b - 4.0 * a * c).sqrt();
        let w2 = [(-b - d) / (2.0 * a), (-b + d) / (2.0 * a)];
        w2.iter()
            .map(|w| w.sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Two stiffnesses from two frequencies: a determined problem, recovered to the
    /// solver's tolerance (MINPACK's default xtol 1e-8 relative on the internal variables;
    /// 1e-6 relative on the stiffness leaves margin for the sin transformation).
    #[test]
    fn a_determined_problem_recovers_its_parameters() {
        let truth = [3.0e4, 1.2e4];
        let measured = chain_hz(truth[0], truth[1]);
        let fit = fit_frequencies(
            |p| Ok(chain_hz(p[0], p[1])),
            &[
                FitParameter::new("k1", 1.0e4, 1.0e3, 1.0e5),
                FitParameter::new("k2", 2.0e4, 1.0e3, 1.0e5),
            ],
            &measured,
            &[1.0, 1.0],
        )
        .unwrap();
        for (v, t) in fit.values.iter().zip(truth) {
            assert!((v / t - 1.0).abs() < 1e-6, "{fit:?}");
        }
        assert!(fit.rms_fractional_error < 1e-9, "{fit:?}");
        assert!(fit.initial_rms_fractional_error > 0.1);
        assert_eq!(fit.on_bound, vec![false, false]);
    }

    /// A target the bounds do not allow: the parameter comes to rest on its bound.
    #[test]
    fn an_unreachable_target_ends_on_the_bound() {
        let measured = chain_hz(3.0e4, 1.2e4);
        let fit = fit_frequencies(
            |p| Ok(chain_hz(p[0], 1.2e4)),
            &[FitParameter::new("k1", 1.0e4, 1.0e3, 2.0e4)],
            &measured,
            &[1.0, 1.0],
        )
        .unwrap();
        assert_eq!(fit.on_bound, vec![true], "{fit:?}");
        assert!((fit.values[0] - 2.0e4).abs() < 1e-6 * 2.0e4, "{fit:?}");
        assert!(fit.rms_fractional_error < fit.initial_rms_fractional_error);
    }

    /// A region where the model cannot be built (here k1 > 5e4) is stepped around, not an
    /// error: the fit still recovers the truth inside the good region.
    #[test]
    fn a_failed_trial_point_shortens_the_step() {
        let truth = [3.0e4, 1.2e4];
        let measured = chain_hz(truth[0], truth[1]);
        let fit = fit_frequencies(
            |p| {
                if p[0] > 5.0e4 {
                    Err("no model here".into())
                } else {
                    Ok(chain_hz(p[0], p[1]))
                }
            },
            &[
                FitParameter::new("k1", 4.9e4, 1.0e3, 1.0e6),
                FitParameter::new("k2", 2.0e4, 1.0e3, 1.0e5),
            ],
            &measured,
            &[1.0, 1.0],
        )
        .unwrap();
        for (v, t) in fit.values.iter().zip(truth) {
            assert!((v / t - 1.0).abs() < 1e-6, "{fit:?}");
        }
    }

    #[test]
    fn bad_input_is_refused_with_its_reason() {
        let f = |_: &[f64]| Ok(vec![1.0]);
        let p = [FitParameter::new("a", 5.0, 0.0, 1.0)];
        let e = fit_frequencies(f, &p, &[1.0], &[1.0]).unwrap_err();
        assert!(e.to_string().contains("outside its bounds"), "{e}");
        let p = [FitParameter::new("a", 0.5, 0.0, 1.0)];
        let e = fit_frequencies(f, &p, &[1.0], &[1.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("2 weights for 1"), "{e}");
        let e = fit_frequencies(f, &p, &[-1.0], &[1.0]).unwrap_err();
        assert!(e.to_string().contains("expected > 0"), "{e}");
    }

    #[test]
    fn the_rms_fractional_error_is_eq_1() {
        // sqrt((0.1² + 0.2²) / (1² + 2²)) = 0.1
        let e = rms_fractional_error(&[1.0, 2.0], &[1.1, 1.8]);
        assert!((e - 0.1).abs() < 1e-15);
        assert!(rms_fractional_error(&[1.0], &[1.0, 2.0]).is_nan());
    }
}
