//! One cylinder's tangential torque and its harmonic coefficients (seed 001 §4.3 D-E, the
//! thesis's `T_n = t_n A R`): the gas pressure of the project's single-zone model
//! ([`crate::combustion`]) and the reciprocating inertia, through the exact slider-crank
//! kinematics, and the calibration of the genset's cylinder to its rating.
//!
//! **Kinematics.** With the crank angle `θ` after the cylinder's TDC, crank radius `r` and
//! conrod `l`, the gudgeon pin sits `z(θ) = r cos θ + √(l² − r² sin² θ)` above the crank axis;
//! `z' = dz/dθ = −r s − r² s c / w` and
//! `z'' = −r c − r² (c² − s²)/w − r⁴ s² c² / w³` (`s = sin θ`, `c = cos θ`,
//! `w = √(l² − r² s²)`).
//!
//! **Torque on the crank** (positive driving), N m, at the constant crank speed `ω`:
//! gas `T_g = −(p − p_cc) A z'` (the force `(p − p_cc) A` pushes the piston down, `ż = z' ω`)
//! and reciprocating inertia `T_i = −m_rec ω² z' z''` (the `½ J'(θ) θ̇²` term of the variable
//! inertia `J(θ) = m_rec z'²`, seed 001 eq 4.1). The cycle mean of `T_i` is zero, so the mean
//! of `T_g + T_i` is the mean indicated torque `W_i / 4π`.
//!
//! **Harmonics** over the 720° cycle from the cylinder's firing TDC: order `q = k/2`,
//! `T(θ) ≈ T̄ + Σ_k Re[c_k e^(i k θ / 2)]` ([`crate::orders`]'s convention), so a cylinder that
//! fires `φ` after cylinder 1 contributes `Re[c_k e^(−i k φ / 2) e^(i k α / 2)]` at crank angle
//! `α` of cylinder 1.

use crate::combustion::{
    AIR_GAS_CONSTANT, CombustionError, Cycle, HeatTransfer, SingleZoneModel, SingleZoneParameters,
    Wiebe,
};
use crate::orders::Phasor;
use std::f64::consts::PI;

/// Points per 720° cycle of the tabulated torque and pressure (0.25°).
pub const CYCLE_POINTS: usize = 2880;

/// Slider-crank geometry and reciprocating mass of one cylinder, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliderCrank {
    /// Bore, m.
    pub bore: f64,
    /// Crank radius (half the stroke), m.
    pub crank_radius: f64,
    /// Conrod length between pin centres, m.
    pub conrod: f64,
    /// Reciprocating mass (piston assembly plus the rod's small-end share), kg.
    pub reciprocating_mass: f64,
}

impl SliderCrank {
    /// Piston crown area `π B² / 4`, m².
    pub fn area(&self) -> f64 {
        0.25 * PI * self.bore * self.bore
    }

    /// `(z, z', z'')`: pin height above the crank axis (m) and its first and second
    /// derivatives with respect to the crank angle (m/rad, m/rad²) at `theta` (rad after TDC).
    pub fn kinematics(&self, theta: f64) -> (f64, f64, f64) {
        let (r, l) = (self.crank_radius, self.conrod);
        let (s, c) = theta.sin_cos();
        let w = (l * l - r * r * s * s).sqrt();
        let z = r * c + w;
        let z1 = -r * s - r * r * s * c / w;
        let z2 = -r * c - r * r * (c * c - s * s) / w - r.powi(4) * s * s * c * c / w.powi(3);
        (z, z1, z2)
    }

    /// The cycle mean of `m_rec z'²`, kg m²: the reciprocating mass's share of the constant
    /// station inertia of a lumped model (trapezoidal rule on [`CYCLE_POINTS`] per 720°,
    /// spectrally exact for this smooth periodic integrand).
    pub fn mean_reciprocating_inertia(&self) -> f64 {
        let n = CYCLE_POINTS;
        (0..n)
            .map(|m| {
                let (_, z1, _) = self.kinematics(4.0 * PI * m as f64 / n as f64);
                z1 * z1
            })
            .sum::<f64>()
            * self.reciprocating_mass
            / n as f64
    }

    /// Gas torque `−(p − p_cc) A z'` at `theta` for the absolute cylinder pressure `p` and
    /// crankcase pressure `p_cc` (Pa), N m.
    pub fn gas_torque(&self, theta: f64, p: f64, p_cc: f64) -> f64 {
        -(p - p_cc) * self.area() * self.kinematics(theta).1
    }

