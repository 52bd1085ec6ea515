//! The genset as the framework's multibody crank train (issue 19 item 4): the six-cylinder
//! crank train of `crate::crank_train::CrankTrain` on a ground block (rigid crank:
//! pulley, throws and flywheel one body; conrods and pistons on their joints, exact
//! slider-crank kinematics and inertia), its own gas force per cylinder with that cylinder's
//! gauge-pressure scale, the flexible coupling as a torsional bushing to the generator (hub
//! and rotor one body on a revolute joint) and the grid's synchronising spring and electrical
//! damping on the generator against the synchronous angle `Ω t`. It is the two-mass model of
//! seed 001 eqs 4.1-4.3 built from bodies and joints, the one
//! [`crate::torsion::time_domain::two_mass`] integrates as a lumped model.
//!
//! The conrod is the framework's: a body with its centre at mid-length. genset.md splits its
//! 3.60 kg as 2.24 kg rotating and 1.36 kg reciprocating; a mid-length rod of 2.72 kg gives
//! the same 1.36 kg at the small end, and the other 0.88 kg × r² goes on the throws. The
//! rod's own moment of inertia (2.72 × 0.2225²/12) is the difference from the lumped model.
//!
//! Each cylinder's gas force (`gas{k}`) has its own trace, the fired one with its gauge
//! pressure scaled (`CrankTrain::add_rigid_traces`). Cycle-to-cycle variation is not possible
//! this way (a trace sees only the cycle angle).

