//! Misfire (weak cylinder) detection from crankshaft tooth timing (seed 001 §4.3-4.4, issue
//! 19 items 4-6): the tooth-timing file format and the speed from it ([`teeth`], eq 4.4),
//! a synthesizer of development data with the noise of `../shared/genset.md` ([`synth`]),
//! and the detector ([`detect`]). [`Genset`] ties them to the bundled genset.

pub mod detect;
pub mod synth;
pub mod teeth;

use crate::combustion::{CombustionError, SingleZoneModel, SingleZoneParameters};
use crate::torsion::excitation::{
    AMBIENT, CylinderTorque, GensetCylinder, GensetRating, PressureTable, SliderCrank,
    calibrate_with, genset_combustion_parameters, genset_slider_crank,
};
use crate::torsion::{EngineLayout, TorsionModel, TorsionSpec};
use detect::Detector;
use synth::{SynthCase, SynthSettings, ToothNoise, case_rng, genset_sim, synthesize};
use teeth::ToothRecord;

/// The genset with a calibrated cylinder: everything the synthesizer and the detector need.
#[derive(Debug, Clone)]
pub struct Genset {
    /// The chain.
    pub model: TorsionModel,
    /// Its engine.
    pub layout: EngineLayout,
    /// The slider crank of each cylinder.
    pub crank: SliderCrank,
    /// The calibrated cylinder.
    pub cylinder: GensetCylinder,
    /// Its motored pressure (the same model without fuel).
    pub motored: PressureTable,
    /// Its torque at the rated speed.
    pub torque: CylinderTorque,
    /// The rating.
    pub rating: GensetRating,
}

impl Genset {
    /// The genset of `spec` (which needs an `engine` section) with the cylinder of
    /// [`genset_combustion_parameters`] calibrated to [`GensetRating::genset`].
    pub fn new(spec: &TorsionSpec) -> Result<Self, String> {
        Self::with_pressure(spec, genset_combustion_parameters)
    }

    /// The same with another fixed parameter set `params(fuel_mass, speed)` (another burn
    /// law, say), calibrated to the same rating.
    pub fn with_pressure(
        spec: &TorsionSpec,
        params: impl Fn(f64, f64) -> SingleZoneParameters,
    ) -> Result<Self, String> {
        let layout = spec
            .engine_layout()
            .ok_or("the model has no engine section (cylinders, firing, pickup)")?;
        let rating = GensetRating {
            speed: layout.speed,
            ..GensetRating::genset()
        };
        let err = |e: CombustionError| format!("combustion model: {e}");
        let cylinder = calibrate_with(&rating, |fuel| params(fuel, rating.speed)).map_err(err)?;
        let motored_cycle = SingleZoneModel::new(params(0.0, rating.speed))
            .map_err(err)?
            .run()
            .map_err(err)?;
        let motored = PressureTable::from_cycle(&motored_cycle, AMBIENT);
        let crank = genset_slider_crank();
        let torque = CylinderTorque::new(&crank, &cylinder.table, rating.speed, 12.0);
        Ok(Genset {
            model: spec.model(),
            layout,
            crank,
            cylinder,
            motored,
            torque,
            rating,
        })
    }

    /// Synthesize the tooth record of `case` (every random draw from `case.seed`).
    pub fn synthesize(&self, case: &SynthCase, settings: &SynthSettings) -> ToothRecord {
        let mut rng = case_rng(case.seed);
        let cycles_total = (self.layout.speed * settings.settle / (4.0 * std::f64::consts::PI))
            .ceil() as usize
            + case.cycles
            + 3;
        let sim = genset_sim(
            &self.model,
            &self.layout,
            &self.crank,
            &self.cylinder,
            &self.motored,
            self.rating.fmep,
            case.weak,
            &case.noise,
            cycles_total,
            &mut rng,
        );
        synthesize(&sim, case, settings, &mut rng)
    }

    /// The detector for this genset, expecting `noise`.
    pub fn detector(&self, noise: ToothNoise) -> Result<Detector, String> {
        Detector::new(&self.model, &self.layout, self.torque.clone(), noise)
    }
}
