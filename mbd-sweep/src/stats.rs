//! The outputs of a run: numbers of its summary, by dotted path or JSON pointer, and
//! statistics of its output channels ([`crate::spec::Stat`]).

use crate::spec::{OutputSpec, Stat};
use mbd_core::results::History;

/// The number at `key` of `summary`: a JSON pointer (`/final_state/block.x`) or a dotted
/// path (`contact.separations`, `statistics.steps`; an array element by its index,
/// `frequency_response_lines.0.1`). Booleans count as 0 and 1.
pub fn summary_value(summary: &serde_json::Value, key: &str) -> Result<f64, String> {
    let found = if key.starts_with('/') {
        summary.pointer(key)
    } else {
        key.split('.').try_fold(summary, |v, step| match v {
            serde_json::Value::Object(m) => m.get(step),
            serde_json::Value::Array(a) => step.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        })
    };
    match found {
        Some(serde_json::Value::Number(n)) => n
            .as_f64()
            .ok_or_else(|| format!("summary key `{key}`: {n} is not a number")),
        Some(serde_json::Value::Bool(b)) => Ok(f64::from(u8::from(*b))),
        Some(serde_json::Value::Null) => Err(format!("summary key `{key}` is null in this run")),
        Some(other) => Err(format!(
            "summary key `{key}` is not a number but {}",
            match other {
                serde_json::Value::Object(_) => "an object",
                serde_json::Value::Array(_) => "an array",
                _ => "a string",
            }
        )),
        None => {
            let keys = match summary {
                serde_json::Value::Object(m) => m.keys().cloned().collect::<Vec<_>>().join(", "),
                _ => String::new(),
            };
            Err(format!(
                "summary key `{key}` is not in the run's summary (its keys: {keys})"
            ))
        }
    }
}

/// The samples of `channel` in `h` at or after `after` s, with their times.
fn samples(h: &History, channel: &str, after: f64) -> Result<(Vec<f64>, Vec<f64>), String> {
    let x = h.channel(channel).ok_or_else(|| {
        format!(
            "channel `{channel}` is not among the run's output channels ({}); list it in the \
             model's `output.channels`",
            h.channels.join(", ")
        )
    })?;
    let t = h
        .channel("time")
        .ok_or_else(|| "the run has no `time` channel".to_string())?;
    let keep: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= after).collect();
    if keep.is_empty() {
        return Err(format!(
            "channel `{channel}`: no samples at or after {after} s"
        ));
    }
    Ok((
        keep.iter().map(|&k| t[k]).collect(),
        keep.iter().map(|&k| x[k]).collect(),
    ))
}

/// `∫ f dt / T` by the trapezoidal rule over the samples (the value itself for one sample).
fn time_mean(t: &[f64], f: impl Fn(usize) -> f64) -> f64 {
    let span = t[t.len() - 1] - t[0];
    if t.len() < 2 || span <= 0.0 {
        return f(0);
    }
    (1..t.len())
        .map(|k| 0.5 * (f(k - 1) + f(k)) * (t[k] - t[k - 1]))
        .sum::<f64>()
        / span
}

/// The statistic `stat` of `channel` over the samples of `h` at or after `after` s.
pub fn channel_stat(h: &History, channel: &str, stat: &Stat, after: f64) -> Result<f64, String> {
    let (t, x) = samples(h, channel, after)?;
    let max = || x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = || x.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(match stat {
        Stat::Max => max(),
        Stat::Min => min(),
        Stat::PeakToPeak => max() - min(),
        Stat::Mean => time_mean(&t, |k| x[k]),
        Stat::Rms => time_mean(&t, |k| x[k] * x[k]).sqrt(),
        Stat::Order {
            angle,
            order,
            cycle,
        } => {
            let (_, a) = samples(h, angle, after)?;
            let cycle = cycle.unwrap_or(std::f64::consts::TAU);
            let covered = (a[a.len() - 1] - a[0]).abs();
            let cycles = (covered / cycle + 1e-9).floor() as usize;
            let sp = engine_models::orders::order_spectrum(&a, &x, cycle, cycles, order.max(1.0))
                .map_err(|e| format!("order {order} of `{channel}` against `{angle}`: {e}"))?;
            sp.amplitude_at(*order).ok_or_else(|| {
                format!(
                    "order {order} of `{channel}`: not a line of the spectrum over {cycles} \
                     whole cycles (orders are multiples of 1/cycles)"
                )
            })?
        }
    })
}

