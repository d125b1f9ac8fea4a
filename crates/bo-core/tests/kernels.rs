//! Every registered kernel ([`KernelKind::ALL`]) against central finite differences over
//! seeded random draws: the profile derivative and the log-derivative ratio, the kernel's
//! gradient in x and in its log-hyperparameters, and through the GP the log marginal
//! likelihood gradient (which uses the ratio) and the predictive gradients (which use the
//! derivative). A kernel added to the registry is checked here without further code; the
//! Matérn-3/2 kernel also against its closed form.

use bo_core::gp::{GaussianProcess, Hyperparameters, MeanFunction};
use bo_core::kernel::{Kernel, KernelKind, Matern32, StationaryKernel};
use bo_core::rng::Rng;

fn assert_close(what: &str, an: f64, fd: f64, rtol: f64) {
    let scale = an.abs().max(fd.abs()).max(1.0);
    assert!(
        (an - fd).abs() <= rtol * scale,
        "{what}: analytic {an:e} vs finite difference {fd:e} (diff {:e})",
        (an - fd).abs()
    );
}

#[test]
fn the_registry_holds_the_three_kernels_by_name() {
    let names: Vec<&str> = KernelKind::ALL.iter().map(|k| k.name()).collect();
    assert_eq!(names, ["se_ard", "matern52", "matern32"]);
    for &k in KernelKind::ALL {
        assert_eq!(KernelKind::from_name("kernel", k.name()).unwrap(), k);
    }
    let err = KernelKind::from_name("kernel", "rbf")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("kernel") && err.contains("\"rbf\"") && err.contains("\"matern32\""),
        "{err}"
    );
}

#[test]
fn matern32_matches_its_closed_form() {
    let s3 = 3f64.sqrt();
    for &r in &[0.0, 0.05, 0.7, 1.0, 2.5, 9.0] {
        let rho = (1.0 + s3 * r) * (-s3 * r).exp();
        // dρ/dr = −3 r e^{−√3 r}, so dρ/d(r²) = −(3/2) e^{−√3 r}.
        let drho = -1.5 * (-s3 * r).exp();
        let (v, d) = Matern32::profile_and_derivative(r * r);
        assert!((v - rho).abs() <= 1e-15, "r = {r}: {v} vs {rho}");
        assert!((d - drho).abs() <= 1e-15, "r = {r}: {d} vs {drho}");
        assert_eq!(Matern32::profile(r * r), v);
        let want = -2.0 * drho / rho;
        let got = Matern32::neg2_dlog_profile(r * r);
        assert!(
            (got - want).abs() <= 1e-14 * want,
            "r = {r}: {got} vs {want}"
        );
    }
    let k = Kernel::new(KernelKind::Matern32, vec![2.0], 1.5).unwrap();
    let r = 0.6f64 / 2.0;
    let want = 1.5 * (1.0 + s3 * r) * (-s3 * r).exp();
    assert!((k.eval(&[0.1], &[0.7]) - want).abs() < 1e-15);
}

#[test]
fn profile_derivative_and_ratio_match_finite_differences() {
    for &kind in KernelKind::ALL {
        assert_eq!(kind.value(0.0), 1.0, "{kind:?}");
        for &r2 in &[0.01, 0.3, 1.0, 4.0, 17.0] {
            let h = 1e-6 * r2;
            let fd = (kind.value(r2 + h) - kind.value(r2 - h)) / (2.0 * h);
            let (rho, d) = kind.profile(r2);
            assert_eq!(rho, kind.value(r2), "{kind:?} {r2}");
            assert_close(&format!("{kind:?} dρ/dr² at {r2}"), d, fd, 1e-6);
            assert_close(
                &format!("{kind:?} −2ρ'/ρ at {r2}"),
                kind.neg2_dlog_profile(r2),
                -2.0 * d / rho,
                1e-13,
            );
        }
        let (_, d0) = kind.profile(0.0);
        assert!(d0.is_finite() && d0 < 0.0, "{kind:?}: dρ/dr² at 0 is {d0}");
    }
}

