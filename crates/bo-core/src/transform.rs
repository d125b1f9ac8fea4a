//! Output transforms: how observed objective values are mapped before the GP sees them.
//!
//! The GP of the paper has a zero prior mean and a stationary kernel, so it expects outputs
//! of order one, centred at zero. [`OutputTransform::Standardize`] subtracts the mean and
//! divides by the standard deviation. Objectives such as the stochastic LQR span orders of
//! magnitude (about −3.6 near the optimum, hundreds for unstable gains): one huge value then
//! dominates the standard deviation and flattens everything near the optimum.
//! [`OutputTransform::LogTail`] first compresses the upper tail — values more than `c` robust
//! standard deviations above the median grow only logarithmically — and then standardizes.
//! The map is monotone and continuous with a continuous first derivative, so the ordering of
//! the observations, and hence the location of the minimum, is kept. Values at or below the
//! median (where a minimizer looks) are mapped linearly.

use crate::error::{Error, Result};
use crate::special::{norm_cdf, norm_pdf};

/// Where the tail compression of [`OutputTransform::LogTail`] starts, in robust standard
/// deviations (MAD × 1.4826) above the median.
pub const LOG_TAIL_START: f64 = 2.0;

/// [`OutputTransform::Auto`] squeezes the worse half when `(max - median) / (median - min)`
/// of the observed values exceeds this.
pub const AUTO_HEAVY_TAIL_RATIO: f64 = 300.0;

/// Which transform to apply to observed values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputTransform {
    /// `(y - mean) / std`.
    Standardize,
    /// Compress the upper tail logarithmically, then standardize.
    LogTail,
    /// Doubly-logarithmic compression of everything above the median,
    /// `g = c + τ ln(1 + ln(1 + (y - c)/τ))` for `y > c` (identity below), with `c` the median
    /// and `τ = c - min(y)` the spread of the better half; then standardize. The better half
    /// of the data, where a minimizer looks, keeps its shape; the worse half is squeezed into
    /// a few `τ` above the median however heavy its tail (a value `10^6 τ` above the median
    /// lands `2.7 τ` above it), so it cannot dominate the model's range or its noise estimate.
    LogLogTail,
    /// Chosen from the data at each fit: [`OutputTransform::LogLogTail`] when the worse half
    /// of the observations spreads more than [`AUTO_HEAVY_TAIL_RATIO`] times as far above the
    /// median as the better half lies below it (a heavy upper tail, e.g. unstable controllers
    /// or Goldstein-Price's 10^6 range), else [`OutputTransform::LogTail`]. Squeezing the
    /// worse half pays off only there: under roughly symmetric noise it skews the noise of the
    /// flat regions and hurts (docs/design/output-transform.md, "Measured"). The default.
    #[default]
    Auto,
    /// Gaussian copula: each observation is replaced by the normal score of its rank,
    /// `Φ⁻¹((r - 1/2) / n)`, interpolated piecewise-linearly between the observed values;
    /// then standardized. Only the ordering of the data matters, so any heavy tail is tamed
    /// and the best observations get as much of the model's range as the worst.
    Copula,
}

impl OutputTransform {
    /// Parse `"standardize"`, `"log-tail"` (also `"logtail"`), `"log-log-tail"`, `"copula"`
    /// or `"auto"`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "standardize" | "standard" => Ok(OutputTransform::Standardize),
            "log-tail" | "logtail" | "log_tail" => Ok(OutputTransform::LogTail),
            "log-log-tail" | "loglogtail" | "log_log_tail" => Ok(OutputTransform::LogLogTail),
            "copula" | "rank" => Ok(OutputTransform::Copula),
            "auto" => Ok(OutputTransform::Auto),
            other => Err(Error::invalid(
                "output_transform",
                format!(
                    "unknown transform {other:?}; expected \"standardize\", \"log-tail\", \
                     \"log-log-tail\", \"copula\" or \"auto\""
                ),
            )),
        }
    }

    /// The name accepted by [`OutputTransform::from_name`].
    pub fn name(self) -> &'static str {
        match self {
            OutputTransform::Standardize => "standardize",
            OutputTransform::LogTail => "log-tail",
            OutputTransform::LogLogTail => "log-log-tail",
            OutputTransform::Copula => "copula",
            OutputTransform::Auto => "auto",
        }
    }
}

