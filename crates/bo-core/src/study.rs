//! A run of Bayesian optimization as a front end drives it: the [`Settings`], the
//! [`Ledger`] of trials and the [`Optimizer`] whose model they feed.
//!
//! [`Study::ask`] hands out trials with ids; [`Study::tell`] takes a result by id; the failure
//! policy (`on_error`), pending trials (offered again first after a resume, and held in the
//! model at their predicted mean while others are chosen), corrections
//! ([`Study::retract`], [`Study::amend`]), prior data and warm starts live here. A front end
//! keeps the journal: it writes what `ask` and `tell` return and, to resume, restores the
//! trials ([`Study::restore_trial`]) and tells the finished ones again in the order they
//! were recorded; the model is then the one an uninterrupted run would have.
//!
//! The data the model sees are a pure function of the ledger: the successful values of the
//! finished trials in the order they were told (corrections applied in place), failed ones
//! as the policy says, retracted ones left out. A correction rebuilds the model's data from
//! that rule, keeping the fitted hyperparameters as the warm start of the next fit.
//!
//! Cancellation ([`crate::cancel`]): the calls that fit a model ([`Study::ask`],
//! [`Study::recommend`], [`Study::predict`], [`Study::model`], [`Study::fall_probability`])
//! have `_with_interrupt` variants that stop with [`Error::Interrupted`] at the next poll
//! once the interrupt fires, leaving the study as it was: nothing is handed out and the next
//! call returns what an uninterrupted one would have. The other calls (tell, corrections,
//! resume) only record data and never fit, so they have nothing to interrupt.

use crate::cancel::{Interrupt, Never};
use crate::error::{Error, Result};
use crate::gp::GaussianProcess;
use crate::ledger::{Ledger, Outcome, Trial, TrialSource, TrialState};
use crate::optimizer::{Optimizer, OptimizerState, Recommendation, Source, Suggestion};
use crate::settings::Settings;
use crate::transform::FittedTransform;
use std::collections::VecDeque;

/// Failed trials under `on_error = "penalize"` get `worst + PENALTY_MARGIN * spread` over the
/// successful values told so far (`spread` = max - min, or 1 with fewer than two distinct
/// values; 1.0 if there is none): worse than anything seen, on the same scale, so the GP
/// learns "bad here" without one huge outlier wrecking its fit.
pub const PENALTY_MARGIN: f64 = 0.1;

/// What a failed trial does to the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnError {
    /// Told at the penalty value ([`PENALTY_MARGIN`]).
    Penalize,
    /// Left out of the model.
    Skip,
    /// Left out of the model, and [`Study::tell`] returns an error (after recording it).
    Raise,
}

impl OnError {
    fn parse(name: &str) -> Result<OnError> {
        match name {
            "penalize" => Ok(OnError::Penalize),
            "skip" => Ok(OnError::Skip),
            "raise" => Ok(OnError::Raise),
            other => Err(Error::invalid(
                "on_error",
                format!("unknown value {other:?}; expected one of penalize, skip, raise"),
            )),
        }
    }
}

/// A trial handed out by [`Study::ask`].
#[derive(Debug, Clone, PartialEq)]
pub struct Asked {
    /// The trial's id.
    pub id: u64,
    /// The point, user units.
    pub x: Vec<f64>,
    /// Where it came from.
    pub source: TrialSource,
    /// The engine's suggestion (prediction, acquisition value, ...); `None` for a pending
    /// trial offered again.
    pub suggestion: Option<Suggestion>,
    /// The optimizer state after choosing it (what a journal needs to resume); `None` for a
    /// trial offered again or before the first fit.
    pub state: Option<OptimizerState>,
}

/// What [`Study::ask`] changes in a study besides caches: taken by
/// [`Study::ask_checkpoint`], restored by [`Study::undo_ask`].
#[derive(Debug, Clone)]
pub struct AskCheckpoint {
    reoffer: VecDeque<u64>,
    n_trials: usize,
    next_id: u64,
    init_used: usize,
}

