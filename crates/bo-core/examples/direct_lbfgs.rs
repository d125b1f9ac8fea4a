//! The two inner optimizers on their own: DIRECT finds the basin, L-BFGS-B polishes it.
//!
//! `cargo run --example direct_lbfgs` minimizes the six-hump camel function
//! (two global minima, f* = -1.0316) over [-3, 3] x [-2, 2], as the optimizer does with the
//! acquisition function (paper Section 2.4).
use bo_core::Result;
use bo_core::direct::{self, DirectOptions};
use bo_core::lbfgs::{self, LbfgsOptions};

fn camel(x: &[f64]) -> f64 {
    let (a, b) = (x[0], x[1]);
    (4.0 - 2.1 * a * a + a.powi(4) / 3.0) * a * a + a * b + (-4.0 + 4.0 * b * b) * b * b
}

fn camel_grad(x: &[f64], g: &mut [f64]) {
    let (a, b) = (x[0], x[1]);
    g[0] = 8.0 * a - 8.4 * a.powi(3) + 2.0 * a.powi(5) + b;
    g[1] = a - 8.0 * b + 16.0 * b.powi(3);
}

fn main() -> Result<()> {
    let bounds = [(-3.0, 3.0), (-2.0, 2.0)];

    // DIRECT: derivative-free and global, with a budget of 200 evaluations.
    let opts = DirectOptions {
        max_evals: Some(200),
        ..DirectOptions::default()
    };
    let d = direct::minimize(|x| Ok(camel(x)), &bounds, &opts)?;
    println!(
        "DIRECT:   x = [{:.5}, {:.5}], f = {:.6} after {} evaluations ({})",
        d.x[0],
        d.x[1],
        d.f,
        d.nfev,
        d.termination.message()
    );

    // L-BFGS-B from DIRECT's best point, with the analytic gradient.
    let l = lbfgs::minimize(
        |x, g| {
            camel_grad(x, g);
            Ok(camel(x))
        },
        &d.x,
        Some(&bounds),
        &LbfgsOptions::default(),
    )?;
    println!(
        "L-BFGS-B: x = [{:.5}, {:.5}], f = {:.6} after {} evaluations ({})",
        l.x[0],
        l.x[1],
        l.f,
        l.nfev,
        l.termination.message()
    );
    assert!(l.f <= d.f && (l.f + 1.031_628).abs() < 1e-5);
    Ok(())
}
