//! Tests of `bo_problems::lqr` against independent oracles: the finite-horizon Riccati recursion,
//! brute-force covariance sums from explicit matrix powers, a naive (unscaled) reimplementation
//! of the rollout, and closed-form scalar cases.

use bo_core::Error;
use bo_core::rng::Rng;
use bo_problems::lqr::{LqrConfig, NormalStream, StochasticLqr, dare_residual, solve_dare};
use nalgebra::DMatrix;

fn random_matrix(rng: &mut Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| rng.normal())
}

/// A random system with n states and m controls (generic, hence controllable), random PD Q, R.
fn random_config(seed: u64, n: usize, m: usize) -> LqrConfig {
    let mut rng = Rng::new(seed);
    let a = random_matrix(&mut rng, n, n) * 0.7;
    let b = random_matrix(&mut rng, n, m);
    let gq = random_matrix(&mut rng, n, n);
    let gr = random_matrix(&mut rng, m, m);
    let q = &gq * gq.transpose() + DMatrix::identity(n, n) * 0.1;
    let r = &gr * gr.transpose() + DMatrix::identity(m, m) * 0.5;
    let gw = random_matrix(&mut rng, n, n) * 0.1;
    LqrConfig {
        a,
        b,
        q,
        r,
        w: &gw * gw.transpose(),
        horizon: 1000,
        bounds: None,
    }
}

fn row_major(l: &DMatrix<f64>) -> Vec<f64> {
    (0..l.nrows())
        .flat_map(|i| (0..l.ncols()).map(move |j| l[(i, j)]))
        .collect()
}

#[test]
fn dare_residual_is_at_rounding_level() {
    let mut configs = vec![LqrConfig::default()];
    for (seed, n, m) in [(1, 3, 2), (2, 5, 3), (3, 1, 1), (4, 4, 1)] {
        configs.push(random_config(seed, n, m));
    }
    for cfg in configs {
        let s = solve_dare(&cfg.a, &cfg.b, &cfg.q, &cfg.r).unwrap();
        let res = dare_residual(&cfg.a, &cfg.b, &cfg.q, &cfg.r, &s.p).unwrap();
        let rel = res.norm() / s.p.norm().max(1.0);
        println!(
            "n={} m={}: relative DARE residual {rel:.2e}, {} doublings, rho(A+BL*)={:.4}",
            cfg.a.nrows(),
            cfg.b.ncols(),
            s.iterations,
            s.closed_loop_spectral_radius
        );
        assert!(rel < 1e-12, "residual {rel:e}");
        assert!((s.residual - rel).abs() <= 1e-15 + 1e-6 * rel);
        assert!(s.closed_loop_spectral_radius < 1.0);
        // P is symmetric positive definite here (Q is PD).
        assert!((&s.p - s.p.transpose()).amax() == 0.0);
        assert!(s.p.clone().cholesky().is_some());
    }
}

/// Oracle: iterate the finite-horizon Riccati recursion P ← Q + AᵀPA − AᵀPB(R+BᵀPB)⁻¹BᵀPA
/// from P = Q until it stops changing; its gain is the stationary gain.
#[test]
fn dare_gain_is_the_limit_of_the_riccati_recursion() {
    for cfg in [LqrConfig::default(), random_config(11, 3, 2)] {
        let (a, b, q, r) = (&cfg.a, &cfg.b, &cfg.q, &cfg.r);
        let mut p = q.clone();
        for _ in 0..100_000 {
            let s = r + b.transpose() * &p * b;
            let k = s.cholesky().unwrap().solve(&(b.transpose() * &p * a));
            let next = q + a.transpose() * &p * a - a.transpose() * &p * b * k;
            let next = (&next + next.transpose()) * 0.5;
            let done = (&next - &p).norm() <= 1e-15 * next.norm();
            p = next;
            if done {
                break;
            }
        }
        let s = r + b.transpose() * &p * b;
        let l_ref = -s.cholesky().unwrap().solve(&(b.transpose() * &p * a));
        let lqr = StochasticLqr::new(cfg.clone()).unwrap();
        let l = lqr.optimal_gain().unwrap();
        let rel = (&l - &l_ref).norm() / l_ref.norm();
        assert!(rel < 1e-10, "gain differs from Riccati iteration: {rel:e}");
        assert_eq!(lqr.optimal_theta().unwrap(), row_major(&l));
    }
}

