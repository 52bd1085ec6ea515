//! Clutch whoop (seed 002 §3.6, Figs 13-15): the seed engine with the clutch release system on
//! its flywheel, run at a set speed (a load calibrated per speed) while the pedal is depressed, held and released; the
//! lever's natural frequency from the linear analysis; and the whoop frequency found in the
//! time-domain response.
//!
//! **Finding the whoop frequency.** At steady running every signal repeats each engine cycle
//! (720°), so the clutch response is a set of lines at the half orders of the crank speed;
//! the lever resonance shows as the envelope of those lines. Over whole cycles of the hold,
//! the complex amplitude of each half order of the lever response `Y_k` and of the flywheel's
//! axial motion at the clutch face `X_k` give the frequency response `H_k = Y_k / X_k` at
//! `f_k = k f_rev / 2`. Near an isolated mode `1/|H|² = c₀ + c₁ f² + c₂ f⁴` exactly (a single
//! degree of freedom), so a weighted least-squares fit of that quadratic in `f²` over the lines
//! within ±30 % of the strongest gives the undamped natural frequency `f_n = (c₀/c₂)^¼` of the
//! oscillator the response rings at: the whoop ("carrier") frequency, found from the response
//! alone, which the tests compare with the modal analysis.

use crate::clutch::{ClutchParts, ClutchSpec, PedalProfile, lever_mode};
use crate::engine::{Combustion, Crankshaft, EngineParts, EngineSpec, shaft_axes};
use crate::orders::{OrderSpectrum, Phasor, Window, order_spectrum_after};
use crate::runs::unwrap::AngleUnwrap;
use crate::runs::whirl::{build_engine, probe_reading, shaft_angle};
use anyhow::Context;
use mbd_core::body::{Body, BodyRef};
use mbd_core::linear::{modes, static_equilibrium};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::results::{CsvSink, ResultSink};
use mbd_core::{Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use std::f64::consts::PI;
use std::path::Path;

mod summary;
pub use summary::{ContactEvents, WhoopSummary, contact_events, summarize};

/// Refuses a clutch override of the pedal's timing (`clutch.pedal.` anything but
/// `clutch.pedal.travel`): a whoop run times the pedal from its speed
/// ([`WhoopCase::schedule`]).
pub fn refuse_pedal_timing(clutch_sets: &[mbd_model::Override]) -> anyhow::Result<()> {
    if let Some(o) = clutch_sets
        .iter()
        .find(|o| o.path.starts_with("clutch.pedal.") && o.path != "clutch.pedal.travel")
    {
        anyhow::bail!(
            "--set {}: the whoop run times the pedal from its speed (engine_models::runs::whoop::WhoopCase::schedule); of the pedal only `clutch.pedal.travel` can be set",
            o.path
        );
    }
    Ok(())
}

/// One whoop run: the engine speed and the clutch variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WhoopCase {
    /// Engine speed, rpm: the load is calibrated for it ([`WhoopCase::engine`]).
    pub rpm: f64,
    /// With the seed's palliative (mass and rubber on the lever).
    pub fix: bool,
    /// Whole engine cycles analysed while the pedal is held down.
    pub cycles: usize,
}

/// The time line of a run, s: the pedal goes down from `depress` to `held`, the analysis
/// window is `window`, the pedal comes up from `window.1` and the run ends at `end`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Schedule {
    /// Start of the depression, s.
    pub depress: f64,
    /// End of the depression, s.
    pub held: f64,
    /// Analysis window (whole cycles while held), s.
    pub window: (f64, f64),
    /// End of the run, s.
    pub end: f64,
}