    /// Reciprocating inertia torque `−m_rec ω² z' z''` at `theta` and crank speed `omega`
    /// (rad/s), N m.
    pub fn inertia_torque(&self, theta: f64, omega: f64) -> f64 {
        let (_, z1, z2) = self.kinematics(theta);
        -self.reciprocating_mass * omega * omega * z1 * z2
    }
}

/// A cylinder pressure tabulated over the 720° cycle from firing TDC: `CYCLE_POINTS` samples
/// at `θ_m = 4π m / N`, Pa absolute, linearly interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureTable {
    /// Absolute pressure at `θ_m`, Pa.
    pub pa: Vec<f64>,
    /// The ambient (and crankcase) pressure the gauge pressure is measured from, Pa.
    pub ambient: f64,
}

impl PressureTable {
    /// Sample a combustion cycle.
    pub fn from_cycle(cycle: &Cycle, ambient: f64) -> Self {
        let n = CYCLE_POINTS;
        let pa = (0..n)
            .map(|m| cycle.pressure(4.0 * PI * m as f64 / n as f64))
            .collect();
        PressureTable { pa, ambient }
    }

    /// Pressure at the cycle angle `theta` (rad after firing TDC, any value), Pa.
    pub fn pressure(&self, theta: f64) -> f64 {
        let n = self.pa.len();
        let u = theta.rem_euclid(4.0 * PI) / (4.0 * PI) * n as f64;
        let i = (u.floor() as usize).min(n - 1);
        let f = u - i as f64;
        self.pa[i] + f * (self.pa[(i + 1) % n] - self.pa[i])
    }

    /// The same cylinder with its gauge pressure (above ambient) scaled by `factor`: the
    /// weak-cylinder fault of `../shared/genset.md` is `factor = 1 − r`.
    pub fn gauge_scaled(&self, factor: f64) -> Self {
        PressureTable {
            pa: self
                .pa
                .iter()
                .map(|p| self.ambient + factor * (p - self.ambient))
                .collect(),
            ambient: self.ambient,
        }
    }

    /// Peak pressure, Pa absolute.
    pub fn peak(&self) -> f64 {
        self.pa.iter().copied().fold(f64::MIN, f64::max)
    }

    /// Net indicated work `∮ p dV` over the 720° cycle, J (trapezoidal on the table,
    /// `dV = −A z' dθ`).
    pub fn indicated_work(&self, crank: &SliderCrank) -> f64 {
        let n = self.pa.len();
        let h = 4.0 * PI / n as f64;
        (0..n)
            .map(|m| crank.gas_torque(m as f64 * h, self.pa[m], self.ambient) * h)
            .sum()
    }
}

/// The tabulated torque of one cylinder over its 720° cycle and its harmonic coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct CylinderTorque {
    /// Crank speed the inertia part was evaluated at, rad/s.
    pub omega: f64,
    /// Total (gas plus inertia) torque at `θ_m = 4π m / N`, N m.
    pub torque: Vec<f64>,
    /// Gas torque alone at `θ_m`, N m.
    pub gas: Vec<f64>,
    /// Cycle mean of the torque: the mean indicated torque, N m.
    pub mean: f64,
    /// `c_k` of the total torque for orders `k/2`, `k = 1..=harmonics.len()`
    /// (`harmonics[k − 1]`), N m.
    pub harmonics: Vec<Phasor>,
    /// The gas torque's share of `harmonics`, N m.
    pub gas_harmonics: Vec<Phasor>,
}

impl CylinderTorque {
    /// Tabulate gas plus inertia torque of `crank` with the pressure `table` at speed
    /// `omega` and take its harmonics up to order `max_order` (a DFT of the whole cycle: with
    /// [`CYCLE_POINTS`] samples the orders up to 720 are below Nyquist).
    pub fn new(crank: &SliderCrank, table: &PressureTable, omega: f64, max_order: f64) -> Self {
        let n = table.pa.len();
        let h = 4.0 * PI / n as f64;
        let gas: Vec<f64> = (0..n)
            .map(|m| crank.gas_torque(m as f64 * h, table.pa[m], table.ambient))
            .collect();
        let torque: Vec<f64> = gas
            .iter()
            .enumerate()
            .map(|(m, g)| g + crank.inertia_torque(m as f64 * h, omega))
            .collect();
        let mean = torque.iter().sum::<f64>() / n as f64;
        let k_max = (2.0 * max_order).round() as usize;
        let harmonics = (1..=k_max).map(|k| dft(&torque, k)).collect();
        let gas_harmonics = (1..=k_max).map(|k| dft(&gas, k)).collect();
        CylinderTorque {
            omega,
            torque,
            gas,
            mean,
            harmonics,
            gas_harmonics,
        }
    }