use crate::crank_train::{ConrodJoints, CrankTrain, CrankTrainParts, ShaftSegment};
use crate::gas::{PressureTrace, TracePressure};
use crate::misfire::Genset;
use crate::torsion::excitation::AMBIENT;
use crate::torsion::time_domain::PickupHistory;
use anyhow::Context;
use mbd_beams::{Bushing, BushingProperties};
use mbd_core::body::{Body, BodyRef};
use mbd_core::force::{Applied, Direction};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{BodyId, Model, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use std::f64::consts::PI;
use std::sync::Arc;

/// A trace `p_a + g (p(φ) − p_a)`.
struct ScaledTrace {
    base: TracePressure,
    gauge: f64,
}

impl PressureTrace for ScaledTrace {
    fn pressure(&self, phi: f64) -> f64 {
        AMBIENT + self.gauge * (self.base.pressure(phi) - AMBIENT)
    }
    fn derivative(&self, phi: f64) -> f64 {
        self.gauge * self.base.derivative(phi)
    }
}

/// The built multibody genset.
pub struct MultibodyGenset {
    /// The model.
    pub model: Model,
    /// The crank train's parts.
    pub parts: CrankTrainParts,
    /// The generator body.
    pub generator: BodyId,
    /// Synchronous speed, rad/s.
    pub speed: f64,
}

/// Body frame with z along the global x axis (the crank axis), x up.
fn axial() -> Rot3 {
    Rot3::from_matrix_unchecked(Mat3::from_columns(&[Vec3::z(), -Vec3::y(), Vec3::x()]))
}

/// Build the multibody genset of `g` (its two-mass split: stations up to the flywheel on the
/// crank, the rest on the generator) with per-cylinder gauge scales `gauge` (cylinder 1
/// first; `(1 − r)` for a weak cylinder).
pub fn build(g: &Genset, gauge: &[f64]) -> anyhow::Result<MultibodyGenset> {
    let lay = &g.layout;
    let m = &g.model;
    let n = lay.firing.len();
    anyhow::ensure!(
        gauge.len() == n,
        "{n} cylinders, {} gauge scales",
        gauge.len()
    );
    let flywheel = lay.pickup;
    let (r, l) = (g.crank.crank_radius, g.crank.conrod);
    // Throw inertia: the station's, less the lumped rod and piston shares (cycle mean of the
    // reciprocating mass and the 2.24 kg rotating rod mass), plus the 0.88 kg a mid-length
    // rod of 2.72 kg leaves on the pin (see the module docs).
    let rod = 2.0 * 1.36;
    let rotating_rod = 2.24;
    let throw_polar = m.inertia[lay.cylinder_station[0]]
        - g.crank.mean_reciprocating_inertia()
        - rotating_rod * r * r
        + (rotating_rod - 0.5 * rod) * r * r;
    let pitch = 0.15;
    let mut segments: Vec<ShaftSegment> = (0..n)
        .map(|k| ShaftSegment {
            x: pitch * (k as f64 + 0.5),
            mass: 20.0,
            polar: throw_polar,
            transverse: 0.05,
        })
        .collect();
    // Pulley at the free end, flywheel at the far end (the stations outside the cylinders on
    // the engine side).
    let engine_side: Vec<usize> = (0..=flywheel)
        .filter(|j| !lay.cylinder_station.contains(j))
        .collect();
    for &j in &engine_side {
        let x = if j < lay.cylinder_station[0] {
            -0.1
        } else {
            pitch * n as f64 + 0.1
        };
        segments.push(ShaftSegment {
            x,
            mass: 30.0,
            polar: m.inertia[j],
            transverse: 0.5 * m.inertia[j],
        });
    }
    let firing = lay.firing.clone();
    let train = CrankTrain {
        crank_radius: r,
        conrod_length: l,
        bore: g.crank.bore,
        pin_x: (0..n).map(|k| pitch * (k as f64 + 0.5)).collect(),
        // Cylinder k reaches TDC at α = φ_k: its pin leads cylinder 1's by −φ_k.
        throw: firing.iter().map(|f| (-f).rem_euclid(2.0 * PI)).collect(),
        firing: firing.clone(),
        conrod_mass: rod,
        conrod_inertia: Vec3::new(rod * l * l / 12.0, rod * l * l / 12.0, 2e-3),
        piston_mass: g.crank.reciprocating_mass - 0.5 * rod,
        piston_inertia: Vec3::new(5e-3, 5e-3, 5e-3),
        segments,
        initial_speed: lay.speed,
        initial_angle: 0.0,
        load_damping: 0.0,
        crankcase_pressure: AMBIENT,
        conrod_joints: ConrodJoints::BigEndRevolute,
        block: crate::block::Block::Ground,
    };
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::zeros());
    let fired = g
        .cylinder
        .model
        .run()
        .and_then(|c| c.trace())
        .map_err(|e| anyhow::anyhow!("the cylinder's trace: {e}"))?;
    let traces: Vec<Arc<dyn PressureTrace>> = gauge
        .iter()
        .map(|&gauge| {
            Arc::new(ScaledTrace {
                base: TracePressure(fired.0.clone()),
                gauge,
            }) as Arc<dyn PressureTrace>
        })
        .collect();
    let parts = train
        .add_rigid_traces(&mut mb, &traces)
        .map_err(|e| anyhow::anyhow!("building the crank train: {e}"))?;
    // Mean friction: the FMEP torque of every cylinder on the crank.
    let friction = n as f64 * g.rating.fmep * g.cylinder.model.displacement() / (4.0 * PI);
    mb.add_force(Applied::torque(
        "friction",
        parts.crank_axis,
        Direction::Global,
        move |_, _| Vec3::new(-friction, 0.0, 0.0),
    ));
    // The generator: the load side of the two-mass split on a revolute joint.
    let gen_j: f64 = (flywheel + 1..m.len()).map(|j| m.inertia[j]).sum();
    let x_gen = pitch * n as f64 + 0.5;
    // Mean torque and the static twists: the coupling's and the grid's load angle.
    let mean_torque = g.torque.mean * n as f64 - friction;
    let k_c = m.shaft_stiffness[flywheel];
    let c_c = m.shaft_damping[flywheel];
    let k_g: f64 = m.ground_stiffness.iter().sum();
    let c_g: f64 = (flywheel + 1..m.len()).map(|j| m.ground_damping[j]).sum();
    let twist = mean_torque / k_c;
    let generator = mb.add_body(
        Body::new(
            "generator",
            200.0,
            Mat3::from_diagonal(&Vec3::new(1.0, 1.0, gen_j)),
        )
        .at(Vec3::new(x_gen, 0.0, 0.0))
        .oriented(Rot3::from_axis_angle(&Vec3::x_axis(), -twist) * axial())
        .with_angular_velocity(Vec3::new(lay.speed, 0.0, 0.0)),
    );
    let frame = |x: f64| Frame {
        origin: Vec3::new(x, 0.0, 0.0),
        rotation: axial(),
    };
    let block = mb.add_marker("block.generator_bearing", BodyRef::Ground, frame(x_gen));
    let gen_axis =
        mb.add_marker_global("generator.bearing", BodyRef::Body(generator), frame(x_gen));
    mb.add_constraint(Joint::revolute("generator_bearing", block, gen_axis));
    let x_c = x_gen - 0.2;
    let crank = parts.shaft[0];
    let on_crank = mb.add_marker_global("crankshaft.coupling", BodyRef::Body(crank), frame(x_c));
    let on_gen = mb.add_marker_global("generator.coupling", BodyRef::Body(generator), frame(x_c));
    mb.add_force(
        Bushing::new(
            "coupling",
            on_gen,
            on_crank,
            BushingProperties::new(Vec3::zeros(), Vec3::new(0.0, 0.0, k_c))
                .with_damping(Vec3::zeros(), Vec3::new(0.0, 0.0, c_c)),
        )
        .context("the coupling bushing")?,
    );
    // Grid: −k_g (θ − Ω t − θ_ref) − c_g (ω − Ω), θ_ref so that the spring carries the mean
    // torque at the start.
    let speed = lay.speed;
    let theta_ref = -twist - mean_torque / k_g;
    mb.add_force(Applied::torque(
        "grid",
        gen_axis,
        Direction::Global,
        move |t, mk| {
            let ax = mk.axis(0);
            let theta = (-ax.y).atan2(ax.z);
            let d = theta - speed * t - theta_ref;
            let d = d - 2.0 * PI * (d / (2.0 * PI)).round();
            Vec3::new(-k_g * d - c_g * (mk.body.omega().x - speed), 0.0, 0.0)
        },
    ));
    let model = mb.build().context("compiling the multibody genset")?;
    Ok(MultibodyGenset {
        model,
        parts,
        generator,
        speed,
    })
}