/// Bayesian optimization of one box under one set of [`Settings`], with its trial ledger.
#[derive(Debug, Clone)]
pub struct Study {
    settings: Settings,
    on_error: OnError,
    opt: Optimizer,
    ledger: Ledger,
    /// Open trials still to be offered again by `ask` (after a resume), oldest first.
    reoffer: VecDeque<u64>,
    /// Finished trials in the order their results were told.
    told: Vec<u64>,
    /// Prior data (user units): told to the model before any trial.
    prior: Vec<(Vec<f64>, f64)>,
    /// Successful values told so far (the penalty's reference).
    ok_values: Vec<f64>,
    /// What the model was told for each trial in `told`, in order: `(id, value)`.
    model_values: Vec<(u64, f64)>,
    /// Finished evaluations (results told, retracted ones included: they were evaluated).
    n_evaluated: usize,
    /// Initial-design points consumed by prior data.
    init_from_prior: usize,
}

impl Study {
    /// A study of the box `bounds` (user units). `settings.seed` must be set (a front end
    /// draws and records one when the user gives none); all settings are validated here.
    pub fn new(bounds: Vec<(f64, f64)>, mut settings: Settings) -> Result<Study> {
        settings.validate()?;
        if settings.seed.is_none() {
            return Err(Error::invalid(
                "seed",
                "a study needs a seed; draw one and record it",
            ));
        }
        let on_error = OnError::parse(&settings.on_error)?;
        let cfg = settings.optimizer_config(bounds)?;
        Ok(Study {
            opt: Optimizer::new(cfg)?,
            settings,
            on_error,
            ledger: Ledger::new(),
            reoffer: VecDeque::new(),
            told: Vec::new(),
            prior: Vec::new(),
            ok_values: Vec::new(),
            model_values: Vec::new(),
            n_evaluated: 0,
            init_from_prior: 0,
        })
    }

    /// The settings (validated, seed set).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The optimizer (model, scaling, configuration).
    pub fn optimizer(&self) -> &Optimizer {
        &self.opt
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.opt.dim()
    }

    /// The ledger.
    pub fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    /// The trial `id`.
    pub fn trial(&self, id: u64) -> Result<&Trial> {
        self.ledger.get(id)
    }

    /// Finished evaluations so far (failed and retracted ones included).
    pub fn n_evaluated(&self) -> usize {
        self.n_evaluated
    }

    /// Observations the model holds (prior data included).
    pub fn n_obs(&self) -> usize {
        self.opt.n_obs()
    }

    /// Ids of the open (pending or running) trials, oldest first.
    pub fn open_ids(&self) -> Vec<u64> {
        self.ledger
            .trials()
            .iter()
            .filter(|t| t.state.is_open())
            .map(|t| t.id)
            .collect()
    }

    /// What the model was told for each finished trial, in order: `(id, value)` (penalties
    /// included, skipped and retracted trials left out; prior data not included).
    pub fn model_values(&self) -> &[(u64, f64)] {
        &self.model_values
    }

    /// Earlier data (user units) for the model, before any trial. Points must lie inside the
    /// bounds; each one takes the place of one point of the initial design.
    pub fn add_prior(&mut self, x: &[f64], y: f64) -> Result<()> {
        if !self.ledger.trials().is_empty() {
            return Err(Error::invalid(
                "prior_data",
                "prior data must be given before the first trial",
            ));
        }
        if !y.is_finite() {
            return Err(Error::invalid(
                "prior_data",
                format!("values must be finite, got {y}"),
            ));
        }
        self.opt.tell(x, y).map_err(|e| match e {
            Error::InvalidArgument { message, .. } => Error::invalid("prior_data", message),
            other => other,
        })?;
        self.prior.push((x.to_vec(), y));
        self.init_from_prior = self.prior.len().min(self.opt.config().n_init);
        self.opt.set_init_used(self.init_from_prior);
        Ok(())
    }

