//! DIRECT against independent oracles: the evaluation counts published by Jones, Perttunen &
//! Stuckman (1993, Table 3) for DIRECT and by Gablonsky & Kelley (2001) for DIRECT-L, the
//! counts of `scipy.optimize.direct` (scipy 1.17.1, measured with the same objective), and the
//! known minima of the benchmark functions.

use bo_core::Error;
use bo_core::direct::{
    DirectOptions, DirectResult, DirectTermination, SelectionRule, minimize, minimize_batch,
};
use bo_problems::testfns::{self, TestFunction};

const SIX: [&str; 6] = [
    "branin",
    "goldstein_price",
    "six_hump_camel",
    "shekel5",
    "hartmann3",
    "hartmann6",
];

fn run(tf: &TestFunction, opts: &DirectOptions) -> DirectResult {
    minimize(|x| Ok(tf.eval(x)), &tf.bounds, opts).unwrap()
}

fn with_f_min(tf: &TestFunction, locally_biased: bool, rule: SelectionRule) -> DirectOptions {
    DirectOptions {
        locally_biased,
        rule,
        f_min: Some(tf.f_opt),
        f_min_rtol: 1e-4,
        ..Default::default()
    }
}

fn rel_err(tf: &TestFunction, f: f64) -> f64 {
    (f - tf.f_opt) / tf.f_opt.abs().max(f64::MIN_POSITIVE)
}

/// Jones et al. (1993), Table 3: evaluations of DIRECT to reach a relative error of 1e-4;
/// Gablonsky & Kelley (2001): the same for DIRECT-L.
#[test]
fn convex_hull_rule_reproduces_published_counts() {
    let published = [
        ("shekel5", 155, 147),
        ("shekel7", 145, 141),
        ("shekel10", 145, 139),
        ("hartmann3", 199, 111),
        ("hartmann6", 571, 295),
        ("goldstein_price", 191, 115),
        ("branin", 195, 159),
        ("six_hump_camel", 285, 191),
    ];
    for (name, direct, direct_l) in published {
        let tf = testfns::by_name(name).unwrap();
        for (lb, want) in [(false, direct), (true, direct_l)] {
            let r = run(&tf, &with_f_min(&tf, lb, SelectionRule::ConvexHull));
            assert_eq!(
                r.termination,
                DirectTermination::FMinReached,
                "{name} lb={lb}"
            );
            assert_eq!(r.nfev, want, "{name} locally_biased={lb}");
        }
    }
}

/// `scipy.optimize.direct(f, bounds, locally_biased=lb, f_min=f_opt)` with scipy 1.17.1:
/// `(nfev, nit)` for locally_biased = True and False.
#[test]
fn scipy_rule_reproduces_scipy_counts() {
    let scipy = [
        ("branin", (175, 16), (255, 15)),
        ("goldstein_price", (117, 14), (209, 14)),
        ("six_hump_camel", (211, 20), (321, 13)),
        ("shekel5", (231, 15), (1089, 15)),
        ("hartmann3", (139, 14), (355, 14)),
        ("hartmann6", (299, 21), (1485, 21)),
    ];
    for (name, biased, original) in scipy {
        let tf = testfns::by_name(name).unwrap();
        for (lb, (nfev, nit)) in [(true, biased), (false, original)] {
            let r = run(&tf, &with_f_min(&tf, lb, SelectionRule::Scipy));
            assert_eq!(r.termination, DirectTermination::FMinReached);
            assert_eq!(r.nfev, nfev, "{name} locally_biased={lb}");
            assert_eq!(r.nit, nit, "{name} locally_biased={lb}");
        }
    }
}