/// Oracle: E[x_t x_tᵀ] = M^t (M^t)ᵀ + Σ_{k<t} M^k W (M^k)ᵀ from explicit matrix powers.
fn brute_force_expected_cost(cfg: &LqrConfig, theta: &[f64]) -> f64 {
    let (n, m) = (cfg.a.nrows(), cfg.b.ncols());
    let l = DMatrix::from_row_slice(m, n, theta);
    let mm = &cfg.a + &cfg.b * &l;
    let power = |k: usize| {
        let mut p = DMatrix::<f64>::identity(n, n);
        for _ in 0..k {
            p = &mm * p;
        }
        p
    };
    let cov = |t: usize| {
        let mut s = power(t) * power(t).transpose();
        for k in 0..t {
            s += power(k) * &cfg.w * power(k).transpose();
        }
        s
    };
    let mut total = 0.0;
    for t in 0..cfg.horizon {
        let s = cov(t);
        total += (&cfg.q * &s).trace() + (l.transpose() * &cfg.r * &l * &s).trace();
    }
    total + (&cfg.q * cov(cfg.horizon)).trace()
}

#[test]
fn expected_cost_equals_brute_force_covariance_sums() {
    let mut rng = Rng::new(5);
    for horizon in 1..=5 {
        for base in [LqrConfig::default(), random_config(21, 3, 2)] {
            let cfg = LqrConfig { horizon, ..base };
            let lqr = StochasticLqr::new(cfg.clone()).unwrap();
            for _ in 0..5 {
                let theta: Vec<f64> = (0..lqr.dim()).map(|_| rng.uniform_in(-2.0, 2.0)).collect();
                let exact = brute_force_expected_cost(&cfg, &theta);
                let ours = lqr.expected_cost(&theta).unwrap();
                assert!(
                    (ours - exact).abs() <= 1e-12 * exact,
                    "N={horizon}: {ours} vs {exact}"
                );
                let log_ours = lqr.expected_log_cost(&theta).unwrap();
                assert!((log_ours - (exact / horizon as f64).ln()).abs() < 1e-12);
            }
        }
    }
}

/// Oracle for the rescaled arithmetic: the plain recursions, where they do not overflow.
#[test]
fn scaled_arithmetic_matches_plain_arithmetic_for_unstable_gains() {
    let lqr = StochasticLqr::with_defaults();
    let cfg = LqrConfig::default();
    let n = 2;
    // Unstable gains whose J stays below f64::MAX over N = 1000 (log J up to ~600).
    let mut rng = Rng::new(9);
    let mut checked = 0;
    while checked < 20 {
        let theta: Vec<f64> = (0..8).map(|_| rng.uniform_in(-2.0, 2.0)).collect();
        let rho = lqr.spectral_radius(&theta).unwrap();
        if !(1.01..1.3).contains(&rho) {
            continue;
        }
        checked += 1;
        let l = DMatrix::from_row_slice(4, 2, &theta);
        let mm = &cfg.a + &cfg.b * &l;
        let cc = &cfg.q + l.transpose() * &cfg.r * &l;
        // Plain covariance recursion.
        let mut s = DMatrix::<f64>::identity(n, n);
        let mut ej = 0.0;
        for _ in 0..cfg.horizon {
            ej += (&cc * &s).trace();
            s = &mm * &s * mm.transpose() + &cfg.w;
        }
        ej += (&cfg.q * &s).trace();
        assert!(ej.is_finite() && ej > 1e10);
        let ours = lqr.log_expected_cost(&theta).unwrap();
        assert!(
            (ours - ej.ln()).abs() < 1e-10 * ej.ln(),
            "{ours} vs {}",
            ej.ln()
        );
        // Plain rollout with the documented draw order and W = 0.01 I (F = 0.1 I).
        let seed = 1000 + checked as u64;
        let mut r = NormalStream::new(seed);
        let mut x = nalgebra::DVector::from_fn(n, |_, _| r.next());
        let mut j = 0.0;
        for _ in 0..cfg.horizon {
            j += (x.transpose() * &cc * &x)[(0, 0)];
            let w = nalgebra::DVector::from_fn(n, |_, _| 0.1 * r.next());
            x = &mm * &x + w;
        }
        j += (x.transpose() * &cfg.q * &x)[(0, 0)];
        let f_plain = (j / cfg.horizon as f64).ln();
        let f = lqr.evaluate(&theta, seed).unwrap();
        assert!(
            (f - f_plain).abs() < 1e-9 * f_plain.abs().max(1.0),
            "{f} vs {f_plain}"
        );
    }
}

