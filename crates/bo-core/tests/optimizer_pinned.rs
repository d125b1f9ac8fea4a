//! Determinism contract of the ask/tell loop: short optimizer runs reproduce pinned asks to
//! the last bit. Any change to the kernels, acquisitions, the acquisition search (DIRECT,
//! L-BFGS-B, the duplicate filter), the MAP fit or the output transform that moves a
//! floating-point result shows up here.
//!
//! The literals were produced by this file's `record` function (run it with
//! `cargo test -p bo-core --test optimizer_pinned -- --ignored --nocapture record`), printed
//! with `{:?}` (the shortest decimal that round-trips to the same `f64`), before the kernels,
//! acquisitions and the acquisition search were split into components.

use bo_core::acquisition::Acquisition;
use bo_core::kernel::KernelKind;
use bo_core::optimizer::{Optimizer, OptimizerConfig};
use bo_core::rng::Rng;
use bo_problems::testfns;

/// 15 asks on Branin, seed 0, the default configuration (SE-ARD, GP-UCB, noise estimated).
fn branin_run() -> Vec<(Vec<f64>, f64)> {
    let f = testfns::branin();
    let mut opt = Optimizer::new(OptimizerConfig::new(f.bounds.clone())).unwrap();
    (0..15)
        .map(|_| {
            let s = opt.ask(&[]).unwrap();
            opt.tell(&s.x, f.eval(&s.x)).unwrap();
            (s.x, s.acquisition)
        })
        .collect()
}

/// 15 asks on Branin declared deterministic (min noise variance 1e-14: the duplicate filter
/// and the log-log output transform are active), Matérn-5/2, fixed-kappa UCB, seed 3.
fn branin_deterministic_run() -> Vec<(Vec<f64>, f64)> {
    let f = testfns::branin();
    let mut cfg = OptimizerConfig::new(f.bounds.clone());
    cfg.seed = 3;
    cfg.kernel = KernelKind::Matern52;
    cfg.acquisition = Acquisition::ucb(2.0).unwrap();
    cfg.min_noise_variance = 1e-14;
    let mut opt = Optimizer::new(cfg).unwrap();
    (0..15)
        .map(|_| {
            let s = opt.ask(&[]).unwrap();
            opt.tell(&s.x, f.eval(&s.x)).unwrap();
            (s.x, s.acquisition)
        })
        .collect()
}

/// 15 asks on Hartmann-3 plus Gaussian noise of std 0.1 (drawn from `Rng::new(7)`), seed 0,
/// Matérn-5/2 and EI; ask 12 is made with ask 11 still pending (kriging believer).
fn noisy_3d_run() -> Vec<(Vec<f64>, f64)> {
    let f = testfns::hartmann3();
    let mut cfg = OptimizerConfig::new(f.bounds.clone());
    cfg.kernel = KernelKind::Matern52;
    cfg.acquisition = Acquisition::ei(0.0).unwrap();
    let mut opt = Optimizer::new(cfg).unwrap();
    let mut noise = Rng::new(7);
    let mut asks = Vec::new();
    let mut pending: Option<Vec<f64>> = None;
    for i in 0..15 {
        let s = opt.ask(pending.as_deref().unwrap_or(&[])).unwrap();
        asks.push((s.x.clone(), s.acquisition));
        if i == 10 {
            pending = Some(s.x);
            continue;
        }
        for x in pending.take().into_iter().chain([s.x]) {
            opt.tell(&x, f.eval(&x) + 0.1 * noise.normal()).unwrap();
        }
    }
    asks
}

#[test]
#[ignore = "prints the runs; used to produce the pinned literals"]
fn record() {
    for (name, run) in [
        ("BRANIN", branin_run()),
        ("BRANIN_DETERMINISTIC", branin_deterministic_run()),
        ("NOISY_3D", noisy_3d_run()),
    ] {
        println!(
            "const {name}: [[f64; {}]; {}] = [",
            run[0].0.len(),
            run.len()
        );
        for (x, _) in &run {
            println!("    {x:?},");
        }
        println!("];");
        println!("const {name}_ACQ: [f64; {}] = [", run.len());
        for (_, a) in &run {
            println!("    {a:?},");
        }
        println!("];");
    }
}

