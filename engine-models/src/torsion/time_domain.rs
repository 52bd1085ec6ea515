//! The genset in the time domain (seed 001 eqs 4.1-4.3): a torsional chain driven by its
//! cylinders' pressures through the exact slider crank, turning at the grid's synchronous
//! speed, integrated by fixed-step RK4.
//!
//! **Coordinates.** Station `j` turns by `α_j = Ω t + x_j`, `Ω` the synchronous speed
//! (rad/s) and `x_j` its deviation (rad); the grid spring to ground acts on `x` (the generator's
//! load angle), so the mean engine torque is carried by its static twist.
//!
//! **Equations** (eq 4.1 per station, the two-mass eqs 4.1-4.3 when the chain is
//! [`two_mass`]): with `J_j` the model's constant inertia (which holds the cycle mean of the
//! reciprocating inertia `m z'²`) and the cylinders `c` on station `j` at their own angles
//! `θ_c = α_j − φ_c`,
//!
//! ```text
//! J_j(θ) ẍ_j = Σ_c [T_gas,c(θ_c) − m z' z'' (Ω + ẋ_j)² − T_f] − (K x)_j − (C ẋ)_j
//! J_j(θ) = J_j + Σ_c m (z'(θ_c)² − ⟨z'²⟩)
//! ```
//!
//! (the variable inertia and its `½ J'(θ) θ̇²` term, [`super::excitation`]), `K` the
//! stiffness (shafts and the grid spring), `C` the damping matrix with the crank modes'
//! modal damping ([`super::forced::damping_with_crank_modes`]) acting on the deviation
//! speeds (the 1 N m s/rad of crank friction and the generator's electrical damping are
//! vibratory dampers; the mean friction is the constant FMEP torque `T_f = FMEP V_d / 4π`
//! per cylinder).
//!
//! **Pressure.** Cylinder `c` in its `n`-th cycle (the one around its `n`-th firing TDC,
//! `θ_c ∈ [4πn − 2π, 4πn + 2π)`) has `p = p_a + g_c [(p_m − p_a) + s_{c,n} (p_f − p_m)]`:
//! the motored trace `p_m`, the fired `p_f`, the ambient `p_a`, a gauge scale `g_c` (a fixed
//! imbalance, times `1 − r` for a weak cylinder) and a combustion scale `s_{c,n}` per cycle
//! (cycle-to-cycle variation).

use super::excitation::{AMBIENT, PressureTable, SliderCrank};
use super::{EngineLayout, TorsionModel};
use faer::Mat;
use faer::linalg::solvers::Solve;
use std::f64::consts::PI;

/// The pressure of one cylinder ([module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct CylinderPressure {
    /// Gauge scale `g_c` (1 healthy; `(1 − r)` for a weak cylinder, times its imbalance).
    pub gauge: f64,
    /// Combustion scale `s_{c,n}` of its cycles `n = 0, 1, ...`; 1 beyond the list (and for
    /// the cycles before 0).
    pub per_cycle: Vec<f64>,
}

impl CylinderPressure {
    /// A healthy cylinder without variation.
    pub fn nominal() -> Self {
        CylinderPressure {
            gauge: 1.0,
            per_cycle: Vec::new(),
        }
    }
}

/// A chain with its cylinders, ready to integrate.
#[derive(Debug, Clone)]
pub struct GensetSim {
    /// The chain.
    pub model: TorsionModel,
    /// Its engine.
    pub layout: EngineLayout,
    /// Damping matrix (N m s/rad).
    pub damping: Mat<f64>,
    /// Slider crank of every cylinder.
    pub crank: SliderCrank,
    /// Motored and fired pressure tables.
    pub motored: PressureTable,
    /// Fired pressure.
    pub fired: PressureTable,
    /// Per cylinder.
    pub cylinders: Vec<CylinderPressure>,
    /// Constant friction torque per cylinder, N m.
    pub friction_torque: f64,
    /// Synchronous speed Ω, rad/s.
    pub speed: f64,
}

