//! Synthesized tooth-timing data (development data): the genset simulated in the time
//! domain ([`crate::torsion::time_domain`]) with a weak cylinder and the noise sources of
//! `../shared/genset.md`, turned into the edge times a toothed wheel on the pickup station
//! would give.

use super::teeth::ToothRecord;
use crate::torsion::excitation::{GensetCylinder, PressureTable, SliderCrank};
use crate::torsion::forced::damping_with_crank_modes;
use crate::torsion::time_domain::{CylinderPressure, GensetSim, PickupHistory};
use crate::torsion::{EngineLayout, TorsionModel};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::f64::consts::PI;

/// The noise of real tooth-timing data (`../shared/genset.md`), each a standard deviation
/// except the run-out (an amplitude).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothNoise {
    /// Fixed cylinder-to-cylinder imbalance of the gauge pressure, fraction (1.5 %).
    pub imbalance: f64,
    /// Cycle-to-cycle variation of each cylinder's combustion, fraction per cycle (1.5 %).
    pub cycle_variation: f64,
    /// Fixed tooth pitch errors, rad (0.01°).
    pub pitch_error: f64,
    /// Once-per-revolution run-out of the wheel, amplitude, rad (0.02°).
    pub runout: f64,
    /// Trigger jitter of each edge time, s (1 µs).
    pub jitter: f64,
    /// Timer resolution, s (0.1 µs, a 10 MHz timer).
    pub resolution: f64,
}

impl ToothNoise {
    /// The values of `../shared/genset.md`.
    pub fn genset() -> Self {
        ToothNoise {
            imbalance: 0.015,
            cycle_variation: 0.015,
            pitch_error: 0.01f64.to_radians(),
            runout: 0.02f64.to_radians(),
            jitter: 1e-6,
            resolution: 1e-7,
        }
    }

    /// No noise at all (exact edge times, no rounding).
    pub fn none() -> Self {
        ToothNoise {
            imbalance: 0.0,
            cycle_variation: 0.0,
            pitch_error: 0.0,
            runout: 0.0,
            jitter: 0.0,
            resolution: 0.0,
        }
    }
}

/// One synthesized case.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthCase {
    /// The weak cylinder (1-based, as numbered from the free end) and its reduction `r`
    /// (gauge pressure times `1 − r`); None for a healthy engine.
    pub weak: Option<(usize, f64)>,
    /// Teeth on the wheel.
    pub teeth: usize,
    /// Whole 720° cycles in the file.
    pub cycles: usize,
    /// RNG seed (every random draw of the case comes from it).
    pub seed: u64,
    /// Noise.
    pub noise: ToothNoise,
}

/// The simulation settings of [`synthesize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthSettings {
    /// Time simulated before the record starts, s (the grid mode, 15 % of critical at
    /// 4.2 Hz, decays by e^−7.7 in 2 s).
    pub settle: f64,
    /// RK4 step, degrees of crank angle.
    pub step_deg: f64,
}

impl Default for SynthSettings {
    fn default() -> Self {
        SynthSettings {
            settle: 2.0,
            step_deg: 0.25,
        }
    }
}

/// Build the time-domain genset for a case: every cylinder's gauge scale `(1 + ε_c)` with the
/// fixed imbalance `ε_c ~ N(0, imbalance²)`, times `1 − r` on the weak one, and a combustion
/// scale `1 + η` per cylinder and cycle, `η ~ N(0, cycle_variation²)`.
#[allow(clippy::too_many_arguments)]
pub fn genset_sim(
    model: &TorsionModel,
    layout: &EngineLayout,
    crank: &SliderCrank,
    cylinder: &GensetCylinder,
    motored: &PressureTable,
    fmep: f64,
    weak: Option<(usize, f64)>,
    noise: &ToothNoise,
    cycles_total: usize,
    rng: &mut impl Rng,
) -> GensetSim {
    let modes = model.natural_modes().expect("the genset's modes");
    let damping = damping_with_crank_modes(model, &modes, layout);
    let n_cyl = layout.firing.len();
    let imb = Normal::new(0.0, noise.imbalance.max(0.0)).expect("finite σ");
    let ccv = Normal::new(0.0, noise.cycle_variation.max(0.0)).expect("finite σ");
    let cylinders = (0..n_cyl)
        .map(|c| {
            let mut gauge = 1.0 + imb.sample(rng);
            if let Some((k, r)) = weak
                && k == c + 1
            {
                gauge *= 1.0 - r;
            }
            CylinderPressure {
                gauge,
                per_cycle: (0..cycles_total).map(|_| 1.0 + ccv.sample(rng)).collect(),
            }
        })
        .collect();
    GensetSim {
        model: model.clone(),
        layout: layout.clone(),
        damping,
        crank: *crank,
        motored: motored.clone(),
        fired: cylinder.table.clone(),
        cylinders,
        friction_torque: fmep * cylinder.model.displacement() / (4.0 * PI),
        speed: layout.speed,
    }
}