/// Integrate to `t_end` with the solver's default options (rtol 1e-7), sampling the crank
/// (the flywheel is on it) every `output_step` from `t_record` on: its unwrapped angle and
/// speed, a [`PickupHistory`] for [`crate::misfire::synth::synthesize_from`].
pub fn run(
    mb: &MultibodyGenset,
    t_end: f64,
    t_record: f64,
    output_step: f64,
) -> anyhow::Result<PickupHistory> {
    let options = SimulationOptions {
        rtol: 1e-7,
        ..SimulationOptions::default()
    };
    let mut sim = Simulation::new(&mb.model, &options).context("starting the multibody run")?;
    let crank = mb.parts.shaft[0];
    let mut unwrap = crate::runs::unwrap::AngleUnwrap::default();
    let mut h = PickupHistory {
        t: vec![],
        angle: vec![],
        speed: vec![],
    };
    let n = (t_end / output_step).ceil() as usize;
    for k in 0..=n {
        if k > 0 {
            sim.advance_to(k as f64 * output_step).map_err(|e| {
                anyhow::anyhow!("the multibody run failed at t = {} s: {e}", sim.t())
            })?;
        }
        let b = sim.body(crank);
        let a = unwrap.update(crate::runs::whirl::shaft_angle(&b.orientation));
        if sim.t() >= t_record {
            h.t.push(sim.t());
            h.angle.push(a);
            h.speed.push(b.angular_velocity.x);
        }
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::misfire::synth::{SynthCase, ToothNoise, case_rng, edges_from_history};
    use crate::misfire::teeth::speed_orders;
    use crate::orders::Phasor;
    use crate::torsion::TorsionSpec;
    use crate::torsion::time_domain::two_mass;

    /// The multibody genset against the lumped two-mass model of eqs 4.1-4.3 it corresponds
    /// to, without noise: the change a weak cylinder (3 at r = 0.5) makes to the speed orders
    /// ½, 1, 1½ at the crank agrees to 2 % of its size (measured 0.3-0.5 %: the multibody rod
    /// is a body with its own moment of inertia where the lumped model has two point masses,
    /// and the solvers differ, IDA at rtol 1e-7 against RK4 at 0.5°).
    #[test]
    fn multibody_against_the_two_mass_model() {
        let g = Genset::new(&TorsionSpec::genset()).unwrap();
        let (m2, l2) = two_mass(&g.model, &g.layout, g.layout.pickup);
        let lumped = Genset {
            model: m2,
            layout: l2,
            ..g.clone()
        };
        let settle = 1.5;
        let orders = [0.5, 1.0, 1.5];
        let case = |weak| SynthCase {
            weak,
            teeth: 36,
            cycles: 3,
            seed: 1,
            noise: ToothNoise::none(),
        };
        let mb_orders = |gauge: &[f64]| {
            let mb = build(&g, gauge).unwrap();
            let (_, t0) = crate::misfire::synth::record_start(g.layout.speed, settle);
            let t_end = t0 + 3.05 * 4.0 * PI / g.layout.speed;
            let h = run(&mb, t_end, t0 - 0.01, 1f64.to_radians() / g.layout.speed).unwrap();
            let rec = edges_from_history(&h, g.layout.speed, settle, &case(None), &mut case_rng(1));
            speed_orders(&rec, &orders).phasors
        };
        let settings = crate::misfire::synth::SynthSettings {
            settle,
            step_deg: 0.5,
        };
        let lp_orders =
            |weak| speed_orders(&lumped.synthesize(&case(weak), &settings), &orders).phasors;
        let diff = |a: Vec<Phasor>, b: Vec<Phasor>| {
            a.iter()
                .zip(&b)
                .map(|(x, y)| *x + *y * -1.0)
                .collect::<Vec<_>>()
        };
        let mb = diff(
            mb_orders(&[1.0, 1.0, 0.5, 1.0, 1.0, 1.0]),
            mb_orders(&[1.0; 6]),
        );
        let lp = diff(lp_orders(Some((3, 0.5))), lp_orders(None));
        for k in 0..3 {
            let err = (mb[k].re - lp[k].re).hypot(mb[k].im - lp[k].im);
            println!(
                "order {}: multibody {:?} lumped {:?} rel {:.3}",
                orders[k],
                mb[k],
                lp[k],
                err / lp[k].amplitude()
            );
            assert!(
                err < 0.02 * lp[k].amplitude(),
                "order {}: {:?} vs {:?}",
                orders[k],
                mb[k],
                lp[k]
            );
        }
    }
}
