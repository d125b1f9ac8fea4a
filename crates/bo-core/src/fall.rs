//! Falls as information: a GP classifier of `P(fall | x)` beside the objective model, and the
//! acquisition search that uses it.
//!
//! A trial may report, besides its value, that `k` of its `m` runs fell. The fall model is a
//! binomial GP classifier ([`crate::gp::classifier::GpClassifier`], Laplace approximation,
//! logit or probit link, MAP hyperparameters) on those counts, over the same unit-cube inputs
//! as the objective model. Why a classifier on the counts rather than a survival model of the
//! fall times: on Fox, the logit classifier with a learned bias predicted held-out falls best
//! (log-loss 0.351 against 0.471 for the base rate, `crates/fox-sim/examples/
//! fall_model_check.rs`), and it needs nothing but the counts, which every robot can report.
//!
//! The search ([`FallAware`]) changes the objective acquisition `alpha(x)` (minimized) in two
//! ways, each optional ([`FallConfig`]):
//!
//! - **weight** (constrained improvement; Gardner et al. 2014, Gelbart et al. 2014): for EI
//!   and PI, whose `alpha` is `-ln EI` / `-ln PI`, `alpha - ln P(no fall | x)`, the logarithm
//!   of the improvement times the probability of not falling;
//! - **bound** (risk-bounded search): points with `P(fall | x) > max_risk` are refused; the
//!   search sees `alpha + BOUND_PENALTY (1 + P - max_risk)` there, so it returns an allowed
//!   point whenever one is found and otherwise the least risky point it saw.
//!
//! With a fixed prior risk ([`FallConfig::prior_risk`], the safe start), the classifier's
//! prior mean is held pessimistic: far from every trial that walked, a fall is presumed
//! likely, so the region the bound allows grows outward from the known safe gaits as trials
//! near its edge walk (in the spirit of SafeOpt, Berkenkamp et al. 2016, without a grid).

use crate::acqopt::{GpAcquisition, GpScratch, SearchObjective};
use crate::acquisition::AcquisitionFunction;
use crate::error::{Error, Result};
use crate::gp::classifier::{
    BiasMode, ClassifierFitOptions, ClassifierHyperparameters, ClassifierWorkspace, GpClassifier,
    Link,
};
use crate::kernel::KernelKind;
use crate::rng::Rng;

/// Added to the acquisition where `P(fall | x)` exceeds the bound (acquisition units; far
/// above any value of `-ln EI`, `-ln PI` or a standardized lower confidence bound).
pub const BOUND_PENALTY: f64 = 1e9;

/// L-BFGS-B starts of each fall-model fit (the deterministic default start plus random ones).
pub const FIT_RESTARTS: usize = 3;

/// How falls enter the search and the recommendation.
#[derive(Debug, Clone, PartialEq)]
pub struct FallConfig {
    /// The classifier's link; `None`: no fall model (falls are recorded, not modelled).
    pub link: Option<Link>,
    /// Weight the acquisition by `P(no fall)` (EI and PI only).
    pub weight: bool,
    /// Refuse points with `P(fall) > max_risk` (`0 < max_risk < 1`); `None`: no bound.
    pub max_risk: Option<f64>,
    /// Hold the classifier's prior mean so that `P(fall)` far from all data is this value
    /// (`0 < prior_risk < 1`); `None`: the prior mean is fitted with the hyperparameters.
    pub prior_risk: Option<f64>,
    /// The recommendation is the evaluated point of best posterior mean among those with
    /// `P(fall) <= recommend_risk` (`0 < recommend_risk <= 1`).
    pub recommend_risk: f64,
}

impl Default for FallConfig {
    /// No fall model, no weight, no bound, learned prior mean, `recommend_risk = 0.1`.
    fn default() -> Self {
        FallConfig {
            link: None,
            weight: false,
            max_risk: None,
            prior_risk: None,
            recommend_risk: 0.1,
        }
    }
}

impl FallConfig {
    /// Check the probabilities are in range (errors name the field and the value).
    pub fn validate(&self) -> Result<()> {
        let open = |name: &'static str, v: Option<f64>| match v {
            Some(p) if !(p > 0.0 && p < 1.0) => Err(Error::invalid(
                name,
                format!("need a probability with 0 < p < 1, got {p}"),
            )),
            _ => Ok(()),
        };
        open("max_fall_risk", self.max_risk)?;
        open("fall_prior_risk", self.prior_risk)?;
        let r = self.recommend_risk;
        if !(r > 0.0 && r <= 1.0) {
            return Err(Error::invalid(
                "recommend_fall_risk",
                format!("need a probability with 0 < p <= 1, got {r}"),
            ));
        }
        Ok(())
    }

    /// Whether the search uses the fall model at all.
    pub fn shapes_search(&self) -> bool {
        self.link.is_some() && (self.weight || self.max_risk.is_some())
    }
}