#[test]
fn rollout_matches_plain_arithmetic_for_stable_gains() {
    let lqr = StochasticLqr::with_defaults();
    let cfg = LqrConfig::default();
    let theta = lqr.optimal_theta().unwrap();
    let l = lqr.optimal_gain().unwrap();
    let mm = &cfg.a + &cfg.b * &l;
    let cc = &cfg.q + l.transpose() * &cfg.r * &l;
    for seed in [0_u64, 1, 123_456_789] {
        let mut r = NormalStream::new(seed);
        let mut x = nalgebra::DVector::from_fn(2, |_, _| r.next());
        let mut j = 0.0;
        for _ in 0..cfg.horizon {
            j += (x.transpose() * &cc * &x)[(0, 0)];
            let w = nalgebra::DVector::from_fn(2, |_, _| 0.1 * r.next());
            x = &mm * &x + w;
        }
        j += (x.transpose() * &cfg.q * &x)[(0, 0)];
        let f = lqr.evaluate(&theta, seed).unwrap();
        assert!((f - (j / 1000.0).ln()).abs() < 1e-12);
    }
}

#[test]
fn unstable_gains_are_finite_large_and_never_nan() {
    let lqr = StochasticLqr::with_defaults();
    let mut rng = Rng::new(2014);
    let k = 10_000;
    let thetas = DMatrix::from_fn(k, 8, |_, _| rng.uniform_in(-2.0, 2.0));
    let seeds: Vec<u64> = (0..k as u64).collect();
    let fs = lqr.evaluate_many(&thetas, &seeds).unwrap();
    let (mut lo, mut hi, mut unstable) = (f64::INFINITY, f64::NEG_INFINITY, 0);
    let (mut elo, mut ehi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (i, &f) in fs.iter().enumerate() {
        let theta: Vec<f64> = thetas.row(i).iter().copied().collect();
        let fe = lqr.expected_log_cost(&theta).unwrap();
        let ec = lqr.expected_cost(&theta).unwrap();
        assert!(
            f.is_finite() && fe.is_finite() && ec.is_finite(),
            "theta {theta:?}"
        );
        let rho = lqr.spectral_radius(&theta).unwrap();
        if rho > 1.0 {
            unstable += 1;
        }
        if rho > 1.05 {
            // J grows like rho^(2N): log J/N >= 2000 log(1.05) - O(log of the transient).
            assert!(f > 50.0 && fe > 50.0, "rho {rho}: f {f}, E-log {fe}");
        }
        // One rollout and the exact expectation agree up to the randomness of x_0 and w.
        assert!((f - fe).abs() < 25.0, "rho {rho}: f {f} vs {fe}");
        lo = lo.min(f);
        hi = hi.max(f);
        elo = elo.min(fe);
        ehi = ehi.max(fe);
    }
    println!(
        "10,000 uniform thetas: f in [{lo:.3}, {hi:.1}], expected_log_cost in [{elo:.3}, {ehi:.1}], \
         unstable fraction {:.4}",
        unstable as f64 / k as f64
    );
    let frac = unstable as f64 / k as f64;
    assert!((0.70..0.80).contains(&frac), "unstable fraction {frac}");
    assert!(lo > -4.0 && hi < 5000.0);
}

#[test]
fn extreme_gains_stay_finite() {
    let lqr = StochasticLqr::with_defaults();
    for v in [1e3, 1e50, 1e100, -1e100] {
        let theta = vec![v; 8];
        let f = lqr.evaluate(&theta, 3).unwrap();
        let fe = lqr.expected_log_cost(&theta).unwrap();
        assert!(f.is_finite() && fe.is_finite(), "{v}: {f} {fe}");
        assert!(f > 1000.0 && fe > 1000.0);
    }
    let err = lqr.evaluate(&[1e101; 8], 0).unwrap_err();
    assert!(matches!(err, Error::InvalidArgument { name: "theta", .. }));
}

/// More unstable is worse: scalar system x' = 1.2 x + l x + w, rho = |1.2 + l|.
#[test]
fn cost_is_monotone_in_instability() {
    let lqr = StochasticLqr::new(LqrConfig {
        a: DMatrix::from_element(1, 1, 1.2),
        b: DMatrix::from_element(1, 1, 1.0),
        q: DMatrix::from_element(1, 1, 1.0),
        r: DMatrix::from_element(1, 1, 1.0),
        w: DMatrix::from_element(1, 1, 0.01),
        horizon: 1000,
        bounds: Some(vec![(-5.0, 5.0)]),
    })
    .unwrap();
    let mut prev = f64::NEG_INFINITY;
    for i in 0..=60 {
        let l = -0.15 + 0.05 * i as f64; // rho from 1.05 to 4.05
        let f = lqr.expected_log_cost(&[l]).unwrap();
        assert!(f > prev, "l={l}: {f} <= {prev}");
        prev = f;
    }
    // Closed form: S_t = α ρ^{2t} − β with β = w/(ρ²−1), α = 1 + β, so
    // E[J] = c [α (ρ^{2N} − 1)/(ρ² − 1) − Nβ] + α ρ^{2N} − β, c = 1 + l²; for ρ = 4 and
    // N = 1000 the ρ^{2N} terms dominate to far below rounding: log E[J] = 2N log ρ + log(α(c/(ρ²−1) + 1)).
    let (l, w): (f64, f64) = (2.8, 0.01);
    let rho2 = (1.2 + l) * (1.2 + l);
    let beta = w / (rho2 - 1.0);
    let c = 1.0 + l * l;
    let exact = 1000.0 * rho2.ln() + ((1.0 + beta) * (c / (rho2 - 1.0) + 1.0)).ln();
    let f = lqr.log_expected_cost(&[l]).unwrap();
    assert!((f - exact).abs() < 1e-12 * exact, "{f} vs {exact}");
}

#[test]
fn evaluate_is_deterministic_and_thread_count_independent() {
    let lqr = StochasticLqr::with_defaults();
    let mut rng = Rng::new(77);
    let k = 64;
    let thetas = DMatrix::from_fn(k, 8, |_, _| rng.uniform_in(-1.0, 1.0));
    let seeds: Vec<u64> = (0..k as u64).map(|i| i * 7919 + 1).collect();
    let sequential: Vec<f64> = (0..k)
        .map(|i| {
            let theta: Vec<f64> = thetas.row(i).iter().copied().collect();
            lqr.evaluate(&theta, seeds[i]).unwrap()
        })
        .collect();
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let par = pool.install(|| lqr.evaluate_many(&thetas, &seeds).unwrap());
        assert_eq!(par, sequential, "{threads} threads");
    }
    let theta = lqr.optimal_theta().unwrap();
    assert_eq!(
        lqr.evaluate(&theta, 5).unwrap(),
        lqr.evaluate(&theta, 5).unwrap()
    );
    assert_ne!(
        lqr.evaluate(&theta, 5).unwrap(),
        lqr.evaluate(&theta, 6).unwrap()
    );
}

