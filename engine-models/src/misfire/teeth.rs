//! Tooth-timing files (`../shared/genset.md`), crankshaft speed from them (seed 001 eq 4.4)
//! and the speed's order analysis over whole 720° cycles from cylinder 1's firing TDC.

use crate::orders::Phasor;
use std::f64::consts::PI;

/// A tooth-timing record: the capture time of every leading edge.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothRecord {
    /// Teeth on the wheel `Z`.
    pub teeth: usize,
    /// Edge times, s (edge `j` at the nominal crank angle `j · 2π/Z` after cylinder 1's firing
    /// TDC), strictly increasing; `2 Z n + 1` of them for `n` whole cycles.
    pub times: Vec<f64>,
}

/// Why a tooth-timing file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToothError {
    /// A malformed line.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// File name.
        file: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// The record as a whole does not fit.
    #[error("{file}: {message}")]
    Record {
        /// File name.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl ToothRecord {
    /// Read the CSV of `../shared/genset.md` (`tooth,t_us`, cumulative edge index from 0,
    /// capture time in µs) for a wheel of `teeth` teeth. Errors name the file, line and
    /// column: a missing or different header, a non-numeric field, an edge index that is not
    /// the previous plus one (from 0), a time that does not increase, and a record that is
    /// not a whole number (at least one) of 720° cycles.
    pub fn parse(text: &str, file: &str, teeth: usize) -> Result<Self, ToothError> {
        let syntax = |line: usize, column: usize, message: String| ToothError::Syntax {
            file: file.to_string(),
            line,
            column,
            message,
        };
        let mut lines = text.lines().enumerate();
        let header = lines.next().map(|(_, l)| l.trim()).unwrap_or("");
        if header != "tooth,t_us" {
            return Err(syntax(
                1,
                1,
                format!("expected the header \"tooth,t_us\", got \"{header}\""),
            ));
        }
        let mut times = Vec::new();
        for (i, raw) in lines {
            let line = i + 1;
            let l = raw.trim_end();
            if l.trim().is_empty() {
                continue;
            }
            let Some((a, b)) = l.split_once(',') else {
                return Err(syntax(line, 1, "expected two fields \"tooth,t_us\"".into()));
            };
            let tooth: usize = a.trim().parse().map_err(|_| {
                syntax(
                    line,
                    1,
                    format!("tooth index \"{}\" is not a non-negative integer", a.trim()),
                )
            })?;
            let col = a.len() + 2;
            let t_us: f64 = b.trim().parse().map_err(|_| {
                syntax(
                    line,
                    col,
                    format!("time \"{}\" is not a number (µs)", b.trim()),
                )
            })?;
            if !t_us.is_finite() {
                return Err(syntax(line, col, format!("time {t_us} is not finite")));
            }
            if tooth != times.len() {
                return Err(syntax(
                    line,
                    1,
                    format!(
                        "expected edge {} (edges count up from 0 by one), got {tooth}",
                        times.len()
                    ),
                ));
            }
            let t = t_us * 1e-6;
            if let Some(&last) = times.last()
                && t <= last
            {
                return Err(syntax(
                    line,
                    col,
                    format!(
                        "time {t_us} µs does not increase (previous {} µs)",
                        last * 1e6
                    ),
                ));
            }
            times.push(t);
        }
        let per_cycle = 2 * teeth;
        let intervals = times.len().saturating_sub(1);
        if intervals < per_cycle || intervals % per_cycle != 0 {
            return Err(ToothError::Record {
                file: file.to_string(),
                message: format!(
                    "{} edges make {intervals} intervals: expected a whole number (at least 1) of 720° cycles of {per_cycle} intervals for {teeth} teeth, i.e. 2·{teeth}·n + 1 edges",
                    times.len()
                ),
            });
        }
        Ok(ToothRecord { teeth, times })
    }

    /// The record as the CSV of `../shared/genset.md`, times in µs to 0.1 µs.
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(16 * self.times.len() + 16);
        s.push_str("tooth,t_us\n");
        for (j, t) in self.times.iter().enumerate() {
            s.push_str(&format!("{j},{:.1}\n", t * 1e6));
        }
        s
    }

    /// Whole 720° cycles held.
    pub fn cycles(&self) -> usize {
        (self.times.len() - 1) / (2 * self.teeth)
    }

    /// Speed per interval by eq 4.4, `ω_m = Δφ / Δt_m` with `Δφ = 2π/Z` (rad/s), placed at the
    /// interval's middle angle `α_m = (m + ½) Δφ` (rad after cylinder 1's firing TDC).
    pub fn speed(&self) -> (Vec<f64>, Vec<f64>) {
        let dphi = 2.0 * PI / self.teeth as f64;
        let n = self.times.len() - 1;
        let angles = (0..n).map(|m| (m as f64 + 0.5) * dphi).collect();
        let speed = self
            .times
            .windows(2)
            .map(|w| dphi / (w[1] - w[0]))
            .collect();
        (angles, speed)
    }
}

/// The order content of the speed of a [`ToothRecord`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedOrders {
    /// Mean speed, rad/s.
    pub mean: f64,
    /// The orders analysed.
    pub orders: Vec<f64>,
    /// Their phasors over all the record's cycles, rad/s: `ω ≈ ω̄ + Σ Re[S_q e^(i q α)]`.
    pub phasors: Vec<Phasor>,
    /// The same per cycle, `[cycle][order]`.
    pub per_cycle: Vec<Vec<Phasor>>,
}

/// The order components of the tooth speed at `orders` (multiples of 0.5), over every whole
/// 720° cycle of the record, phases referred to cylinder 1's firing TDC (`α = 0` at edge 0):
/// `S_q = (2/N) Σ_m (ω_m − ω̄) e^(−i q α_m) / sinc(q Δφ / 2)`, the sinc undoing the average
/// over a tooth interval (a component `cos(q α)` averaged over `Δφ` is scaled by
/// `sin(qΔφ/2)/(qΔφ/2)`). Whole cycles make every half order an exact harmonic of the window,
/// so the fixed tooth pitch errors and the wheel's run-out (once per revolution) reach only the
/// whole orders.
pub fn speed_orders(rec: &ToothRecord, orders: &[f64]) -> SpeedOrders {
    let (angles, speed) = rec.speed();
    let per = 2 * rec.teeth;
    let dphi = 2.0 * PI / rec.teeth as f64;
    let mean = speed.iter().sum::<f64>() / speed.len() as f64;
    let sinc = |q: f64| {
        let x = 0.5 * q * dphi;
        if x == 0.0 { 1.0 } else { x.sin() / x }
    };
    let dft = |range: std::ops::Range<usize>, q: f64| {
        let n = range.len() as f64;
        let c = range.fold(Phasor::ZERO, |a, m| {
            a + Phasor::from_polar(speed[m] - mean, -q * angles[m])
        });
        c * (2.0 / (n * sinc(q)))
    };
    let cycles = rec.cycles();
    let phasors = orders.iter().map(|&q| dft(0..cycles * per, q)).collect();
    let per_cycle = (0..cycles)
        .map(|c| {
            orders
                .iter()
                .map(|&q| dft(c * per..(c + 1) * per, q))
                .collect()
        })
        .collect();
    SpeedOrders {
        mean,
        orders: orders.to_vec(),
        phasors,
        per_cycle,
    }
}