impl WhoopCase {
    /// The time line: one engine cycle (at least 40 ms) for the start transient, 200 ms to
    /// depress (a quick foot), 200 ms for the depression transient to ring out (the slowest
    /// clutch mode, the release chain on the falling branch of the diaphragm at about 53 Hz
    /// with 3.3 % damping, decays by e⁻² in that time, the lever's within 10 ms), `cycles`
    /// whole cycles held, 60 ms to release, 40 ms after.
    pub fn schedule(&self) -> Schedule {
        let cycle = 120.0 / self.rpm;
        let depress = cycle.max(0.04);
        let held = depress + 0.2;
        let w0 = held + 0.2;
        let w1 = w0 + self.cycles as f64 * cycle + 0.002;
        Schedule {
            depress,
            held,
            window: (w0, w1),
            end: w1 + 0.1,
        }
    }

    /// The clutch `base` (the bundled one: [`ClutchSpec::seed_default`]) with the pedal
    /// profile of [`WhoopCase::schedule`] (the travel is `base`'s) and, for a case with the
    /// fix, `base`'s fix if it has one, else [`crate::clutch::LeverFix::seed_default`].
    pub fn clutch(&self, base: &ClutchSpec) -> ClutchSpec {
        let base = base.clone();
        let s = self.schedule();
        let pedal = PedalProfile {
            depress_start: s.depress,
            depress_time: s.held - s.depress,
            hold_time: s.window.1 - s.held,
            release_time: 0.06,
            travel: base.pedal.travel,
        };
        let fix = base.fix;
        let spec = base.with_pedal(pedal);
        match (self.fix, fix) {
            (false, _) => ClutchSpec { fix: None, ..spec },
            (true, Some(_)) => spec,
            (true, None) => spec.with_fix(),
        }
    }

    /// The engine running at this case's speed: fired on the full trace from the start, no
    /// starter, the load calibrated for this speed ([`EngineSpec::calibrated_load`]: the
    /// cycle-mean gas torque less the friction at `rpm`, the procedure of the seed engine's
    /// 3660 rpm load), and a governor that holds the speed there: full fuel up to `rpm`, none
    /// from 3 % above. At `rpm` the full trace balances the load, so the engine runs the
    /// seed's operating point (the full trace) at every speed of a sweep; the governor only
    /// makes the mean speed settle within a few cycles (the load alone, a water brake, sets a
    /// time constant of about 0.5 s, longer than a whoop run: measured, without it the mean
    /// speed of a 4500 rpm case was still 3 % low in the window and the resonance fit failed
    /// at 3500 and 4500 rpm).
    pub fn engine(&self, spec: &EngineSpec, combustion: &Combustion) -> anyhow::Result<EngineSpec> {
        let mut e = spec.clone();
        e.ignition_time = 0.0;
        e.starter = None;
        e.load = e
            .calibrated_load(combustion, self.rpm)
            .map_err(anyhow::Error::msg)?;
        e.governor = Some(crate::engine::GovernorSpec {
            full_fuel_rpm: self.rpm,
            no_fuel_rpm: 1.03 * self.rpm,
        });
        Ok(e)
    }
}

/// The clutch face frame of the seed engine's flywheel: at the face centre, z along the crank
/// axis (global +x, away from the engine), x up (the lever above the axis).
pub fn face_frame(parts: &EngineParts, flywheel_position: &Vec3, orientation: &Rot3) -> Frame {
    Frame {
        origin: flywheel_position + orientation * parts.face_centre,
        rotation: shaft_axes(),
    }
}

/// The signals of a whoop run.
#[derive(Debug, Clone, Default)]
pub struct WhoopSignals {
    /// Time, s.
    pub t: Vec<f64>,
    /// Crank angle at journal 1 (unwrapped), rad.
    pub crank_angle: Vec<f64>,
    /// Crank speed at journal 1, rad/s.
    pub crank_speed: Vec<f64>,
    /// Axial position of the flywheel's clutch-face centre from its initial position, m.
    pub face_axial: Vec<f64>,
    /// Flywheel nodding at the rim probe, m (as the flywheel-whirl example).
    pub nodding: Vec<f64>,
    /// Release-bearing axial position from its initial position, m (+x: away from the engine).
    pub bearing_axial: Vec<f64>,
    /// Diaphragm finger tips' axial position from their initial position, m.
    pub finger_axial: Vec<f64>,
    /// Lever release angle, rad.
    pub lever_angle: Vec<f64>,
    /// Contact force between release bearing and fingers, N.
    pub contact_force: Vec<f64>,
}

