//! Shooting to the periodic state of an engine on its mounts.
//!
//! A running engine's mount forces repeat every engine cycle (720°) once the start-up
//! transient has gone; the mount modes are lightly damped (the fourth at 0.8 % of critical
//! with the identified positions), so waiting for it takes seconds. Shooting finds the
//! periodic state instead: the block's state `x` (12 values: the position and velocity of
//! the block-fixed point at the engine's centre of mass, its rotation and angular
//! velocity) at one cycle phase is mapped by one cycle of the full simulation to
//! `P(x)`, and the periodic state is the fixed point `x* = P(x*)`. About it the map is
//! nearly linear, `P(x) ≈ x* + Φ (x − x*)`, so from two successive boundary states
//! `x₀`, `x₁ = P(x₀)`: `x* ≈ x₀ + (1 − Φ)⁻¹ (x₁ − x₀)`.
//!
//! **Phase.** The forces repeat with the crank angle, not with time: while the crank speed
//! still settles (the dynamometer's time constant is 0.29 s) the crank is `ε` ahead of its
//! set angle at a boundary, the periodic state there is `x*(t + Δt)`, `Δt = ε/ω`, and
//! comparing states a cycle of time apart would chase a target that moves by `ẋ Δt` every
//! cycle (measured: corrections of 3-7 N of mount force falling only 35 % a cycle, the
//! dynamometer's rate). So the difference is taken at equal crank angle:
//! `Δ = x₁ − x₀ − ẋ₁ (Δt₁ − Δt₀)`, the estimate `x₀ + (1 − Φ)⁻¹ Δ` is the periodic state at
//! the crank angle of `x₀`, and the block is moved to it advanced by `ẋ₁ (Δt₁ − Δt₀)`.
//!
//! `Φ` is the monodromy matrix `exp(A T)` of the rigid engine on its mounts over the cycle
//! `T` ([`crate::mounts::modal::rigid_engine_matrices`]: `A = [0 1; −M⁻¹K −M⁻¹C]`), the model
//! the quiescent modes come from. For the one-way coupled model's block (that rigid body
//! itself, driven by recorded forces) it is nearly the exact map's Jacobian (it leaves out
//! the preloaded mounts' geometric stiffness and that of the recorded reactions, which turn
//! with the block); for the fully coupled model it also leaves out what the moving crank
//! train adds (its reciprocating masses' varying inertia, the crank's gyroscopic moment,
//! the dynamometer's hold on the crank rather than on the block), a few per cent of the
//! block's dynamics, so each correction leaves a fraction of the error it corrects and the
//! corrections are repeated at successive cycle boundaries
//! ([`super::run::RunOptions::shooting_cycles`]). The crank train's own state is carried
//! with the block as it is (its motion relative to the block is kept: [`RigidMove`]).
//!
//! Each correction is reported as the largest change of a mount force it made (N: the
//! stiffness and damping forces of the change of deflection and its rate), so that the
//! convergence can be judged against the mount forces themselves. The first correction
//! (from the damped settling's state) is the largest by far; a later one larger than it
//! means the iteration diverges (`1 − Φ` nearly singular and `Φ` too far from the map's
//! Jacobian): it is not applied, the shooting stops there ([`Shooting::stopped`]) and the
//! run goes on from where the cycle took it, the corrections already made in it (so its
//! window carries what is left of the transient: `engine-mounts` warns, and `summary.json`
//! says `shooting_stopped`).

use crate::block::MountSpec;
use crate::mounts::modal::{RigidEngine, mount_deflection_map, rigid_engine_matrices};
use mbd_core::math::{Mat3, Rot3, Vec3};
use mbd_core::{BodyId, RigidMove, Simulation};
use nalgebra::{SMatrix, SVector};

type Matrix12 = SMatrix<f64, 12, 12>;
type Vector12 = SVector<f64, 12>;