/// Every output of `outputs` for one run: `(column, value or why not)`.
pub fn outputs_of(
    outputs: &[OutputSpec],
    summary: &serde_json::Value,
    history: Option<&History>,
) -> Vec<(String, Result<f64, String>)> {
    outputs
        .iter()
        .map(|o| {
            let v = match o {
                OutputSpec::Summary { key, .. } => summary_value(summary, key),
                OutputSpec::Channel {
                    channel,
                    stat,
                    after,
                    ..
                } => match history {
                    Some(h) => channel_stat(h, channel, stat, after.unwrap_or(f64::NEG_INFINITY)),
                    None => Err("channel statistics need a Model base".to_string()),
                },
            };
            (o.name(), v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine_history(n: usize) -> History {
        // x = 1 + 2 sin(3θ), θ = 2π t over 4 s: 4 revolutions.
        let mut h = History {
            channels: vec!["time".into(), "theta".into(), "x".into()],
            rows: Vec::new(),
        };
        for k in 0..=n {
            let t = 4.0 * k as f64 / n as f64;
            let th = std::f64::consts::TAU * t;
            h.rows.push(vec![t, th, 1.0 + 2.0 * (3.0 * th).sin()]);
        }
        h
    }

    #[test]
    fn statistics_of_a_sine_match_the_closed_forms() {
        let h = sine_history(4000);
        let s = |st: Stat| channel_stat(&h, "x", &st, f64::NEG_INFINITY).unwrap();
        // Sampled at 4000 points over 12 periods: the extremes within 1 - cos(2π·3/1000).
        assert!((s(Stat::Max) - 3.0).abs() < 1e-3);
        assert!((s(Stat::Min) + 1.0).abs() < 1e-3);
        assert!((s(Stat::PeakToPeak) - 4.0).abs() < 2e-3);
        // Trapezoidal means over whole periods: exact to round-off for a sampled sine.
        assert!((s(Stat::Mean) - 1.0).abs() < 1e-9);
        // rms² = 1 + 2²/2 = 3.
        assert!((s(Stat::Rms) - 3f64.sqrt()).abs() < 1e-9);
        let o3 = s(Stat::Order {
            angle: "theta".into(),
            order: 3.0,
            cycle: None,
        });
        // The spectrum resamples the record linearly onto its angle grid: a harmonic that
        // advances θ per sample is attenuated by at most θ²/6 (θ = 3·2π/1000: 5.9e-5).
        let theta: f64 = 3.0 * std::f64::consts::TAU / 1000.0;
        assert!(
            (o3 - 2.0).abs() < 2.0 * theta * theta / 6.0,
            "order 3 amplitude {o3}"
        );
    }

    #[test]
    fn summary_keys_by_dots_and_by_pointer() {
        let v = serde_json::json!({"a": {"b.c": 2.5, "d": [1, 2]}, "ok": true, "s": "x"});
        assert_eq!(summary_value(&v, "a.d.1"), Ok(2.0));
        assert_eq!(summary_value(&v, "/a/b.c"), Ok(2.5));
        assert_eq!(summary_value(&v, "ok"), Ok(1.0));
        assert!(summary_value(&v, "s").unwrap_err().contains("not a number"));
        assert!(
            summary_value(&v, "zz")
                .unwrap_err()
                .contains("its keys: a, ok, s")
        );
    }
}