/// Fit the fall model on `n` trials: inputs `xu` (unit cube, row-major n × d), `falls[i]` of
/// `runs[i]` runs fell. Deterministic in (`seed`, data): the first start is the isotropic
/// length-scale 0.5, signal variance 4 and the prior mean the configuration implies, the
/// others are drawn from the classifier's prior.
///
/// Returns `Ok(None)` without a link or data.
pub fn fit(
    cfg: &FallConfig,
    kernel: KernelKind,
    xu: &[f64],
    falls: &[u32],
    runs: &[u32],
    d: usize,
    seed: u64,
) -> Result<Option<GpClassifier>> {
    let Some(link) = cfg.link else {
        return Ok(None);
    };
    if falls.is_empty() {
        return Ok(None);
    }
    let bias = match cfg.prior_risk {
        Some(p) => BiasMode::Rate(p),
        None => BiasMode::Learned,
    };
    let b0 = match cfg.prior_risk {
        Some(p) => link.inverse_response(p),
        None => {
            // The empirical log-odds, shrunk: a start near the base rate.
            let k: u32 = falls.iter().sum();
            let m: u32 = runs.iter().sum();
            link.inverse_response((k as f64 + 0.5) / (m as f64 + 1.0))
        }
    };
    let initial = ClassifierHyperparameters::isotropic(d, 0.5, 4.0, b0);
    let opts = ClassifierFitOptions {
        bias,
        restarts: FIT_RESTARTS,
        seed: Rng::from_stream(seed, STREAM_FALL + falls.len() as u64).next_u64(),
        parallel: false,
        ..ClassifierFitOptions::default()
    };
    let (clf, _report) = GpClassifier::fit(kernel, link, &initial, xu, falls, runs, &opts)?;
    Ok(Some(clf))
}

/// Random stream of the fall-model fits (disjoint from the optimizer's).
const STREAM_FALL: u64 = 0x5000_0000;

/// The objective acquisition changed by the fall model (module docs), as a
/// [`SearchObjective`] over the unit cube.
#[derive(Debug)]
pub struct FallAware<'a, A: ?Sized> {
    /// The objective acquisition on the objective GP.
    pub base: GpAcquisition<'a, A>,
    /// The fall model, on the same inputs.
    pub classifier: &'a GpClassifier,
    /// Add `-ln P(no fall)` (constrained improvement).
    pub weight: bool,
    /// Refuse `P(fall) > max_risk`.
    pub max_risk: Option<f64>,
}

/// Working memory of [`FallAware`].
#[derive(Debug, Clone)]
pub struct FallScratch {
    base: GpScratch,
    ws: ClassifierWorkspace,
    dprob: Vec<f64>,
    dz: Vec<f64>,
}

impl<A: ?Sized> FallAware<'_, A> {
    /// The change of the acquisition value at a point with prediction `z`, `prob`.
    #[inline]
    fn shift(&self, z: f64, prob: f64) -> f64 {
        let link = self.classifier.link();
        let mut v = 0.0;
        if self.weight {
            // P(no fall) = g(-z).
            v -= link.log_response(-z);
        }
        if let Some(r) = self.max_risk
            && prob > r
        {
            v += BOUND_PENALTY * (1.0 + prob - r);
        }
        v
    }
}

