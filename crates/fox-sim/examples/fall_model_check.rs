//! Which fall model predicts Fox's falls best? Uniform random gaits in the eight-parameter box,
//! `runs` 12-s runs each (the paper's episode and noise), split into a training set and a
//! held-out set; every model is fitted on the training counts and scored on the held-out runs
//! by the per-run log-loss (nats) and Brier score (lower is better for both).
//!
//! Models: the training base rate (a constant); the binomial GP classifier of
//! `bo_core::gp::classifier` (SE-ARD on the unit cube, MAP hyperparameters, 5 starts) with the
//! logit link (bias learned, or tied to the base rate) and with the probit link; and a GP
//! regression (`bo_core::gp`, SE-ARD, MAP, standardized targets) on a survival margin, the mean
//! over a gait's runs of `log T` with `T` the fall time (12 s, censored, for a run that walks),
//! turned into a per-run fall probability `Φ((log 12 − δ − μ) / √(σ² + runs · s_w²))` with the one
//! offset `δ ≥ 0` that maximizes the training counts' binomial likelihood; and the censored
//! log-time GP of `bo_core::gp::fall_time` (Laplace, MAP, the fall times and the walked runs
//! as censored observations), asked for `P(a 12-s run falls)`.
//!
//! `cargo run --release -p fox-sim --example fall_model_check -- [n_train] [n_test] [runs] [seed] [radius]`
//! (defaults 100, 400, 3, 0, 0). `radius = 0` draws gaits uniformly in the whole box;
//! `radius = r` in percent draws them uniformly within ±r % of each parameter's range around
//! `HAND_TUNED` (clipped to the box), the neighbourhood a safe start explores. Simulating the
//! 1,500 default episodes took 40-60 s on two shared cores for the whole box and 80-100 s
//! around `HAND_TUNED` (more gaits walk the full 12 s there); each fit takes about a second.
use std::time::Instant;

use bo_core::gp::classifier::{
    BiasMode, ClassifierFitOptions, ClassifierHyperparameters, GpClassifier, Link,
};
use bo_core::gp::fall_time::{FallTimeFitOptions, FallTimeHyperparameters, GpFallTime};
use bo_core::gp::{FitOptions, GaussianProcess, Hyperparameters, MeanFunction};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;
use bo_core::special::norm_cdf;
use fox_sim::{EpisodeConfig, GaitParams, PARAMETERS, run_seed, simulate_batch};

/// Uniform gaits, their counts of falls in `runs` runs, and the fall times (s) of every run
/// (`None`: walked the whole episode).
struct Gaits {
    /// Row-major n × 8, scaled to the unit cube.
    unit: Vec<f64>,
    falls: Vec<u32>,
    runs: Vec<u32>,
    fall_times: Vec<Vec<Option<f64>>>,
}

/// `n` gaits, each run `runs` times; `radius` as in the module docs (a fraction, 0 = the box).
fn simulate(
    n: usize,
    runs: usize,
    radius: f64,
    rng: &mut Rng,
    seed_base: u64,
    config: &EpisodeConfig,
) -> Gaits {
    let mut unit = Vec::with_capacity(n * 8);
    let mut params = Vec::with_capacity(n * runs);
    let mut seeds = Vec::with_capacity(n * runs);
    let centre = GaitParams::HAND_TUNED.to_array();
    for g in 0..n {
        let x: Vec<f64> = PARAMETERS
            .iter()
            .zip(centre)
            .map(|(s, c)| {
                if radius > 0.0 {
                    let r = radius * (s.hi - s.lo);
                    rng.uniform_in((c - r).max(s.lo), (c + r).min(s.hi))
                } else {
                    rng.uniform_in(s.lo, s.hi)
                }
            })
            .collect();
        unit.extend(
            x.iter()
                .zip(&PARAMETERS)
                .map(|(v, s)| (v - s.lo) / (s.hi - s.lo)),
        );
        let p = GaitParams::from_array(&x).expect("a draw inside the box is a valid gait");
        for r in 0..runs {
            params.push(p);
            // Run r of gait g: the seed `objective` would use with seed `seed_base + g`.
            seeds.push(run_seed(seed_base + g as u64, r as u64));
        }
    }
    let res = simulate_batch(&params, &seeds, config).expect("valid gaits and config");
    let mut falls = Vec::with_capacity(n);
    let mut fall_times = Vec::with_capacity(n);
    for chunk in res.chunks_exact(runs) {
        falls.push(chunk.iter().filter(|r| r.fell).count() as u32);
        fall_times.push(chunk.iter().map(|r| r.fall_time).collect());
    }
    Gaits {
        unit,
        falls,
        runs: vec![runs as u32; n],
        fall_times,
    }
}