#[test]
fn kernel_gradients_in_x_and_log_hyperparameters_match_finite_differences() {
    let mut rng = Rng::new(31);
    for &kind in KernelKind::ALL {
        for _ in 0..20 {
            let d = 1 + rng.below(4) as usize;
            let ls: Vec<f64> = (0..d).map(|_| rng.uniform_in(0.2, 2.0)).collect();
            let k = Kernel::new(kind, ls, rng.uniform_in(0.5, 2.0)).unwrap();
            let a: Vec<f64> = (0..d).map(|_| rng.uniform()).collect();
            let b: Vec<f64> = (0..d).map(|_| rng.uniform()).collect();
            let mut ga = vec![0.0; d];
            let v = k.eval_grad_a(&a, &b, &mut ga);
            let mut gt = vec![0.0; d + 1];
            assert_eq!(k.eval_grad_log_params(&a, &b, &mut gt), v);
            assert_eq!(k.eval(&a, &b), v);
            let h = 1e-6;
            for p in 0..d {
                let (mut ap, mut am) = (a.clone(), a.clone());
                ap[p] += h;
                am[p] -= h;
                let fd = (k.eval(&ap, &b) - k.eval(&am, &b)) / (2.0 * h);
                assert_close(&format!("{kind:?} dk/da_{p}"), ga[p], fd, 1e-7);
            }
            let theta = k.log_params();
            for j in 0..=d {
                let (mut tp, mut tm) = (theta.clone(), theta.clone());
                tp[j] += h;
                tm[j] -= h;
                let kp = Kernel::from_log_params(kind, &tp).unwrap().eval(&a, &b);
                let km = Kernel::from_log_params(kind, &tm).unwrap().eval(&a, &b);
                let fd = (kp - km) / (2.0 * h);
                assert_close(&format!("{kind:?} dk/dtheta_{j}"), gt[j], fd, 1e-7);
            }
        }
    }
}

fn data(n: usize, d: usize, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..n * d).map(|_| rng.uniform()).collect();
    let y = x
        .chunks_exact(d)
        .map(|r| (3.0 * r[0]).sin() + 0.5 * r.iter().sum::<f64>() + 0.1 * rng.normal())
        .collect();
    (x, y)
}

fn gp_at(kind: KernelKind, theta: &[f64], x: &[f64], y: &[f64]) -> GaussianProcess {
    let hyp = Hyperparameters::from_log(theta).unwrap();
    GaussianProcess::new(kind, &hyp, MeanFunction::Estimated, x, y).unwrap()
}

#[test]
fn gp_likelihood_and_predictive_gradients_match_finite_differences() {
    for &kind in KernelKind::ALL {
        for seed in 0..4u64 {
            let mut rng = Rng::new(500 + seed);
            let d = 1 + seed as usize % 3;
            let (x, y) = data(15 + 6 * seed as usize, d, &mut rng);
            let mut theta: Vec<f64> = (0..d).map(|_| rng.uniform_in(-1.5, 0.5)).collect();
            theta.push(rng.uniform_in(-0.5, 0.8));
            theta.push(rng.uniform_in(-5.0, -1.0));
            let gp = gp_at(kind, &theta, &x, &y);
            assert_eq!(gp.jitter(), 0.0);
            let g = gp.log_marginal_likelihood_gradient();
            let h = 1e-5;
            for j in 0..d + 2 {
                let (mut tp, mut tm) = (theta.clone(), theta.clone());
                tp[j] += h;
                tm[j] -= h;
                let fd = (gp_at(kind, &tp, &x, &y).log_marginal_likelihood()
                    - gp_at(kind, &tm, &x, &y).log_marginal_likelihood())
                    / (2.0 * h);
                assert_close(
                    &format!("{kind:?} dLML/dtheta_{j} seed {seed}"),
                    g[j],
                    fd,
                    1e-6,
                );
            }
            let mut ws = gp.workspace();
            let (mut dmu, mut dvar) = (vec![0.0; d], vec![0.0; d]);
            for _ in 0..4 {
                let q: Vec<f64> = (0..d).map(|_| rng.uniform_in(-0.2, 1.2)).collect();
                let (mu, var) = gp.predict_with_grad(&q, &mut ws, &mut dmu, &mut dvar);
                let (m1, v1) = gp.predict_one(&q, &mut ws);
                assert!((m1 - mu).abs() <= 1e-12 * mu.abs().max(1.0) && (v1 - var).abs() <= 1e-12);
                assert!(
                    var > 1e-8,
                    "query point too close to the data for the check"
                );
                for p in 0..d {
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[p] += h;
                    qm[p] -= h;
                    let (mp, vp) = gp.predict_one(&qp, &mut ws);
                    let (mm, vm) = gp.predict_one(&qm, &mut ws);
                    let what = format!("{kind:?} seed {seed} x_{p}");
                    assert_close(&format!("dmu/d{what}"), dmu[p], (mp - mm) / (2.0 * h), 1e-6);
                    assert_close(
                        &format!("dvar/d{what}"),
                        dvar[p],
                        (vp - vm) / (2.0 * h),
                        1e-6,
                    );
                }
            }
        }
    }
}
