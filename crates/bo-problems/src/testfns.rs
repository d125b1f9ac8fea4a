//! Benchmark functions with known global minima (the set of limbo's `testfunctions.hpp`),
//! in their standard minimization form and domains (Surjanovic & Bingham's Virtual Library of
//! Simulation Experiments): Branin, Goldstein-Price, six-hump camel, Shekel-5 (and Shekel-7,
//! Shekel-10, the rest of Jones et al.'s 1993 test set), Hartmann-3, Hartmann-6, and
//! Rastrigin, Rosenbrock and the sphere in any dimension.
//!
//! Each [`TestFunction`] carries its bounds, all of its global minimizers `x_opt` and the
//! minimum value `f_opt`. The minimizers are given to about 1e-9 so that
//! `f(x_opt) == f_opt` holds to well below 1e-6 (the published 4-6 digit coordinates of
//! Shekel and Hartmann are not accurate enough for that; the digits here come from polishing
//! the published points with a local optimizer and agree with them to the published digits).
//!
//! ```
//! let f = bo_problems::testfns::by_name("branin").unwrap();
//! for x in &f.x_opt {
//!     assert!((f.eval(x) - f.f_opt).abs() < 1e-6);
//! }
//! ```

use bo_core::{Error, Result};
use std::f64::consts::PI;

/// A benchmark objective on a box, with its known global minimum.
#[derive(Debug, Clone)]
pub struct TestFunction {
    /// Lower-case name, as accepted by [`by_name`].
    pub name: &'static str,
    /// Input dimension `d`.
    pub dim: usize,
    /// Standard domain, `(lo, hi)` per dimension.
    pub bounds: Vec<(f64, f64)>,
    /// All global minimizers (each of length `d`).
    pub x_opt: Vec<Vec<f64>>,
    /// Global minimum value.
    pub f_opt: f64,
    func: fn(&[f64]) -> f64,
}

impl TestFunction {
    /// Value at `x`; `x.len()` must equal [`TestFunction::dim`] (checked in debug builds; use
    /// [`TestFunction::value`] for a checked call).
    pub fn eval(&self, x: &[f64]) -> f64 {
        debug_assert_eq!(x.len(), self.dim);
        (self.func)(x)
    }

    /// Value at `x`, with an error naming `x` when its length is not [`TestFunction::dim`].
    pub fn value(&self, x: &[f64]) -> Result<f64> {
        if x.len() != self.dim {
            return Err(Error::invalid(
                "x",
                format!(
                    "{} takes {} coordinates, got {}",
                    self.name,
                    self.dim,
                    x.len()
                ),
            ));
        }
        Ok((self.func)(x))
    }
}

fn branin_f(x: &[f64]) -> f64 {
    let (x1, x2) = (x[0], x[1]);
    let b = 5.1 / (4.0 * PI * PI);
    let c = 5.0 / PI;
    let t = 1.0 / (8.0 * PI);
    (x2 - b * x1 * x1 + c * x1 - 6.0).powi(2) + 10.0 * (1.0 - t) * x1.cos() + 10.0
}

/// Branin (Branin-Hoo), `d = 2` on `[-5, 10] × [0, 15]`; three minimizers, `f* = 5 / (4π)`
/// `= 0.397887...`.
pub fn branin() -> TestFunction {
    TestFunction {
        name: "branin",
        dim: 2,
        bounds: vec![(-5.0, 10.0), (0.0, 15.0)],
        // The three minimizers solve x2 = b x1^2 - c x1 + 6 with sin(x1) = 0: x1 = -π, π, 3π.
        x_opt: [-PI, PI, 3.0 * PI]
            .iter()
            .map(|&x1| {
                let b = 5.1 / (4.0 * PI * PI);
                vec![x1, b * x1 * x1 - 5.0 / PI * x1 + 6.0]
            })
            .collect(),
        f_opt: 10.0 / (8.0 * PI),
        func: branin_f,
    }
}

fn goldstein_price_f(x: &[f64]) -> f64 {
    let (x1, x2) = (x[0], x[1]);
    let a = 1.0
        + (x1 + x2 + 1.0).powi(2)
            * (19.0 - 14.0 * x1 + 3.0 * x1 * x1 - 14.0 * x2 + 6.0 * x1 * x2 + 3.0 * x2 * x2);
    let b = 30.0
        + (2.0 * x1 - 3.0 * x2).powi(2)
            * (18.0 - 32.0 * x1 + 12.0 * x1 * x1 + 48.0 * x2 - 36.0 * x1 * x2 + 27.0 * x2 * x2);
    a * b
}