/// Per-run log-loss (nats) and Brier score of probabilities `p` (one per gait) on `g`.
fn score(p: &[f64], g: &Gaits) -> (f64, f64) {
    let (mut ll, mut brier, mut total) = (0.0, 0.0, 0.0);
    for ((&pi, &k), &m) in p.iter().zip(&g.falls).zip(&g.runs) {
        let pi = pi.clamp(1e-12, 1.0 - 1e-12);
        let (k, m) = (k as f64, m as f64);
        ll -= k * pi.ln() + (m - k) * (1.0 - pi).ln();
        brier += k * (1.0 - pi).powi(2) + (m - k) * pi * pi;
        total += m;
    }
    (ll / total, brier / total)
}

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("arguments are non-negative integers"))
        .collect();
    let n_train = args.first().copied().unwrap_or(100) as usize;
    let n_test = args.get(1).copied().unwrap_or(400) as usize;
    let runs = args.get(2).copied().unwrap_or(3) as usize;
    let seed = args.get(3).copied().unwrap_or(0);
    let radius = args.get(4).copied().unwrap_or(0) as f64 / 100.0;
    let config = EpisodeConfig::default();

    let t0 = Instant::now();
    let mut rng = Rng::from_stream(seed, 0);
    let train = simulate(n_train, runs, radius, &mut rng, seed * 1_000_000, &config);
    let test = simulate(
        n_test,
        runs,
        radius,
        &mut rng,
        seed * 1_000_000 + 500_000,
        &config,
    );
    let sim_s = t0.elapsed().as_secs_f64();
    let share = |g: &Gaits| {
        let k: u32 = g.falls.iter().sum();
        let m: u32 = g.runs.iter().sum();
        let all = g.falls.iter().zip(&g.runs).filter(|(k, m)| k == m).count();
        let none = g.falls.iter().filter(|&&k| k == 0).count();
        (k as f64 / m as f64, all, none)
    };
    let (tr_rate, tr_all, tr_none) = share(&train);
    let (te_rate, te_all, te_none) = share(&test);
    let early = |g: &Gaits| {
        let t: Vec<f64> = g.fall_times.iter().flatten().flatten().copied().collect();
        let mut t = t.clone();
        t.sort_by(f64::total_cmp);
        if t.is_empty() {
            f64::NAN
        } else {
            t[t.len() / 2]
        }
    };
    println!(
        "Fox fall-model check: {n_train} training and {n_test} held-out gaits x {runs} runs of {} s, {}, seed {seed} ({sim_s:.0} s to simulate)",
        config.duration,
        if radius > 0.0 {
            format!(
                "uniform within +-{:.0} % of the ranges around HAND_TUNED",
                100.0 * radius
            )
        } else {
            "uniform in the box".to_string()
        }
    );
    println!(
        "  training: {:.1} % of runs fall; {tr_all} gaits fall in every run, {tr_none} in none; median fall time {:.2} s",
        100.0 * tr_rate,
        early(&train)
    );
    println!(
        "  held-out: {:.1} % of runs fall; {te_all} gaits fall in every run, {te_none} in none; median fall time {:.2} s",
        100.0 * te_rate,
        early(&test)
    );
    println!();
    println!(
        "{:<34} {:>10} {:>8} {:>8}  fitted hyperparameters",
        "model", "log-loss", "Brier", "fit s"
    );

    let base = (train.falls.iter().sum::<u32>() as f64 + 0.5)
        / (train.runs.iter().sum::<u32>() as f64 + 1.0);
    let (ll, br) = score(&vec![base; n_test], &test);
    println!(
        "{:<34} {ll:>10.4} {br:>8.4} {:>8}  p = {base:.3}",
        "(a) base rate", "-"
    );

    let models = [
        ("(b) GP classifier, logit", Link::Logit, BiasMode::Learned),
        (
            "(b') logit, bias from base rate",
            Link::Logit,
            BiasMode::BaseRate,
        ),
        ("(c) GP classifier, probit", Link::Probit, BiasMode::Learned),
    ];
    for (name, link, bias) in models {
        let opts = ClassifierFitOptions {
            bias,
            ..ClassifierFitOptions::default()
        };
        let init = ClassifierHyperparameters::isotropic(8, 0.5, 4.0, 0.0);
        let t = Instant::now();
        let (clf, _) = GpClassifier::fit(
            KernelKind::SeArd,
            link,
            &init,
            &train.unit,
            &train.falls,
            &train.runs,
            &opts,
        )
        .expect("the classifier fits");
        let fit_s = t.elapsed().as_secs_f64();
        let p: Vec<f64> = clf
            .predict(&test.unit)
            .expect("finite held-out points")
            .iter()
            .map(|q| q.prob)
            .collect();
        let (ll, br) = score(&p, &test);
        let h = clf.hyperparameters();
        let ls: Vec<String> = h.lengthscales.iter().map(|l| format!("{l:.2}")).collect();
        println!(
            "{name:<34} {ll:>10.4} {br:>8.4} {fit_s:>8.2}  l = [{}], s_f^2 = {:.2}, b = {:.2}",
            ls.join(" "),
            h.signal_variance,
            h.bias
        );
    }
    let (ll, br, desc) = margin_model(&train, &test, config.duration);
    println!(
        "{:<34} {ll:>10.4} {br:>8.4} {:>8}  {desc}",
        "(d) GP regression on log T", "-"
    );

    let init = FallTimeHyperparameters::isotropic(8, 0.5, 1.0, 0.0, 0.5);
    let t = Instant::now();
    let (ft, _) = GpFallTime::fit(
        KernelKind::SeArd,
        &init,
        &train.unit,
        &train.fall_times,
        config.duration,
        &FallTimeFitOptions::default(),
    )
    .expect("the fall-time model fits");
    let fit_s = t.elapsed().as_secs_f64();
    let p: Vec<f64> = ft
        .predict(&test.unit, config.duration)
        .expect("finite held-out points")
        .iter()
        .map(|q| q.prob)
        .collect();
    let (ll, br) = score(&p, &test);
    let h = ft.hyperparameters();
    let ls: Vec<String> = h.lengthscales.iter().map(|l| format!("{l:.2}")).collect();
    println!(
        "{:<34} {ll:>10.4} {br:>8.4} {fit_s:>8.2}  l = [{}], s_f^2 = {:.2}, b = {:.2}, s = {:.2}",
        "(e) censored log-time GP",
        ls.join(" "),
        h.signal_variance,
        h.mean,
        h.noise_std
    );
}

