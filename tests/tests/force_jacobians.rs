//! The analytic force-element Jacobians (`ForceElement::jacobian`) in the assembled iteration
//! matrix: the elastic crank train (shaft segments joined by bushings, gas forces) against
//! central differences of the whole residual, and a shaft of beams whose matrix is the same
//! whether the beams' blocks are analytic or differenced.

use engine_models::crank_train::CrankTrain;
use mbd_beams::{Beam, BeamSection};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::dae::Dae;
use mbd_core::force::{ForceElement, ForceJacobian, ForceSink};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::{Frame, Vec3};
use mbd_core::{MarkerId, Model, ModelBuilder};

#[path = "support/matrix_check.rs"]
mod matrix_check;
use matrix_check::compare;

/// The elastic benchmark crank train 2 ms after firing TDC (bushings of 1e8 N/m and
/// 1e5 N m/rad between nine segments turning at 3600 rpm, gas forces near their peak): bound
/// 1e-6, the residual differences' own error on these stiff rows (their round-off `ε |r| / h`
/// and truncation `h² r'''/6`; measured 6e-9) with margin; forward-differenced element blocks
/// had errors up to 4e-6 of the row.
#[test]
fn elastic_crank_train_matrix_matches_differences_of_the_residual() {
    let mut mb = ModelBuilder::new();
    CrankTrain::add_benchmark_elastic(&mut mb).unwrap();
    let model = mb.build().unwrap();
    let (worst, missing, _) = compare(&model, 0.002, 5.0e4, Some(2));
    println!("elastic crank train: worst relative difference {worst:.2e}");
    assert_eq!(missing, 0);
    assert!(worst < 1e-6, "{worst}");
}

/// A beam whose Jacobian is left to the core's differences.
struct Differenced(Beam);

impl ForceElement for Differenced {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn markers(&self) -> &[MarkerId] {
        self.0.markers()
    }
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        self.0.load(kin, sink)
    }
    fn jacobian(&self, _kin: &Kinematics, _jac: &mut ForceJacobian) -> bool {
        false
    }
}

/// A spinning shaft of `n` lumped masses joined by steel beams.
fn beam_shaft(n: usize, analytic: bool) -> Model {
    let s = BeamSection::circular(2.1e11, 8.1e10, 0.03).with_c_ratio(1e-5);
    let mut mb = ModelBuilder::new();
    let spin = Vec3::new(300.0, 0.0, 0.0);
    let mut prev = None;
    for k in 0..n {
        let r = Vec3::new(0.1 * k as f64, 1e-5 * k as f64, -2e-5 * (k % 3) as f64);
        let b = mb.add_body(
            Body::new(format!("m{k}"), 2.0, cuboid_inertia(2.0, 0.05, 0.1, 0.1))
                .at(r)
                .with_velocity(spin.cross(&r) + Vec3::new(0.0, 0.01 * k as f64, 0.0))
                .with_angular_velocity(spin + Vec3::new(0.1 * k as f64, 0.0, 0.2)),
        );
        if let Some(p) = prev {
            let j = mb.add_marker(
                format!("m{}.j", k - 1),
                BodyRef::Body(p),
                Frame::at(Vec3::new(0.03, 0.0, 0.0)),
            );
            let i = mb.add_marker(
                format!("m{k}.i"),
                BodyRef::Body(b),
                Frame::at(Vec3::new(-0.03, 0.0, 0.0)),
            );
            let beam = Beam::new(format!("beam{k}"), i, j, 0.04, s).unwrap();
            if analytic {
                mb.add_force(beam);
            } else {
                mb.add_force(Differenced(beam));
            }
        }
        prev = Some(b);
    }
    mb.build().unwrap()
}

/// The same shaft with analytic and with differenced beam blocks: the same entries to the forward differences' truncation (4e-6 of the row, bound 1e-5), and
/// the time of a matrix assembly of each (printed, not asserted).
#[test]
fn beam_shaft_matrix_is_the_same_analytic_or_differenced() {
    let n = 12;
    let (ma, md) = (beam_shaft(n, true), beam_shaft(n, false));
    let mut da = Dae::new(&ma, 0.5);
    let mut dd = Dae::new(&md, 0.5);
    let (y, _) = da.consistent_initial_state(0.0).unwrap();
    // The patterns hold the entries nonzero at generic states, and the differences' round-off
    // differs from the closed forms there: compare the values on both patterns' entries.
    let pa = da.jacobian_pattern().clone();
    let pd = dd.jacobian_pattern().clone();
    let (mut va, mut vd) = (vec![0.0; pa.nnz()], vec![0.0; pd.nnz()]);
    let time = |dae: &mut Dae, vals: &mut [f64]| {
        assert_eq!(dae.jacobian_values(0.0, &y, 1e4, vals), 0);
        let start = std::time::Instant::now();
        for _ in 0..20 {
            dae.jacobian_values(0.0, &y, 1e4, vals);
        }
        start.elapsed().as_secs_f64() / 20.0
    };
    let (ta, td) = (time(&mut da, &mut va), time(&mut dd, &mut vd));
    let mut row_scale = vec![1.0f64; pa.n()];
    let mut diff = vec![0.0f64; pa.n()];
    let value = |p: &mbd_core::jacobian::JacobianPattern, v: &[f64], r: usize, c: usize| {
        p.index(r, c).map_or(0.0, |i| v[i])
    };
    for p in [&pa, &pd] {
        for c in 0..p.n() {
            for &r in &p.row_idx()[p.col_ptr()[c]..p.col_ptr()[c + 1]] {
                let (a, d) = (value(&pa, &va, r, c), value(&pd, &vd, r, c));
                row_scale[r] = row_scale[r].max(d.abs());
                diff[r] = diff[r].max((a - d).abs());
            }
        }
    }
    let worst = diff
        .iter()
        .zip(&row_scale)
        .map(|(d, s)| d / s)
        .fold(0.0, f64::max);
    println!(
        "beam shaft ({n} bodies): analytic vs differenced {worst:.1e}; assembly {:.0} µs analytic, {:.0} µs differenced",
        ta * 1e6,
        td * 1e6
    );
    assert!(worst < 1e-5, "{worst}");
}