/// Goldstein-Price, `d = 2` on `[-2, 2]^2`; `f* = 3` at `(0, -1)`.
pub fn goldstein_price() -> TestFunction {
    TestFunction {
        name: "goldstein_price",
        dim: 2,
        bounds: vec![(-2.0, 2.0); 2],
        x_opt: vec![vec![0.0, -1.0]],
        f_opt: 3.0,
        func: goldstein_price_f,
    }
}

fn six_hump_camel_f(x: &[f64]) -> f64 {
    let (x1, x2) = (x[0], x[1]);
    let x1s = x1 * x1;
    let x2s = x2 * x2;
    (4.0 - 2.1 * x1s + x1s * x1s / 3.0) * x1s + x1 * x2 + (-4.0 + 4.0 * x2s) * x2s
}

/// Six-hump camel, `d = 2` on `[-3, 3] × [-2, 2]`; `f* = -1.0316284534898774` at
/// `±(0.0898420089, -0.7126564030)`.
pub fn six_hump_camel() -> TestFunction {
    let (a, b) = (0.089_842_008_9, -0.712_656_403_0);
    TestFunction {
        name: "six_hump_camel",
        dim: 2,
        bounds: vec![(-3.0, 3.0), (-2.0, 2.0)],
        x_opt: vec![vec![a, b], vec![-a, -b]],
        f_opt: -1.031_628_453_489_877_4,
        func: six_hump_camel_f,
    }
}

const SHEKEL_BETA: [f64; 10] = [1.0, 2.0, 2.0, 4.0, 4.0, 6.0, 3.0, 7.0, 5.0, 5.0];
const SHEKEL_C: [[f64; 4]; 10] = [
    [4.0, 4.0, 4.0, 4.0],
    [1.0, 1.0, 1.0, 1.0],
    [8.0, 8.0, 8.0, 8.0],
    [6.0, 6.0, 6.0, 6.0],
    [3.0, 7.0, 3.0, 7.0],
    [2.0, 9.0, 2.0, 9.0],
    [5.0, 5.0, 3.0, 3.0],
    [8.0, 1.0, 8.0, 1.0],
    [6.0, 2.0, 6.0, 2.0],
    [7.0, 3.6, 7.0, 3.6],
];

fn shekel(x: &[f64], m: usize) -> f64 {
    -(0..m)
        .map(|i| {
            let s: f64 = (0..4).map(|j| (x[j] - SHEKEL_C[i][j]).powi(2)).sum();
            1.0 / (s + 0.1 * SHEKEL_BETA[i])
        })
        .sum::<f64>()
}

fn shekel5_f(x: &[f64]) -> f64 {
    shekel(x, 5)
}

fn shekel7_f(x: &[f64]) -> f64 {
    shekel(x, 7)
}

fn shekel10_f(x: &[f64]) -> f64 {
    shekel(x, 10)
}

/// Shekel with `m = 5` terms, `d = 4` on `[0, 10]^4`; `f* = -10.153199679058229` near
/// `(4, 4, 4, 4)`.
pub fn shekel5() -> TestFunction {
    TestFunction {
        name: "shekel5",
        dim: 4,
        bounds: vec![(0.0, 10.0); 4],
        x_opt: vec![vec![
            4.000_037_152_4,
            4.000_133_277_9,
            4.000_037_152_4,
            4.000_133_277_9,
        ]],
        f_opt: -10.153_199_679_058_229,
        func: shekel5_f,
    }
}

/// Shekel with `m = 7` terms, `d = 4` on `[0, 10]^4`; `f* = -10.402940566818662` near
/// `(4, 4, 4, 4)`.
pub fn shekel7() -> TestFunction {
    TestFunction {
        name: "shekel7",
        dim: 4,
        bounds: vec![(0.0, 10.0); 4],
        x_opt: vec![vec![
            4.000_572_914_3,
            4.000_689_366_0,
            3.999_489_710_8,
            3.999_606_160_0,
        ]],
        f_opt: -10.402_940_566_818_662,
        func: shekel7_f,
    }
}

/// Shekel with `m = 10` terms, `d = 4` on `[0, 10]^4`; `f* = -10.536409816692046` near
/// `(4, 4, 4, 4)`.
pub fn shekel10() -> TestFunction {
    TestFunction {
        name: "shekel10",
        dim: 4,
        bounds: vec![(0.0, 10.0); 4],
        x_opt: vec![vec![
            4.000_746_533_2,
            4.000_592_934_5,
            3.999_663_397_2,
            3.999_509_801_3,
        ]],
        f_opt: -10.536_409_816_692_046,
        func: shekel10_f,
    }
}