/// A simulated history of the pickup station.
#[derive(Debug, Clone, PartialEq)]
pub struct PickupHistory {
    /// Times, s.
    pub t: Vec<f64>,
    /// Absolute angle of the pickup station `Ω t + x_p`, rad (0 at cylinder 1's firing TDC
    /// of the untwisted shaft).
    pub angle: Vec<f64>,
    /// Its speed `Ω + ẋ_p`, rad/s.
    pub speed: Vec<f64>,
}

impl GensetSim {
    /// Number of degrees of freedom.
    fn n(&self) -> usize {
        self.model.len()
    }

    fn pressure(&self, c: usize, theta: f64) -> f64 {
        let cyl = &self.cylinders[c];
        let n = ((theta + 2.0 * PI) / (4.0 * PI)).floor();
        let s = if n >= 0.0 {
            cyl.per_cycle.get(n as usize).copied().unwrap_or(1.0)
        } else {
            1.0
        };
        let pm = self.motored.pressure(theta);
        let pf = self.fired.pressure(theta);
        AMBIENT + cyl.gauge * ((pm - AMBIENT) + s * (pf - pm))
    }

    /// `(ẋ, ẍ)` at time `t`.
    #[allow(clippy::too_many_arguments)]
    fn rates(
        &self,
        t: f64,
        x: &[f64],
        v: &[f64],
        out_a: &mut [f64],
        jeff: &mut [f64],
        mean_rec: f64,
    ) {
        let n = self.n();
        let k = &self.model;
        for j in 0..n {
            // Elastic chain: −(K x)_j.
            let mut f = -k.ground_stiffness[j] * x[j];
            if j > 0 {
                f -= k.shaft_stiffness[j - 1] * (x[j] - x[j - 1]);
            }
            if j + 1 < n {
                f -= k.shaft_stiffness[j] * (x[j] - x[j + 1]);
            }
            for (i, vi) in v.iter().enumerate() {
                f -= self.damping[(j, i)] * vi;
            }
            out_a[j] = f;
            jeff[j] = k.inertia[j];
        }
        let m = self.crank.reciprocating_mass;
        for (c, (&s, &phi)) in self
            .layout
            .cylinder_station
            .iter()
            .zip(&self.layout.firing)
            .enumerate()
        {
            let theta = self.speed * t + x[s] - phi;
            let (_, z1, z2) = self.crank.kinematics(theta);
            let w = self.speed + v[s];
            let p = self.pressure(c, theta);
            out_a[s] += self.crank.gas_torque(theta, p, AMBIENT)
                - m * z1 * z2 * w * w
                - self.friction_torque;
            jeff[s] += m * z1 * z1 - mean_rec;
        }
        for j in 0..n {
            out_a[j] /= jeff[j];
        }
    }

    /// The static deviation under the mean torques: `K x = f̄` with the cylinders' mean
    /// indicated torque less friction on their stations (rad).
    pub fn static_twist(&self) -> Vec<f64> {
        let n = self.n();
        let k = self.model.stiffness_matrix();
        let mut f = Mat::<f64>::zeros(n, 1);
        let crank = &self.crank;
        let h = 4.0 * PI / self.fired.pa.len() as f64;
        for (c, &s) in self.layout.cylinder_station.iter().enumerate() {
            let g = self.cylinders[c].gauge;
            let mean: f64 = (0..self.fired.pa.len())
                .map(|m| {
                    let th = m as f64 * h;
                    let p = AMBIENT + g * (self.fired.pa[m] - AMBIENT);
                    crank.gas_torque(th, p, AMBIENT)
                })
                .sum::<f64>()
                / self.fired.pa.len() as f64;
            f[(s, 0)] += mean - self.friction_torque;
        }
        k.partial_piv_lu().solve_in_place(f.as_mut());
        (0..n).map(|i| f[(i, 0)]).collect()
    }

