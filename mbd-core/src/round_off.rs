//! Round-off floors of the tolerances: how precisely a Newton solution can be known.
//!
//! IDA's Newton iteration solves `J δ = −F` with the residual `F` evaluated in double
//! precision: each entry carries a round-off of about `ε` times the magnitude of the terms it
//! sums, `n_i = ε (Σ_j |J_ij| |y_j| + |∂F_i/∂y'_i| |y'_i|)` (the entries of `y` are exact to
//! `ε |y_j|`, and the iteration matrix `J = ∂F/∂y + c_j ∂F/∂y'` carries each of them into
//! the residual). Any correction is therefore uncertain by `J⁻¹ n`, whatever the tolerance.
//! Away from singular positions that is far below every tolerance. Near a position where the
//! constraint Jacobian `Φ_q` loses rank (a flat four-bar), the motions its dependent rows no
//! longer fix are fixed only through its vanishing singular value `σ`, and their velocities
//! are uncertain by `n/σ`: measured on the 40-loop N-four-bar (`examples::parallelogram`),
//! 2 ms before the first flat position the couplers' Euler rates by ±7.5e-10 rad/s, with
//! the residual at its round-off (`Φ_q u` 3.5e-14 m/s, for coordinates of up to 40 m). At
//! rtol 1e-10 that is 7.5 tolerances: every Newton iteration stalled at round-off, IDA cut
//! the step to 1e-8 s and stopped.
//!
//! So after a setup of the iteration matrix (every setup once a floor comes within
//! [`FAR_BELOW`] of its tolerance, every [`SPARSE_EVERY`]-th before) the uncertainty is
//! estimated and each component's tolerance raised to it where it is larger
//! ([`DaeProblem::tolerance_floor`]): `J x = n ∘ s` is solved for [`SAMPLES`] vectors of
//! pseudo-random signs `s` (one while far below), and the floor of component `j` is
//! [`SAFETY`] times the largest `|x_j|`. The round-off `n_i` is taken
//! as the largest of its group (the three rows of one kind of a body; the position or the
//! velocity rows of a constraint), so that a row whose own terms happen to vanish is not
//! credited with a round-off far below its neighbours'. Where the floors are below the
//! tolerances (everywhere but near a rank loss) the weights are IDA's to the bit. IDA
//! computes its weights once per step, so a floor estimated during a step's retries takes
//! effect from the next step; a finite floor has no ceiling (a component whose floor is far
//! above its tolerance is then barely tested; a mechanism driven through a dead centre still
//! stops there, test `a_failure_at_a_dead_centre_names_the_dependent_rows`). A restart
//! ([`crate::ida::Ida::reinit`], as at a re-basing of a body's angles) drops the floors
//! ([`DaeProblem::forget_tolerance_floor`]): the restart's first step is weighed by the
//! tolerances alone, and its first setup estimates them afresh with all samples.
//!
//! [`DaeProblem::tolerance_floor`]: crate::ida::DaeProblem::tolerance_floor
//! [`DaeProblem::forget_tolerance_floor`]: crate::ida::DaeProblem::forget_tolerance_floor

use crate::dae::Dae;
use crate::layout::BODY_SLOTS;

/// Random-sign samples of the round-off per estimate.
pub const SAMPLES: usize = 3;

/// The floor is this multiple of the largest sampled uncertainty: the sampled `|x_j|` are
/// a typical size of `J⁻¹ n`, not a bound. Measured on the 40-loop N-four-bar over 20 s:
/// with 4 every tolerance from 1e-6 to 1e-12 passes (tip errors 0.36, 1.8e-3, 1.5e-4,
/// 6.3e-7 m), and 5 and 20 loops pass 1e-8 to 1e-12; 60 loops stop at a flat position at
/// 4.65 s at 1e-11 and 1e-12. In an earlier form of the rule (tolerance plus floor, the
/// floors also applied at once in the Newton test) 2, 4, 8 and 16 all passed the 40 loops.
/// With one sample instead of three the 40 loops stopped even at 1e-8 (at 10.5 s).
pub const SAFETY: f64 = 4.0;

/// While every floor is below this fraction of its tolerance, the estimate is made at
/// every [`SPARSE_EVERY`]-th setup only, with one sample instead of [`SAMPLES`] (a floor
/// approaches its tolerance as `1/σ`, slowly against the setups: on the N-four-bar it passes
/// from 1e-3 of the tolerance to the tolerance over hundreds of steps). Measured, `mbd-bench`
/// against the build without floors, same steps in every case: chain-1000 8.3-8.9 s
/// without, 9.1-9.9 s with (interleaved), of which `perf` puts 2-3 % in the floors.
pub const FAR_BELOW: f64 = 1e-3;