const HARTMANN_ALPHA: [f64; 4] = [1.0, 1.2, 3.0, 3.2];
const HARTMANN3_A: [[f64; 3]; 4] = [
    [3.0, 10.0, 30.0],
    [0.1, 10.0, 35.0],
    [3.0, 10.0, 30.0],
    [0.1, 10.0, 35.0],
];
const HARTMANN3_P: [[f64; 3]; 4] = [
    [0.3689, 0.1170, 0.2673],
    [0.4699, 0.4387, 0.7470],
    [0.1091, 0.8732, 0.5547],
    [0.038150, 0.5743, 0.8828],
];
const HARTMANN6_A: [[f64; 6]; 4] = [
    [10.0, 3.0, 17.0, 3.50, 1.7, 8.0],
    [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
    [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
    [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
];
const HARTMANN6_P: [[f64; 6]; 4] = [
    [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
    [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
    [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
    [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
];

fn hartmann3_f(x: &[f64]) -> f64 {
    -(0..4)
        .map(|i| {
            let s: f64 = (0..3)
                .map(|j| HARTMANN3_A[i][j] * (x[j] - HARTMANN3_P[i][j]).powi(2))
                .sum();
            HARTMANN_ALPHA[i] * (-s).exp()
        })
        .sum::<f64>()
}

fn hartmann6_f(x: &[f64]) -> f64 {
    -(0..4)
        .map(|i| {
            let s: f64 = (0..6)
                .map(|j| HARTMANN6_A[i][j] * (x[j] - HARTMANN6_P[i][j]).powi(2))
                .sum();
            HARTMANN_ALPHA[i] * (-s).exp()
        })
        .sum::<f64>()
}

/// Hartmann-3, `d = 3` on `[0, 1]^3`; `f* = -3.862782147820755` at
/// `(0.114614, 0.555649, 0.852547)`.
pub fn hartmann3() -> TestFunction {
    TestFunction {
        name: "hartmann3",
        dim: 3,
        bounds: vec![(0.0, 1.0); 3],
        x_opt: vec![vec![0.114_614_342_0, 0.555_648_850_8, 0.852_546_953_8]],
        f_opt: -3.862_782_147_820_755,
        func: hartmann3_f,
    }
}

/// Hartmann-6, `d = 6` on `[0, 1]^6`; `f* = -3.322368011415515` at
/// `(0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573)`.
pub fn hartmann6() -> TestFunction {
    TestFunction {
        name: "hartmann6",
        dim: 6,
        bounds: vec![(0.0, 1.0); 6],
        x_opt: vec![vec![
            0.201_689_510_4,
            0.150_010_691_5,
            0.476_873_973_4,
            0.275_332_428_9,
            0.311_651_616_6,
            0.657_300_530_8,
        ]],
        f_opt: -3.322_368_011_415_515,
        func: hartmann6_f,
    }
}

fn rastrigin_f(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|&v| v * v - 10.0 * (2.0 * PI * v).cos())
            .sum::<f64>()
}

fn rosenbrock_f(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn sphere_f(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn check_dim(dim: usize, min: usize, name: &str) -> Result<()> {
    if dim < min {
        return Err(Error::invalid(
            "dim",
            format!("{name} needs dim >= {min}, got {dim}"),
        ));
    }
    Ok(())
}

/// Rastrigin in `d >= 1` dimensions on `[-5.12, 5.12]^d`; `f* = 0` at the origin.
pub fn rastrigin(dim: usize) -> Result<TestFunction> {
    check_dim(dim, 1, "rastrigin")?;
    Ok(TestFunction {
        name: "rastrigin",
        dim,
        bounds: vec![(-5.12, 5.12); dim],
        x_opt: vec![vec![0.0; dim]],
        f_opt: 0.0,
        func: rastrigin_f,
    })
}

/// Rosenbrock in `d >= 2` dimensions on `[-5, 10]^d`; `f* = 0` at `(1, ..., 1)`.
pub fn rosenbrock(dim: usize) -> Result<TestFunction> {
    check_dim(dim, 2, "rosenbrock")?;
    Ok(TestFunction {
        name: "rosenbrock",
        dim,
        bounds: vec![(-5.0, 10.0); dim],
        x_opt: vec![vec![1.0; dim]],
        f_opt: 0.0,
        func: rosenbrock_f,
    })
}

/// Sphere `sum x_i^2` in `d >= 1` dimensions on `[-5.12, 5.12]^d`; `f* = 0` at the origin.
pub fn sphere(dim: usize) -> Result<TestFunction> {
    check_dim(dim, 1, "sphere")?;
    Ok(TestFunction {
        name: "sphere",
        dim,
        bounds: vec![(-5.12, 5.12); dim],
        x_opt: vec![vec![0.0; dim]],
        f_opt: 0.0,
        func: sphere_f,
    })
}

/// The names accepted by [`by_name`], in the order of [`all`].
pub const NAMES: [&str; 11] = [
    "branin",
    "goldstein_price",
    "six_hump_camel",
    "shekel5",
    "shekel7",
    "shekel10",
    "hartmann3",
    "hartmann6",
    "rastrigin",
    "rosenbrock",
    "sphere",
];

/// Default dimension of the dimension-free functions (Rastrigin, Rosenbrock, sphere) in
/// [`all`] and [`by_name`].
pub const DEFAULT_DIM: usize = 2;

/// Every benchmark, the dimension-free ones in [`DEFAULT_DIM`] dimensions.
pub fn all() -> Vec<TestFunction> {
    NAMES
        .iter()
        .map(|n| by_name(n).expect("every listed name resolves"))
        .collect()
}

/// The benchmark called `name` (see [`NAMES`]), dimension-free ones in [`DEFAULT_DIM`]
/// dimensions; `None` for an unknown name.
pub fn by_name(name: &str) -> Option<TestFunction> {
    by_name_dim(name, None).ok()
}

/// The benchmark called `name` in `dim` dimensions. `dim = None` takes the function's own
/// dimension ([`DEFAULT_DIM`] for the dimension-free ones); a fixed-dimension function only
/// accepts its own. Errors name `name` or `dim`.
pub fn by_name_dim(name: &str, dim: Option<usize>) -> Result<TestFunction> {
    let fixed = match name {
        "branin" => Some(branin()),
        "goldstein_price" => Some(goldstein_price()),
        "six_hump_camel" => Some(six_hump_camel()),
        "shekel5" => Some(shekel5()),
        "shekel7" => Some(shekel7()),
        "shekel10" => Some(shekel10()),
        "hartmann3" => Some(hartmann3()),
        "hartmann6" => Some(hartmann6()),
        _ => None,
    };
    if let Some(tf) = fixed {
        return match dim {
            Some(d) if d != tf.dim => Err(Error::invalid(
                "dim",
                format!("{name} is {}-dimensional, got dim = {d}", tf.dim),
            )),
            _ => Ok(tf),
        };
    }
    let d = dim.unwrap_or(DEFAULT_DIM);
    match name {
        "rastrigin" => rastrigin(d),
        "rosenbrock" => rosenbrock(d),
        "sphere" => sphere(d),
        _ => Err(Error::invalid(
            "name",
            format!(
                "unknown test function {name:?}; known: {}",
                NAMES.join(", ")
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published optima (Surjanovic & Bingham; Jones et al. 1993), independent of the
    /// constants above.
    #[test]
    fn known_optima_match_published_values() {
        let published = [
            ("branin", 0.397887),
            ("goldstein_price", 3.0),
            ("six_hump_camel", -1.0316),
            ("shekel5", -10.1532),
            ("shekel7", -10.4029),
            ("shekel10", -10.5364),
            ("hartmann3", -3.86278),
            ("hartmann6", -3.32237),
            ("rastrigin", 0.0),
            ("rosenbrock", 0.0),
            ("sphere", 0.0),
        ];
        for (name, fstar) in published {
            let tf = by_name(name).unwrap();
            assert!(
                (tf.f_opt - fstar).abs() < 1e-4,
                "{name}: {} vs {fstar}",
                tf.f_opt
            );
            for x in &tf.x_opt {
                assert_eq!(x.len(), tf.dim);
                let v = tf.value(x).unwrap();
                assert!(
                    (v - tf.f_opt).abs() < 1e-8,
                    "{name} at {x:?}: {v} vs {}",
                    tf.f_opt
                );
                for (xi, &(lo, hi)) in x.iter().zip(&tf.bounds) {
                    assert!(lo <= *xi && *xi <= hi);
                }
            }
        }
    }

    #[test]
    fn registry_resolves_names_and_checks_dimensions() {
        let all = all();
        assert_eq!(all.len(), NAMES.len());
        for (tf, name) in all.iter().zip(NAMES) {
            assert_eq!(tf.name, name);
            assert_eq!(tf.bounds.len(), tf.dim);
        }
        assert_eq!(by_name_dim("rastrigin", Some(7)).unwrap().dim, 7);
        assert_eq!(by_name_dim("hartmann6", Some(6)).unwrap().dim, 6);
        let name_of = |e: Error| match e {
            Error::InvalidArgument { name, .. } => name,
            e => panic!("{e:?}"),
        };
        assert_eq!(
            name_of(by_name_dim("hartmann6", Some(3)).unwrap_err()),
            "dim"
        );
        assert_eq!(
            name_of(by_name_dim("rosenbrock", Some(1)).unwrap_err()),
            "dim"
        );
        assert_eq!(name_of(by_name_dim("nope", None).unwrap_err()), "name");
        assert!(by_name("nope").is_none());
        assert_eq!(name_of(branin().value(&[0.0]).unwrap_err()), "x");
    }
}