/// A finished (or failed) whoop run.
pub struct WhoopRun {
    /// The case.
    pub case: WhoopCase,
    /// The signals up to the end or the failure.
    pub signals: WhoopSignals,
    /// The clutch's parts (for the lever arm and the modal analysis).
    pub clutch: ClutchSpec,
    /// Solver statistics.
    pub statistics: mbd_core::ida::Statistics,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Why the run stopped early, if it did.
    pub failure: Option<String>,
}

/// The engine with the clutch, compiled, for one case.
pub struct WhoopModel {
    /// The case.
    pub case: WhoopCase,
    /// The compiled model.
    pub model: Model,
    /// The engine's parts.
    pub parts: EngineParts,
    /// The clutch's parts.
    pub clutch_parts: ClutchParts,
    /// The clutch's description (with the case's pedal profile).
    pub clutch: ClutchSpec,
}

/// Build the seed engine (from `engine`, held at the case's speed by [`WhoopCase::engine`]) with
/// the clutch `clutch` (timed and fitted by [`WhoopCase::clutch`]).
pub fn build_whoop(
    engine: &EngineSpec,
    clutch: &ClutchSpec,
    case: WhoopCase,
) -> anyhow::Result<WhoopModel> {
    let combustion = Combustion::seed(engine.n_cylinders()).map_err(anyhow::Error::msg)?;
    let spec = case.engine(engine, &combustion)?;
    let clutch = case.clutch(clutch);
    let mut clutch_parts: Option<ClutchParts> = None;
    let (model, parts) = build_engine(
        &spec,
        Crankshaft::Elastic,
        &combustion,
        case.rpm * PI / 30.0,
        |mb, parts| {
            let fw = mb.body(parts.flywheel);
            let face = face_frame(parts, &fw.position.clone(), &fw.orientation.clone());
            clutch_parts = Some(clutch.add(mb, parts.flywheel, face)?);
            Ok(())
        },
    )?;
    Ok(WhoopModel {
        case,
        model,
        parts,
        clutch_parts: clutch_parts.context("the clutch was not added")?,
        clutch,
    })
}

