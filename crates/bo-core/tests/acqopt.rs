//! The public acquisition optimizer ([`bo_core::acqopt`]): on closures and on GP
//! acquisitions, with the built-in stages and replaced ones, serial and parallel, and the
//! duplicate filter.

use bo_core::Error;
use bo_core::acqopt::{
    AcquisitionOptimizer, DuplicateFilter, GlobalResult, GlobalSearch, NoRefinement,
    SearchObjective,
};
use bo_core::acquisition::{AcqContext, Acquisition, AcquisitionFunction, Ei, GpUcb, Pi, Ucb};
use bo_core::cancel::{Interrupt, Never};
use bo_core::gp::{GaussianProcess, Hyperparameters, MeanFunction};
use bo_core::kernel::KernelKind;
use bo_core::rng::Rng;

fn gp(n: usize, d: usize, seed: u64) -> GaussianProcess {
    let mut rng = Rng::new(seed);
    let x: Vec<f64> = (0..n * d).map(|_| rng.uniform()).collect();
    let y: Vec<f64> = x
        .chunks_exact(d)
        .map(|r| (5.0 * r[0]).sin() + (r[d - 1] - 0.4).powi(2))
        .collect();
    let hyp = Hyperparameters::isotropic(d, 0.3, 1.0, 1e-4);
    GaussianProcess::new(KernelKind::SeArd, &hyp, MeanFunction::Zero, &x, &y).unwrap()
}

fn bits(c: &[(Vec<f64>, f64)]) -> Vec<(Vec<u64>, u64)> {
    c.iter()
        .map(|(x, v)| (x.iter().map(|a| a.to_bits()).collect(), v.to_bits()))
        .collect()
}

#[test]
fn a_closure_is_minimized_to_its_bounded_optimum() {
    // The unconstrained minimum (1.3, -0.2) lies outside the box in x0.
    let f = |x: &[f64], g: &mut [f64]| {
        g[0] = 2.0 * (x[0] - 1.3);
        g[1] = 4.0 * (x[1] + 0.2);
        (x[0] - 1.3).powi(2) + 2.0 * (x[1] + 0.2).powi(2)
    };
    let (x, v) = AcquisitionOptimizer::new()
        .direct_evals_per_dim(50)
        .minimize_fn(f, &[(-1.0, 1.0); 2])
        .unwrap();
    assert_eq!(x[0], 1.0);
    assert!(
        (x[1] + 0.2).abs() < 1e-7 && (v - 0.09).abs() < 1e-12,
        "{x:?} {v}"
    );
}

/// The trait objects of the built-in files give bit for bit what the enum gives.
#[test]
fn built_in_acquisitions_through_the_trait_equal_the_enum() {
    let gp = gp(30, 3, 1);
    let ctx = AcqContext::new(30, 3, -0.5).unwrap();
    let unit = [(0.0, 1.0); 3];
    let search = AcquisitionOptimizer::new().direct_evals_per_dim(80);
    let pairs: [(Acquisition, &dyn AcquisitionFunction); 4] = [
        (
            Acquisition::gp_ucb(0.1).unwrap(),
            &GpUcb::new(0.1, 0.1).unwrap(),
        ),
        (Acquisition::ucb(1.5).unwrap(), &Ucb::new(1.5).unwrap()),
        (Acquisition::ei(0.01).unwrap(), &Ei::new(0.01).unwrap()),
        (Acquisition::pi(0.0).unwrap(), &Pi::new(0.0).unwrap()),
    ];
    for (enum_acq, file_acq) in pairs {
        let a = search
            .minimize_acquisition(&gp, &enum_acq, ctx, &unit, &[], &Never)
            .unwrap();
        let b = search
            .minimize_acquisition(&gp, file_acq, ctx, &unit, &[], &Never)
            .unwrap();
        assert_eq!(bits(&a.points), bits(&b.points), "{enum_acq}");
        // Sorted, in the box, the best first.
        assert!(a.points.windows(2).all(|w| w[0].1 <= w[1].1));
        assert!(
            a.points
                .iter()
                .all(|(x, _)| x.iter().all(|v| (0.0..=1.0).contains(v)))
        );
        assert_eq!(a.best().1, a.points[0].1);
    }
}

#[test]
fn serial_and_parallel_local_stages_agree_to_the_bit() {
    let gp = gp(120, 4, 2);
    let ctx = AcqContext::new(120, 4, -1.0).unwrap();
    let acq = Acquisition::default();
    let unit = [(0.0, 1.0); 4];
    let extra = [0.5, 0.5, 0.5, 0.5];
    let run = |parallel: bool| {
        AcquisitionOptimizer::new()
            .direct_evals_per_dim(60)
            .local_starts(4)
            .parallel(parallel)
            .minimize_acquisition(&gp, &acq, ctx, &unit, &[&extra], &Never)
            .unwrap()
    };
    let (s, p) = (run(false), run(true));
    assert_eq!(bits(&s.points), bits(&p.points));
    // 1 global best + 4 + 1 refined starts + 4 global best points.
    assert_eq!(s.points.len(), 10);
}

