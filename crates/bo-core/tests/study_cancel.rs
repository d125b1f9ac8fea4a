//! Cancellation of the study's long calls ([`Study::ask_with_interrupt`] and the others): an
//! interrupt that fires after N polls stops the call with `Error::Interrupted`, the study is
//! left as it was (ledger, design, trials to offer again), and the next uninterrupted call
//! returns exactly what it would have returned without the interruption.

use bo_core::Error;
use bo_core::cancel::Interrupt;
use bo_core::ledger::Outcome;
use bo_core::settings::Settings;
use bo_core::study::{Asked, Study};
use serde_json::json;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Fires from poll `n + 1` on and counts every poll.
struct AfterChecks {
    n: usize,
    checks: AtomicUsize,
}

impl AfterChecks {
    fn new(n: usize) -> Self {
        AfterChecks {
            n,
            checks: AtomicUsize::new(0),
        }
    }

    fn checks(&self) -> usize {
        self.checks.load(Ordering::SeqCst)
    }
}

impl Interrupt for AfterChecks {
    fn should_stop(&self) -> bool {
        self.checks.fetch_add(1, Ordering::SeqCst) >= self.n
    }
}

const D: usize = 3;

fn f(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| (v - 0.2 * i as f64).powi(2))
        .sum::<f64>()
        + 0.3 * x[0].sin()
}

/// A study with `told` results (falls reported for each, so the fall model is fitted too)
/// whose next model use is a MAP refit.
fn study(told: usize) -> Study {
    let mut s = Settings::default();
    s.set("seed", &json!(11)).unwrap();
    s.set("n_init", &json!(4)).unwrap();
    s.set("direct_evals_per_dim", &json!(60)).unwrap();
    let mut st = Study::new(vec![(-1.0, 1.0); D], s).unwrap();
    for _ in 0..told {
        let a = st.ask(1).unwrap().remove(0);
        let falls = u32::from(a.x[0] > 0.5);
        let out = Outcome::value(f(&a.x)).with_falls(falls, 2).unwrap();
        st.tell(a.id, out, false).unwrap();
    }
    st
}

/// Every trial (id, point, state), the next id, the open ids.
type LedgerView = (Vec<(u64, Vec<f64>, String)>, u64, Vec<u64>);

/// Everything of the ledger a caller can observe.
fn ledger_view(s: &Study) -> LedgerView {
    let trials = s
        .ledger()
        .trials()
        .iter()
        .map(|t| (t.id, t.x.clone(), t.state.name().to_string()))
        .collect();
    (trials, s.ledger().next_id(), s.open_ids())
}

/// The asked trials, every number to the bit (the suggestions hold NaNs, which `==` does
/// not equate).
fn bits(asked: &[Asked]) -> String {
    format!("{asked:?}")
}

/// How many polls an uninterrupted `call` makes on a fresh `study(told)`.
fn polls<T>(told: usize, call: impl Fn(&mut Study, &AfterChecks) -> bo_core::Result<T>) -> usize {
    let mut s = study(told);
    let count = AfterChecks::new(usize::MAX);
    call(&mut s, &count).unwrap();
    count.checks()
}

/// Poll counts to interrupt at: the first poll, a few inside, the last.
fn stops(total: usize) -> Vec<usize> {
    let mut v = vec![0, 1, total / 4, total / 2, 3 * total / 4, total - 1];
    v.sort_unstable();
    v.dedup();
    v
}

fn check_asks(told: usize, n: usize) {
    let mut reference = study(told);
    let expected = reference.ask(n).unwrap();
    let total = polls(told, |s, i| s.ask_with_interrupt(n, i));
    assert!(total > 10, "too few polls to test: {total}");
    for stop in stops(total) {
        let mut s = study(told);
        let before = ledger_view(&s);
        let interrupt = AfterChecks::new(stop);
        let r = s.ask_with_interrupt(n, &interrupt);
        assert_eq!(
            r.unwrap_err(),
            Error::Interrupted,
            "stop after {stop} of {total}"
        );
        // Parallel local searches may each poll once more before they see it.
        assert!(interrupt.checks() > stop, "{} polls", interrupt.checks());
        assert_eq!(ledger_view(&s), before, "interrupted after {stop} polls");
        assert_eq!(
            bits(&s.ask(n).unwrap()),
            bits(&expected),
            "after {stop} polls"
        );
        assert_eq!(ledger_view(&s), ledger_view(&reference));
    }
    // An interrupt that fires only after the last poll changes nothing.
    let mut s = study(told);
    let done = s.ask_with_interrupt(n, &AfterChecks::new(total)).unwrap();
    assert_eq!(bits(&done), bits(&expected));
}