/// Run a built whoop model through its schedule, sampling every `output_step` s; write the
/// samples to `csv` if given; `progress(t)` after each sample. A solver failure ends the run
/// early with what it had.
pub fn simulate_whoop(
    w: &WhoopModel,
    output_step: f64,
    options: &SimulationOptions,
    csv: Option<&Path>,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<WhoopRun> {
    let (case, model, parts, cp) = (w.case, &w.model, &w.parts, &w.clutch_parts);
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(model, options).context("starting the whoop run")?;
    // The contact force: element and channel (only that element's channels are read).
    let contact_name = format!("{}.force", cp.contact);
    let (contact_element, contact) = model
        .forces()
        .iter()
        .enumerate()
        .find_map(|(i, f)| {
            let k = f.channel_names().iter().position(|n| *n == contact_name)?;
            Some((i, k))
        })
        .with_context(|| format!("no channel {contact_name}"))?;
    let mut sink = match csv {
        Some(p) => {
            let mut s = CsvSink::create(p).with_context(|| format!("creating {}", p.display()))?;
            s.begin(
                &[
                    "time",
                    "crank_angle_rad",
                    "crank_speed_rpm",
                    "face_axial_mm",
                    "nodding_mm",
                    "bearing_axial_mm",
                    "lever_angle_rad",
                    "contact_force_n",
                ]
                .map(String::from),
            )?;
            Some(s)
        }
        None => None,
    };
    let schedule = case.schedule();
    let mut unwrap = AngleUnwrap::default();
    let mut sig = WhoopSignals::default();
    let mut row = Vec::new();
    let mut origin: Option<(f64, f64, f64, f64)> = None;
    let n = (schedule.end / output_step).round() as usize;
    let mut failure = None;
    for k in 0..=n {
        if k > 0
            && let Err(e) = sim.advance_to(k as f64 * output_step)
        {
            failure = Some(format!("the run failed at t = {:.6} s: {e}", sim.t()));
            break;
        }
        let j = sim.body(parts.journals[0]);
        let f = sim.body(parts.flywheel);
        let b = sim.body(cp.bearing);
        let l = sim.body(cp.lever);
        let face = (f.position + f.orientation * parts.face_centre).x;
        let tip = sim.body(cp.fingers).position.x;
        let nod = probe_reading(parts, &f.position, &f.orientation);
        let (f0, n0, b0, p0) = *origin.get_or_insert((face, nod, b.position.x, tip));
        sim.force_element_channel_values(contact_element, &mut row);
        sig.t.push(sim.t());
        sig.crank_angle
            .push(unwrap.update(shaft_angle(&j.orientation)));
        sig.crank_speed.push(j.angular_velocity.x);
        sig.face_axial.push(face - f0);
        sig.nodding.push(nod - n0);
        sig.bearing_axial.push(b.position.x - b0);
        sig.finger_axial.push(tip - p0);
        sig.lever_angle.push(cp.lever_angle(&l.orientation));
        sig.contact_force.push(row[contact]);
        if let Some(s) = sink.as_mut() {
            let last = sig.t.len() - 1;
            s.record(&[
                sig.t[last],
                sig.crank_angle[last],
                sig.crank_speed[last] * 30.0 / PI,
                sig.face_axial[last] * 1e3,
                sig.nodding[last] * 1e3,
                sig.bearing_axial[last] * 1e3,
                sig.lever_angle[last],
                sig.contact_force[last],
            ])?;
        }
        progress(sim.t());
    }
    if let Some(mut s) = sink {
        s.finish()?;
    }
    Ok(WhoopRun {
        case,
        signals: sig,
        clutch: w.clutch.clone(),
        statistics: sim.statistics(),
        wall_time_s: start.elapsed().as_secs_f64(),
        failure,
    })
}

/// Build and run `case` ([`build_whoop`], [`simulate_whoop`]).
pub fn run_whoop(
    engine: &EngineSpec,
    clutch: &ClutchSpec,
    case: WhoopCase,
    output_step: f64,
    options: &SimulationOptions,
    csv: Option<&Path>,
    progress: impl FnMut(f64),
) -> anyhow::Result<WhoopRun> {
    simulate_whoop(
        &build_whoop(engine, clutch, case)?,
        output_step,
        options,
        csv,
        progress,
    )
}

/// A mode of the clutch on its rig.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ClutchMode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Share of the kinetic energy in the lever.
    pub lever_share: f64,
    /// Share in the release bearing.
    pub bearing_share: f64,
}

