//! The seed-000 modal comparison of a mounted-engine description: its quiescent modes at the
//! chosen mount positions, the mount positions identified from the measured frequencies
//! (Table 3), and the modes there against Tables 3 and 4 (eq 1), for `summary.json`.

use super::identify::{InertiaBounds, MountFit, PositionBounds, identify_mounts_and_inertia_with};
use super::modal::{
    MEASURED_DAMPING_HZ, MEASURED_FREQUENCIES_HZ, MountedMode, RigidEngine, SEED_MODEL_DAMPING_HZ,
    SEED_MODEL_FREQUENCIES_HZ, quiescent_modes, rigid_engine_frequencies, rigid_engine_model,
};
use crate::block::MountSpec;
use crate::mounted::{MountedEngineSpec, Params};
use mbd_core::linear::rms_fractional_error;
use std::collections::BTreeMap;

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
    /// The six modes at the identified positions.
    pub modes: Vec<ModeReport>,
    /// The six modes at the description's chosen positions.
    pub modes_at_chosen_positions: Vec<ModeReport>,
    /// Table 3's measured frequencies, Hz.
    pub measured_frequencies_hz: Vec<f64>,
    /// Table 4's measured damping, Hz (`ζ f`).
    pub measured_damping_hz: Vec<f64>,
    /// The seed's own optimized model, Tables 3 and 4: frequencies and damping (`ζ f`), Hz.
    pub seed_model_hz: SeedModel,
    /// Eq 1 on the frequencies at the identified positions (a fit; the seed's 0.021).
    pub modal_frequency_rms_error: f64,
    /// Eq 1 on the frequencies at the chosen positions (before the fit).
    pub chosen_positions_frequency_rms_error: f64,
    /// Eq 1 on the damping (`ζ f`) at the identified positions: a prediction (the seed's
    /// 0.16 was fitted).
    pub modal_damping_rms_error: f64,
    /// Identified position per mount, m.
    pub identified_mount_positions_m: BTreeMap<String, [f64; 3]>,
    /// Per mount and axis, whether the identified coordinate sits on its bound.
    pub on_bound: BTreeMap<String, [bool; 3]>,
    /// The bounds, per mount: (lower corner, upper corner), m.
    pub bounds_m: BTreeMap<String, ([f64; 3], [f64; 3])>,
    /// Model evaluations of the fit.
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

/// The seed's optimized model's modal figures (Tables 3-4), for comparison.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeedModel {
    /// Frequencies, Hz (eq 1 against the measured: 0.021).
    pub frequencies: Vec<f64>,
    /// Damping `ζ f`, Hz (eq 1: 0.16).
    pub damping: Vec<f64>,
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
/// train, a test of `engine-models/tests/mount_modes.rs`), the rear pair mirrored, within
/// [`PositionBounds::heavy_duty_inline_six`], every frequency weighted alike. Returns the
/// report and the mounts at the identified positions.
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
    let names: Vec<&str> = set.mounts.iter().map(|m| m.name.as_str()).collect();
    if names != ["mount_rl", "mount_rr", "mount_front"] {
        return Err(format!(
            "the modal identification's bounds are for the mounts mount_rl, mount_rr, \
             mount_front in that order; the description has {names:?}"
        ));
    }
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
    let bounds = PositionBounds::heavy_duty_inline_six();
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
        true,
        inertia,
        &MEASURED_FREQUENCIES_HZ,
        &[1.0; 6],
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
    let freq = |m: &[MountedMode]| m.iter().take(6).map(|m| m.frequency_hz).collect::<Vec<_>>();
    let damping: Vec<f64> = fit.modes.iter().take(6).map(|m| m.damping_hz).collect();
    let names = || set.mounts.iter().map(|m| m.name.clone());
    let report = ModalReport {
        params,
        gravity,
        modes: reports(&fit.modes, &identified),
        modes_at_chosen_positions: reports(&chosen, &set.mounts),
        measured_frequencies_hz: MEASURED_FREQUENCIES_HZ.to_vec(),
        measured_damping_hz: MEASURED_DAMPING_HZ.to_vec(),
        seed_model_hz: SeedModel {
            frequencies: SEED_MODEL_FREQUENCIES_HZ.to_vec(),
            damping: SEED_MODEL_DAMPING_HZ.to_vec(),
        },
        modal_frequency_rms_error: rms_fractional_error(
            &MEASURED_FREQUENCIES_HZ,
            &freq(&fit.modes),
        ),
        chosen_positions_frequency_rms_error: rms_fractional_error(
            &MEASURED_FREQUENCIES_HZ,
            &freq(&chosen),
        ),
        modal_damping_rms_error: rms_fractional_error(&MEASURED_DAMPING_HZ, &damping),
        identified_mount_positions_m: names().zip(fit.positions.iter().copied()).collect(),
        on_bound: names().zip(fit.on_bound.iter().copied()).collect(),
        bounds_m: names()
            .zip(
                bounds
                    .boxes
                    .iter()
                    .map(|(lo, hi)| ((*lo).into(), (*hi).into())),
            )
            .collect(),
        fit_evaluations: fit.fit.evaluations,
        inertia_fitted: inertia.is_some(),
        inertia_scale: fit.inertia_scale,
        inertia_on_bound: fit.inertia_on_bound,
        inertia_kg_m2: scaled_inertia(set.inertia.inertia, fit.inertia_scale),
    };
    Ok((report, identified))
}