/// The shooting iteration of one run (module docs).
#[derive(Debug, Clone)]
pub struct Shooting {
    block: BodyId,
    /// Every body moved with the block (the block included).
    carried: Vec<BodyId>,
    /// `(1 − Φ)⁻¹`.
    step: Matrix12,
    /// The block-fixed point at the engine's centre of mass, block axes, m (set at the
    /// first boundary).
    offset: Option<Vec3>,
    /// The block's orientation at the first boundary: the origin of the rotation
    /// coordinates.
    reference: Mat3,
    /// The state after the last boundary and the crank's lead on its set angle there, s.
    last: Option<(Vector12, f64)>,
    /// The set crank speed, rad/s.
    omega: f64,
    /// Mounts and engine, for the size of a correction in mount forces.
    engine: RigidEngine,
    mounts: Vec<MountSpec>,
    /// The largest mount-force change of each correction, N (the last one not applied when
    /// `stopped`).
    corrections: Vec<f64>,
    /// Whether a correction was refused as divergent (module docs).
    stopped: bool,
}

impl Shooting {
    /// The iteration for `engine` on `mounts` (positions in the global axes the run uses)
    /// at the set crank speed `omega` (rad/s; the cycle is `4π/ω`); `block` is the mounted
    /// body and `carried` every body that moves with it (the block included).
    pub fn new(
        engine: &RigidEngine,
        mounts: &[MountSpec],
        omega: f64,
        block: BodyId,
        carried: Vec<BodyId>,
    ) -> Result<Self, String> {
        if !(omega.is_finite() && omega > 0.0) {
            return Err(format!(
                "shooting: the crank speed must be positive ({omega} rad/s)"
            ));
        }
        if !carried.contains(&block) {
            return Err("shooting: the bodies moved with the block must include it".into());
        }
        let period = 4.0 * std::f64::consts::PI / omega;
        let (m, k, c) = rigid_engine_matrices(engine, mounts)?;
        let m_inv = m
            .try_inverse()
            .ok_or("shooting: the rigid engine's mass matrix is singular")?;
        let (mk, mc) = (m_inv * k, m_inv * c);
        let a = Matrix12::from_fn(|i, j| match (i < 6, j < 6) {
            (true, true) => 0.0,
            (true, false) => f64::from(u8::from(j - 6 == i)),
            (false, true) => -mk[(i - 6, j)],
            (false, false) => -mc[(i - 6, j - 6)],
        });
        let phi = (a * period).exp();
        let step = (Matrix12::identity() - phi).try_inverse().ok_or(
            "shooting: 1 − Φ is singular (an undamped mount mode at a multiple of the cycle \
             frequency)",
        )?;
        Ok(Shooting {
            block,
            carried,
            step,
            offset: None,
            reference: Mat3::identity(),
            last: None,
            omega,
            engine: engine.clone(),
            mounts: mounts.to_vec(),
            corrections: Vec::new(),
            stopped: false,
        })
    }

    /// The largest mount-force change of each correction so far, N.
    pub fn corrections(&self) -> &[f64] {
        &self.corrections
    }

    /// True once a correction was refused as divergent (module docs): the last of
    /// [`Shooting::corrections`] was not applied, and no boundary moves the block any more.
    pub fn stopped(&self) -> bool {
        self.stopped
    }

    /// The rate `ẋ` of the block's state (module docs).
    fn rate(&self, sim: &mut Simulation, offset: Vec3) -> Vector12 {
        let b = sim.body(self.block);
        let (acc, alpha) = sim.body_acceleration(self.block);
        let arm = b.orientation.matrix() * offset;
        let w = b.angular_velocity;
        let mut r = Vector12::zeros();
        r.fixed_rows_mut::<3>(0)
            .copy_from(&(b.velocity + w.cross(&arm)));
        r.fixed_rows_mut::<3>(3).copy_from(&w);
        r.fixed_rows_mut::<3>(6)
            .copy_from(&(acc + alpha.cross(&arm) + w.cross(&w.cross(&arm))));
        r.fixed_rows_mut::<3>(9).copy_from(&alpha);
        r
    }