/// A fitted transform: `w(y) = (g(y) - shift) / scale`, with `g` the tail compression.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedTransform {
    kind: OutputTransform,
    /// Centre and robust scale of the compression (user units).
    median: f64,
    rscale: f64,
    /// Standardization of the compressed values.
    shift: f64,
    scale: f64,
    /// [`OutputTransform::Copula`] only: knots `(y_k, g_k)`, both strictly increasing; `g` is
    /// linear in `y` between knots (empty for the other kinds).
    knots: Vec<(f64, f64)>,
}

fn median_of(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// Knots of the copula transform for sorted values: one knot per distinct value, at the
/// mean normal score `Φ⁻¹((r - 1/2) / n)` of its ranks `r` (ties share their scores).
fn copula_knots(sorted: &[f64]) -> Vec<(f64, f64)> {
    let n = sorted.len();
    let mut knots: Vec<(f64, f64)> = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && sorted[j] == sorted[i] {
            j += 1;
        }
        let score: f64 = (i..j)
            .map(|r| norm_ppf((r as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / (j - i) as f64;
        knots.push((sorted[i], score));
        i = j;
    }
    knots
}

/// Inverse standard normal cdf for `p` in (0, 1): Acklam's rational approximation (relative
/// error 1.2e-9) polished by one Halley step on [`norm_cdf`], which brings it to ~1e-15.
fn norm_ppf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    let x = if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let e = norm_cdf(x) - p;
    let u = e / norm_pdf(x);
    x - u / (1.0 + 0.5 * x * u)
}

impl FittedTransform {
    /// Fit the transform to the observed values `y` (finite, at least one).
    pub fn fit(kind: OutputTransform, y: &[f64]) -> Result<Self> {
        if y.is_empty() {
            return Err(Error::invalid(
                "y",
                "no values to fit the output transform to",
            ));
        }
        if let Some(v) = y.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid("y", format!("non-finite value {v}")));
        }
        let mut sorted = y.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = median_of(&sorted);
        let mut dev: Vec<f64> = sorted.iter().map(|v| (v - median).abs()).collect();
        dev.sort_by(f64::total_cmp);
        let mad = 1.4826 * median_of(&dev);
        let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
        // A zero MAD (many equal values) falls back to the range, then to 1.
        let rscale = if mad > 1e-12 * (1.0 + median.abs()) {
            mad
        } else if hi > lo {
            (hi - lo) / 4.0
        } else {
            1.0
        };
        let kind = match kind {
            OutputTransform::Auto => {
                let (below, above) = (median - lo, hi - median);
                if above > AUTO_HEAVY_TAIL_RATIO * below.max(1e-12 * (1.0 + median.abs())) {
                    OutputTransform::LogLogTail
                } else {
                    OutputTransform::LogTail
                }
            }
            k => k,
        };
        // LogLogTail: the tail starts at the median, on the scale of the better half.
        let rscale = if kind == OutputTransform::LogLogTail {
            let half = median - lo;
            if half > 1e-12 * (1.0 + median.abs()) {
                half
            } else {
                rscale
            }
        } else {
            rscale
        };
        let knots = if kind == OutputTransform::Copula {
            copula_knots(&sorted)
        } else {
            Vec::new()
        };
        let mut t = FittedTransform {
            kind,
            median,
            rscale,
            shift: 0.0,
            scale: 1.0,
            knots,
        };
        let g: Vec<f64> = y.iter().map(|&v| t.compress(v)).collect();
        let n = g.len() as f64;
        let mean = g.iter().sum::<f64>() / n;
        let var = g.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let sd = var.sqrt();
        t.shift = mean;
        t.scale = if sd > 1e-12 * (1.0 + mean.abs()) {
            sd
        } else {
            1.0
        };
        Ok(t)
    }

    /// The identity-like transform used before any data exists (shift 0, scale 1).
    pub fn identity(kind: OutputTransform) -> Self {
        FittedTransform {
            kind: if kind == OutputTransform::Auto {
                OutputTransform::LogTail
            } else {
                kind
            },
            median: 0.0,
            rscale: 1.0,
            shift: 0.0,
            scale: 1.0,
            knots: Vec::new(),
        }
    }

    fn compress(&self, y: f64) -> f64 {
        match self.kind {
            OutputTransform::Standardize => y,
            OutputTransform::LogTail | OutputTransform::Auto => {
                let z = (y - self.median) / self.rscale;
                let c = LOG_TAIL_START;
                let zc = if z > c { c + (z - c).ln_1p() } else { z };
                self.median + self.rscale * zc
            }
            OutputTransform::LogLogTail => {
                let z = (y - self.median) / self.rscale;
                let zc = if z > 0.0 { z.ln_1p().ln_1p() } else { z };
                self.median + self.rscale * zc
            }
            OutputTransform::Copula => self.copula_forward(y),
        }
    }

    /// Slopes `dg/dy` used beyond the lowest and the highest knot: secants over the lowest
    /// and highest tenth of the knots (a single close pair would give an arbitrary slope).
    fn copula_tail_slopes(&self) -> (f64, f64) {
        let k = &self.knots;
        let n = k.len();
        if n < 2 {
            return (1.0 / self.rscale, 1.0 / self.rscale);
        }
        let m = (n / 10).max(1);
        let lo = (k[m].1 - k[0].1) / (k[m].0 - k[0].0);
        let hi = (k[n - 1].1 - k[n - 1 - m].1) / (k[n - 1].0 - k[n - 1 - m].0);
        (lo, hi)
    }

    fn copula_forward(&self, y: f64) -> f64 {
        let k = &self.knots;
        let Some(&(y0, g0)) = k.first() else {
            return y;
        };
        let (ylast, glast) = k[k.len() - 1];
        let (s_lo, s_hi) = self.copula_tail_slopes();
        if y <= y0 {
            return g0 + s_lo * (y - y0);
        }
        if y >= ylast {
            // Beyond the largest observation: logarithmic growth on the data's robust scale,
            // so that a new, much worse value does not dwarf everything the model has seen.
            let tau = self.rscale;
            return glast + s_hi * tau * ((y - ylast) / tau).ln_1p();
        }
        let j = k.partition_point(|&(yk, _)| yk <= y);
        let (ya, ga) = k[j - 1];
        let (yb, gb) = k[j];
        ga + (gb - ga) * (y - ya) / (yb - ya)
    }

    /// Inverse of [`Self::copula_forward`] with `dy/dg`.
    fn copula_inverse(&self, g: f64) -> (f64, f64) {
        let k = &self.knots;
        let Some(&(y0, g0)) = k.first() else {
            return (g, 1.0);
        };
        let (ylast, glast) = k[k.len() - 1];
        let (s_lo, s_hi) = self.copula_tail_slopes();
        if g <= g0 {
            return (y0 + (g - g0) / s_lo, 1.0 / s_lo);
        }
        if g >= glast {
            let tau = self.rscale;
            // Cap the exponent so that absurd model values stay finite.
            let e = ((g - glast) / (s_hi * tau)).min(700.0).exp();
            return (ylast + tau * (e - 1.0), e / s_hi);
        }
        let j = k.partition_point(|&(_, gk)| gk <= g);
        let (ya, ga) = k[j - 1];
        let (yb, gb) = k[j];
        let slope = (yb - ya) / (gb - ga);
        (ya + slope * (g - ga), slope)
    }

    fn expand(&self, g: f64) -> (f64, f64) {
        // Returns (y, dy/dg).
        match self.kind {
            OutputTransform::Standardize => (g, 1.0),
            OutputTransform::LogTail | OutputTransform::Auto => {
                let zc = (g - self.median) / self.rscale;
                let c = LOG_TAIL_START;
                if zc > c {
                    // Cap the exponent so that absurd model values stay finite.
                    let e = (zc - c).min(700.0).exp();
                    (self.median + self.rscale * (c + e - 1.0), e)
                } else {
                    (g, 1.0)
                }
            }
            OutputTransform::LogLogTail => {
                let zc = (g - self.median) / self.rscale;
                if zc > 0.0 {
                    // z = exp(exp(zc) - 1) - 1; cap the inner exponent so that the outer one
                    // stays finite (exp(6.55) - 1 < 700) for absurd model values.
                    let e1 = zc.min(6.55).exp();
                    let e2 = (e1 - 1.0).exp();
                    (self.median + self.rscale * (e2 - 1.0), e2 * e1)
                } else {
                    (g, 1.0)
                }
            }
            OutputTransform::Copula => self.copula_inverse(g),
        }
    }

    /// Forward map `w(y)` (user units -> model units).
    pub fn forward(&self, y: f64) -> f64 {
        (self.compress(y) - self.shift) / self.scale
    }

    /// Inverse map of a model-space value, with its derivative `dy/dw` (for the delta method).
    pub fn inverse(&self, w: f64) -> (f64, f64) {
        let (y, dg) = self.expand(self.shift + self.scale * w);
        (y, dg * self.scale)
    }

    /// A model-space Gaussian `N(mean, std^2)` reported in user units: the inverse of the mean
    /// (the median of the transformed predictive) and the delta-method std.
    pub fn inverse_normal(&self, mean: f64, std: f64) -> (f64, f64) {
        let (y, dy) = self.inverse(mean);
        (y, dy.abs() * std)
    }

    /// Multiplier from model-space to user-space standard deviations near the bulk of the data
    /// (exact for [`OutputTransform::Standardize`]).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Offset of the standardization (user units, exact for [`OutputTransform::Standardize`]).
    pub fn shift(&self) -> f64 {
        self.shift
    }

    /// Which transform this is.
    pub fn kind(&self) -> OutputTransform {
        self.kind
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standardize_is_affine_and_invertible() {
        let y = [1.0, 2.0, 3.0, 10.0];
        let t = FittedTransform::fit(OutputTransform::Standardize, &y).unwrap();
        let w: Vec<f64> = y.iter().map(|&v| t.forward(v)).collect();
        let mean = w.iter().sum::<f64>() / 4.0;
        let var = w.iter().map(|v| v * v).sum::<f64>() / 4.0 - mean * mean;
        assert!(mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12);
        for &v in &y {
            assert!((t.inverse(t.forward(v)).0 - v).abs() < 1e-12);
        }
    }

    /// `t` strictly increasing on `v = -4 + i step`, `i < n`, and `inverse(forward(v)) = v`.
    fn assert_increasing_and_invertible(t: &FittedTransform, n: usize, step: f64) {
        let mut prev = f64::NEG_INFINITY;
        for i in 0..n {
            let v = -4.0 + i as f64 * step;
            let w = t.forward(v);
            assert!(w > prev, "not increasing at {v}");
            prev = w;
            let back = t.inverse(w).0;
            assert!(
                (back - v).abs() <= 1e-9 * (1.0 + v.abs()),
                "{v} -> {w} -> {back}"
            );
        }
    }

    #[test]
    fn log_tail_is_monotone_and_invertible() {
        let y = [-3.6, -3.5, -3.0, -2.0, 5.0, 50.0, 400.0, 1e6];
        let t = FittedTransform::fit(OutputTransform::LogTail, &y).unwrap();
        assert_increasing_and_invertible(&t, 2000, 0.5);
        // The huge values no longer dominate: the transformed range is modest.
        let w_max = t.forward(1e6);
        assert!(w_max < 10.0, "w(1e6) = {w_max}");
        // The derivative from inverse matches a finite difference.
        let w0 = t.forward(60.0);
        let (_, dy) = t.inverse(w0);
        let h = 1e-6;
        let fd = (t.inverse(w0 + h).0 - t.inverse(w0 - h).0) / (2.0 * h);
        assert!((dy - fd).abs() < 1e-5 * fd.abs());
    }

    #[test]
    fn log_log_tail_keeps_the_better_half_and_squeezes_the_rest() {
        let y = [-3.6, -3.5, -3.0, -2.0, 5.0, 50.0, 400.0, 2400.0];
        let t = FittedTransform::fit(OutputTransform::LogLogTail, &y).unwrap();
        // Below the median (1.5) the map is affine: equal steps stay equal.
        let d1 = t.forward(-3.5) - t.forward(-3.6);
        let d2 = t.forward(-3.0) - t.forward(-3.1);
        assert!((d1 - d2).abs() < 1e-12);
        assert_increasing_and_invertible(&t, 4000, 0.7);
        // The worst value lands within a few half-spreads (tau = 1.5 + 3.6) above the median:
        // ln(1 + ln(1 + 2398.5 / 5.1)) = 1.967.
        let spread = (t.forward(2400.0) - t.forward(1.5)) / (t.forward(1.5) - t.forward(-3.6));
        assert!((spread - 1.967).abs() < 1e-3, "{spread}");
        let w0 = t.forward(60.0);
        let (_, dy) = t.inverse(w0);
        let h = 1e-6;
        let fd = (t.inverse(w0 + h).0 - t.inverse(w0 - h).0) / (2.0 * h);
        assert!((dy - fd).abs() < 1e-5 * fd.abs());
    }

    #[test]
    fn auto_squeezes_only_a_heavy_upper_tail() {
        // LQR-like: the worse half spans hundreds of times the better half.
        let heavy = [-3.6, -3.5, -3.0, -2.0, 5.0, 50.0, 400.0, 2400.0];
        let t = FittedTransform::fit(OutputTransform::Auto, &heavy).unwrap();
        assert_eq!(t.kind(), OutputTransform::LogLogTail);
        let same = FittedTransform::fit(OutputTransform::LogLogTail, &heavy).unwrap();
        for &v in &heavy {
            assert_eq!(t.forward(v), same.forward(v));
        }
        assert_increasing_and_invertible(&t, 2000, 0.5);
        // Symmetric noise around a level: left to the log tail, exactly.
        let sym = [-1.2, -0.7, -0.1, 0.0, 0.2, 0.4, 0.9, 1.3];
        let t = FittedTransform::fit(OutputTransform::Auto, &sym).unwrap();
        assert_eq!(t.kind(), OutputTransform::LogTail);
        let same = FittedTransform::fit(OutputTransform::LogTail, &sym).unwrap();
        for &v in &sym {
            assert_eq!(t.forward(v), same.forward(v));
        }
        // Just below and above the threshold ratio (median 0, better half 1 below it).
        let below = [-1.0, 0.0, 0.0, 0.0, AUTO_HEAVY_TAIL_RATIO * 0.99];
        let above = [-1.0, 0.0, 0.0, 0.0, AUTO_HEAVY_TAIL_RATIO * 1.01];
        let kind = |y: &[f64]| {
            FittedTransform::fit(OutputTransform::Auto, y)
                .unwrap()
                .kind()
        };
        assert_eq!(kind(&below), OutputTransform::LogTail);
        assert_eq!(kind(&above), OutputTransform::LogLogTail);
        // Before any data, and by name.
        assert_eq!(
            FittedTransform::identity(OutputTransform::Auto).kind(),
            OutputTransform::LogTail
        );
        assert_eq!(
            OutputTransform::from_name("auto").unwrap(),
            OutputTransform::Auto
        );
        assert_eq!(OutputTransform::Auto.name(), "auto");
    }

    #[test]
    fn norm_ppf_inverts_norm_cdf() {
        for &p in &[1e-10, 1e-4, 0.01, 0.0243, 0.1, 0.5, 0.77, 0.976, 0.999] {
            let x = norm_ppf(p);
            assert!((norm_cdf(x) - p).abs() < 1e-14 * p.max(1e-2), "{p}");
        }
        // Known quantile (scipy.stats.norm.ppf(0.975)).
        assert!((norm_ppf(0.975) - 1.959_963_984_540_054).abs() < 1e-13);
    }

    #[test]
    fn copula_uses_rank_scores_and_is_invertible() {
        let y = [10.0, -1.0, 3.0, 3.0, 1e6];
        let t = FittedTransform::fit(OutputTransform::Copula, &y).unwrap();
        // Ranks: -1 -> 1, 3 -> 2,3 (tied), 10 -> 4, 1e6 -> 5, scores Φ⁻¹((r - 1/2)/5).
        let s = |r: f64| norm_ppf((r - 0.5) / 5.0);
        let g: Vec<f64> = [-1.0, 3.0, 10.0, 1e6]
            .iter()
            .map(|&v| t.compress(v))
            .collect();
        let want = [s(1.0), 0.5 * (s(2.0) + s(3.0)), s(4.0), s(5.0)];
        for (a, b) in g.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
        for &v in &[-5.0, -1.0, 0.0, 3.0, 7.0, 1e3, 1e6, 1e7] {
            let back = t.inverse(t.forward(v)).0;
            assert!((back - v).abs() <= 1e-9 * (1.0 + v.abs()), "{v} -> {back}");
        }
    }

    #[test]
    fn degenerate_data() {
        let t = FittedTransform::fit(OutputTransform::LogTail, &[2.0, 2.0, 2.0]).unwrap();
        assert!(t.forward(2.0).abs() < 1e-12);
        assert!(t.forward(3.0).is_finite());
        assert!(FittedTransform::fit(OutputTransform::LogTail, &[]).is_err());
        assert!(FittedTransform::fit(OutputTransform::LogTail, &[f64::NAN]).is_err());
    }
}
