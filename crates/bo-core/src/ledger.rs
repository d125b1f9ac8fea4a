//! The trial ledger: every trial of a run, identified by its id, with its state and its runs.
//!
//! A trial is created when a point is handed out ([`TrialState::Pending`]) or when a result
//! arrives for a point nobody asked for (user data). It is measured (optionally in several
//! runs, [`TrialState::Running`]), then finished ([`TrialState::Ok`] or
//! [`TrialState::Failed`]). Corrections never erase: a finished trial can be
//! [`TrialState::Retracted`] or amended, and a pending one [`TrialState::Abandoned`]; the
//! model always sees the corrected data ([`crate::study::Study`]).

use crate::error::{Error, Result};

/// Where a trial's point came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TrialSource {
    /// The initial design.
    Init,
    /// The acquisition optimum.
    Bo,
    /// Given by the caller (a result told for a point nobody asked for), or any other label a
    /// front end records (`"prior"`, ...).
    Other(String),
}

impl TrialSource {
    /// `"init"`, `"bo"` or the label, as written in the journal.
    pub fn name(&self) -> &str {
        match self {
            TrialSource::Init => "init",
            TrialSource::Bo => "bo",
            TrialSource::Other(s) => s,
        }
    }

    /// The source named `name` (the inverse of [`TrialSource::name`]).
    pub fn from_name(name: &str) -> TrialSource {
        match name {
            "init" => TrialSource::Init,
            "bo" => TrialSource::Bo,
            other => TrialSource::Other(other.to_string()),
        }
    }
}

/// The state of a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialState {
    /// Handed out, no result yet.
    Pending,
    /// Being measured: some runs recorded, the result not yet final.
    Running,
    /// Finished with a value.
    Ok,
    /// Finished without a value (the evaluation failed).
    Failed,
    /// Given up before a result: never to be measured; leaves the model untouched.
    Abandoned,
    /// Its result was withdrawn; it no longer counts for the model.
    Retracted,
}

impl TrialState {
    /// `"pending"`, `"running"`, `"ok"`, `"failed"`, `"abandoned"` or `"retracted"`.
    pub fn name(self) -> &'static str {
        match self {
            TrialState::Pending => "pending",
            TrialState::Running => "running",
            TrialState::Ok => "ok",
            TrialState::Failed => "failed",
            TrialState::Abandoned => "abandoned",
            TrialState::Retracted => "retracted",
        }
    }

    /// True for a trial that still waits for its result.
    pub fn is_open(self) -> bool {
        matches!(self, TrialState::Pending | TrialState::Running)
    }

    /// True for a finished trial whose result counts (ok or failed).
    pub fn is_finished(self) -> bool {
        matches!(self, TrialState::Ok | TrialState::Failed)
    }
}

/// The result of a trial, or of one run of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The measured value (user units, finite), or `None` for a failure.
    pub value: Option<f64>,
    /// Why it failed (or any note on it).
    pub reason: Option<String>,
    /// How many of the trial's runs fell, `(k, m)`: `k` falls in `m >= 1` runs (`None`: not
    /// reported). Independent of `value`: a run that fell may still have a measured value.
    pub falls: Option<(u32, u32)>,
}

impl Outcome {
    /// A measured value; a non-finite one is a failure that says so.
    pub fn value(y: f64) -> Outcome {
        if y.is_finite() {
            Outcome {
                value: Some(y),
                reason: None,
                falls: None,
            }
        } else {
            Outcome::failed(Some(format!("non-finite value {y}")))
        }
    }

    /// A failure, with its reason.
    pub fn failed(reason: Option<String>) -> Outcome {
        Outcome {
            value: None,
            reason,
            falls: None,
        }
    }

    /// The same outcome with `k` falls in `m` runs; an error unless `m >= 1` and `k <= m`.
    pub fn with_falls(mut self, k: u32, m: u32) -> Result<Outcome> {
        if m == 0 || k > m {
            return Err(Error::invalid(
                "falls",
                format!("need k falls of m >= 1 runs with 0 <= k <= m, got {k}/{m}"),
            ));
        }
        self.falls = Some((k, m));
        Ok(self)
    }
}

/// One trial of the ledger.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// Its id: unique in the run, increasing in the order trials were created.
    pub id: u64,
    /// The point, user units (length d).
    pub x: Vec<f64>,
    /// Where the point came from.
    pub source: TrialSource,
    /// Its state.
    pub state: TrialState,
    /// Its result once finished (the amended one after an amendment).
    pub outcome: Option<Outcome>,
    /// The runs recorded so far while [`TrialState::Running`], in order.
    pub runs: Vec<Outcome>,
}

/// All trials of a run, by id.
#[derive(Debug, Clone, Default)]
pub struct Ledger {
    trials: Vec<Trial>,
    next_id: u64,
}

impl Ledger {
    /// An empty ledger.
    pub fn new() -> Ledger {
        Ledger::default()
    }

    /// The id the next new trial gets.
    pub fn next_id(&self) -> u64 {
        self.next_id
    }

    /// Add a pending trial; `id` = `None` takes the next id. An id already in use is an error.
    pub fn add(&mut self, id: Option<u64>, x: Vec<f64>, source: TrialSource) -> Result<u64> {
        let id = id.unwrap_or(self.next_id);
        if self.index(id).is_some() {
            return Err(Error::invalid("id", format!("trial {id} exists already")));
        }
        let pos = self.trials.partition_point(|t| t.id < id);
        self.trials.insert(
            pos,
            Trial {
                id,
                x,
                source,
                state: TrialState::Pending,
                outcome: None,
                runs: Vec::new(),
            },
        );
        self.next_id = self.next_id.max(id + 1);
        Ok(id)
    }

    /// Forget the trials added after the ledger held `len` trials and its next id was
    /// `next_id` (an undone `ask`: those trials were appended last, with new ids).
    pub(crate) fn truncate(&mut self, len: usize, next_id: u64) {
        self.trials.truncate(len);
        self.next_id = next_id;
    }

    fn index(&self, id: u64) -> Option<usize> {
        self.trials.binary_search_by_key(&id, |t| t.id).ok()
    }

    /// The trial `id`.
    pub fn get(&self, id: u64) -> Result<&Trial> {
        self.index(id)
            .map(|i| &self.trials[i])
            .ok_or_else(|| Error::invalid("id", format!("no trial with id {id}")))
    }

    pub(crate) fn get_mut(&mut self, id: u64) -> Result<&mut Trial> {
        match self.index(id) {
            Some(i) => Ok(&mut self.trials[i]),
            None => Err(Error::invalid("id", format!("no trial with id {id}"))),
        }
    }

    /// Every trial, in id order.
    pub fn trials(&self) -> &[Trial] {
        &self.trials
    }

    /// The open (pending or running) trials whose point equals `x` exactly.
    pub fn open_with_x(&self, x: &[f64]) -> Vec<u64> {
        self.trials
            .iter()
            .filter(|t| t.state.is_open() && t.x == x)
            .map(|t| t.id)
            .collect()
    }
}