    /// Use `log_hyperparameters` (`[log l_1..log l_d, log s_f², log s_w²]`, model units) of
    /// an earlier model as the start of the MAP fits (the paper's Algorithm 1, line 2): the
    /// next refits start only there, until the periodic full refit adds random restarts.
    pub fn warm_start(&mut self, log_hyperparameters: &[f64]) -> Result<()> {
        self.opt.set_state(&OptimizerState {
            log_hyperparameters: log_hyperparameters.to_vec(),
            n_fit: 0,
            n_refits: 1,
        })
    }

    /// `n` trials to evaluate. Open trials waiting to be offered again (after a resume) come
    /// first; new ones are chosen with every open trial held in the model at its predicted
    /// mean (kriging believer), so a batch spreads out.
    pub fn ask(&mut self, n: usize) -> Result<Vec<Asked>> {
        self.ask_with_interrupt(n, &Never)
    }

    /// [`Study::ask`] polling `interrupt` in the model refits and the acquisition searches.
    /// A batch is all or nothing: on [`Error::Interrupted`] (or any other error) the trials
    /// already chosen for it are withdrawn from the ledger, the initial design and the queue
    /// of trials to offer again are restored, and the next `ask` returns what an
    /// uninterrupted one would have (the model fits done on the way are kept: they are the
    /// ones that call makes).
    pub fn ask_with_interrupt(
        &mut self,
        n: usize,
        interrupt: &dyn Interrupt,
    ) -> Result<Vec<Asked>> {
        let checkpoint = self.ask_checkpoint();
        let r = self.ask_batch(n, interrupt);
        if r.is_err() {
            self.undo_ask(checkpoint);
        }
        r
    }

    /// The state [`Study::undo_ask`] returns to: take it just before an `ask`.
    pub fn ask_checkpoint(&self) -> AskCheckpoint {
        AskCheckpoint {
            reoffer: self.reoffer.clone(),
            n_trials: self.ledger.trials().len(),
            next_id: self.ledger.next_id(),
            init_used: self.opt.init_used(),
        }
    }

    /// Undo the `ask` calls made since `checkpoint` was taken, with nothing else in between
    /// (for a caller that gives up on a batch that did complete, e.g. when Ctrl-C arrived as
    /// it returned): their trials leave the ledger, the initial design and the queue of
    /// trials to offer again are as they were, and the next `ask` returns the same batch.
    pub fn undo_ask(&mut self, checkpoint: AskCheckpoint) {
        self.ledger
            .truncate(checkpoint.n_trials, checkpoint.next_id);
        self.reoffer = checkpoint.reoffer;
        self.opt.set_init_used(checkpoint.init_used);
    }