/// With a long horizon the stationary DARE gain minimizes E[J]/N: perturbing it costs more.
#[test]
fn optimal_theta_minimizes_the_expected_cost() {
    let lqr = StochasticLqr::new(LqrConfig {
        horizon: 20_000,
        ..LqrConfig::default()
    })
    .unwrap();
    let star = lqr.optimal_theta().unwrap();
    let f_star = lqr.expected_log_cost(&star).unwrap();
    let mut rng = Rng::new(8);
    for _ in 0..50 {
        let theta: Vec<f64> = star.iter().map(|v| v + 0.05 * rng.normal()).collect();
        assert!(lqr.expected_log_cost(&theta).unwrap() > f_star);
    }
}

/// Noise at the optimum and the optimum's value (numbers for the report; loose checks).
#[test]
fn noise_at_the_optimum() {
    let lqr = StochasticLqr::with_defaults();
    let star = lqr.optimal_theta().unwrap();
    let k = 1000;
    let thetas = DMatrix::from_fn(k, 8, |_, j| star[j]);
    let seeds: Vec<u64> = (0..k as u64).collect();
    let fs = lqr.evaluate_many(&thetas, &seeds).unwrap();
    let mean = fs.iter().sum::<f64>() / k as f64;
    let std = (fs.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / (k as f64 - 1.0)).sqrt();
    let f_star = lqr.expected_log_cost(&star).unwrap();
    println!(
        "theta* = {star:?}\nf at theta* over 1000 seeds: mean {mean:.5}, std {std:.5}; \
         expected_log_cost(theta*) = {f_star:.5}"
    );
    assert!(std > 0.01 && std < 0.5);
    // Jensen: E[log J] < log E[J], by about var/2.
    assert!(mean < f_star && f_star - mean < 3.0 * std);
}