/// The linear analysis of the clutch: its oscillating modes below 2 kHz and the lever's
/// natural frequency (the lever-dominated mode), on a flywheel turning freely in a revolute
/// bearing, about the static equilibrium with the pedal held at the full travel of `spec`
/// (where the whoop is heard: the seed's 250-270 Hz "depending upon the position of the lever
/// during the clutch pedal travel").
pub fn clutch_modes(
    spec: &ClutchSpec,
    flywheel: &EngineSpec,
) -> anyhow::Result<(f64, Vec<ClutchMode>)> {
    let mut mb = ModelBuilder::new();
    let (i0, i1, i2) = flywheel.flywheel.inertia;
    let base = shaft_axes();
    let fw = mb.add_body(
        Body::new(
            "flywheel",
            flywheel.flywheel.mass,
            Mat3::from_diagonal(&Vec3::new(i0, i1, i2)),
        )
        .oriented(base),
    );
    let axis = Frame {
        origin: Vec3::zeros(),
        rotation: base,
    };
    let g = mb.add_marker("block.crank_axis", BodyRef::Ground, axis);
    let f = mb.add_marker_global("flywheel.axis", BodyRef::Body(fw), axis);
    mb.add_constraint(Joint::revolute("main_bearing", g, f));
    let held = spec
        .clone()
        .with_pedal(PedalProfile::held(spec.pedal.travel));
    let face = Frame {
        origin: Vec3::new(0.5 * flywheel.shaft.flywheel_thickness, 0.0, 0.0),
        rotation: base,
    };
    let parts = held.add(&mut mb, fw, face)?;
    let model = mb.build()?;
    let op = static_equilibrium(&model, 0.0)?;
    let analysis = modes(&model, &op)?;
    let lever = lever_mode(&analysis, &parts).context("the clutch has no lever mode")?;
    let list = analysis
        .modes
        .iter()
        .filter(|m| m.damped_frequency_hz > 0.0 && m.frequency_hz < 2000.0)
        .map(|m| ClutchMode {
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            lever_share: m.energy[parts.lever.0].fraction,
            bearing_share: m.energy[parts.bearing.0].fraction,
        })
        .collect();
    Ok((lever.frequency_hz, list))
}

/// The whoop frequency found in a run's response ([module docs](self)).
#[derive(Debug, Clone, serde::Serialize)]
pub struct WhoopEstimate {
    /// Natural frequency of the fitted resonance, Hz.
    pub frequency_hz: f64,
    /// The strongest line of the frequency response, Hz.
    pub peak_line_hz: f64,
    /// Lines used in the fit: (Hz, |H| in mm of cable end per mm of face motion).
    pub fit_lines: Vec<(f64, f64)>,
    /// Every well-excited line of the band: (Hz, |H|).
    pub lines_h: Vec<(f64, f64)>,
    /// Mean crank speed over the window, rpm.
    pub mean_rpm: f64,
    /// The lever response (cable end, mm) at each half order: (Hz, amplitude), the true line
    /// amplitude (half peak to peak; Hann-windowed, divided by the window's coherent gain).
    pub response_lines: Vec<(f64, f64)>,
    /// The face's axial motion (mm) at each half order: (Hz, amplitude), as `response_lines`.
    pub excitation_lines: Vec<(f64, f64)>,
}

/// Complex amplitudes at every half order up to `max_order` over the run's window, after
/// removing the least-squares line in time over the window: slow settling (the lever creeping
/// after the depression, the flywheel's mean axial position following the load) would leak
/// into every order as a ramp does.
fn lines(
    s: &WhoopSignals,
    v: &[f64],
    window: (f64, f64),
    max_order: f64,
) -> anyhow::Result<OrderSpectrum> {
    let k0 = s.t.iter().position(|&t| t >= window.0).unwrap_or(0);
    let k1 = s.t.iter().position(|&t| t > window.1).unwrap_or(s.t.len());
    let (t, v) = (&s.t[k0..k1], &v[k0..k1]);
    let n = t.len() as f64;
    let (mt, mv) = (t.iter().sum::<f64>() / n, v.iter().sum::<f64>() / n);
    let (stv, stt) = t.iter().zip(v).fold((0.0, 0.0), |(a, b), (ti, vi)| {
        (a + (ti - mt) * (vi - mv), b + (ti - mt) * (ti - mt))
    });
    let slope = if stt > 0.0 { stv / stt } else { 0.0 };
    // A Hann window over the whole cycles: what is not synchronous with the cycle (the
    // release chain ringing at its own low frequency) would otherwise leak into every line
    // with 1/f sidelobes; a whole-cycle Hann window leaves each half-order line at half its
    // amplitude (its coherent gain) in every signal alike, so the ratio H is unchanged, and
    // dividing by that gain gives the lines their true amplitudes.
    let a = &s.crank_angle[k0..k1];
    let (a0, a1) = (
        a[0],
        a[0] + 4.0 * PI * ((a[a.len() - 1] - a[0]) / (4.0 * PI)).floor(),
    );
    let detrended: Vec<f64> = t
        .iter()
        .zip(v)
        .zip(a)
        .map(|((ti, vi), ai)| {
            let w = Window::Hann.weight((ai - a0) / (a1 - a0));
            w * (vi - slope * (ti - mt))
        })
        .collect();
    Ok(order_spectrum_after(
        t,
        &s.crank_angle[k0..k1],
        &detrended,
        t[0],
        4.0 * PI,
        max_order,
    )?
    .window_corrected(Window::Hann))
}