    fn ask_batch(&mut self, n: usize, interrupt: &dyn Interrupt) -> Result<Vec<Asked>> {
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let Some(id) = self.reoffer.pop_front() else {
                break;
            };
            let t = self.ledger.get(id)?;
            out.push(Asked {
                id,
                x: t.x.clone(),
                source: t.source.clone(),
                suggestion: None,
                state: None,
            });
        }
        while out.len() < n {
            let d = self.dim();
            let open = self.open_ids();
            let mut pending = Vec::with_capacity(open.len() * d);
            for id in &open {
                pending.extend_from_slice(&self.ledger.get(*id)?.x);
            }
            self.sync_falls()?;
            let s = self.opt.ask_with_interrupt(&pending, interrupt)?;
            let source = match s.source {
                Source::Init => TrialSource::Init,
                Source::Bo => TrialSource::Bo,
            };
            let id = self.ledger.add(None, s.x.clone(), source.clone())?;
            out.push(Asked {
                id,
                x: s.x.clone(),
                source,
                state: self.opt.state(),
                suggestion: Some(s),
            });
        }
        Ok(out)
    }

    /// The open trial whose point equals `x` exactly, `None` if there is none; an error if
    /// several open trials share it (tell by id then).
    pub fn open_trial_at(&self, x: &[f64]) -> Result<Option<u64>> {
        let ids = self.ledger.open_with_x(x);
        match ids.len() {
            0 => Ok(None),
            1 => Ok(Some(ids[0])),
            _ => Err(Error::invalid(
                "x",
                format!(
                    "{} open trials (ids {:?}) share this point; tell by id",
                    ids.len(),
                    ids
                ),
            )),
        }
    }

    /// A new trial for a point nobody asked for (user data), `source` as labelled; returns
    /// its id. Tell its result with [`Study::tell`].
    pub fn add_trial(&mut self, x: &[f64], source: &str) -> Result<u64> {
        self.check_x(x)?;
        self.ledger
            .add(None, x.to_vec(), TrialSource::from_name(source))
    }

    /// Re-create trial `id` as recorded in a journal (pending until its result is told
    /// again). Trials must be restored before any is told; [`Study::finish_restore`] ends it.
    pub fn restore_trial(&mut self, id: u64, x: &[f64], source: &str) -> Result<()> {
        self.check_x(x)?;
        self.ledger
            .add(Some(id), x.to_vec(), TrialSource::from_name(source))?;
        Ok(())
    }

    /// Mark the initial-design points the restored trials used (call after the last
    /// [`Study::restore_trial`], before telling).
    pub fn restored_design(&mut self) {
        let n_init = self
            .ledger
            .trials()
            .iter()
            .filter(|t| t.source == TrialSource::Init)
            .count();
        self.opt.set_init_used(self.init_from_prior + n_init);
    }

    /// End a resume: restore the optimizer state recorded last (if any) and queue the trials
    /// still open to be offered again by [`Study::ask`].
    ///
    /// `corrected_after`: a correction (retract, amend) was recorded after that state. The
    /// live run then re-derived its data and kept only the fitted hyperparameters, to start
    /// the next fit from; so does the resumed one (also when the state counts more
    /// observations than remain after a retraction).
    pub fn finish_restore(
        &mut self,
        state: Option<&OptimizerState>,
        corrected_after: bool,
    ) -> Result<()> {
        if let Some(s) = state {
            if corrected_after || s.n_fit > self.opt.n_obs() {
                self.opt.set_state(&OptimizerState {
                    n_fit: 0,
                    ..s.clone()
                })?;
            } else {
                self.opt.set_state(s)?;
            }
        }
        self.reoffer = self.open_ids().into();
        Ok(())
    }

    fn check_x(&self, x: &[f64]) -> Result<()> {
        // The optimizer's own check, without telling anything.
        let d = self.dim();
        if x.len() != d {
            return Err(Error::invalid(
                "x",
                format!("need {d} values (the dimension of bounds), got {}", x.len()),
            ));
        }
        for (i, (&v, &(lo, hi))) in x.iter().zip(&self.opt.config().bounds).enumerate() {
            if !v.is_finite() || v < lo || v > hi {
                return Err(Error::invalid(
                    "x",
                    format!("component {i} = {v} lies outside the bounds ({lo}, {hi})"),
                ));
            }
        }
        Ok(())
    }

    /// Mark the open trial `id` as being measured (runs follow).
    pub fn start(&mut self, id: u64) -> Result<()> {
        let t = self.ledger.get_mut(id)?;
        if !t.state.is_open() {
            return Err(Error::invalid(
                "id",
                format!("trial {id} is {}, not open", t.state.name()),
            ));
        }
        t.state = TrialState::Running;
        Ok(())
    }

    /// Record one run of the open trial `id` (it becomes running).
    pub fn add_run(&mut self, id: u64, run: Outcome) -> Result<()> {
        self.start(id)?;
        self.ledger.get_mut(id)?.runs.push(run);
        Ok(())
    }

    /// Give up the open trial `id`: it will not be measured and does not enter the model.
    pub fn abandon(&mut self, id: u64) -> Result<()> {
        let t = self.ledger.get_mut(id)?;
        if !t.state.is_open() {
            return Err(Error::invalid(
                "id",
                format!("trial {id} is {}, not open", t.state.name()),
            ));
        }
        t.state = TrialState::Abandoned;
        self.reoffer.retain(|&i| i != id);
        Ok(())
    }

    /// The result of the open trial `id`. A failure enters the model as the `on_error`
    /// policy says; under `"raise"` the trial is recorded and an error returned, unless
    /// `replay` (a resume re-tells what was recorded).
    pub fn tell(&mut self, id: u64, outcome: Outcome, replay: bool) -> Result<()> {
        let t = self.ledger.get_mut(id)?;
        if !t.state.is_open() {
            return Err(Error::invalid(
                "id",
                format!(
                    "trial {id} is already {}; correct it with amend or retract",
                    t.state.name()
                ),
            ));
        }
        t.state = if outcome.value.is_some() {
            TrialState::Ok
        } else {
            TrialState::Failed
        };
        t.outcome = Some(outcome.clone());
        let x = t.x.clone();
        self.reoffer.retain(|&i| i != id);
        self.told.push(id);
        self.n_evaluated += 1;
        match outcome.value {
            Some(y) => {
                self.ok_values.push(y);
                self.opt.tell(&x, y)?;
                self.model_values.push((id, y));
            }
            None => match self.on_error {
                OnError::Penalize => {
                    let p = self.penalty();
                    self.opt.tell(&x, p)?;
                    self.model_values.push((id, p));
                }
                OnError::Skip => {}
                OnError::Raise if replay => {}
                OnError::Raise => {
                    return Err(Error::invalid(
                        "on_error",
                        format!(
                            "trial {id} at x={x:?} failed: {} (policy \"raise\"; the trial is \
                             recorded)",
                            outcome.reason.as_deref().unwrap_or("failed")
                        ),
                    ));
                }
            },
        }
        Ok(())
    }

    /// Value told to the model for a failed trial under `"penalize"`, given the successful
    /// values so far.
    pub fn penalty(&self) -> f64 {
        penalty_of(&self.ok_values)
    }

    /// Withdraw the result of the finished trial `id`: it no longer enters the model.
    pub fn retract(&mut self, id: u64) -> Result<()> {
        let t = self.ledger.get_mut(id)?;
        if !t.state.is_finished() {
            return Err(Error::invalid(
                "id",
                format!(
                    "trial {id} is {}; only a finished trial can be retracted",
                    t.state.name()
                ),
            ));
        }
        t.state = TrialState::Retracted;
        self.rebuild_model()
    }

    /// Replace the result of the finished (or retracted) trial `id` by `outcome`; it keeps
    /// its place in the order of results. An outcome without fall counts keeps the recorded
    /// ones.
    pub fn amend(&mut self, id: u64, outcome: Outcome) -> Result<()> {
        let t = self.ledger.get_mut(id)?;
        if !matches!(
            t.state,
            TrialState::Ok | TrialState::Failed | TrialState::Retracted
        ) {
            return Err(Error::invalid(
                "id",
                format!(
                    "trial {id} is {}; tell its result instead of amending it",
                    t.state.name()
                ),
            ));
        }
        t.state = if outcome.value.is_some() {
            TrialState::Ok
        } else {
            TrialState::Failed
        };
        let mut outcome = outcome;
        if outcome.falls.is_none() {
            // A correction of the value alone keeps the fall count (as a journal replays it).
            outcome.falls = t.outcome.as_ref().and_then(|o| o.falls);
        }
        t.outcome = Some(outcome);
        self.rebuild_model()
    }

    /// Re-derive the model's data from the ledger (see the module docs).
    fn rebuild_model(&mut self) -> Result<()> {
        self.opt.clear_observations();
        for (x, y) in &self.prior {
            self.opt.tell(x, *y)?;
        }
        self.ok_values.clear();
        self.model_values.clear();
        for &id in &self.told {
            let t = self.ledger.get(id)?;
            let value = match (t.state, t.outcome.as_ref().and_then(|o| o.value)) {
                (TrialState::Ok, Some(y)) => {
                    self.ok_values.push(y);
                    Some(y)
                }
                (TrialState::Failed, _) if self.on_error == OnError::Penalize => {
                    Some(penalty_of(&self.ok_values))
                }
                _ => None,
            };
            if let Some(v) = value {
                let x = t.x.clone();
                self.opt.tell(&x, v)?;
                self.model_values.push((id, v));
            }
        }
        Ok(())
    }

    /// The fall data of the finished trials, in the order they were told: points (user
    /// units, row-major n × d), falls `k` and runs `m` per trial. Trials that reported no
    /// falls and retracted ones are left out.
    pub fn fall_data(&self) -> (Vec<f64>, Vec<u32>, Vec<u32>) {
        let (mut x, mut k, mut m) = (Vec::new(), Vec::new(), Vec::new());
        for &id in &self.told {
            let Ok(t) = self.ledger.get(id) else { continue };
            if !t.state.is_finished() {
                continue;
            }
            if let Some((ki, mi)) = t.outcome.as_ref().and_then(|o| o.falls) {
                x.extend_from_slice(&t.x);
                k.push(ki);
                m.push(mi);
            }
        }
        (x, k, m)
    }

    /// The recommendation (see [`Optimizer::recommend`]).
    pub fn recommend(&mut self) -> Result<Recommendation> {
        self.recommend_with_interrupt(&Never)
    }

    /// [`Study::recommend`] polling `interrupt` in the model refits.
    pub fn recommend_with_interrupt(
        &mut self,
        interrupt: &dyn Interrupt,
    ) -> Result<Recommendation> {
        if self.opt.n_obs() == 0 {
            return Err(Error::invalid(
                "recommend",
                "no observations yet; tell at least one result first",
            ));
        }
        self.sync_falls()?;
        // Only trials that succeeded (and prior data) compete: a failed trial's penalized
        // value may still have a low posterior mean among good neighbours.
        let mut ok = vec![true; self.prior.len()];
        for (id, _) in &self.model_values {
            ok.push(self.ledger.get(*id)?.state == TrialState::Ok);
        }
        let aligned = ok.len() == self.opt.n_obs();
        self.opt
            .recommend_among(aligned.then_some(ok.as_slice()), interrupt)
    }

    /// Hand the fall data of the ledger to the optimizer's fall model.
    fn sync_falls(&mut self) -> Result<()> {
        if self.settings.fall_model == "none" {
            return Ok(());
        }
        let (x, k, m) = self.fall_data();
        self.opt.set_fall_data(&x, &k, &m)
    }

    /// `P(fall | x)` of the fall model at the row-major points `x` (m × d, user units); NaN
    /// without a fall model or before any trial reported falls.
    pub fn fall_probability(&mut self, x: &[f64]) -> Result<Vec<f64>> {
        self.fall_probability_with_interrupt(x, &Never)
    }

    /// [`Study::fall_probability`] polling `interrupt` around the fall-model refit.
    pub fn fall_probability_with_interrupt(
        &mut self,
        x: &[f64],
        interrupt: &dyn Interrupt,
    ) -> Result<Vec<f64>> {
        self.sync_falls()?;
        self.opt.fall_probability_with_interrupt(x, interrupt)
    }

    /// Posterior mean and std (user units) at the row-major points `x` (m × d).
    pub fn predict(&mut self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        self.predict_with_interrupt(x, &Never)
    }

    /// [`Study::predict`] polling `interrupt` in the model refit.
    pub fn predict_with_interrupt(
        &mut self,
        x: &[f64],
        interrupt: &dyn Interrupt,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        self.opt.predict_with_interrupt(x, interrupt)
    }

    /// The fitted model and its output transform (`None` before any data).
    pub fn model(&mut self) -> Result<Option<(&GaussianProcess, &FittedTransform)>> {
        self.model_with_interrupt(&Never)
    }

    /// [`Study::model`] polling `interrupt` in the model refit.
    pub fn model_with_interrupt(
        &mut self,
        interrupt: &dyn Interrupt,
    ) -> Result<Option<(&GaussianProcess, &FittedTransform)>> {
        self.opt.model_with_interrupt(interrupt)
    }

    /// The optimizer state a journal records with each ask.
    pub fn state(&self) -> Option<OptimizerState> {
        self.opt.state()
    }
}

fn penalty_of(ok: &[f64]) -> f64 {
    if ok.is_empty() {
        return 1.0;
    }
    let worst = ok.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let best = ok.iter().copied().fold(f64::INFINITY, f64::min);
    let spread = if worst > best { worst - best } else { 1.0 };
    worst + PENALTY_MARGIN * spread
}
