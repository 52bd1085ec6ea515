//! The points of a sweep, in a fixed order, each with a stable id.
//!
//! **Grid**: every combination of the axes' values, the last axis varying fastest; a
//! `range: (start, stop, n)` gives `start + k (stop − start)/(n − 1)`, `k = 0..n` (`start`
//! alone for `n = 1`). **List**: the points as listed. **Random**: each coordinate
//! `low + u (high − low)`, `u` uniform in [0, 1). **Latin hypercube** (McKay, Beckman and
//! Conover 1979): for each parameter `j` a random permutation `π_j` of `0..n`, and point `i`
//! at `u_ij = (π_j(i) + v_ij)/n` with `v_ij` uniform in [0, 1): each parameter's range is cut
//! into `n` equal strata and every stratum holds exactly one point. The random draws come
//! from ChaCha8 seeded with `seed` (`rand_chacha`, a stable stream), drawn in the order
//! point by point, parameter by parameter (Random) or parameter by parameter, the
//! permutation then the offsets (Latin hypercube): the same seed gives the same points.

use crate::spec::{Bound, Parameters, SweepSpec};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One point of a sweep (serde: a point travels to a worker as JSON).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Point {
    /// Position in the sweep, from 0.
    pub index: usize,
    /// Stable id: `p` and the index, zero-padded to the width of the last index (`p03` of
    /// 16 points); the name of the point's folder under `runs/`.
    pub id: String,
    /// `(path, value)` per parameter, in the spec's order.
    pub values: Vec<(String, f64)>,
}

/// The value `k` of `n` evenly spaced from `start` to `stop` inclusive.
fn linspace(start: f64, stop: f64, n: usize, k: usize) -> f64 {
    if n <= 1 {
        start
    } else if k == n - 1 {
        stop
    } else {
        start + (stop - start) * k as f64 / (n - 1) as f64
    }
}

/// The coordinates in [0, 1) of `n` points in `d` dimensions: a Latin hypercube or
/// independent uniform draws (module docs).
fn unit_samples(n: usize, d: usize, seed: u64, latin: bool) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = vec![vec![0.0; d]; n];
    if latin {
        for j in 0..d {
            let mut perm: Vec<usize> = (0..n).collect();
            perm.shuffle(&mut rng);
            for (i, p) in perm.iter().enumerate() {
                let v: f64 = rng.random();
                u[i][j] = (*p as f64 + v) / n as f64;
            }
        }
    } else {
        for row in &mut u {
            for x in row.iter_mut() {
                *x = rng.random();
            }
        }
    }
    u
}

fn sampled(n: usize, seed: u64, bounds: &[Bound], latin: bool) -> Vec<Vec<(String, f64)>> {
    unit_samples(n, bounds.len(), seed, latin)
        .into_iter()
        .map(|row| {
            row.iter()
                .zip(bounds)
                .map(|(u, b)| (b.path.clone(), b.low + u * (b.high - b.low)))
                .collect()
        })
        .collect()
}

impl SweepSpec {
    /// The points, in order (module docs); deterministic for a given spec (and seed).
    pub fn points(&self) -> Vec<Point> {
        let values: Vec<Vec<(String, f64)>> = match &self.parameters {
            Parameters::Grid(axes) => {
                let levels: Vec<Vec<f64>> = axes
                    .iter()
                    .map(|a| match (&a.values, a.range) {
                        (Some(v), _) => v.clone(),
                        (None, Some((start, stop, n))) => {
                            (0..n).map(|k| linspace(start, stop, n, k)).collect()
                        }
                        (None, None) => Vec::new(),
                    })
                    .collect();
                let total: usize = levels.iter().map(Vec::len).product();
                (0..total)
                    .map(|mut k| {
                        let mut point = vec![(String::new(), 0.0); axes.len()];
                        for (j, a) in axes.iter().enumerate().rev() {
                            let n = levels[j].len();
                            point[j] = (a.path.clone(), levels[j][k % n]);
                            k /= n;
                        }
                        point
                    })
                    .collect()
            }
            Parameters::List { paths, points } => points
                .iter()
                .map(|v| paths.iter().cloned().zip(v.iter().copied()).collect())
                .collect(),
            Parameters::Random { n, seed, bounds } => sampled(*n, *seed, bounds, false),
            Parameters::LatinHypercube { n, seed, bounds } => sampled(*n, *seed, bounds, true),
        };
        let width = values.len().saturating_sub(1).to_string().len();
        values
            .into_iter()
            .enumerate()
            .map(|(index, values)| Point {
                index,
                id: format!("p{index:0width$}"),
                values,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_hits_both_ends_exactly() {
        assert_eq!(linspace(1500.0, 4500.0, 16, 0), 1500.0);
        assert_eq!(linspace(1500.0, 4500.0, 16, 15), 4500.0);
        assert_eq!(linspace(1500.0, 4500.0, 16, 1), 1700.0);
        assert_eq!(linspace(2.0, 9.0, 1, 0), 2.0);
    }
}