/// Mean over a gait's runs of `log T` (s), `T` the fall time or `duration` for a run that walks.
fn margins(g: &Gaits, duration: f64) -> Vec<f64> {
    g.fall_times
        .iter()
        .map(|ts| {
            ts.iter()
                .map(|t| t.unwrap_or(duration).max(1e-3).ln())
                .sum::<f64>()
                / ts.len() as f64
        })
        .collect()
}

/// Model (d) of the module docs: its held-out log-loss and Brier score and a description.
fn margin_model(train: &Gaits, test: &Gaits, duration: f64) -> (f64, f64, String) {
    let y = margins(train, duration);
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let std = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n)
        .sqrt()
        .max(1e-9);
    let ys: Vec<f64> = y.iter().map(|v| (v - mean) / std).collect();
    let init = Hyperparameters::isotropic(8, 0.5, 1.0, 1e-2);
    let (gp, _) = GaussianProcess::fit(
        KernelKind::SeArd,
        &init,
        MeanFunction::Zero,
        &train.unit,
        &ys,
        &FitOptions::default(),
    )
    .expect("the margin GP fits");
    // One run's margin ~ N(μ, σ² + runs · s_w²) in log seconds (s_w² is the noise of a mean
    // over `runs` runs); a run falls when it is below log T − δ.
    let runs = train.runs[0] as f64;
    let sw2 = gp.hyperparameters().noise_variance;
    let predictive = |x: &[f64]| {
        let (m, v) = gp.predict(x, false).expect("finite points");
        m.iter()
            .zip(&v)
            .map(|(m, v)| (mean + std * m, std * (v + runs * sw2).sqrt()))
            .collect::<Vec<_>>()
    };
    let prob = |pred: &[(f64, f64)], delta: f64| -> Vec<f64> {
        pred.iter()
            .map(|(m, s)| norm_cdf((duration.ln() - delta - m) / s.max(1e-9)))
            .collect()
    };
    let tr = predictive(&train.unit);
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..=300 {
        let delta = i as f64 * 0.01;
        let (ll, _) = score(&prob(&tr, delta), train);
        if ll < best.0 {
            best = (ll, delta);
        }
    }
    let p = prob(&predictive(&test.unit), best.1);
    let (ll, br) = score(&p, test);
    let h = gp.hyperparameters();
    (
        ll,
        br,
        format!(
            "delta = {:.2}, s_w = {:.2} (standardized), mean l = {:.2}",
            best.1,
            h.noise_variance.sqrt(),
            h.lengthscales.iter().sum::<f64>() / 8.0
        ),
    )
}