    /// The block's state `x` (module docs).
    fn state(&self, sim: &Simulation, offset: Vec3) -> Vector12 {
        let b = sim.body(self.block);
        let a = *b.orientation.matrix();
        let arm = a * offset;
        let theta = Rot3::from_matrix_unchecked(a * self.reference.transpose()).scaled_axis();
        let v = b.velocity + b.angular_velocity.cross(&arm);
        let mut x = Vector12::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&(b.position + arm));
        x.fixed_rows_mut::<3>(3).copy_from(&theta);
        x.fixed_rows_mut::<3>(6).copy_from(&v);
        x.fixed_rows_mut::<3>(9).copy_from(&b.angular_velocity);
        x
    }

    /// At a cycle boundary, time `t` (s), the crank at `crank_angle` (rad, unwrapped; its
    /// set angle is `ω t`): the first records the state; each later one moves the block (and
    /// what it carries) to the fixed-point estimate from the state recorded at the one before
    /// (module docs) and records the moved state.
    pub fn boundary(&mut self, sim: &mut Simulation, crank_angle: f64) -> Result<(), String> {
        if !crank_angle.is_finite() {
            return Err(format!("shooting: no crank angle at t = {:.4} s", sim.t()));
        }
        if self.stopped {
            return Ok(());
        }
        let lead = (crank_angle - self.omega * sim.t()) / self.omega;
        let offset = match self.offset {
            Some(o) => o,
            None => {
                let b = sim.body(self.block);
                self.reference = *b.orientation.matrix();
                let o = self.reference.transpose() * (self.engine.centre_of_mass - b.position);
                self.offset = Some(o);
                o
            }
        };
        let x = self.state(sim, offset);
        let Some((previous, previous_lead)) = self.last else {
            self.last = Some((x, lead));
            return Ok(());
        };
        let drift = self.rate(sim, offset) * (lead - previous_lead);
        let target = previous + self.step * (x - previous - drift) + drift;
        let change = target - x;
        let centre = x.fixed_rows::<3>(0).into_owned();
        let omega = x.fixed_rows::<3>(9).into_owned();
        let rotation = Rot3::new(change.fixed_rows::<3>(3).into_owned());
        let rot = *rotation.matrix();
        let v_target = target.fixed_rows::<3>(6).into_owned();
        let w_target = target.fixed_rows::<3>(9).into_owned();
        let v_now = x.fixed_rows::<3>(6).into_owned();
        let motion = RigidMove {
            about: centre,
            rotation,
            translation: change.fixed_rows::<3>(0).into_owned(),
            velocity: v_target - rot * v_now,
            angular_velocity: w_target - rot * omega,
        };
        let size = self.force_change(&change);
        self.corrections.push(size);
        if self.corrections.len() > 1 && (size.is_nan() || size > self.corrections[0]) {
            self.stopped = true;
            return Ok(());
        }
        sim.move_rigidly(&self.carried, &motion)
            .map_err(|e| format!("shooting correction at t = {:.4} s: {e}", sim.t()))?;
        self.last = Some((self.state(sim, offset), lead));
        Ok(())
    }

    /// The largest change of a mount force (N, any mount and axis) that a state change `dx`
    /// makes: `k ∘ (G δ) + c ∘ (G δ')` per mount ([`mount_deflection_map`]).
    fn force_change(&self, dx: &Vector12) -> f64 {
        let (d, dv) = (
            dx.fixed_rows::<6>(0).into_owned(),
            dx.fixed_rows::<6>(6).into_owned(),
        );
        self.mounts
            .iter()
            .map(|m| {
                let g = mount_deflection_map(&self.engine, m);
                let (s, r) = (g * d, g * dv);
                (0..3)
                    .map(|i| (m.stiffness[i] * s[i] + m.damping[i] * r[i]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }
}