impl<A: AcquisitionFunction + ?Sized> SearchObjective for FallAware<'_, A> {
    type Scratch = FallScratch;

    fn scratch(&self) -> FallScratch {
        let d = self.classifier.dim();
        FallScratch {
            base: self.base.scratch(),
            ws: self.classifier.workspace(),
            dprob: vec![0.0; d],
            dz: vec![0.0; d],
        }
    }

    fn values(&self, xs: &[f64], out: &mut [f64], s: &mut FallScratch) {
        self.base.values(xs, out, &mut s.base);
        let d = self.classifier.dim();
        for (o, x) in out.iter_mut().zip(xs.chunks_exact(d)) {
            let p = self.classifier.predict_one(x, &mut s.ws);
            *o += self.shift(p.z, p.prob);
        }
    }

    fn value_and_grad(&self, x: &[f64], grad: &mut [f64], s: &mut FallScratch) -> f64 {
        let v = self.base.value_and_grad(x, grad, &mut s.base);
        let p = self
            .classifier
            .predict_with_grad(x, &mut s.ws, &mut s.dprob, &mut s.dz);
        let link = self.classifier.link();
        if self.weight {
            // d/dx [-ln g(-z)] = g'(-z)/g(-z) dz.
            let c = link.dlog_response(-p.z);
            for (g, dz) in grad.iter_mut().zip(&s.dz) {
                *g += c * dz;
            }
        }
        if let Some(r) = self.max_risk
            && p.prob > r
        {
            for (g, dp) in grad.iter_mut().zip(&s.dprob) {
                *g += BOUND_PENALTY * dp;
            }
        }
        v + self.shift(p.z, p.prob)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acquisition::{self, AcqContext};
    use crate::gp::{GaussianProcess, Hyperparameters, MeanFunction};

    fn data() -> (Vec<f64>, Vec<f64>, Vec<u32>, Vec<u32>) {
        // 2-D: falls on the right half, walks on the left.
        let mut x = Vec::new();
        let (mut y, mut k, mut m) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..5 {
            for j in 0..5 {
                let (a, b) = (0.1 + 0.2 * i as f64, 0.1 + 0.2 * j as f64);
                x.extend_from_slice(&[a, b]);
                y.push((a - 0.6).powi(2) + (b - 0.5).powi(2));
                k.push(if a > 0.5 { 3 } else { 0 });
                m.push(3);
            }
        }
        (x, y, k, m)
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (x, y, k, m) = data();
        let hyp = Hyperparameters::isotropic(2, 0.3, 1.0, 1e-4);
        let gp = GaussianProcess::new(KernelKind::SeArd, &hyp, MeanFunction::Zero, &x, &y).unwrap();
        let cfg = FallConfig {
            link: Some(Link::Logit),
            weight: true,
            max_risk: Some(0.5),
            ..FallConfig::default()
        };
        let clf = fit(&cfg, KernelKind::SeArd, &x, &k, &m, 2, 1)
            .unwrap()
            .unwrap();
        let acq = acquisition::parse("ei", None, None, None).unwrap();
        let ctx = AcqContext::new(25, 2, 0.01).unwrap();
        let obj = FallAware {
            base: GpAcquisition::new(&gp, &acq, ctx),
            classifier: &clf,
            weight: true,
            max_risk: Some(0.5),
        };
        let mut s = obj.scratch();
        for p in [[0.2, 0.3], [0.45, 0.7], [0.8, 0.4]] {
            let mut g = [0.0; 2];
            let v = obj.value_and_grad(&p, &mut g, &mut s);
            let mut out = [0.0];
            obj.values(&p, &mut out, &mut s);
            assert!(
                (out[0] - v).abs() <= 1e-9 * v.abs().max(1.0),
                "{v} vs {}",
                out[0]
            );
            for i in 0..2 {
                let h = 1e-6;
                let (mut a, mut b) = (p, p);
                a[i] += h;
                b[i] -= h;
                let (mut ga, mut gb) = ([0.0; 2], [0.0; 2]);
                let fd = (obj.value_and_grad(&a, &mut ga, &mut s)
                    - obj.value_and_grad(&b, &mut gb, &mut s))
                    / (2.0 * h);
                let tol = 1e-4 * fd.abs().max(1.0);
                // Skip points where the bound switches on between a and b.
                if (ga[i] - gb[i]).abs() < 1e3 {
                    assert!(
                        (fd - g[i]).abs() < tol,
                        "dim {i} at {p:?}: {fd} vs {}",
                        g[i]
                    );
                }
            }
        }
    }

    #[test]
    fn the_bound_refuses_the_falling_half() {
        let (x, _, k, m) = data();
        let cfg = FallConfig {
            link: Some(Link::Logit),
            max_risk: Some(0.2),
            ..FallConfig::default()
        };
        let clf = fit(&cfg, KernelKind::SeArd, &x, &k, &m, 2, 1)
            .unwrap()
            .unwrap();
        let mut ws = clf.workspace();
        assert!(clf.prob(&[0.9, 0.5], &mut ws) > 0.8);
        assert!(clf.prob(&[0.1, 0.5], &mut ws) < 0.2);
    }

    #[test]
    fn a_fixed_prior_risk_is_pessimistic_far_from_walking_data() {
        // Three gaits that walked, near one corner: far away a fall stays likely.
        let x = [0.1, 0.1, 0.15, 0.1, 0.1, 0.15];
        let (k, m) = ([0, 0, 0], [3, 3, 3]);
        let cfg = FallConfig {
            link: Some(Link::Logit),
            prior_risk: Some(0.9),
            ..FallConfig::default()
        };
        let clf = fit(&cfg, KernelKind::SeArd, &x, &k, &m, 2, 0)
            .unwrap()
            .unwrap();
        let mut ws = clf.workspace();
        let (near, far) = (
            clf.prob(&[0.12, 0.12], &mut ws),
            clf.prob(&[0.9, 0.9], &mut ws),
        );
        assert!(near < 0.3 && far > 0.7, "near {near}, far {far}");
        // A learned prior mean follows the data: nothing fell, so far away is not presumed
        // dangerous.
        let learned = FallConfig {
            prior_risk: None,
            ..cfg
        };
        let clf = fit(&learned, KernelKind::SeArd, &x, &k, &m, 2, 0)
            .unwrap()
            .unwrap();
        let far_learned = clf.prob(&[0.9, 0.9], &mut ws);
        assert!(
            far_learned < far - 0.3,
            "learned {far_learned}, fixed {far}"
        );
    }

    #[test]
    fn bad_probabilities_name_the_setting() {
        for (cfg, name) in [
            (
                FallConfig {
                    max_risk: Some(1.0),
                    ..FallConfig::default()
                },
                "max_fall_risk",
            ),
            (
                FallConfig {
                    prior_risk: Some(0.0),
                    ..FallConfig::default()
                },
                "fall_prior_risk",
            ),
            (
                FallConfig {
                    recommend_risk: f64::NAN,
                    ..FallConfig::default()
                },
                "recommend_fall_risk",
            ),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}