/// The band searched for the lever resonance, Hz: around the seed's 250-270 Hz and the fix's
/// 450-520 Hz, and below the release-bearing and finger mode of the seed clutch at 674 Hz
/// (linear analysis: 2 % damping, 0.07 % of its kinetic energy in the lever). That mode
/// rings in the cable response too, most when the Newton iterations are converged tightly
/// (measured with a fresh iteration matrix at every step: |H| 0.26 at 673 Hz against 0.16 at
/// 245 Hz), and it is not the lever's.
pub const WHOOP_BAND: (f64, f64) = (150.0, 600.0);

/// Relative tolerance of the whoop runs. The lever's response is a lightly damped ring at
/// 260 Hz driven by small motions, and the integrator's error shows in it before it shows in
/// the crank speed. At low speed the ring is weakest: near 1500 rpm about 6e-9 m at the cable
/// end, below the position tolerance `rtol L`, and the error then excites the release-bearing
/// and finger mode (674 Hz), whose flank leads the band's top. Measured with the default
/// Newton test (`mbd_core::ida::NEWTON_RATE_FLOOR`), governed speeds: at rtol 2e-7 the
/// whoop found at 1511 rpm (set 1500) is 540 Hz; at 1e-7 258.6 Hz there, but 530-562 Hz at
/// 1516-1526 rpm (set 1505-1515); at 5e-8 every point of `--sweep 1480:1540:5` (set speeds)
/// is within 0.46 % of the lever mode, and across `--sweep 1500:4500:500` the worst is
/// −0.46 %. (IDA's own test, which accepted unconverged
/// Newton iterations and so damped that mode, found 258.5 Hz at 2e-7 and 252.7 Hz at 1e-6.)
pub const WHOOP_RTOL: f64 = 5e-8;