#[test]
fn interrupted_ask_leaves_the_study_unchanged() {
    // In the initial design (a refit for the prediction), then in the BO phase.
    check_asks(2, 1);
    check_asks(7, 1);
}

#[test]
fn interrupted_batch_withdraws_the_trials_already_chosen() {
    // A batch of 3 in the BO phase: polls past the first trial's search stop the batch with
    // trials already chosen; none of them may stay in the ledger.
    let total_one = polls(7, |s, i| s.ask_with_interrupt(1, i));
    let total = polls(7, |s, i| s.ask_with_interrupt(3, i));
    assert!(total > total_one + 5, "{total} vs {total_one}");
    check_asks(7, 3);
    // Across the design's end: the design counter is restored too.
    check_asks(3, 3);
}

#[test]
fn interrupted_ask_keeps_the_trials_to_offer_again() {
    // A resumed study with one open trial: it comes first in the next batch.
    let mut live = study(6);
    let open = live.ask(1).unwrap().remove(0);
    let mut resumed = study(6);
    let state = live.state();
    let _ = resumed.ask(1).unwrap(); // the same trial, as a front end re-creates it
    resumed.finish_restore(state.as_ref(), false).unwrap();
    let mut reference = resumed.clone();
    let expected = reference.ask(2).unwrap();
    assert_eq!(
        (expected[0].id, expected[0].suggestion.is_none()),
        (open.id, true)
    );
    for stop in [0, 5, 40] {
        let mut s = resumed.clone();
        let r = s.ask_with_interrupt(2, &AfterChecks::new(stop));
        assert_eq!(r.unwrap_err(), Error::Interrupted);
        assert_eq!(
            bits(&s.ask(2).unwrap()),
            bits(&expected),
            "after {stop} polls"
        );
    }
}

#[test]
fn interrupted_model_calls_return_the_uninterrupted_answer_next() {
    let told = 9;
    let xs: Vec<f64> = (0..4 * D)
        .map(|i| ((i * 7) % 11) as f64 / 11.0 - 0.5)
        .collect();

    let rec = study(told).recommend().unwrap();
    let total = polls(told, |s, i| s.recommend_with_interrupt(i));
    for stop in stops(total) {
        let mut s = study(told);
        let r = s.recommend_with_interrupt(&AfterChecks::new(stop));
        assert_eq!(r.unwrap_err(), Error::Interrupted);
        assert_eq!(s.recommend().unwrap(), rec, "recommend after {stop} polls");
    }

    let pred = study(told).predict(&xs).unwrap();
    let total = polls(told, |s, i| s.predict_with_interrupt(&xs, i));
    for stop in stops(total) {
        let mut s = study(told);
        let r = s.predict_with_interrupt(&xs, &AfterChecks::new(stop));
        assert_eq!(r.unwrap_err(), Error::Interrupted);
        assert_eq!(s.predict(&xs).unwrap(), pred, "predict after {stop} polls");
    }

    let theta = |s: &mut Study| s.model().unwrap().unwrap().0.log_hyperparameters();
    let model = theta(&mut study(told));
    let total = polls(told, |s, i| s.model_with_interrupt(i).map(|_| ()));
    for stop in stops(total) {
        let mut s = study(told);
        let r = s.model_with_interrupt(&AfterChecks::new(stop)).map(|_| ());
        assert_eq!(r.unwrap_err(), Error::Interrupted);
        assert_eq!(theta(&mut s), model, "model after {stop} polls");
    }

    // The fall model is polled before and after its fit.
    let p = study(told).fall_probability(&xs).unwrap();
    assert!(p.iter().all(|v| v.is_finite()));
    let total = polls(told, |s, i| s.fall_probability_with_interrupt(&xs, i));
    assert_eq!(total, 2);
    for stop in [0, 1] {
        let mut s = study(told);
        let r = s.fall_probability_with_interrupt(&xs, &AfterChecks::new(stop));
        assert_eq!(r.unwrap_err(), Error::Interrupted);
        assert_eq!(s.fall_probability(&xs).unwrap(), p, "after {stop} polls");
        assert_eq!(s.recommend().unwrap(), rec);
    }
}