#[test]
fn reaches_known_minimum_with_f_min() {
    for name in SIX {
        let tf = testfns::by_name(name).unwrap();
        for lb in [false, true] {
            for rule in [SelectionRule::Scipy, SelectionRule::ConvexHull] {
                let r = run(&tf, &with_f_min(&tf, lb, rule));
                assert!(r.termination.is_success());
                let e = rel_err(&tf, r.f);
                assert!((0.0..=1e-4).contains(&e), "{name} lb={lb} {rule:?}: {e}");
                assert!((tf.eval(&r.x) - r.f).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn reaches_known_minimum_on_plain_budget() {
    for name in SIX {
        let tf = testfns::by_name(name).unwrap();
        for lb in [false, true] {
            for rule in [SelectionRule::Scipy, SelectionRule::ConvexHull] {
                let opts = DirectOptions {
                    locally_biased: lb,
                    rule,
                    ..Default::default()
                };
                let r = run(&tf, &opts);
                let e = rel_err(&tf, r.f);
                assert!(
                    (0.0..=1e-4).contains(&e),
                    "{name} lb={lb} {rule:?}: rel err {e} after {} evals ({:?})",
                    r.nfev,
                    r.termination
                );
            }
        }
    }
}

#[test]
fn batch_and_scalar_objectives_agree_bit_for_bit() {
    for name in ["hartmann6", "six_hump_camel", "rastrigin"] {
        let tf = testfns::by_name(name).unwrap();
        for lb in [false, true] {
            let opts = DirectOptions {
                locally_biased: lb,
                max_evals: Some(1500),
                keep_best: 5,
                ..Default::default()
            };
            let a = run(&tf, &opts);
            let d = tf.dim;
            let mut calls = 0;
            let b = minimize_batch(
                |xs, out| {
                    calls += 1;
                    assert_eq!(xs.len(), out.len() * d);
                    for (x, o) in xs.chunks_exact(d).zip(out.iter_mut()) {
                        *o = tf.eval(x);
                    }
                    Ok(())
                },
                &tf.bounds,
                &opts,
            )
            .unwrap();
            assert_eq!(a, b);
            // One call for the center, then one per iteration.
            assert_eq!(calls, b.nit + 1);
        }
    }
}

#[test]
fn callback_error_stops_at_once() {
    let tf = testfns::hartmann3();
    let mut calls = 0;
    let r = minimize(
        |x| {
            calls += 1;
            if calls == 37 {
                Err(Error::Aborted("stop".into()))
            } else {
                Ok(tf.eval(x))
            }
        },
        &tf.bounds,
        &DirectOptions::default(),
    );
    assert_eq!(r.unwrap_err(), Error::Aborted("stop".into()));
    assert_eq!(calls, 37);
}

#[test]
fn bad_input_names_the_argument() {
    let f = |x: &[f64]| Ok(x[0]);
    let name = |r: bo_core::Result<DirectResult>| match r.unwrap_err() {
        Error::InvalidArgument { name, message } => {
            assert!(!message.is_empty());
            name
        }
        e => panic!("unexpected {e:?}"),
    };
    let ok = DirectOptions::default();
    assert_eq!(name(minimize(f, &[], &ok)), "bounds");
    assert_eq!(name(minimize(f, &[(1.0, 1.0)], &ok)), "bounds");
    assert_eq!(name(minimize(f, &[(2.0, 1.0)], &ok)), "bounds");
    assert_eq!(name(minimize(f, &[(f64::NAN, 1.0)], &ok)), "bounds");
    assert_eq!(name(minimize(f, &[(0.0, f64::INFINITY)], &ok)), "bounds");
    assert_eq!(name(minimize(f, &[(-f64::MAX, f64::MAX)], &ok)), "bounds");
    let b = [(0.0, 1.0)];
    let bad = |o: DirectOptions| name(minimize(f, &b, &o));
    assert_eq!(
        bad(DirectOptions {
            max_evals: Some(0),
            ..Default::default()
        }),
        "max_evals"
    );
    assert_eq!(
        bad(DirectOptions {
            max_iter: 0,
            ..Default::default()
        }),
        "max_iter"
    );
    for eps in [-1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(
            bad(DirectOptions {
                eps,
                ..Default::default()
            }),
            "eps"
        );
    }
    assert_eq!(
        bad(DirectOptions {
            f_min: Some(f64::NAN),
            ..Default::default()
        }),
        "f_min"
    );
    assert_eq!(
        bad(DirectOptions {
            f_min_rtol: 2.0,
            ..Default::default()
        }),
        "f_min_rtol"
    );
    assert_eq!(
        bad(DirectOptions {
            vol_tol: -1.0,
            ..Default::default()
        }),
        "vol_tol"
    );
    assert_eq!(
        bad(DirectOptions {
            len_tol: f64::NAN,
            ..Default::default()
        }),
        "len_tol"
    );
}

#[test]
fn non_finite_values_are_never_preferred() {
    // NaN on the left half, +inf in a band: the minimum at (0.7, 0.3) must still be found.
    let f = |x: &[f64]| {
        Ok(if x[0] < 0.5 {
            f64::NAN
        } else if x[1] > 0.8 {
            f64::INFINITY
        } else {
            (x[0] - 0.7).powi(2) + (x[1] - 0.3).powi(2)
        })
    };
    let opts = DirectOptions {
        keep_best: 50,
        ..Default::default()
    };
    let r = minimize(f, &[(0.0, 1.0); 2], &opts).unwrap();
    assert!(r.f < 1e-6, "{}", r.f);
    assert!(r.f.is_finite());
    assert!(r.best.iter().all(|(x, v)| v.is_finite() && x[0] >= 0.5));
    // Nothing finite at all is an error, not a result.
    let e = minimize(|_| Ok(f64::NAN), &[(0.0, 1.0)], &DirectOptions::default()).unwrap_err();
    assert!(matches!(e, Error::NonFinite { .. }), "{e:?}");
}

#[test]
fn results_stay_in_the_box_and_best_points_are_sorted_and_distinct() {
    let mut rng = bo_core::rng::Rng::new(7);
    for _ in 0..20 {
        let d = 1 + rng.below(5);
        let bounds: Vec<(f64, f64)> = (0..d)
            .map(|_| {
                let lo = rng.uniform_in(-100.0, 100.0);
                (lo, lo + rng.uniform_in(1e-3, 50.0))
            })
            .collect();
        // Minimum outside the box, in a corner: DIRECT must approach the corner from inside.
        let target: Vec<f64> = bounds.iter().map(|b| b.1 + 1.0).collect();
        let mut seen_outside = false;
        let opts = DirectOptions {
            max_evals: Some(600),
            keep_best: 10,
            locally_biased: rng.below(2) == 0,
            len_tol: 0.0,
            vol_tol: 0.0,
            ..Default::default()
        };
        let r = minimize(
            |x| {
                seen_outside |= x.iter().zip(&bounds).any(|(v, b)| *v < b.0 || *v > b.1);
                Ok(x.iter().zip(&target).map(|(a, t)| (a - t).powi(2)).sum())
            },
            &bounds,
            &opts,
        )
        .unwrap();
        assert!(!seen_outside);
        for (v, b) in r.x.iter().zip(&bounds) {
            assert!(b.0 <= *v && *v <= b.1);
        }
        assert_eq!(r.best.len(), 10);
        assert_eq!(r.best[0].1, r.f);
        assert!(r.best.windows(2).all(|w| w[0].1 <= w[1].1));
        for i in 0..r.best.len() {
            for j in 0..i {
                assert_ne!(r.best[i].0, r.best[j].0);
            }
        }
    }
}

#[test]
fn budgets_follow_scipy_conventions() {
    let tf = testfns::hartmann6();
    // max_iter = 1: only the center and its 2d neighbours.
    let r = run(
        &tf,
        &DirectOptions {
            max_iter: 1,
            ..Default::default()
        },
    );
    assert_eq!(
        (r.nfev, r.nit, r.termination),
        (13, 1, DirectTermination::MaxIter)
    );
    // scipy stops before iteration `maxiter` starts.
    let r = run(
        &tf,
        &DirectOptions {
            max_iter: 5,
            ..Default::default()
        },
    );
    assert_eq!((r.nit, r.termination), (4, DirectTermination::MaxIter));
    // The budget is checked after each iteration: exceeded, but by less than one iteration.
    let r = run(
        &tf,
        &DirectOptions {
            max_evals: Some(500),
            len_tol: 0.0,
            vol_tol: 0.0,
            ..Default::default()
        },
    );
    assert_eq!(r.termination, DirectTermination::MaxEvals);
    assert!(r.nfev > 500);
    let fewer = run(
        &tf,
        &DirectOptions {
            max_iter: r.nit,
            ..Default::default()
        },
    );
    assert!(fewer.nfev <= 500, "{}", fewer.nfev);
}

#[test]
fn f_min_zero_uses_an_absolute_tolerance() {
    // Sphere shifted off the grid of centers so that DIRECT cannot hit it exactly.
    let f = |x: &[f64]| Ok(x.iter().map(|v| (v - 0.1234).powi(2)).sum::<f64>());
    let opts = DirectOptions {
        f_min: Some(0.0),
        f_min_rtol: 1e-3,
        ..Default::default()
    };
    let r = minimize(f, &[(-1.0, 1.0); 3], &opts).unwrap();
    assert_eq!(r.termination, DirectTermination::FMinReached);
    assert!(r.f <= 1e-3 && r.f > 0.0);
}

#[test]
fn runs_are_deterministic() {
    let tf = testfns::shekel5();
    let opts = DirectOptions {
        max_evals: Some(3000),
        keep_best: 3,
        ..Default::default()
    };
    assert_eq!(run(&tf, &opts), run(&tf, &opts));
}