/// Setups per estimate while the floors are [`FAR_BELOW`] the tolerances.
pub const SPARSE_EVERY: usize = 8;

/// Scratch of the estimate (allocated with the first one).
#[derive(Debug)]
pub(crate) struct FloorScratch {
    noise: Vec<f64>,
    x: Vec<f64>,
    /// `∂F_i/∂y'_i`, the only entries of `∂F/∂y'` (1 for the coordinates and momenta, the
    /// mass for the velocities, 0 for the algebraic rows).
    d_yp: Vec<f64>,
    /// The largest floor-to-tolerance ratio IDA last reported (infinite: none yet).
    pub(crate) ratio: f64,
    /// Setups since the last estimate.
    skipped: usize,
}

impl Default for FloorScratch {
    fn default() -> Self {
        FloorScratch {
            noise: Vec::new(),
            x: Vec::new(),
            d_yp: Vec::new(),
            ratio: f64::INFINITY,
            skipped: 0,
        }
    }
}

/// A pseudo-random sign for entry `i` of sample `k` (splitmix64's finalizer).
fn sign(i: usize, k: usize) -> f64 {
    let mut h = (i as u64 + 1)
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add((k as u64 + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9));
    h = (h ^ (h >> 31)).wrapping_mul(0x94D0_49BB_1331_11EB);
    if (h >> 40) & 1 == 0 { 1.0 } else { -1.0 }
}

impl Dae<'_> {
    /// The round-off floors of the tolerances at `(y, y')`, from the iteration matrix just
    /// factored (module docs); none when the sparse solver is not in use.
    pub(crate) fn update_tolerance_floor(&mut self, y: &[f64], yp: &[f64]) {
        if !self.floor.is_empty()
            && self.floor_scratch.ratio < FAR_BELOW
            && self.floor_scratch.skipped + 1 < SPARSE_EVERY
        {
            self.floor_scratch.skipped += 1;
            return;
        }
        self.floor_scratch.skipped = 0;
        let Some(mut sys) = self.linear.take() else {
            self.floor.clear();
            return;
        };
        let l = self.layout;
        let n = l.len();
        let mut s = std::mem::take(&mut self.floor_scratch);
        if s.d_yp.len() != n {
            s.noise = vec![0.0; n];
            s.x = vec![0.0; n];
            s.d_yp = vec![0.0; n];
            for (b, body) in self.model.bodies().iter().enumerate() {
                s.d_yp[l.q(b)].fill(1.0);
                s.d_yp[l.u(b).start..l.u(b).start + 3].fill(body.mass);
                s.d_yp[l.gamma(b)].fill(1.0);
            }
        }
        let pattern = self
            .pattern
            .as_ref()
            .expect("a factored matrix has its pattern");
        for ((v, d), yp) in s.noise.iter_mut().zip(&s.d_yp).zip(yp) {
            *v = (d * yp).abs();
        }
        for (c, yc) in y.iter().enumerate() {
            let span = pattern.col_ptr()[c]..pattern.col_ptr()[c + 1];
            for (&r, v) in pattern.row_idx()[span.clone()].iter().zip(&sys.vals[span]) {
                s.noise[r] += (v * yc).abs();
            }
        }
        let group_max = |noise: &mut [f64]| {
            let m = noise.iter().fold(0.0f64, |a, v| a.max(*v));
            noise.fill(m * f64::EPSILON);
        };
        for b in 0..l.n_bodies {
            for k in 0..BODY_SLOTS / 3 {
                group_max(&mut s.noise[BODY_SLOTS * b + 3 * k..BODY_SLOTS * b + 3 * k + 3]);
            }
        }
        for ci in 0..self.model.constraints().len() {
            let rows = self.model.constraint_rows(ci);
            for start in [l.lambda().start, l.mu().start] {
                group_max(&mut s.noise[start + rows.start..start + rows.end]);
            }
        }
        // Far below every tolerance the estimate only watches for the floors' approach: one
        // sample is enough for that (the floors then change no weight).
        let far = !self.floor.is_empty() && s.ratio < FAR_BELOW;
        let samples = if far { 1 } else { SAMPLES };
        self.floor.clear();
        self.floor.resize(n, 0.0);
        for k in 0..samples {
            for (i, (x, v)) in s.x.iter_mut().zip(&s.noise).enumerate() {
                *x = v * sign(i, k);
            }
            if sys.lu.solve_in_place(&mut s.x).is_err() {
                self.floor.clear();
                break;
            }
            for (f, x) in self.floor.iter_mut().zip(&s.x) {
                *f = f.max(SAFETY * x.abs());
            }
        }
        self.linear = Some(sys);
        self.floor_scratch = s;
    }
}