/// A global stage of the caller's: a regular grid.
struct Grid(usize);

impl GlobalSearch for Grid {
    fn search<O: SearchObjective + ?Sized>(
        &self,
        obj: &O,
        bounds: &[(f64, f64)],
        keep: usize,
        _interrupt: &dyn Interrupt,
    ) -> bo_core::Result<GlobalResult> {
        assert_eq!(bounds.len(), 2);
        let k = self.0;
        let at = |i: usize, (lo, hi): (f64, f64)| lo + (hi - lo) * i as f64 / (k - 1) as f64;
        let xs: Vec<f64> = (0..k * k)
            .flat_map(|i| [at(i / k, bounds[0]), at(i % k, bounds[1])])
            .collect();
        let mut out = vec![0.0; k * k];
        obj.values(&xs, &mut out, &mut obj.scratch());
        let mut pts: Vec<(Vec<f64>, f64)> =
            xs.chunks_exact(2).map(|p| p.to_vec()).zip(out).collect();
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        pts.truncate(keep);
        Ok(GlobalResult {
            x: pts[0].0.clone(),
            f: pts[0].1,
            best: pts,
            nfev: k * k,
        })
    }
}

#[test]
fn stages_can_be_replaced() {
    let f = |x: &[f64], g: &mut [f64]| {
        g[0] = 2.0 * (x[0] - 0.33);
        g[1] = 2.0 * (x[1] - 0.71);
        (x[0] - 0.33).powi(2) + (x[1] - 0.71).powi(2)
    };
    let obj = bo_core::acqopt::FnObjective::new(2, f);
    let unit = [(0.0, 1.0); 2];
    let grid = AcquisitionOptimizer::new()
        .with_global(Grid(11))
        .local_starts(2);
    let c = grid.minimize(&obj, &unit, &[], &Never).unwrap();
    assert_eq!(c.global_nfev, 121);
    let (x, _) = c.best();
    assert!(
        (x[0] - 0.33).abs() < 1e-7 && (x[1] - 0.71).abs() < 1e-7,
        "{x:?}"
    );
    // Without the local stage the grid's best point is the answer.
    let c = grid
        .with_local(NoRefinement)
        .minimize(&obj, &unit, &[], &Never)
        .unwrap();
    assert_eq!(c.best().0, &[0.3, 0.7]);
    assert_eq!(c.points.len(), 3); // the grid's best, then its 2 best points
}

#[test]
fn an_interrupt_and_bad_starts_are_errors() {
    let gp = gp(20, 2, 3);
    let ctx = AcqContext::new(20, 2, 0.0).unwrap();
    let acq = Acquisition::default();
    let unit = [(0.0, 1.0); 2];
    let search = AcquisitionOptimizer::new();
    let r = search.minimize_acquisition(&gp, &acq, ctx, &unit, &[], &|| true);
    assert_eq!(r.unwrap_err(), Error::Interrupted);
    let r = search.minimize_acquisition(&gp, &acq, ctx, &unit, &[&[0.5]], &Never);
    assert!(matches!(
        r,
        Err(Error::InvalidArgument {
            name: "extra_starts",
            ..
        })
    ));
    let r = search.minimize_acquisition(&gp, &acq, ctx, &[(0.0, 1.0)], &[], &Never);
    assert!(matches!(
        r,
        Err(Error::InvalidArgument { name: "bounds", .. })
    ));
    let r = search.clone().direct_evals_per_dim(0).minimize_acquisition(
        &gp,
        &acq,
        ctx,
        &unit,
        &[],
        &Never,
    );
    assert!(matches!(
        r,
        Err(Error::InvalidArgument {
            name: "direct_evals_per_dim",
            ..
        })
    ));
}

#[test]
fn the_duplicate_filter_rejects_a_training_point_without_a_predicted_gain() {
    let gp = gp(10, 2, 4);
    let mut ws = gp.workspace();
    let filter = DuplicateFilter {
        min_scaled_distance: 1e-3,
    };
    let p = gp.x_train()[..2].to_vec();
    let mu = gp.predict_mean(&p, &mut ws);
    assert!(
        !filter.accepts(&gp, &p, mu, &mut ws),
        "no gain at the incumbent level"
    );
    assert!(
        filter.accepts(&gp, &p, mu + 1e-9, &mut ws),
        "a predicted gain is taken"
    );
    // A point 0.01 length-scales away is not a duplicate.
    let far = [p[0] + 0.003, p[1]];
    assert!(filter.accepts(&gp, &far, f64::NEG_INFINITY, &mut ws));
}
