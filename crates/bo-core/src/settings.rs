//! The one configuration of a run: every setting a user can choose, its default, its
//! validation, its documentation and its serialized form (the `config` of a journal header).
//!
//! [`Settings`] is the single source of truth. The Python package builds `gaitbo.Config`,
//! the keyword arguments of `BayesOpt`/`minimize`, their stubs and the reference from
//! [`FIELDS`] and [`Settings::default`]; nothing re-types a default or re-validates a value.
//! A setting is set by name from a JSON value ([`Settings::set`]), so every front end maps
//! its arguments onto it mechanically and every error names the setting and the value.
//!
//! Journals store the settings as JSON (`serde`). [`Settings::from_journal`] reads any
//! version of that form: journals written before a setting existed were run without it, and
//! the migration that says what they ran with lives here, in one place.
//!
//! ```
//! use bo_core::settings::Settings;
//! use serde_json::json;
//!
//! let mut s = Settings::default();
//! s.set("acquisition", &json!("ei"))?;
//! s.set("n_init", &json!(5))?;
//! assert!(s.set("kappa", &json!(-1.0)).is_err()); // names the setting and the value
//! let cfg = s.optimizer_config(vec![(0.0, 1.0); 2])?;
//! assert_eq!(cfg.n_init, 5);
//! # Ok::<(), bo_core::Error>(())
//! ```

use crate::acquisition::{self, Acquisition};
use crate::design::Design;
use crate::error::{Error, Result};
use crate::fall::FallConfig;
use crate::gp::LogNormalPrior;
use crate::gp::classifier::Link;
use crate::kernel::KernelKind;
use crate::optimizer::{LOW_NOISE_PRIOR, OptimizerConfig};
use crate::transform::OutputTransform;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Version of the serialized form written by [`Settings::to_journal`].
pub const SETTINGS_VERSION: u32 = 2;

/// One documented setting of [`Settings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// The setting's name, as Python's keyword argument and the journal spell it.
    pub name: &'static str,
    /// What values it accepts, for error messages and the reference.
    pub accepts: &'static str,
    /// Its documentation (behaviour, default, units).
    pub doc: &'static str,
}

/// A prior given by name or as `(median, log_std)` of a log-normal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PriorSpec {
    /// A named prior (`"dim-scaled"` for length-scales, `"low"` for the noise).
    Named(String),
    /// Median (> 0) and standard deviation of the log (> 0).
    Pair(Vec<f64>),
}