    /// Integrate from the static twist at rest in the rotating frame (`ẋ = 0`) at `t = 0`
    /// (cylinder 1 at its firing TDC) for `t_end` s with RK4 steps of `step_deg` degrees of
    /// crank angle at the synchronous speed; record the pickup station at every step from
    /// `t_record` on.
    pub fn run(&self, t_end: f64, t_record: f64, step_deg: f64) -> PickupHistory {
        let n = self.n();
        let h = step_deg.to_radians() / self.speed;
        let steps = (t_end / h).ceil() as usize;
        let mut x = self.static_twist();
        let mut v = vec![0.0; n];
        let (mut a1, mut a2, mut a3, mut a4) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut jeff = vec![0.0; n];
        let (mut xt, mut vt) = (vec![0.0; n], vec![0.0; n]);
        let mean_rec = self.crank.mean_reciprocating_inertia();
        let p = self.layout.pickup;
        let mut out = PickupHistory {
            t: Vec::new(),
            angle: Vec::new(),
            speed: Vec::new(),
        };
        for step in 0..=steps {
            let t = step as f64 * h;
            if t >= t_record {
                out.t.push(t);
                out.angle.push(self.speed * t + x[p]);
                out.speed.push(self.speed + v[p]);
            }
            if step == steps {
                break;
            }
            self.rates(t, &x, &v, &mut a1, &mut jeff, mean_rec);
            for i in 0..n {
                xt[i] = x[i] + 0.5 * h * v[i];
                vt[i] = v[i] + 0.5 * h * a1[i];
            }
            let v2 = vt.clone();
            self.rates(t + 0.5 * h, &xt, &vt, &mut a2, &mut jeff, mean_rec);
            for i in 0..n {
                xt[i] = x[i] + 0.5 * h * v2[i];
                vt[i] = v[i] + 0.5 * h * a2[i];
            }
            let v3 = vt.clone();
            self.rates(t + 0.5 * h, &xt, &vt, &mut a3, &mut jeff, mean_rec);
            for i in 0..n {
                xt[i] = x[i] + h * v3[i];
                vt[i] = v[i] + h * a3[i];
            }
            let v4 = vt.clone();
            self.rates(t + h, &xt, &vt, &mut a4, &mut jeff, mean_rec);
            for i in 0..n {
                x[i] += h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                v[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
            }
        }
        out
    }
}

/// The two-mass model of seed 001 eqs 4.1-4.3 from a chain: the stations up to and
/// including `engine_end` become the engine side `J_1` (pulley, throws, flywheel), the rest
/// the load side `J_2`; the shaft between them (the flexible coupling) is `K_1, C_1`; springs
/// to ground and absolute dampers are summed per side (`K_2, C_2` the grid's, `D_1` the crank
/// friction). Every cylinder and the pickup move to the engine mass (a rigid crank). The
/// crank modes vanish, so the layout's `first_crank_mode` is set past the two modes.
pub fn two_mass(
    model: &TorsionModel,
    layout: &EngineLayout,
    engine_end: usize,
) -> (TorsionModel, EngineLayout) {
    let side = |j: usize| usize::from(j > engine_end);
    let mut inertia = [0.0; 2];
    let mut gk = [0.0; 2];
    let mut gc = [0.0; 2];
    for j in 0..model.len() {
        inertia[side(j)] += model.inertia[j];
        gk[side(j)] += model.ground_stiffness[j];
        gc[side(j)] += model.ground_damping[j];
    }
    let m = TorsionModel {
        name: format!("{} (two-mass)", model.name),
        station_names: vec!["engine".into(), "load".into()],
        shaft_names: vec![model.shaft_names[engine_end].clone()],
        inertia: inertia.to_vec(),
        shaft_stiffness: vec![model.shaft_stiffness[engine_end]],
        shaft_damping: vec![model.shaft_damping[engine_end]],
        shaft_diameter: vec![model.shaft_diameter[engine_end]],
        speed_ratio: vec![1.0, 1.0],
        ground_stiffness: gk.to_vec(),
        ground_damping: gc.to_vec(),
    };
    let l = EngineLayout {
        cylinder_station: vec![0; layout.cylinder_station.len()],
        first_crank_mode: 2,
        pickup: side(layout.pickup),
        ..layout.clone()
    };
    (m, l)
}