// Produced by `record` above from the code before the component split (see the module docs).
const BRANIN: [[f64; 2]; 15] = [
    [3.3417522693184267, 6.463574752792882],
    [-2.121820523685502, 10.956588340705295],
    [5.610037524635139, 8.411522005753644],
    [-0.4782143438010369, 5.483336779530765],
    [-2.566147264852101, 14.834513278566885],
    [-4.762598526722819, 10.399024979026189],
    [-0.037455680069352404, 12.104241378891054],
    [-2.3575199296141895, 5.587741372510682],
    [1.9440344860536687, 2.8264984102265793],
    [3.4467207798463644, 0.19887455139628604],
    [0.3862422205425666, 0.0],
    [3.3804575355184383, 2.8204831222183424],
    [10.0, 0.0],
    [10.0, 5.603457695402422],
    [10.0, 12.293943876644112],
];
const BRANIN_ACQ: [f64; 15] = [
    f64::NAN,
    f64::NAN,
    f64::NAN,
    -2.2384537012712933,
    -1.8761735003658082,
    -2.112523016701286,
    -2.35133415819297,
    -2.1549576742792382,
    -2.1047737707232734,
    -1.912576316089218,
    -1.712831081326388,
    -1.88653196321604,
    -1.7744213402670033,
    -1.8256133090242257,
    -1.8237766250669432,
];
const BRANIN_DETERMINISTIC: [[f64; 2]; 15] = [
    [8.168236321951682, 10.005351372080105],
    [2.4652574198948276, 4.256169283763175],
    [-2.229161837396378, 3.830133413553501],
    [3.8150400576992443, 0.0],
    [2.4004749413005477, 15.0],
    [8.520452618018776, 0.0],
    [5.722524051589074, 3.1571268865427506],
    [1.4730610066094334, 0.0],
    [10.0, 0.0],
    [-5.0, 15.0],
    [2.206771305335492, 7.112119518512863],
    [3.3851374710569715, 2.603907508338431],
    [3.5114932591967047, 4.346906439017058],
    [-5.0, 0.0],
    [-5.0, 9.713331680581458],
];
const BRANIN_DETERMINISTIC_ACQ: [f64; 15] = [
    f64::NAN,
    f64::NAN,
    f64::NAN,
    -2.4654603461195705,
    -2.040501778233011,
    -2.131554563299461,
    -2.100780302340874,
    -2.333671057601485,
    -2.1992030799339917,
    -2.125636573248694,
    -2.198763823173015,
    -2.3087611212741357,
    -1.8149067872109175,
    -1.77625970554626,
    -1.6106398794446946,
];
const NOISY_3D: [[f64; 3]; 15] = [
    [0.5561168179545618, 0.43090498351952544, 0.19187863175429987],
    [0.7304392227136863, 0.707335834975676, 0.5607681337169096],
    [0.2498937089217903, 0.15508621046069915, 0.210663221540063],
    [0.7110247119514324, 0.5560749391670311, 0.07816469982496366],
    [
        0.10178609130983127,
        0.031095534759493126,
        0.25805259414747084,
    ],
    [0.749730360654585, 0.773629816147623, 0.7279576904461034],
    [0.7683900587399508, 0.8336290703900976, 0.8754433949762632],
    [0.6434985699388542, 0.7518059529358128, 0.9034814794552446],
    [0.552227779407015, 0.7098672219434061, 0.9789798661517076],
    [0.676195568660407, 0.6409621790450036, 0.9558532063168291],
    [0.7058699404414236, 0.49138949480555455, 1.0],
    [0.6592277108255928, 0.5764824556961046, 0.8966482364395646],
    [0.623576535939118, 0.5279565771628733, 0.8461387016145591],
    [0.7241988464967485, 0.5544383314166589, 0.8663242789510733],
    [0.6544581112843958, 0.5693347580952343, 0.8741286001793029],
];
const NOISY_3D_ACQ: [f64; 15] = [
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    1.5531411507667263,
    1.5442481676195567,
    1.729441127440934,
    1.9718393891586938,
    1.6402408386454175,
    2.4207682251412077,
    2.3614168788985843,
    2.871344816996972,
    1.380827185216215,
    2.3303066935597894,
    2.884592626987832,
];

/// Bit-for-bit equality of a run with its pinned asks and acquisition values (NaN for the
/// initial design matches NaN).
fn assert_pinned<const D: usize>(name: &str, run: &[(Vec<f64>, f64)], x: &[[f64; D]], acq: &[f64]) {
    assert_eq!(run.len(), x.len(), "{name}: number of asks");
    for (i, ((got_x, got_a), (want_x, want_a))) in run.iter().zip(x.iter().zip(acq)).enumerate() {
        let same_x = got_x
            .iter()
            .zip(want_x)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same_x, "{name}, ask {i}: x = {got_x:?}, pinned {want_x:?}");
        let same_a = got_a.to_bits() == want_a.to_bits() || (got_a.is_nan() && want_a.is_nan());
        assert!(
            same_a,
            "{name}, ask {i}: acquisition = {got_a:?}, pinned {want_a:?}"
        );
    }
}

#[test]
fn branin_default_run_reproduces_its_pinned_asks() {
    assert_pinned("branin", &branin_run(), &BRANIN, &BRANIN_ACQ);
}

#[test]
fn deterministic_branin_run_reproduces_its_pinned_asks() {
    assert_pinned(
        "branin (deterministic)",
        &branin_deterministic_run(),
        &BRANIN_DETERMINISTIC,
        &BRANIN_DETERMINISTIC_ACQ,
    );
}

#[test]
fn noisy_3d_run_reproduces_its_pinned_asks() {
    assert_pinned(
        "noisy hartmann-3",
        &noisy_3d_run(),
        &NOISY_3D,
        &NOISY_3D_ACQ,
    );
}