macro_rules! settings {
    ($( $(#[doc = $doc:literal])* $name:ident : $ty:ty = $default:expr, accepts $accepts:literal; )*) => {
        /// Every setting of a run. `Default` gives each one's default (stated in its doc).
        ///
        /// Serialized (serde) as a flat JSON object keyed by the names of [`FIELDS`]; `None`
        /// is `null`.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Settings {
            $( $(#[doc = $doc])* pub $name: $ty, )*
        }

        impl Default for Settings {
            fn default() -> Self {
                Settings { $( $name: $default, )* }
            }
        }

        /// The settings in declaration order, with what they accept and their docs.
        pub const FIELDS: &[Field] = &[
            $( Field { name: stringify!($name), accepts: $accepts, doc: concat!($($doc, "\n"),*) }, )*
        ];
    };
}

settings! {
    /// The acquisition function minimized to choose the next trial. `"gp-ucb"`: `mu - kappa_t
    /// sigma` with the schedule of Srinivas et al. (2010), or with a fixed `kappa` if one is
    /// given; `"ucb"`: `mu - kappa sigma` with a fixed `kappa` (required); `"ei"`/`"pi"`:
    /// expected improvement / probability of improvement. (default: `"gp-ucb"`)
    acquisition: String = "gp-ucb".into(), accepts "one of gp-ucb, ucb, ei, pi";
    /// Fixed exploration weight of UCB; with `"gp-ucb"` it replaces the schedule.
    /// (default: `None`, the GP-UCB schedule)
    kappa: Option<f64> = None, accepts "None or a finite number >= 0";
    /// GP-UCB confidence parameter delta of the schedule. (default: `0.1`)
    delta: f64 = 0.1, accepts "a number with 0 < delta < 1";
    /// Size of the initial design, evaluated before the model is used; prior data inside the
    /// bounds count toward it. (default: `None`, meaning `d + 1`)
    n_init: Option<usize> = None, accepts "None or an integer >= 0";
    /// Initial design: `"uniform"` random (the paper's), `"lhs"` (Latin hypercube) or
    /// `"sobol"` (scrambled Sobol). (default: `"uniform"`)
    init: String = "uniform".into(), accepts "one of uniform, lhs, sobol";
    /// Seed of every random choice. `None` draws one, which is then recorded, so a resumed
    /// run is still reproducible. (default: `None`)
    seed: Option<u64> = None, accepts "None or an integer >= 0";
    /// What a failed trial (or a NaN/inf value) does to the model: `"penalize"` tells
    /// `worst + 0.1 * spread` of the successful values so far (1.0 if none), `"skip"` leaves
    /// it out, `"raise"` records it and raises. (default: `"penalize"`)
    on_error: String = "penalize".into(), accepts "one of penalize, skip, raise";
    /// GP covariance: `"se_ard"` (the paper's), `"matern52"` or `"matern32"`. (default: `"se_ard"`)
    kernel: String = "se_ard".into(), accepts "one of se_ard, matern52, matern32";
    /// Re-estimate the MAP hyperparameters at most every `refit_every` observations; in
    /// between, observations extend the Cholesky factor. (default: `1`, every observation)
    refit_every: usize = 1, accepts "an integer >= 1";
    /// Also wait until the data have grown by this fraction since the last fit: a refit is
    /// due once `n - n_fit >= max(refit_every, ceil(refit_growth * n_fit))`. `0.05` refits
    /// every observation up to n = 20 and every 50th at n = 1000 (for long runs; evidence in
    /// BENCHMARKS.md, "Thinning the refits"). (default: `0.0`, `refit_every` alone decides)
    refit_growth: f64 = 0.0, accepts "a finite number >= 0";
    /// Iteration limit of the L-BFGS-B runs of the refits that start only from the previous
    /// hyperparameters (full refits with restarts always converge). (default: `0`, no limit)
    warm_refit_max_iter: usize = 0, accepts "an integer >= 0";
    /// GP-UCB's `nu`: `kappa_t = sqrt(nu * 2 log(t^(d/2+2) pi^2 / (3 delta)))`; `1` is the
    /// textbook schedule. (default: `None`, meaning 0.1)
    kappa_scale: Option<f64> = None, accepts "None or a finite number > 0";
    /// Monotone map of the observed values before the GP sees them: `"standardize"`,
    /// `"log-tail"`, `"log-log-tail"`, `"copula"` or `"auto"` (at each fit, `"log-log-tail"`
    /// if the worst observation lies more than 300 times as far above the median as the best
    /// lies below it, else `"log-tail"`). (default: `"auto"`)
    output_transform: String = "auto".into(), accepts "one of standardize, log-tail, log-log-tail, copula, auto";
    /// DIRECT evaluations of the acquisition search per input dimension. (default: `250`)
    direct_evals_per_dim: usize = 250, accepts "an integer >= 1";
    /// How many of the best DIRECT points L-BFGS-B refines (the best observed point is
    /// always refined too). (default: `5`)
    lbfgs_starts: usize = 5, accepts "an integer >= 1";
    /// Lower bound of the model's noise variance, in standardized output units (the
    /// transformed observations have variance 1). At or below `1e-10` the objective counts
    /// as deterministic: the recommendation is the best observed point and `ask` never
    /// repeats a point. (default: `1e-6`)
    min_noise_variance: f64 = 1e-6, accepts "a number with 0 < value < 100";
    /// Log-normal prior of the MAP fit on every length-scale, in unit-cube units: `None`
    /// (median 0.3, log std 0.5 when the noise is estimated; median 0.5, log std 1 for a
    /// deterministic objective), `"dim-scaled"` (median `exp(sqrt(2) + log(d) / 2)`, log std
    /// `sqrt(3)`; Hvarfner et al. 2024) or `[median, log_std]`. (default: `None`)
    lengthscale_prior: Option<PriorSpec> = None, accepts "None, \"dim-scaled\" or [median > 0, log_std > 0]";
    /// Log-normal prior of the MAP fit on the noise variance, in standardized output units:
    /// `None` (median 1e-2, log std 2: the data decide), `"low"` (median 1e-3, log std 0.5,
    /// for a noise std of a few percent of the spread) or `[median, log_std]`.
    /// (default: `None`)
    noise_prior: Option<PriorSpec> = None, accepts "None, \"low\" or [median > 0, log_std > 0]";
    /// The model of `P(fall | x)` fitted on the trials that report falls (`tell(...,
    /// falls=(k, m))`): a binomial GP classifier with the logit (`"gp-logit"`) or probit
    /// (`"gp-probit"`) link, or `"none"` (falls are recorded, not modelled). Trials without
    /// fall counts are left out of it; without any, it is not used. (default: `"gp-logit"`)
    fall_model: String = "gp-logit".into(), accepts "one of gp-logit, gp-probit, none";
    /// Weight the acquisition by `P(no fall | x)` (constrained improvement); applies to
    /// `"ei"` and `"pi"`. `None`: on for those, off for `"gp-ucb"`/`"ucb"`. (default: `None`)
    fall_weight: Option<bool> = None, accepts "None, true or false";
    /// Propose only points with `P(fall | x) <= max_fall_risk`, `P(fall | x)` the probability
    /// that one run at `x` falls (a trial of `m` runs falls in one of them with about `1 - (1
    /// - p)^m`). Without `safe_points` the bound applies once the model believes some
    /// evaluated point meets it (before, all gaits are believed risky; a bound far below what
    /// a few runs can show, e.g. 0.01 after ten trials, may stay inactive); with them it holds
    /// from the first trial. Where the search
    /// finds no point that does, it proposes the least risky one it found. `None`: no bound.
    /// (default: `None`)
    max_fall_risk: Option<f64> = None, accepts "None or a probability with 0 < p < 1";
    /// `P(fall)` the fall model presumes far from every trial, held fixed (a pessimistic value
    /// such as 0.9 makes the region `max_fall_risk` allows grow outward from the trials that
    /// walked: the safe start). `None`: fitted with the model. (default: `None`)
    fall_prior_risk: Option<f64> = None, accepts "None or a probability with 0 < p < 1";
    /// The recommendation is the evaluated point of best posterior mean among those whose
    /// `P(fall)` is at most this (the least risky point if none is). (default: `0.1`)
    recommend_fall_risk: f64 = 0.1, accepts "a probability with 0 < p <= 1";
    /// Points known to be safe (e.g. gaits known to walk), user units, evaluated first,
    /// before the `n_init` initial-design points. (default: `None`)
    safe_points: Option<Vec<Vec<f64>>> = None, accepts "None or a list of points (lists of d numbers)";
}

/// The field named `name`, or an error listing the known ones.
pub fn field(name: &str) -> Result<&'static Field> {
    FIELDS.iter().find(|f| f.name == name).ok_or_else(|| {
        let known: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        Error::invalid(
            "settings",
            format!(
                "unknown setting {name:?}; known settings: {}",
                known.join(", ")
            ),
        )
    })
}

fn choice(name: &'static str, value: &mut String, choices: &[&str]) -> Result<()> {
    let lower = value.to_ascii_lowercase();
    if choices.contains(&lower.as_str()) {
        *value = lower;
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            format!(
                "unknown value {value:?}; expected one of {}",
                choices.join(", ")
            ),
        ))
    }
}