    /// The harmonic of order `order` at another crank speed `omega` (rad/s), N m: the gas
    /// part as tabulated (the same pressure cycle) and the inertia part scaled by
    /// `(ω / ω_table)²`.
    pub fn harmonic_at_speed(&self, order: f64, omega: f64) -> Phasor {
        let k = (2.0 * order).round() as usize;
        if k == 0 || k > self.harmonics.len() {
            return self.harmonic(order);
        }
        let (t, g) = (self.harmonics[k - 1], self.gas_harmonics[k - 1]);
        let s = (omega / self.omega).powi(2);
        Phasor::new(g.re + s * (t.re - g.re), g.im + s * (t.im - g.im))
    }

    /// The harmonic of order `order` (a multiple of 0.5), N m; zero above the table.
    pub fn harmonic(&self, order: f64) -> Phasor {
        let k = (2.0 * order).round() as usize;
        if k == 0 {
            return Phasor::new(self.mean, 0.0);
        }
        self.harmonics.get(k - 1).copied().unwrap_or(Phasor::ZERO)
    }
}

/// `(2/N) Σ_m v_m e^(−i k θ_m / 2)` over `θ_m = 4π m / N`.
fn dft(v: &[f64], k: usize) -> Phasor {
    let n = v.len();
    let (mut re, mut im) = (0.0, 0.0);
    for (m, x) in v.iter().enumerate() {
        let a = 2.0 * PI * (k * m % n) as f64 / n as f64;
        re += x * a.cos();
        im -= x * a.sin();
    }
    Phasor::new(2.0 * re / n as f64, 2.0 * im / n as f64)
}

/// The genset's cylinder (`../shared/genset.md`): 118 mm bore, 135 mm stroke, 222.5 mm
/// conrod, reciprocating 2.70 kg piston assembly plus the rod's 1.36 kg small-end share.
pub fn genset_slider_crank() -> SliderCrank {
    SliderCrank {
        bore: 0.118,
        crank_radius: 0.0675,
        conrod: 0.2225,
        reciprocating_mass: 2.70 + 1.36,
    }
}

/// The rating the genset's cylinder is calibrated to, and what is held fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GensetRating {
    /// Brake power of the six cylinders, W (genset.md: about 130 kW).
    pub brake_power: f64,
    /// Engine speed, rad/s (1500 rpm).
    pub speed: f64,
    /// Friction mean effective pressure, Pa (genset.md: about 1.5 bar).
    pub fmep: f64,
    /// Cylinders.
    pub cylinders: usize,
}

impl GensetRating {
    /// genset.md: 130 kW brake at 1500 rpm, 1.5 bar FMEP, six cylinders.
    pub fn genset() -> Self {
        GensetRating {
            brake_power: 130.0e3,
            speed: 1500.0 * PI / 30.0,
            fmep: 1.5e5,
            cylinders: 6,
        }
    }

    /// The net indicated work per cylinder and cycle that gives the brake power, J:
    /// `W_i = (P_b / (n_cyl N/2) ) + FMEP V_d` with `N/2 = ω/4π` cycles per second.
    pub fn indicated_work_target(&self, displacement: f64) -> f64 {
        let cycles_per_s = self.speed / (4.0 * PI);
        self.brake_power / (self.cylinders as f64 * cycles_per_s) + self.fmep * displacement
    }
}

/// Fixed, documented inputs of the genset's single-zone model (fuel mass aside):
/// compression ratio 15.5 and 2.2 bar gauge charge pressure (the thesis's SL90 data,
/// seed 001 §4.3 Case I, items g and f), charge 330 K after the intercooler, exhaust manifold
/// 0.9 × the charge pressure (a turbocharged diesel's turbine inlet runs near and below its
/// boost at rated load, Heywood 1988 §6.8), wall 450 K, IVC 40° after BDC, EVO 50° before
/// BDC, `γ = 1.35` (the thesis's compression and expansion index, items l-m), diesel LHV
/// 42.5 MJ/kg, a single Wiebe burn `a = 5`, `m = 2` of 60° from 4° before TDC (a DI diesel's
/// start of combustion after its ignition delay), Woschni heat transfer, 5 RK4 steps per
/// degree. The ambient (crankcase) pressure is 1.013 bar.
pub fn genset_combustion_parameters(fuel_mass: f64, speed: f64) -> SingleZoneParameters {
    let charge = 1.013e5 + 2.2e5;
    SingleZoneParameters {
        bore: 0.118,
        stroke: 0.135,
        conrod: 0.2225,
        compression_ratio: 15.5,
        intake_pressure: charge,
        intake_temperature: 330.0,
        exhaust_pressure: 0.9 * charge,
        wall_temperature: 450.0,
        fuel_mass,
        lower_heating_value: 42.5e6,
        wiebe: Wiebe {
            a: 5.0,
            m: 2.0,
            start: (-4f64).to_radians(),
            duration: 60f64.to_radians(),
        },
        speed,
        gamma: 1.35,
        gas_constant: AIR_GAS_CONSTANT,
        ivc: (-140f64).to_radians(),
        evo: 130f64.to_radians(),
        heat_transfer: HeatTransfer::Woschni,
        steps_per_degree: 5,
    }
}

