//! A user-defined acquisition searched by the public acquisition optimizer:
//! `cargo run --example custom_acquisition`.
//!
//! A GP is fitted to 8 samples of a 2-D function on the unit square. The acquisition is the
//! lower confidence bound `mu - kappa sigma` plus a quadratic penalty `w ||x - c||²` that keeps
//! the next trial near a reference point `c` (e.g. the gait a robot runs now, when large
//! parameter jumps are risky). It implements `AcquisitionFunction` (value and gradient in x
//! given the posterior), and `AcquisitionOptimizer` (DIRECT, then L-BFGS-B) minimizes it;
//! the same search with `NoRefinement` as its local stage shows what L-BFGS-B adds.
use bo_core::Result;
use bo_core::acqopt::{AcquisitionOptimizer, NoRefinement};
use bo_core::acquisition::{AcqContext, AcquisitionFunction, floored_sigma};
use bo_core::cancel::Never;
use bo_core::gp::{FitOptions, GaussianProcess, Hyperparameters, MeanFunction};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;

/// `alpha(x) = mu(x) - kappa sigma(x) + weight ||x - center||²`, to minimize.
struct PenalizedLcb {
    kappa: f64,
    center: Vec<f64>,
    weight: f64,
}

impl AcquisitionFunction for PenalizedLcb {
    fn value(&self, _ctx: &AcqContext, x: &[f64], mu: f64, var: f64) -> f64 {
        let (sigma, _) = floored_sigma(var);
        let dist2: f64 = x
            .iter()
            .zip(&self.center)
            .map(|(a, c)| (a - c).powi(2))
            .sum();
        mu - self.kappa * sigma + self.weight * dist2
    }

    fn value_and_grad(
        &self,
        ctx: &AcqContext,
        x: &[f64],
        mu: f64,
        var: f64,
        dmu: &[f64],
        dvar: &[f64],
        grad: &mut [f64],
    ) -> f64 {
        // dsigma/dx = c dvar/dx (c = 1 / (2 sigma), or 0 below the variance floor).
        let (_, c) = floored_sigma(var);
        for i in 0..x.len() {
            grad[i] =
                dmu[i] - self.kappa * c * dvar[i] + 2.0 * self.weight * (x[i] - self.center[i]);
        }
        self.value(ctx, x, mu, var)
    }
}

fn main() -> Result<()> {
    let f = |x: &[f64]| (x[0] - 0.7).powi(2) + (x[1] - 0.6).powi(2) + 0.1 * (9.0 * x[0]).sin();
    let mut rng = Rng::new(2);
    let x: Vec<f64> = (0..16).map(|_| rng.uniform()).collect();
    let y: Vec<f64> = x.chunks_exact(2).map(f).collect();
    let init = Hyperparameters::isotropic(2, 0.5, 1.0, 1e-2);
    let (gp, _) = GaussianProcess::fit(
        KernelKind::Matern52,
        &init,
        MeanFunction::Estimated,
        &x,
        &y,
        &FitOptions::default(),
    )?;
    let best = y.iter().cloned().fold(f64::INFINITY, f64::min);
    let ctx = AcqContext::new(gp.n(), 2, best)?;
    let unit = [(0.0, 1.0); 2];
    let search = AcquisitionOptimizer::new()
        .direct_evals_per_dim(200)
        .local_starts(3);

    let center = vec![0.2, 0.2];
    for weight in [0.0, 2.0] {
        let acq = PenalizedLcb {
            kappa: 1.0,
            center: center.clone(),
            weight,
        };
        let found = search.minimize_acquisition(&gp, &acq, ctx, &unit, &[], &Never)?;
        let (u, v) = found.best();
        let direct_only = search
            .clone()
            .with_local(NoRefinement)
            .minimize_acquisition(&gp, &acq, ctx, &unit, &[], &Never)?;
        let (_, v_direct) = direct_only.best();
        let dist = u
            .iter()
            .zip(&center)
            .map(|(a, c)| (a - c).powi(2))
            .sum::<f64>()
            .sqrt();
        println!(
            "penalty weight {weight}: next point ({:.4}, {:.4}), acquisition {v:.6} \
             (DIRECT alone {v_direct:.6}), {:.3} from the reference point; \
             {} DIRECT evaluations, {} candidates",
            u[0],
            u[1],
            dist,
            found.global_nfev,
            found.points.len(),
        );
        assert!(u.iter().all(|v| (0.0..=1.0).contains(v)));
        assert!(
            v <= v_direct,
            "the local stage never makes the answer worse"
        );
    }
    Ok(())
}