#[test]
fn bad_input_names_the_argument() {
    let name_of = |cfg: LqrConfig| match StochasticLqr::new(cfg) {
        Err(Error::InvalidArgument { name, .. }) => name,
        other => panic!("expected InvalidArgument, got {other:?}"),
    };
    let d = LqrConfig::default;
    assert_eq!(
        name_of(LqrConfig {
            a: DMatrix::zeros(2, 3),
            ..d()
        }),
        "A"
    );
    assert_eq!(
        name_of(LqrConfig {
            b: DMatrix::zeros(3, 4),
            ..d()
        }),
        "B"
    );
    assert_eq!(
        name_of(LqrConfig {
            q: DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]),
            ..d()
        }),
        "Q"
    );
    assert_eq!(
        name_of(LqrConfig {
            q: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -0.1]),
            ..d()
        }),
        "Q"
    );
    assert_eq!(
        name_of(LqrConfig {
            r: DMatrix::from_diagonal_element(4, 4, 0.0),
            ..d()
        }),
        "R"
    );
    assert_eq!(
        name_of(LqrConfig {
            r: DMatrix::identity(3, 3),
            ..d()
        }),
        "R"
    );
    assert_eq!(
        name_of(LqrConfig {
            w: DMatrix::from_diagonal_element(2, 2, -1.0),
            ..d()
        }),
        "W"
    );
    let mut a_nan = d().a;
    a_nan[(0, 1)] = f64::NAN;
    assert_eq!(name_of(LqrConfig { a: a_nan, ..d() }), "A");
    assert_eq!(name_of(LqrConfig { horizon: 0, ..d() }), "horizon");
    assert_eq!(
        name_of(LqrConfig {
            bounds: Some(vec![(-1.0, 1.0); 7]),
            ..d()
        }),
        "bounds"
    );
    assert_eq!(
        name_of(LqrConfig {
            bounds: Some(vec![(1.0, 1.0); 8]),
            ..d()
        }),
        "bounds"
    );

    let lqr = StochasticLqr::with_defaults();
    let theta_err = |r: bo_core::Result<f64>| match r {
        Err(Error::InvalidArgument { name, .. }) => name,
        other => panic!("expected InvalidArgument, got {other:?}"),
    };
    assert_eq!(theta_err(lqr.evaluate(&[0.0; 7], 0)), "theta");
    let mut nan = [0.0; 8];
    nan[3] = f64::NAN;
    assert_eq!(theta_err(lqr.evaluate(&nan, 0)), "theta");
    assert_eq!(theta_err(lqr.expected_cost(&nan)), "theta");
    assert!(matches!(
        lqr.evaluate_many(&DMatrix::zeros(3, 8), &[1, 2]),
        Err(Error::InvalidArgument { name: "seeds", .. })
    ));
    assert!(matches!(
        lqr.evaluate_many(&DMatrix::zeros(3, 7), &[1, 2, 3]),
        Err(Error::InvalidArgument { name: "thetas", .. })
    ));
}

#[test]
fn problem_without_stabilizing_solution_is_still_a_benchmark() {
    let lqr = StochasticLqr::new(LqrConfig {
        a: DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 1.5]),
        b: DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
        q: DMatrix::identity(2, 2),
        r: DMatrix::identity(1, 1),
        w: DMatrix::identity(2, 2) * 0.01,
        horizon: 100,
        bounds: None,
    })
    .unwrap();
    assert!(matches!(
        lqr.optimal_gain(),
        Err(Error::InvalidArgument { name: "A", .. })
    ));
    assert!(lqr.evaluate(&[0.1, 0.2], 0).unwrap().is_finite());
}