/// An alternative burn for the sensitivity study of the misfire detector (a detector
/// calibrated on [`genset_combustion_parameters`] scored on data made with this one): an
/// earlier, faster and more front-loaded burn, Wiebe `m = 1` of 45° from 10° before TDC,
/// everything else as [`genset_combustion_parameters`].
pub fn alternative_combustion_parameters(fuel_mass: f64, speed: f64) -> SingleZoneParameters {
    SingleZoneParameters {
        wiebe: Wiebe {
            a: 5.0,
            m: 1.0,
            start: (-10f64).to_radians(),
            duration: 45f64.to_radians(),
        },
        ..genset_combustion_parameters(fuel_mass, speed)
    }
}

/// Ambient pressure the genset's gauge pressures are measured from, Pa.
pub const AMBIENT: f64 = 1.013e5;

/// The calibrated genset cylinder.
#[derive(Debug, Clone, PartialEq)]
pub struct GensetCylinder {
    /// The model with the solved fuel mass.
    pub model: SingleZoneModel,
    /// Its pressure over the cycle.
    pub table: PressureTable,
    /// Solved fuel per cylinder and cycle, kg.
    pub fuel_mass: f64,
    /// Net indicated work per cylinder and cycle, J.
    pub indicated_work: f64,
    /// Brake power of the engine, W: `n_cyl (W_i − FMEP V_d) ω / 4π`.
    pub brake_power: f64,
    /// Peak pressure, Pa absolute.
    pub peak_pressure: f64,
    /// Crank angle of the peak, rad after firing TDC.
    pub peak_angle: f64,
}

/// Calibrate the genset's cylinder: with everything of [`genset_combustion_parameters`]
/// fixed, the **fuel mass** is the one unknown, solved by bisection (the net indicated work
/// rises monotonically with it) for the net indicated work of `rating`
/// ([`GensetRating::indicated_work_target`]); the peak pressure is then an output (the tests
/// check it lies in genset.md's 100-165 bar).
pub fn calibrate_genset(rating: &GensetRating) -> Result<GensetCylinder, CombustionError> {
    calibrate_with(rating, |fuel| {
        genset_combustion_parameters(fuel, rating.speed)
    })
}

/// [`calibrate_genset`] for another fixed parameter set (`params(fuel_mass)`), e.g. a
/// different burn law for a sensitivity study.
pub fn calibrate_with(
    rating: &GensetRating,
    params: impl Fn(f64) -> SingleZoneParameters,
) -> Result<GensetCylinder, CombustionError> {
    let crank = genset_slider_crank();
    let probe = SingleZoneModel::new(params(0.0))?;
    let target = rating.indicated_work_target(probe.displacement());
    let work =
        |fuel: f64| -> Result<(SingleZoneModel, Cycle, PressureTable, f64), CombustionError> {
            let model = SingleZoneModel::new(params(fuel))?;
            let cycle = model.run()?;
            let table = PressureTable::from_cycle(&cycle, AMBIENT);
            let w = table.indicated_work(&crank);
            Ok((model, cycle, table, w))
        };
    // Bracket: no fuel gives negative net work; 400 mg (about stoichiometric for the
    // trapped air) far more than the rating needs.
    let (mut lo, mut hi) = (0.0, 400e-6);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if work(mid)?.3 < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let fuel = 0.5 * (lo + hi);
    let (model, cycle, table, w) = work(fuel)?;
    let cycles_per_s = rating.speed / (4.0 * PI);
    Ok(GensetCylinder {
        model,
        fuel_mass: fuel,
        indicated_work: w,
        brake_power: rating.cylinders as f64
            * (w - rating.fmep * model.displacement())
            * cycles_per_s,
        peak_pressure: cycle.peak_pressure,
        peak_angle: cycle.peak_angle,
        table,
    })
}
