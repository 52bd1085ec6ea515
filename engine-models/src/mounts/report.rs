//! The modal comparison of a mounted-engine description (seed 000's, for the bundled engine):
//! its quiescent modes at the chosen mount positions, the mount positions identified from
//! the description's measured frequencies (its modal test: Table 3 for the bundled engine),
//! and the modes there against the measured frequencies and damping (Tables 3 and 4, eq 1),
//! for `summary.json`. A description without a modal test gets its modes at the chosen
//! positions and no eq 1 figures.

use super::identify::{InertiaBounds, MountFit, identify_mounts_and_inertia_with};
use super::modal::{
    MountedMode, RigidEngine, quiescent_modes, rigid_engine_frequencies, rigid_engine_model,
};
use crate::block::MountSpec;
use crate::mounted::{ModalFigures, MountedEngineSpec, Params};
use mbd_core::linear::rms_fractional_error;
use std::collections::BTreeMap;

/// A box of mount positions: (lower corner, upper corner), m.
pub type PositionBox = ([f64; 3], [f64; 3]);

/// One quiescent mode for the summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModeReport {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// `ζ f`, Hz (Table 4's form).
    pub damping_hz: f64,
    /// Per mount (by name), the force on the structure along x, y, z, normalized to a
    /// largest component of +1 over the three mounts.
    pub force_signature: BTreeMap<String, [f64; 3]>,
}

/// The modal comparison (module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModalReport {
    /// The parameter set (Tables 1-2).
    pub params: Params,
    /// Whether the modes are about the static equilibrium under gravity.
    pub gravity: bool,
    /// The six modes at the identified positions (at the chosen ones without a modal test).
    pub modes: Vec<ModeReport>,
    /// The six modes at the description's chosen positions.
    pub modes_at_chosen_positions: Vec<ModeReport>,
    /// Where the measured figures come from (none: the description has no modal test, and
    /// every figure below that needs one is none too).
    pub modal_test_source: Option<String>,
    /// The measured frequencies (Table 3), Hz.
    pub measured_frequencies_hz: Option<Vec<f64>>,
    /// The measured damping (Table 4), Hz (`ζ f`).
    pub measured_damping_hz: Option<Vec<f64>>,
    /// A published model's frequencies and damping (`ζ f`), Hz: the seed's own optimized
    /// model of Tables 3 and 4 for the bundled engine.
    pub published_model_hz: Option<ModalFigures>,
    /// Eq 1 on the frequencies at the identified positions (a fit; the seed's 0.021).
    pub modal_frequency_rms_error: Option<f64>,
    /// Eq 1 on the frequencies at the chosen positions (before the fit).
    pub chosen_positions_frequency_rms_error: Option<f64>,
    /// Eq 1 on the damping (`ζ f`) at the identified positions: a prediction (the seed's
    /// 0.16 was fitted).
    pub modal_damping_rms_error: Option<f64>,
    /// Identified position per mount, m.
    pub identified_mount_positions_m: Option<BTreeMap<String, [f64; 3]>>,
    /// Per mount and axis, whether the identified coordinate sits on its bound.
    pub on_bound: Option<BTreeMap<String, [bool; 3]>>,
    /// The bounds, per mount: (lower corner, upper corner), m.
    pub bounds_m: Option<BTreeMap<String, PositionBox>>,
    /// Model evaluations of the fit (0 without a modal test).
    pub fit_evaluations: usize,
    /// Whether Table 1's moments were fitted too ([`modal_report_with`]).
    pub inertia_fitted: bool,
    /// The factors on Table 1's `Ixx`, `Iyy`, `Izz` (all 1 unless fitted).
    pub inertia_scale: [f64; 3],
    /// Whether each factor sits on its bound.
    pub inertia_on_bound: [bool; 3],
    /// Table 1's inertia the modes are computed with, `(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`,
    /// kg m² (the description's unless fitted).
    pub inertia_kg_m2: [f64; 6],
}

/// Table 1's inertia entries `(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)` with the moments multiplied by
/// `scale`, kg m².
pub fn scaled_inertia(inertia: [f64; 6], scale: [f64; 3]) -> [f64; 6] {
    let mut out = inertia;
    for (v, s) in out.iter_mut().zip(scale) {
        *v *= s;
    }
    out
}

fn reports(modes: &[MountedMode], mounts: &[MountSpec]) -> Vec<ModeReport> {
    modes
        .iter()
        .take(6)
        .map(|m| ModeReport {
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            damping_hz: m.damping_hz,
            force_signature: mounts
                .iter()
                .zip(&m.force_signature)
                .map(|(mt, s)| (mt.name.clone(), *s))
                .collect(),
        })
        .collect()
}

/// The modal comparison of `spec` with the parameter set `params` (module docs): the
/// assembled engine as one rigid body on the mounts (the same modes as the locked crank
/// train, a test of `engine-models/tests/mount_modes.rs`), the positions fitted within the
/// boxes of the description's modal test (its first two mounts mirrored if it says so),
/// every frequency weighted alike. Returns the report and the mounts at the identified
/// positions (the chosen ones when the description has no modal test).
pub fn modal_report(
    spec: &MountedEngineSpec,
    params: Params,
    gravity: bool,
) -> Result<(ModalReport, Vec<MountSpec>), String> {
    modal_report_with(spec, params, gravity, None)
}

