//! Frequency and decay of a sampled free response: the dominant frequency from the peak of
//! the Hann-windowed discrete Fourier transform, refined between bins on the discrete-time
//! Fourier transform (a zoom DFT, so the peak is located to rounding rather than to a bin),
//! and the damping ratio from the logarithmic decrement of successive maxima.
//!
//! Why the windowed peak is the damped frequency: a response `e^{−at} cos(ω_d t + φ)` times a
//! real non-negative window `w` is `Re(e^{iω_d t} g(t))` with `g = w e^{−at} e^{iφ}`, whose
//! transform is `G(Ω − ω_d)/2` plus the mirror image at `−ω_d`. `|G|` is even in its argument
//! (`g e^{−iφ}` is real) and largest at zero (`|∫ g e^{−iΩt}| ≤ ∫ |g|`), so the peak is at
//! `ω_d` up to the leakage of the mirror image, which the Hann window makes small once the
//! record holds a few cycles (measured in the tests below).

use std::f64::consts::PI;

/// The symmetric Hann window of `n` points, `w_k = (1 − cos(2πk/(n − 1)))/2` (zero at both
/// ends; `[1.0]` for a single point).
pub fn hann(n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![1.0; n];
    }
    (0..n)
        .map(|k| 0.5 * (1.0 - (2.0 * PI * k as f64 / (n - 1) as f64).cos()))
        .collect()
}

/// `|Σ_k w_k x_k e^{−2πi f k dt}|`: the magnitude of the discrete-time Fourier transform of
/// the windowed samples `w ∘ x` (spacing `dt`, s) at frequency `f` (Hz).
pub fn windowed_dtft_magnitude(x: &[f64], w: &[f64], dt: f64, f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (k, (xk, wk)) in x.iter().zip(w).enumerate() {
        let (s, c) = (2.0 * PI * f * k as f64 * dt).sin_cos();
        re += wk * xk * c;
        im -= wk * xk * s;
    }
    re.hypot(im)
}