/// Whoop intensity: the largest lever response line within ±10 % of the lever mode
/// `f_lever` (Hz): cable end, mm, the true line amplitude (half peak to peak; the lines of
/// [`WhoopEstimate::response_lines`] are window-corrected already).
pub fn whoop_intensity(est: &WhoopEstimate, f_lever: f64) -> Option<f64> {
    est.response_lines
        .iter()
        .filter(|l| (l.0 / f_lever - 1.0).abs() <= 0.1)
        .map(|l| l.1)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

/// Fit the resonance of the lever response in `band` (Hz) from the run's half-order lines.
pub fn whoop_frequency(run: &WhoopRun, band: (f64, f64)) -> anyhow::Result<WhoopEstimate> {
    let s = &run.signals;
    let w = run.case.schedule().window;
    let (k0, k1) = (
        s.t.iter()
            .position(|&t| t >= w.0)
            .context("window after the run")?,
        s.t.iter().position(|&t| t > w.1).unwrap_or(s.t.len()) - 1,
    );
    let rev_hz = (s.crank_angle[k1] - s.crank_angle[k0]) / (s.t[k1] - s.t[k0]) / (2.0 * PI);
    let max_order = ((2.0 * band.1 / rev_hz).ceil() / 2.0).min(300.0);
    let arm = run.clutch.lever_arm;
    let cable: Vec<f64> = s.lever_angle.iter().map(|a| a * arm * 1e3).collect();
    let face: Vec<f64> = s.face_axial.iter().map(|x| x * 1e3).collect();
    let y = lines(s, &cable, w, max_order)?;
    let x = lines(s, &face, w, max_order)?;
    let hz = |o: f64| o * rev_hz;
    // (Hz, H = Y/X as (re, im), |X|) at every line of the band.
    let mut h: Vec<(f64, (f64, f64), f64)> = Vec::new();
    for &o in &y.orders {
        let f = hz(o);
        if f < band.0 || f > band.1 {
            continue;
        }
        let (yk, xk): (Phasor, Phasor) = (
            y.phasor_at(o).context("a line is missing")?,
            x.phasor_at(o).context("a line is missing")?,
        );
        let x2 = xk.re * xk.re + xk.im * xk.im;
        if x2 > 0.0 {
            let hk = (
                (yk.re * xk.re + yk.im * xk.im) / x2,
                (yk.im * xk.re - yk.re * xk.im) / x2,
            );
            h.push((f, hk, x2.sqrt()));
        }
    }
    // Only lines the face moves at with at least 5 % of the strongest line within ±25 % in
    // frequency: at the others what reaches the lever through other paths (the fingers' tilt
    // with the nodding flywheel, acting on a contact the flywheel's radial orbit moves off the
    // axis) is as large as what the axial motion drives, and the ratio is not the lever's.
    let local_max: Vec<f64> = h
        .iter()
        .map(|l| {
            h.iter()
                .filter(|m| (m.0 / l.0 - 1.0).abs() <= 0.25)
                .map(|m| m.2)
                .fold(0.0, f64::max)
        })
        .collect();
    let mut k = 0;
    h.retain(|l| {
        k += 1;
        l.2 >= 0.05 * local_max[k - 1]
    });
    let abs = |c: (f64, f64)| c.0.hypot(c.1);
    // The resonance is fitted around the strongest line; a lone strong line with fewer than
    // three lines within ±15 % (an order at which the face hardly moves, so that Y/X is
    // large) is no resonance to fit, and the next strongest line is tried instead.
    let mut candidates = h.clone();
    candidates.sort_by(|a, b| abs(b.1).total_cmp(&abs(a.1)));
    anyhow::ensure!(!candidates.is_empty(), "no excited half order in the band");
    let mut tried = Vec::new();
    let mut found = None;
    for &peak in &candidates {
        match fit_resonance(&h, peak) {
            Ok(r) => {
                found = Some(r);
                break;
            }
            Err(e) => tried.push(format!("{:.1} Hz: {e}", peak.0)),
        }
    }
    let (fn_hz, peak, fit) = found.with_context(|| {
        format!(
            "no resonance in the band's half-order lines ({})",
            tried.join("; ")
        )
    })?;
    let pairs = |sp: &OrderSpectrum| {
        sp.orders
            .iter()
            .zip(&sp.amplitude)
            .map(|(&o, &a)| (hz(o), a))
            .collect::<Vec<_>>()
    };
    Ok(WhoopEstimate {
        frequency_hz: fn_hz,
        peak_line_hz: peak.0,
        fit_lines: fit.iter().map(|l| (l.0, abs(l.1))).collect(),
        lines_h: h.iter().map(|l| (l.0, abs(l.1))).collect(),
        mean_rpm: rev_hz * 60.0,
        response_lines: pairs(&y),
        excitation_lines: pairs(&x),
    })
}

/// A frequency-response line: (Hz, H as (re, im), |X|).
type Line = (f64, (f64, f64), f64);

/// The single-degree-of-freedom fit of [`whoop_frequency`] around the line `peak`: the
/// undamped natural frequency (Hz), the peak line and the lines used.
fn fit_resonance(h: &[Line], peak: Line) -> anyhow::Result<(f64, Line, Vec<Line>)> {
    let abs = |c: (f64, f64)| c.0.hypot(c.1);
    let fit: Vec<(f64, (f64, f64), f64)> = h
        .iter()
        .copied()
        .filter(|l| (l.0 / peak.0 - 1.0).abs() <= 0.15)
        .collect();
    anyhow::ensure!(
        fit.len() >= 3,
        "only {} half orders within ±15 % of the response peak at {:.1} Hz: too few to fit",
        fit.len(),
        peak.0
    );
    // Near the lever mode the response is that mode plus the quasi-static tail of the
    // others (the release chain at about 50 Hz below, the fingers at about 700 Hz above): a
    // single-degree-of-freedom fit with a residual, H = (g₀ + i g₁ ν)/(κ − ν² + i γ ν) + R
    // with ν = f/f_p, i.e. H (κ − ν² + i γ ν) = a₀ + i a₁ ν − R ν² + ..., linear in
    // (κ, γ, a₀, a₁, R) (a₀ = g₀ + Rκ, a₁ = g₁ + Rγ), a real and an imaginary equation per
    // line, each divided by |H| ν² (the same relative error in every line). The undamped
    // natural frequency is f_p √κ.
    let mut a = nalgebra::Matrix5::<f64>::zeros();
    let mut r = nalgebra::Vector5::<f64>::zeros();
    for &(f, (hr, hi), _) in &fit {
        let nu = f / peak.0;
        let scale = 1.0 / (abs((hr, hi)) * nu * nu);
        // Real: hr κ − hi ν γ − a₀ + R ν² = hr ν²; imaginary: hi κ + hr ν γ − ν a₁ = hi ν².
        let rows = [
            (
                nalgebra::Vector5::new(hr, -hi * nu, -1.0, 0.0, nu * nu),
                hr * nu * nu,
            ),
            (
                nalgebra::Vector5::new(hi, hr * nu, 0.0, -nu, 0.0),
                hi * nu * nu,
            ),
        ];
        for (phi, rhs) in rows {
            let (phi, rhs) = (phi * scale, rhs * scale);
            a += phi * phi.transpose();
            r += phi * rhs;
        }
    }
    let c = a.lu().solve(&r).context("the resonance fit is singular")?;
    anyhow::ensure!(
        c[0] > 0.0,
        "the half-order lines near {:.1} Hz do not trace a resonance (fit {c:?})",
        peak.0
    );
    Ok((peak.0 * c[0].sqrt(), peak, fit))
}

impl WhoopEstimate {
    /// The largest frequency response |H| (cable end per face motion) among the lines within
    /// ±10 % of `f` Hz (and of the band the estimate was made in); `None` if there is none.
    pub fn response_near(&self, f: f64) -> Option<f64> {
        self.lines_h
            .iter()
            .filter(|l| (l.0 / f - 1.0).abs() <= 0.1)
            .map(|l| l.1)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
    }
}

/// Half-order multiples of the crank speed (rpm) within `tolerance` (relative) of `f` (Hz).
pub fn orders_near(rpm: f64, f: f64, tolerance: f64) -> Vec<f64> {
    let rev = rpm / 60.0;
    (1..=200)
        .map(|k| 0.5 * k as f64)
        .filter(|o| ((o * rev) / f - 1.0).abs() <= tolerance)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The intensity is the largest line within ±10 % of the lever mode, as the lines are
    /// (already window-corrected: not scaled again).
    #[test]
    fn whoop_intensity_is_the_largest_true_line_near_the_mode() {
        let est = WhoopEstimate {
            frequency_hz: 260.0,
            peak_line_hz: 260.0,
            fit_lines: vec![],
            lines_h: vec![],
            mean_rpm: 3600.0,
            response_lines: vec![(200.0, 9.0), (240.0, 1.0), (270.0, 2.5), (290.0, 7.0)],
            excitation_lines: vec![],
        };
        assert_eq!(whoop_intensity(&est, 260.0), Some(2.5));
        assert_eq!(whoop_intensity(&est, 500.0), None);
    }
}