fn prior_pair(name: &'static str, spec: &PriorSpec, named: &[&str]) -> Result<()> {
    let bad = || {
        let names: Vec<String> = named.iter().map(|n| format!("{n:?}")).collect();
        Error::invalid(
            name,
            format!(
                "need None, {} or [median > 0, log_std > 0], got {}",
                names.join(", "),
                serde_json::to_string(spec).unwrap_or_default()
            ),
        )
    };
    match spec {
        PriorSpec::Named(s) if named.contains(&s.as_str()) => Ok(()),
        PriorSpec::Named(_) => Err(bad()),
        PriorSpec::Pair(v) if v.len() == 2 && v.iter().all(|x| x.is_finite() && *x > 0.0) => Ok(()),
        PriorSpec::Pair(_) => Err(bad()),
    }
}

impl Settings {
    /// Set the setting `name` from a JSON value (`null` for `None`), then validate it.
    /// Errors name the setting and the value and leave `self` unchanged.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        let f = field(name)?;
        let mut obj = match serde_json::to_value(&*self) {
            Ok(Value::Object(m)) => m,
            _ => unreachable!("Settings serializes to an object"),
        };
        obj.insert(f.name.to_string(), value.clone());
        let mut next: Settings = serde_json::from_value(Value::Object(obj)).map_err(|_| {
            Error::invalid(f.name, format!("need {}, got {}", f.accepts, show(value)))
        })?;
        next.validate_field(f.name)?;
        *self = next;
        Ok(())
    }

    /// The value of setting `name` as JSON.
    pub fn get(&self, name: &str) -> Result<Value> {
        let f = field(name)?;
        match serde_json::to_value(self) {
            Ok(Value::Object(m)) => Ok(m.get(f.name).cloned().unwrap_or(Value::Null)),
            _ => unreachable!("Settings serializes to an object"),
        }
    }

    /// Check every setting and those that constrain each other (and normalize the spelling
    /// of named choices to lower case). [`Settings::set`] checks one setting alone: call this
    /// once all are set.
    pub fn validate(&mut self) -> Result<()> {
        for f in FIELDS {
            self.validate_field(f.name)?;
        }
        self.validate_together()
    }

    fn validate_field(&mut self, name: &str) -> Result<()> {
        let num = |name: &'static str, ok: bool, v: f64| {
            if ok {
                Ok(())
            } else {
                let accepts = field(name).map(|f| f.accepts).unwrap_or("");
                Err(Error::invalid(name, format!("need {accepts}, got {v:?}")))
            }
        };
        let int = |name: &'static str, ok: bool, v: usize| {
            if ok {
                Ok(())
            } else {
                let accepts = field(name).map(|f| f.accepts).unwrap_or("");
                Err(Error::invalid(name, format!("need {accepts}, got {v:?}")))
            }
        };
        match name {
            "acquisition" => choice(
                "acquisition",
                &mut self.acquisition,
                &["gp-ucb", "ucb", "ei", "pi"],
            )?,
            "kappa" => {
                if let Some(k) = self.kappa {
                    num("kappa", k.is_finite() && k >= 0.0, k)?;
                }
            }
            "delta" => num("delta", self.delta > 0.0 && self.delta < 1.0, self.delta)?,
            "init" => choice("init", &mut self.init, &["uniform", "lhs", "sobol"])?,
            "on_error" => choice(
                "on_error",
                &mut self.on_error,
                &["penalize", "skip", "raise"],
            )?,
            "kernel" => {
                let k = KernelKind::from_name("kernel", &self.kernel)?;
                self.kernel = k.name().to_string();
            }
            "refit_every" => int("refit_every", self.refit_every >= 1, self.refit_every)?,
            "refit_growth" => num(
                "refit_growth",
                self.refit_growth.is_finite() && self.refit_growth >= 0.0,
                self.refit_growth,
            )?,
            "kappa_scale" => {
                if let Some(nu) = self.kappa_scale {
                    num("kappa_scale", nu.is_finite() && nu > 0.0, nu)?;
                }
            }
            "output_transform" => {
                let t = OutputTransform::from_name(&self.output_transform)?;
                self.output_transform = t.name().to_string();
            }
            "direct_evals_per_dim" => int(
                "direct_evals_per_dim",
                self.direct_evals_per_dim >= 1,
                self.direct_evals_per_dim,
            )?,
            "lbfgs_starts" => int("lbfgs_starts", self.lbfgs_starts >= 1, self.lbfgs_starts)?,
            "min_noise_variance" => num(
                "min_noise_variance",
                self.min_noise_variance > 0.0 && self.min_noise_variance < 100.0,
                self.min_noise_variance,
            )?,
            "lengthscale_prior" => {
                if let Some(p) = &self.lengthscale_prior {
                    prior_pair("lengthscale_prior", p, &["dim-scaled"])?;
                }
            }
            "noise_prior" => {
                if let Some(p) = &self.noise_prior {
                    prior_pair("noise_prior", p, &["low"])?;
                }
            }
            "fall_model" => choice(
                "fall_model",
                &mut self.fall_model,
                &["gp-logit", "gp-probit", "none"],
            )?,
            "max_fall_risk" => {
                if let Some(p) = self.max_fall_risk {
                    num("max_fall_risk", p > 0.0 && p < 1.0, p)?;
                }
            }
            "fall_prior_risk" => {
                if let Some(p) = self.fall_prior_risk {
                    num("fall_prior_risk", p > 0.0 && p < 1.0, p)?;
                }
            }
            "recommend_fall_risk" => num(
                "recommend_fall_risk",
                self.recommend_fall_risk > 0.0 && self.recommend_fall_risk <= 1.0,
                self.recommend_fall_risk,
            )?,
            "safe_points" => {
                if let Some(v) = self
                    .safe_points
                    .iter()
                    .flatten()
                    .flatten()
                    .find(|v| !v.is_finite())
                {
                    num("safe_points", false, *v)?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Checks of settings that constrain each other (after all are set).
    fn validate_together(&self) -> Result<()> {
        if self.acquisition == "ucb" && self.kappa.is_none() {
            return Err(Error::invalid(
                "kappa",
                "acquisition \"ucb\" needs a fixed kappa (or use \"gp-ucb\" for the schedule)",
            ));
        }
        if self.fall_weight == Some(true) && !matches!(self.acquisition.as_str(), "ei" | "pi") {
            return Err(Error::invalid(
                "fall_weight",
                format!(
                    "applies only to acquisition \"ei\" or \"pi\", not {:?}",
                    self.acquisition
                ),
            ));
        }
        if self.kappa_scale.is_some() && self.acquisition != "gp-ucb" {
            return Err(Error::invalid(
                "kappa_scale",
                format!(
                    "applies only to acquisition \"gp-ucb\", not {:?}",
                    self.acquisition
                ),
            ));
        }
        Ok(())
    }

    /// The settings as a JSON object (the journal header's `config`).
    pub fn to_journal(&self) -> Value {
        serde_json::to_value(self).expect("Settings serializes to JSON")
    }

    /// Read the `config` of a journal header of `version` (the header's `config_version`;
    /// 1 for journals that predate it). Settings missing from an older journal get the value
    /// that journal was run with, which is not always the current default: before `"auto"`
    /// existed, the output transform was the log tail.
    pub fn from_journal(config: &Value, version: u32) -> Result<Settings> {
        if version > SETTINGS_VERSION {
            return Err(Error::invalid(
                "config",
                format!(
                    "journal settings have version {version}, newer than this gaitbo reads \
                     ({SETTINGS_VERSION}); upgrade gaitbo"
                ),
            ));
        }
        let Value::Object(map) = config else {
            return Err(Error::invalid(
                "config",
                format!("need a JSON object, got {}", show(config)),
            ));
        };
        let mut s = Settings::default();
        if version < 2 && !map.contains_key("output_transform") {
            s.output_transform = "log-tail".into();
        }
        if !map.contains_key("fall_model") {
            // Written before the fall model existed: falls were recorded, not modelled.
            s.fall_model = "none".into();
        }
        for (k, v) in map {
            s.set(k, v)?;
        }
        s.validate()?;
        Ok(s)
    }

    /// The settings whose values differ from `other`'s: `(name, self's value, other's)`.
    pub fn diff(&self, other: &Settings) -> Vec<(&'static str, Value, Value)> {
        let (a, b) = (self.to_journal(), other.to_journal());
        FIELDS
            .iter()
            .filter_map(|f| {
                let (va, vb) = (a[f.name].clone(), b[f.name].clone());
                (va != vb).then_some((f.name, va, vb))
            })
            .collect()
    }

    /// The initial-design size for a `d`-dimensional box.
    pub fn n_init_for(&self, d: usize) -> usize {
        self.n_init.unwrap_or(d + 1)
    }

    /// The engine configuration for the box `bounds` (user units); the seed must be set.
    pub fn optimizer_config(&self, bounds: Vec<(f64, f64)>) -> Result<OptimizerConfig> {
        let mut s = self.clone();
        s.validate()?;
        let d = bounds.len();
        let mut cfg = OptimizerConfig::new(bounds);
        cfg.acquisition = s.acquisition_spec()?;
        cfg.n_init = s.n_init_for(d);
        cfg.design = Design::parse(&s.init)?;
        cfg.seed = s.seed.unwrap_or(0);
        cfg.kernel = KernelKind::from_name("kernel", &s.kernel)?;
        cfg.refit_every = s.refit_every;
        cfg.refit_growth = s.refit_growth;
        cfg.warm_refit_max_iter = s.warm_refit_max_iter;
        cfg.output_transform = OutputTransform::from_name(&s.output_transform)?;
        cfg.inner.direct_evals_per_dim = s.direct_evals_per_dim;
        cfg.inner.lbfgs_starts = s.lbfgs_starts;
        cfg.min_noise_variance = s.min_noise_variance;
        cfg.lengthscale_prior = match &s.lengthscale_prior {
            None => None,
            Some(PriorSpec::Named(_)) => Some(LogNormalPrior::with_median(
                (2f64.sqrt() + 0.5 * (d as f64).ln()).exp(),
                3f64.sqrt(),
            )),
            Some(PriorSpec::Pair(v)) => Some(LogNormalPrior::with_median(v[0], v[1])),
        };
        cfg.noise_prior = match &s.noise_prior {
            None => None,
            Some(PriorSpec::Named(_)) => Some(LOW_NOISE_PRIOR),
            Some(PriorSpec::Pair(v)) => Some(LogNormalPrior::with_median(v[0], v[1])),
        };
        let improvement = matches!(s.acquisition.as_str(), "ei" | "pi");
        cfg.fall = FallConfig {
            link: match s.fall_model.as_str() {
                "gp-logit" => Some(Link::Logit),
                "gp-probit" => Some(Link::Probit),
                _ => None,
            },
            weight: s.fall_weight.unwrap_or(improvement),
            max_risk: s.max_fall_risk,
            prior_risk: s.fall_prior_risk,
            recommend_risk: s.recommend_fall_risk,
        };
        cfg.safe_points = s.safe_points.clone().unwrap_or_default();
        Ok(cfg)
    }

    /// The acquisition these settings describe. A fixed `kappa` with `"gp-ucb"` is UCB with
    /// that kappa (the schedule is replaced); `kappa_scale` sets GP-UCB's `nu`.
    fn acquisition_spec(&self) -> Result<Acquisition> {
        let gp_ucb = self.acquisition == "gp-ucb";
        let name = if gp_ucb && self.kappa.is_some() {
            "ucb"
        } else {
            self.acquisition.as_str()
        };
        let delta = (gp_ucb && self.kappa.is_none()).then_some(self.delta);
        let mut acq = acquisition::parse(name, self.kappa, delta, None)?;
        if let Some(nu) = self.kappa_scale {
            acq = acq.with_nu(nu)?;
        }
        Ok(acq)
    }
}

/// A JSON value as a user would read it in an error message.
fn show(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn dim_scaled_prior_has_the_published_median() {
        // Hvarfner, Hellsten & Nardi (ICML 2024): log l ~ N(sqrt(2) + log(d)/2, 3); by hand for
        // d = 1, 8, 20: exp(1.41421) = 4.1133, exp(2.45393) = 11.6334, exp(2.91208) = 18.3956.
        let mut s = Settings::default();
        s.set("lengthscale_prior", &json!("dim-scaled")).unwrap();
        s.seed = Some(0);
        for (d, median) in [(1usize, 4.1133), (8, 11.6334), (20, 18.3956)] {
            let p = s
                .optimizer_config(vec![(0.0, 1.0); d])
                .unwrap()
                .lengthscale_prior
                .unwrap();
            assert!((p.mean.exp() / median - 1.0).abs() < 1e-4, "d = {d}");
            assert!((p.std - 3f64.sqrt()).abs() < 1e-12);
        }
    }

    #[test]
    fn every_field_round_trips_through_the_journal_form() {
        let mut s = Settings::default();
        s.set("kappa", &json!(2.0)).unwrap();
        s.set("noise_prior", &json!([0.01, 1.0])).unwrap();
        let back = Settings::from_journal(&s.to_journal(), SETTINGS_VERSION).unwrap();
        assert_eq!(back, s);
        assert_eq!(FIELDS.len(), s.to_journal().as_object().unwrap().len());
    }

    #[test]
    fn bad_values_name_the_setting_and_leave_it_unchanged() {
        let mut s = Settings::default();
        for (name, v) in [
            ("acquisition", json!("foo")),
            ("kappa", json!(-1.0)),
            ("n_init", json!(2.5)),
            ("n_init", json!(true)),
            ("delta", json!(1.0)),
            ("lengthscale_prior", json!("12")),
            ("noise_prior", json!([1.0])),
            ("min_noise_variance", json!("nan")),
        ] {
            let e = s.set(name, &v).unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
        assert_eq!(s, Settings::default());
        assert!(s.set("nope", &json!(1)).is_err());
    }

    #[test]
    fn old_journals_without_output_transform_ran_the_log_tail() {
        let old = json!({"acquisition": "gp-ucb", "seed": 3});
        assert_eq!(
            Settings::from_journal(&old, 1).unwrap().output_transform,
            "log-tail"
        );
        assert_eq!(
            Settings::from_journal(&old, 2).unwrap().output_transform,
            "auto"
        );
    }

    #[test]
    fn ucb_needs_kappa_and_gp_ucb_with_kappa_is_fixed_ucb() {
        let mut s = Settings::default();
        s.set("acquisition", &json!("ucb")).unwrap();
        assert!(s.clone().validate().is_err());
        s.set("acquisition", &json!("gp-ucb")).unwrap();
        s.set("kappa", &json!(2.0)).unwrap();
        s.seed = Some(1);
        let cfg = s.optimizer_config(vec![(0.0, 1.0)]).unwrap();
        assert_eq!(cfg.acquisition.name(), "ucb");
    }
}