/// The time at which the recorded pickup angle reaches `target` (rad), by cubic Hermite
/// interpolation (angle and speed) in the step that brackets it and bisection; `from` is a
/// step index at or before the crossing, advanced and returned.
fn crossing(h: &PickupHistory, target: f64, from: &mut usize) -> Option<f64> {
    while *from + 1 < h.angle.len() && h.angle[*from + 1] < target {
        *from += 1;
    }
    let i = *from;
    if i + 1 >= h.angle.len() || h.angle[i] > target {
        return None;
    }
    let (t0, t1) = (h.t[i], h.t[i + 1]);
    let dt = t1 - t0;
    let (a0, a1, w0, w1) = (h.angle[i], h.angle[i + 1], h.speed[i], h.speed[i + 1]);
    let hermite = |s: f64| {
        let (h00, h10) = ((1.0 + 2.0 * s) * (1.0 - s).powi(2), s * (1.0 - s).powi(2));
        let (h01, h11) = (s * s * (3.0 - 2.0 * s), s * s * (s - 1.0));
        h00 * a0 + h10 * dt * w0 + h01 * a1 + h11 * dt * w1
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if hermite(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(t0 + 0.5 * (lo + hi) * dt)
}

/// Synthesize the tooth record of `case` from the simulation `sim` (built by [`genset_sim`]
/// with the same RNG): the wheel's teeth sit at `j 2π/Z + e_j` on the pickup station, with
/// fixed pitch errors `e ~ N(0, pitch_error²)` and the run-out `runout · sin(2π j/Z + ψ)`
/// (random phase); each edge is captured at the time the station's angle reaches its tooth,
/// plus jitter `N(0, jitter²)`, rounded to the timer resolution, from a random origin.
/// The record starts at the first 720° boundary after `settings.settle`.
pub fn synthesize(
    sim: &GensetSim,
    case: &SynthCase,
    settings: &SynthSettings,
    rng: &mut impl Rng,
) -> ToothRecord {
    let (_, t_start) = record_start(sim.speed, settings.settle);
    let t_end = t_start + (case.cycles as f64 + 0.05) * 4.0 * PI / sim.speed;
    let history = sim.run(t_end, t_start - 0.01, settings.step_deg);
    edges_from_history(&history, sim.speed, settings.settle, case, rng)
}

/// The crank angle (rad, a 720° boundary) and the time at the synchronous speed `speed`
/// (rad/s) where a record settled for `settle` s starts.
pub fn record_start(speed: f64, settle: f64) -> (f64, f64) {
    let cycle = 4.0 * PI;
    let start_angle = (speed * settle / cycle).ceil() * cycle;
    (start_angle, start_angle / speed)
}

/// The edge times of [`synthesize`] from any simulated history of the pickup station's
/// absolute angle and speed (the lumped time domain or a multibody run), covering the
/// record that starts at [`record_start`]; the wheel's errors, the jitter, the resolution and
/// the origin drawn from `rng` as there.
pub fn edges_from_history(
    history: &PickupHistory,
    speed: f64,
    settle: f64,
    case: &SynthCase,
    rng: &mut impl Rng,
) -> ToothRecord {
    let z = case.teeth;
    let noise = &case.noise;
    let pitch = Normal::new(0.0, noise.pitch_error.max(0.0)).expect("finite σ");
    let jitter = Normal::new(0.0, noise.jitter.max(0.0)).expect("finite σ");
    let tooth_error: Vec<f64> = {
        let psi: f64 = rng.random_range(0.0..2.0 * PI);
        (0..z)
            .map(|j| {
                pitch.sample(rng) + noise.runout * (2.0 * PI * j as f64 / z as f64 + psi).sin()
            })
            .collect()
    };
    let (start_angle, t_start) = record_start(speed, settle);
    let origin: f64 = rng.random_range(0.0..1.0);
    let mut from = 0;
    let edges = 2 * z * case.cycles + 1;
    let mut times = Vec::with_capacity(edges);
    for j in 0..edges {
        let target = start_angle + j as f64 * 2.0 * PI / z as f64 + tooth_error[j % z];
        let t =
            crossing(history, target, &mut from).expect("the simulated history covers every edge");
        let mut t = t - t_start + origin + jitter.sample(rng);
        if noise.resolution > 0.0 {
            t = (t / noise.resolution).round() * noise.resolution;
        }
        times.push(t);
    }
    ToothRecord { teeth: z, times }
}

/// A seeded RNG for a case (ChaCha-based `StdRng`).
pub fn case_rng(seed: u64) -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(seed)
}
