//! Period, baseline and amplitude of a (multi-channel) demonstration by frequency analysis.
//!
//! The period is shared by all channels of a gait: it maximizes the least-squares (Lomb-Scargle)
//! periodogram summed over the mean-removed channels, `P(f) = sum_c` (variance of channel `c`
//! explained by `a cos(2 pi f t) + b sin(2 pi f t)`). The coarse maximum over the DFT
//! frequencies `m / (N dt)`, `m = 1..N/2`, is refined by golden-section search of the continuous
//! `P(f)` between the neighbouring DFT frequencies (the DFT grid alone would quantize the period
//! to `T^2 / (N dt)`). Per channel: baseline `g` = mean, amplitude `sqrt(a^2 + b^2)` and the
//! coefficients `a`, `b` of the least-squares fundamental at the found frequency.

use crate::{Error, Result};
use std::f64::consts::PI;

/// Smallest amplitude `r` (rad) used to scale a forcing term: a constant channel (the torso)
/// has a fundamental amplitude at the noise level, which would make its weights arbitrary.
pub const MIN_AMPLITUDE: f64 = 0.01;

/// The amplitude `r` (rad) of eq. 11 for a channel of fundamental amplitude `amplitude`:
/// `max(amplitude, MIN_AMPLITUDE)`.
pub fn amplitude_scale(amplitude: f64) -> f64 {
    amplitude.max(MIN_AMPLITUDE)
}

/// What [`analyze`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Period (s) of the fundamental shared by all channels.
    pub period: f64,
    /// Per channel: mean (rad).
    pub baseline: Vec<f64>,
    /// Per channel: amplitude of the fundamental (rad).
    pub amplitude: Vec<f64>,
    /// Per channel: cosine coefficient `a` of the fundamental, `y ~ g + a cos(w t) + b sin(w t)`.
    pub cos_coef: Vec<f64>,
    /// Per channel: sine coefficient `b`.
    pub sin_coef: Vec<f64>,
}

/// Variance explained by the least-squares fit of `a cos(2 pi f t) + b sin(2 pi f t)`, summed
/// over channels (the Lomb-Scargle periodogram). Unlike `|X(f)|^2` it is not biased by the
/// leakage of the negative-frequency image, so its maximum is exact for a pure sinusoid.
fn power(chans: &[Vec<f64>], dt: f64, f: f64) -> f64 {
    let w = 2.0 * PI * f * dt;
    let n = chans[0].len();
    let (mut scc, mut sss, mut scs) = (0.0, 0.0, 0.0);
    let trig: Vec<(f64, f64)> = (0..n).map(|k| (w * k as f64).sin_cos()).collect();
    for (s, c) in &trig {
        scc += c * c;
        sss += s * s;
        scs += c * s;
    }
    let det = scc * sss - scs * scs;
    if det <= 1e-12 * (scc * sss).max(1e-300) {
        return 0.0;
    }
    chans
        .iter()
        .map(|ch| {
            let (mut yc, mut ys) = (0.0, 0.0);
            for (y, (s, c)) in ch.iter().zip(&trig) {
                yc += y * c;
                ys += y * s;
            }
            (sss * yc * yc - 2.0 * scs * yc * ys + scc * ys * ys) / det
        })
        .sum()
}

/// Analyze `channels` (each a series sampled every `dt` seconds, all of equal length >= 8).
pub fn analyze(channels: &[Vec<f64>], dt: f64) -> Result<Spectrum> {
    if channels.is_empty() {
        return Err(Error::invalid(
            "channels",
            "need at least one channel, got 0",
        ));
    }
    let n = channels[0].len();
    if n < 8 || channels.iter().any(|c| c.len() != n) {
        return Err(Error::invalid(
            "channels",
            format!(
                "need channels of equal length >= 8, got lengths {:?}",
                channels.iter().map(Vec::len).collect::<Vec<_>>()
            ),
        ));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            format!("must be finite and > 0, got {dt}"),
        ));
    }
    if channels.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::invalid("channels", "contain a non-finite value"));
    }
    let baseline: Vec<f64> = channels
        .iter()
        .map(|c| c.iter().sum::<f64>() / n as f64)
        .collect();
    let centred: Vec<Vec<f64>> = channels
        .iter()
        .zip(&baseline)
        .map(|(c, g)| c.iter().map(|y| y - g).collect())
        .collect();
    let df = 1.0 / (n as f64 * dt);
    let mut best = (1usize, -1.0);
    for m in 1..=n / 2 {
        let p = power(&centred, dt, m as f64 * df);
        if p > best.1 {
            best = (m, p);
        }
    }
    if best.1 <= 0.0 {
        return Err(Error::invalid(
            "channels",
            "are constant: no period to find",
        ));
    }
    // Golden-section search for the maximum of P(f) in the bracket around the DFT peak.
    let (mut lo, mut hi) = (
        (best.0 as f64 - 1.0).max(0.5) * df,
        (best.0 as f64 + 1.0) * df,
    );
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - gr * (hi - lo);
    let mut x2 = lo + gr * (hi - lo);
    let (mut p1, mut p2) = (power(&centred, dt, x1), power(&centred, dt, x2));
    for _ in 0..60 {
        if p1 > p2 {
            hi = x2;
            x2 = x1;
            p2 = p1;
            x1 = hi - gr * (hi - lo);
            p1 = power(&centred, dt, x1);
        } else {
            lo = x1;
            x1 = x2;
            p1 = p2;
            x2 = lo + gr * (hi - lo);
            p2 = power(&centred, dt, x2);
        }
    }
    let f = 0.5 * (lo + hi);
    let w = 2.0 * PI * f;
    // Least-squares fit of a cos + b sin per channel at the found frequency (exact for a
    // non-integer number of cycles, unlike 2 |X| / N).
    let (mut scc, mut sss, mut scs) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (s, c) = (w * k as f64 * dt).sin_cos();
        scc += c * c;
        sss += s * s;
        scs += c * s;
    }
    let det = scc * sss - scs * scs;
    let mut cos_coef = Vec::new();
    let mut sin_coef = Vec::new();
    let mut amplitude = Vec::new();
    for c in &centred {
        let (mut yc, mut ys) = (0.0, 0.0);
        for (k, y) in c.iter().enumerate() {
            let (s, co) = (w * k as f64 * dt).sin_cos();
            yc += y * co;
            ys += y * s;
        }
        let a = (sss * yc - scs * ys) / det;
        let b = (scc * ys - scs * yc) / det;
        cos_coef.push(a);
        sin_coef.push(b);
        amplitude.push(a.hypot(b));
    }
    Ok(Spectrum {
        period: 1.0 / f,
        baseline,
        amplitude,
        cos_coef,
        sin_coef,
    })
}