/// The dominant frequency (Hz) of uniformly spaced samples `x` (spacing `dt`, s): the mean
/// is removed, a Hann window applied, the largest DFT bin above zero frequency found, and the
/// maximum of the DTFT magnitude located between its neighbours by golden-section search
/// (the main lobe of the Hann window spans two bins either side, so the magnitude is
/// unimodal there) to `1e-12` of the bin width. `None` for fewer than 8 samples or a
/// constant signal.
pub fn dominant_frequency(x: &[f64], dt: f64) -> Option<f64> {
    let n = x.len();
    if n < 8 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let w = hann(n);
    let df = 1.0 / (n as f64 * dt);
    let mag = |f: f64| windowed_dtft_magnitude(&centred, &w, dt, f);
    let (best, peak) = (1..n / 2)
        .map(|k| (k, mag(k as f64 * df)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    if peak <= 0.0 {
        return None;
    }
    let (mut a, mut b) = ((best as f64 - 1.0) * df, (best as f64 + 1.0) * df);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (mag(c), mag(d));
    while b - a > 1e-12 * df {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = mag(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = mag(d);
        }
    }
    Some(0.5 * (a + b))
}

/// Interior local maxima `(t, value)` of samples at uniformly spaced `times`, each refined by
/// the parabola through the sample and its two neighbours.
pub fn maxima(times: &[f64], values: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for k in 1..values.len().saturating_sub(1) {
        let (y0, y1, y2) = (values[k - 1], values[k], values[k + 1]);
        if y1 > y0 && y1 >= y2 {
            let curvature = y0 - 2.0 * y1 + y2;
            let p = if curvature < 0.0 {
                0.5 * (y0 - y2) / curvature
            } else {
                0.0
            };
            let h = 0.5 * (times[k + 1] - times[k - 1]);
            out.push((times[k] + p * h, y1 - 0.25 * (y0 - y2) * p));
        }
    }
    out
}

/// Damping ratio from the logarithmic decrement of a free decay: successive maxima of
/// `e^{−ζωt} cos(ω sqrt(1 − ζ²) t + φ)` are one damped period apart and in the ratio
/// `e^{δ}`, `δ = 2πζ / sqrt(1 − ζ²)`, so `ζ = δ / sqrt(4π² + δ²)` with
/// `δ = ln(a_first / a_last) / cycles`.
pub fn damping_from_decrement(a_first: f64, a_last: f64, cycles: usize) -> f64 {
    let delta = (a_first / a_last).ln() / cycles as f64;
    delta / (4.0 * PI * PI + delta * delta).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn damped(f: f64, zeta: f64, dt: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let w = 2.0 * PI * f;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let x = t
            .iter()
            .map(|t| (-zeta * w * t).exp() * (wd * t + 0.3).cos())
            .collect();
        (t, x)
    }

    /// An undamped sine exactly between two bins: the refined peak is its frequency to 1e-6
    /// relative (measured 2e-7: the leakage of the mirror image at −f, 41 bins away, through
    /// the Hann window's sidelobes; a peak picked to the bin would be off by 2.4e-2).
    #[test]
    fn dominant_frequency_of_a_sine_between_bins() {
        let (dt, n) = (1e-3, 2000);
        let f = 10.25; // bin width 0.5 Hz: half-way between bins 20 and 21
        let x: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * f * k as f64 * dt + 1.0).sin())
            .collect();
        let got = dominant_frequency(&x, dt).unwrap();
        assert!((got / f - 1.0).abs() < 1e-6, "{got}");
    }

    /// A damped response (ζ = 2 %, ten cycles, 50 samples per cycle, the sampling the
    /// cantilever test uses): the peak is the damped frequency to 1e-4 relative (measured
    /// 1.1e-5, the mirror image's leakage), far inside the 0.5 % the cantilever test allows.
    #[test]
    fn dominant_frequency_of_a_damped_response_is_the_damped_frequency() {
        let (f, zeta) = (14.0, 0.02);
        let (_, x) = damped(f, zeta, 1.0 / (50.0 * f), 500);
        let got = dominant_frequency(&x, 1.0 / (50.0 * f)).unwrap();
        let fd = f * (1.0 - zeta * zeta).sqrt();
        println!("damped response: peak error {:.1e}", got / fd - 1.0);
        assert!((got / fd - 1.0).abs() < 1e-4, "{got} vs {fd}");
        assert!(dominant_frequency(&[1.0; 100], 1e-3).is_none());
    }

    /// Maxima of the damped response are one damped period apart, and their decrement gives
    /// ζ back; the parabola's error in the peak value at 50 samples per cycle is of order
    /// (2π/50)⁴ ≈ 2e-4 relative per peak, which the ratio of two peaks largely cancels: 1e-4
    /// relative on ζ (measured 8e-6), 1e-5 on the period (measured 5e-7).
    #[test]
    fn decrement_of_a_damped_response() {
        let (f, zeta) = (14.0, 0.02);
        let dt = 1.0 / (50.0 * f);
        let (t, x) = damped(f, zeta, dt, 500);
        let peaks = maxima(&t, &x);
        assert!(peaks.len() >= 9, "{peaks:?}");
        let n = peaks.len() - 1;
        let period = (peaks[n].0 - peaks[0].0) / n as f64;
        let td = 1.0 / (f * (1.0 - zeta * zeta).sqrt());
        assert!((period / td - 1.0).abs() < 1e-5, "{period} vs {td}");
        let z = damping_from_decrement(peaks[0].1, peaks[n].1, n);
        println!(
            "decrement: period error {:.1e}, ζ error {:.1e}",
            period / td - 1.0,
            z / zeta - 1.0
        );
        assert!((z / zeta - 1.0).abs() < 1e-4, "{z}");
        // Exact amplitudes give ζ to rounding.
        let ratio = (2.0 * PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        let exact = damping_from_decrement(ratio.powi(5), 1.0, 5);
        assert!((exact / zeta - 1.0).abs() < 1e-12, "{exact}");
    }

    #[test]
    fn hann_window_ends_and_middle() {
        let w = hann(5);
        assert_eq!(w[0], 0.0);
        assert!((w[2] - 1.0).abs() < 1e-15 && w[4].abs() < 1e-15);
        assert_eq!(hann(1), vec![1.0]);
    }
}