/// [`modal_report`], with `inertia` Table 1's moments fitted too, within those bounds
/// ([`identify_mounts_and_inertia_with`]); the report then gives the factors and the
/// inertia the modes are computed with.
pub fn modal_report_with(
    spec: &MountedEngineSpec,
    params: Params,
    gravity: bool,
    inertia: Option<InertiaBounds>,
) -> Result<(ModalReport, Vec<MountSpec>), String> {
    let set = spec.params(params);
    let base = RigidEngine::of(spec, params);
    let engine_at = |scale: [f64; 3]| {
        if scale == [1.0; 3] {
            return base.clone();
        }
        let mut i = set.inertia;
        i.inertia = scaled_inertia(i.inertia, scale);
        RigidEngine {
            inertia: i.tensor(),
            ..base.clone()
        }
    };
    let modes_of = |m: &[MountSpec], scale: [f64; 3]| {
        let (model, body) = rigid_engine_model(&engine_at(scale), m, gravity)?;
        quiescent_modes(&model, body, m).map_err(|e| e.to_string())
    };
    let chosen = modes_of(&set.mounts, [1.0; 3])?;
    let names = || set.mounts.iter().map(|m| m.name.clone());
    let Some(test) = &spec.modal_test else {
        if inertia.is_some() {
            return Err(
                "fitting the inertia needs measured modes: the description has no modal_test"
                    .into(),
            );
        }
        let report = ModalReport {
            params,
            gravity,
            modes: reports(&chosen, &set.mounts),
            modes_at_chosen_positions: reports(&chosen, &set.mounts),
            modal_test_source: None,
            measured_frequencies_hz: None,
            measured_damping_hz: None,
            published_model_hz: None,
            modal_frequency_rms_error: None,
            chosen_positions_frequency_rms_error: None,
            modal_damping_rms_error: None,
            identified_mount_positions_m: None,
            on_bound: None,
            bounds_m: None,
            fit_evaluations: 0,
            inertia_fitted: false,
            inertia_scale: [1.0; 3],
            inertia_on_bound: [false; 3],
            inertia_kg_m2: set.inertia.inertia,
        };
        return Ok((report, set.mounts.clone()));
    };
    let bounds = test.bounds_for(set)?;
    let measured = &test.frequencies_hz;
    let n = measured.len();
    // Without gravity the fit evaluates the closed form of the same rigid engine (thousands
    // of evaluations; equal to the framework's modes to 1e-9); the modes reported are the
    // framework's.
    let closed_form = |m: &[MountSpec], scale: [f64; 3]| -> Result<Vec<f64>, String> {
        Ok(rigid_engine_frequencies(&engine_at(scale), m)?
            .into_iter()
            .map(|(f, _)| f)
            .collect())
    };
    let framework = |m: &[MountSpec], scale: [f64; 3]| -> Result<Vec<f64>, String> {
        Ok(modes_of(m, scale)?.iter().map(|m| m.frequency_hz).collect())
    };
    let frequencies_of = |m: &[MountSpec], scale: [f64; 3]| {
        if gravity {
            framework(m, scale)
        } else {
            closed_form(m, scale)
        }
    };
    let fit: MountFit = identify_mounts_and_inertia_with(
        frequencies_of,
        modes_of,
        &set.mounts,
        &bounds,
        test.mirrored,
        inertia,
        measured,
        &vec![1.0; n],
    )
    .map_err(|e| e.to_string())?;
    let identified: Vec<MountSpec> = set
        .mounts
        .iter()
        .zip(&fit.positions)
        .map(|(m, p)| MountSpec {
            position: *p,
            ..m.clone()
        })
        .collect();
    let freq = |m: &[MountedMode]| m.iter().take(n).map(|m| m.frequency_hz).collect::<Vec<_>>();
    let damping: Vec<f64> = fit.modes.iter().take(n).map(|m| m.damping_hz).collect();
    let report = ModalReport {
        params,
        gravity,
        modes: reports(&fit.modes, &identified),
        modes_at_chosen_positions: reports(&chosen, &set.mounts),
        modal_test_source: Some(test.source.clone()),
        measured_frequencies_hz: Some(measured.clone()),
        measured_damping_hz: Some(test.damping_hz.clone()),
        published_model_hz: test.model.clone(),
        modal_frequency_rms_error: Some(rms_fractional_error(measured, &freq(&fit.modes))),
        chosen_positions_frequency_rms_error: Some(rms_fractional_error(measured, &freq(&chosen))),
        modal_damping_rms_error: Some(rms_fractional_error(&test.damping_hz, &damping)),
        identified_mount_positions_m: Some(names().zip(fit.positions.iter().copied()).collect()),
        on_bound: Some(names().zip(fit.on_bound.iter().copied()).collect()),
        bounds_m: Some(
            names()
                .zip(
                    bounds
                        .boxes
                        .iter()
                        .map(|(lo, hi)| ((*lo).into(), (*hi).into())),
                )
                .collect(),
        ),
        fit_evaluations: fit.fit.evaluations,
        inertia_fitted: inertia.is_some(),
        inertia_scale: fit.inertia_scale,
        inertia_on_bound: fit.inertia_on_bound,
        inertia_kg_m2: scaled_inertia(set.inertia.inertia, fit.inertia_scale),
    };
    Ok((report, identified))
}
