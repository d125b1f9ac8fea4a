//! The trial ledger of `bo_core::study`: ids, the failure policy, corrections and resume.

use bo_core::ledger::{Outcome, TrialState};
use bo_core::settings::Settings;
use bo_core::study::Study;
use serde_json::json;

fn settings(pairs: &[(&str, serde_json::Value)]) -> Settings {
    let mut s = Settings::default();
    s.set("seed", &json!(7)).unwrap();
    s.set("direct_evals_per_dim", &json!(40)).unwrap();
    for (k, v) in pairs {
        s.set(k, v).unwrap();
    }
    s.validate().unwrap();
    s
}

fn f(x: &[f64]) -> f64 {
    (x[0] - 0.3).powi(2) + (x[1] - 0.6).powi(2)
}

fn run(study: &mut Study, n: usize, fail_every: usize) {
    for k in 0..n {
        let a = study.ask(1).unwrap().remove(0);
        let out = if fail_every > 0 && k % fail_every == fail_every - 1 {
            Outcome::failed(Some("fell".into()))
        } else {
            Outcome::value(f(&a.x))
        };
        study.tell(a.id, out, false).unwrap();
    }
}

#[test]
fn failures_follow_the_policy() {
    let b = vec![(0.0, 1.0); 2];
    let mut pen = Study::new(b.clone(), settings(&[("n_init", json!(3))])).unwrap();
    run(&mut pen, 6, 3);
    let told: Vec<f64> = pen.model_values().iter().map(|v| v.1).collect();
    // Trial 2 failed after two successes: worst + 0.1 * (worst - best) of those two.
    let (y0, y1) = (told[0], told[1]);
    let expect = y0.max(y1) + 0.1 * (y0.max(y1) - y0.min(y1));
    assert_eq!(told[2], expect);
    let mut skip = Study::new(b.clone(), settings(&[("on_error", json!("skip"))])).unwrap();
    run(&mut skip, 6, 3);
    assert_eq!(skip.model_values().len(), 4);
    let mut raise = Study::new(b, settings(&[("on_error", json!("raise"))])).unwrap();
    let a = raise.ask(1).unwrap().remove(0);
    let e = raise.tell(a.id, Outcome::failed(Some("fell".into())), false);
    assert!(e.unwrap_err().to_string().contains("fell"));
    assert_eq!(raise.trial(a.id).unwrap().state, TrialState::Failed); // recorded anyway
}

#[test]
fn a_correction_gives_the_model_of_a_run_told_the_corrected_data() {
    let b = vec![(0.0, 1.0); 2];
    let s = settings(&[("n_init", json!(3))]);
    let mut study = Study::new(b.clone(), s.clone()).unwrap();
    run(&mut study, 8, 4);
    study.amend(5, Outcome::value(0.25)).unwrap();
    study.retract(2).unwrap();
    // The same data told directly, in the same order, without the retracted trial.
    let mut fresh = Study::new(b, s).unwrap();
    for t in study.ledger().trials() {
        fresh.restore_trial(t.id, &t.x, t.source.name()).unwrap();
    }
    fresh.restored_design();
    for t in study.ledger().trials() {
        if t.state != TrialState::Retracted {
            fresh.tell(t.id, t.outcome.clone().unwrap(), true).unwrap();
        }
    }
    assert_eq!(study.model_values(), fresh.model_values());
    assert!(study.model_values().iter().all(|&(id, _)| id != 2));
    let (xa, xb) = (study.ask(1).unwrap(), fresh.ask(1).unwrap());
    assert_eq!(xa[0].x.len(), 2);
    assert!(study.tell(2, Outcome::value(1.0), false).is_err()); // retracted: amend it instead
    assert!(xb[0].x.iter().all(|v| v.is_finite()));
}

#[test]
fn a_resumed_study_asks_what_the_uninterrupted_one_asks() {
    let b = vec![(0.0, 1.0); 2];
    let s = settings(&[("n_init", json!(3))]);
    let mut live = Study::new(b.clone(), s.clone()).unwrap();
    run(&mut live, 6, 4);
    let pending = live.ask(1).unwrap().remove(0);
    let state = live.state();
    let mut again = Study::new(b, s).unwrap();
    for t in live.ledger().trials() {
        again.restore_trial(t.id, &t.x, t.source.name()).unwrap();
    }
    again.restored_design();
    for t in live.ledger().trials() {
        if let Some(o) = &t.outcome {
            again.tell(t.id, o.clone(), true).unwrap();
        }
    }
    again.finish_restore(state.as_ref(), false).unwrap();
    let offered = again.ask(2).unwrap();
    assert_eq!(offered[0].id, pending.id); // the pending trial comes back first
    assert!(offered[0].suggestion.is_none());
    let next_live = live.ask(1).unwrap().remove(0);
    assert_eq!(offered[1].x, next_live.x);
}

#[test]
fn prior_data_replace_design_points_and_ambiguous_points_need_an_id() {
    let b = vec![(0.0, 1.0); 2];
    let mut study = Study::new(b, settings(&[("n_init", json!(2))])).unwrap();
    study.add_prior(&[0.2, 0.2], 1.0).unwrap();
    let first = study.ask(2).unwrap();
    assert_eq!(first[0].source.name(), "init");
    assert_eq!(first[1].source.name(), "bo");
    assert!(study.add_prior(&[0.5, 0.5], 1.0).is_err()); // only before the first trial
    let id = study.add_trial(&first[0].x, "user").unwrap();
    let e = study.open_trial_at(&first[0].x).unwrap_err().to_string();
    assert!(e.contains("tell by id"), "{e}");
    study.abandon(id).unwrap();
    assert_eq!(study.open_trial_at(&first[0].x).unwrap(), Some(first[0].id));
}

#[test]
fn a_resume_after_a_retraction_starts_from_the_kept_hyperparameters() {
    let b = vec![(0.0, 1.0); 2];
    let s = settings(&[("n_init", json!(2))]);
    let mut live = Study::new(b.clone(), s.clone()).unwrap();
    run(&mut live, 3, 0);
    let _pending = live.ask(1).unwrap(); // its state counts 3 observations
    let state = live.state();
    live.retract(1).unwrap();
    let mut again = Study::new(b, s).unwrap();
    for t in live.ledger().trials() {
        again.restore_trial(t.id, &t.x, t.source.name()).unwrap();
    }
    again.restored_design();
    for t in live.ledger().trials() {
        if let Some(o) = &t.outcome {
            again.tell(t.id, o.clone(), true).unwrap();
        }
    }
    again.retract(1).unwrap();
    again.finish_restore(state.as_ref(), true).unwrap();
    assert_eq!(again.model_values(), live.model_values());
    let (a, b) = (live.ask(2).unwrap(), again.ask(2).unwrap());
    assert_eq!(a[0].x, b[1].x); // the same next point once the pending one is offered again
}
