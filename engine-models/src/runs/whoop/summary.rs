//! The summary of a clutch-whoop run: the lever mode, the whoop found in the response, the
//! release bearing's contact and the solver's counters (what `clutch-whoop` writes to
//! `summary.json`, and what a sweep's outputs are read from).

use super::{WHOOP_BAND, WhoopEstimate, WhoopRun, orders_near, whoop_frequency, whoop_intensity};
use crate::engine::EngineSpec;
use crate::runs::report::SolverReport;

/// What a clutch-whoop run reports (`summary.json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct WhoopSummary {
    /// The engine description's name.
    pub engine: String,
    /// The governed (set) speed of the case, rpm.
    pub rpm_governed: f64,
    /// Mean crank speed over the analysis window, rpm.
    pub mean_speed_rpm: f64,
    /// With the seed's palliative on the lever.
    pub fix: bool,
    /// The release lever's natural frequency from the linear analysis, Hz.
    pub release_lever_natural_frequency_hz: f64,
    /// The clutch's modes on its rig (linear analysis), below 2 kHz.
    pub clutch_modes: Vec<super::ClutchMode>,
    /// The whoop frequency found in the response ([`super::whoop_frequency`]), Hz.
    pub whoop_frequency_hz: f64,
    /// `whoop_frequency_hz / release_lever_natural_frequency_hz − 1`.
    pub whoop_error_relative: f64,
    /// The strongest line of the lever response, Hz.
    pub strongest_response_line_hz: f64,
    /// Largest |H| (cable end per face motion) within ±10 % of 260 Hz, the seed's band.
    pub lever_response_near_260_hz: Option<f64>,
    /// The lines of |H| in the band: (Hz, |H|).
    pub frequency_response_lines: Vec<(f64, f64)>,
    /// Whoop intensity ([`super::whoop_intensity`]): the largest lever response line within
    /// ±10 % of the lever mode, cable end, mm (true line amplitude); what
    /// `whoop_intensity.png` plots.
    pub whoop_intensity_mm: Option<f64>,
    /// Engine orders within 10 % of the whoop frequency.
    pub orders_near_whoop: Vec<f64>,
    /// The largest release-bearing contact force over the run, N.
    pub impact_force_peak_n: f64,
    /// The smallest contact force while the pedal is held, N.
    pub impact_force_min_n: f64,
    /// The fraction of output samples with the contact open.
    pub contact_separated_fraction: f64,
    /// Contact: separations (force from positive to zero) and their re-impacts.
    pub contact: ContactEvents,
    /// The run's time line.
    pub schedule: super::Schedule,
    #[serde(flatten)]
    /// Wall time and the solver's counters.
    pub solver: SolverReport,
}

/// The release bearing's contact over the run and over the hold.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ContactEvents {
    /// Separations (the force falling from positive to zero) over the whole run.
    pub separations: usize,
    /// Separations while the pedal is held (the analysis window).
    pub separations_held: usize,
    /// The largest force within 2 ms after a re-impact (zero back to positive), N; `None`
    /// when the contact never separates.
    pub peak_reimpact_force_n: Option<f64>,
    /// The largest force while held, N.
    pub held_force_max_n: f64,
    /// The smallest force while held, N.
    pub held_force_min_n: f64,
}

/// The release bearing's separations and re-impacts of a run.
pub fn contact_events(run: &WhoopRun) -> ContactEvents {
    let s = &run.signals;
    let w = run.case.schedule().window;
    let f = &s.contact_force;
    let (mut separations, mut separations_held, mut peak) = (0, 0, None::<f64>);
    for k in 1..f.len() {
        if f[k - 1] > 0.0 && f[k] <= 0.0 {
            separations += 1;
            if s.t[k] >= w.0 && s.t[k] <= w.1 {
                separations_held += 1;
            }
        }
        if f[k - 1] <= 0.0 && f[k] > 0.0 {
            let m = (k..f.len())
                .take_while(|&j| s.t[j] <= s.t[k] + 0.002)
                .map(|j| f[j])
                .fold(0.0, f64::max);
            peak = Some(peak.map_or(m, |p| p.max(m)));
        }
    }
    let held = || {
        s.t.iter()
            .zip(f)
            .filter(|(t, _)| **t >= w.0 && **t <= w.1)
            .map(|(_, f)| *f)
    };
    ContactEvents {
        separations,
        separations_held,
        peak_reimpact_force_n: peak,
        held_force_max_n: held().fold(f64::MIN, f64::max),
        held_force_min_n: held().fold(f64::MAX, f64::min),
    }
}

/// The summary of a whoop run (what `clutch-whoop` writes to `summary.json`) and its whoop
/// estimate: `f_lever` is the lever's natural frequency and `clutch_modes` the clutch's modes
/// from [`super::clutch_modes`].
pub fn summarize(
    spec: &EngineSpec,
    run: &WhoopRun,
    f_lever: f64,
    clutch_modes: Vec<super::ClutchMode>,
) -> anyhow::Result<(WhoopSummary, WhoopEstimate)> {
    let est = whoop_frequency(run, WHOOP_BAND)?;
    let s = &run.signals;
    let w = run.case.schedule().window;
    let held: Vec<f64> =
        s.t.iter()
            .zip(&s.contact_force)
            .filter(|(t, _)| **t >= w.0 && **t <= w.1)
            .map(|(_, f)| *f)
            .collect();
    let peak = s.contact_force.iter().copied().fold(0.0, f64::max);
    let separated = s.contact_force.iter().filter(|f| **f <= 0.0).count() as f64
        / s.contact_force.len().max(1) as f64;
    let stats = run.statistics;
    Ok((
        WhoopSummary {
            engine: spec.name.clone(),
            rpm_governed: run.case.rpm,
            mean_speed_rpm: est.mean_rpm,
            fix: run.case.fix,
            release_lever_natural_frequency_hz: f_lever,
            clutch_modes,
            whoop_frequency_hz: est.frequency_hz,
            whoop_error_relative: est.frequency_hz / f_lever - 1.0,
            strongest_response_line_hz: est.peak_line_hz,
            lever_response_near_260_hz: est.response_near(260.0),
            frequency_response_lines: est.lines_h.clone(),
            whoop_intensity_mm: whoop_intensity(&est, f_lever),
            orders_near_whoop: orders_near(est.mean_rpm, est.frequency_hz, 0.1),
            impact_force_peak_n: peak,
            impact_force_min_n: held.iter().copied().fold(f64::MAX, f64::min),
            contact_separated_fraction: separated,
            contact: contact_events(run),
            schedule: run.case.schedule(),
            solver: SolverReport::new(&stats, run.wall_time_s),
        },
        est,
    ))
}
