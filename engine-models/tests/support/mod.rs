//! Helpers shared by the mounted-engine tests: the FCM of the seed's imperfect engine and
//! the comparison of two runs' mount-force orders.

use engine_models::mounted::run::{MountRun, RunOptions, run_fcm};
use engine_models::mounted::{MountedEngineSpec, Params, Variant};
use engine_models::orders::order_spectrum;

/// The FCM of the seed's imperfect engine, optimized set, at its first operating point
/// (1200 rpm, 2061 N m), calibrated once, for the options given to each call.
pub fn fcm_imperfect() -> impl Fn(&RunOptions) -> MountRun {
    let spec = MountedEngineSpec::seed();
    let point = spec.operating_points[0];
    let cal = spec.calibrate(&point, Variant::Imperfect).unwrap();
    move |opts| {
        run_fcm(
            &spec,
            Params::Optimized,
            Variant::Imperfect,
            &point,
            &cal,
            opts,
        )
        .unwrap()
    }
}

/// The order-`o` complex amplitudes of the nine mount channels of a run over `cycles`.
pub fn orders(run: &MountRun, cycles: usize, o: f64) -> Vec<(f64, f64)> {
    let h = &run.history;
    let mut out = Vec::new();
    for m in 0..3 {
        for a in 0..3 {
            let v: Vec<f64> = h.forces.iter().map(|f| f[m][a]).collect();
            let s = order_spectrum(&h.crank_angle, &v, 4.0 * std::f64::consts::PI, cycles, 3.0)
                .unwrap();
            let p = s.phasor_at(o).unwrap();
            out.push((p.re, p.im));
        }
    }
    out
}

/// The largest complex difference of `run`'s order amplitudes (`orders`, over `cycles`) from
/// `reference`'s, relative to the largest of them in the reference's channel.
pub fn largest_order_difference(
    run: &MountRun,
    reference: &MountRun,
    cycles: usize,
    order_list: &[f64],
) -> f64 {
    let (a, b): (Vec<_>, Vec<_>) = order_list
        .iter()
        .map(|&o| (orders(run, cycles, o), orders(reference, cycles, o)))
        .unzip();
    let norm = |p: (f64, f64)| p.0.hypot(p.1);
    let mut worst = 0.0f64;
    for ch in 0..9 {
        let scale = b.iter().map(|b| norm(b[ch])).fold(0.0f64, f64::max);
        for (a, b) in a.iter().zip(&b) {
            worst = worst.max(norm((a[ch].0 - b[ch].0, a[ch].1 - b[ch].1)) / scale);
        }
    }
    worst
}
