//! The paper's demonstration (Section 3.2): the two legs sinusoidal between `+A` and `-A`, equal
//! and opposite, the torso constant, each sample with independent Gaussian noise.
//!
//! Channels, in this order: left leg, right leg, torso, as absolute angles from the vertical
//! (rad, positive = leaning forward, i.e. the hip ahead of the foot for a leg). The left leg is
//! `A sin(2 pi t / T)`, the right leg its negative; during the left leg's stance it rises from
//! `-A` to `+A`.

use crate::{Error, Result};
use bo_core::rng::Rng;
use std::f64::consts::PI;

/// Settings of a demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoConfig {
    /// Leg amplitude `A` (rad); the paper's is 10 degrees.
    pub amplitude: f64,
    /// Constant torso angle (rad); the paper's is +30 degrees (forward).
    pub torso: f64,
    /// Period `T` (s) of one gait cycle (two steps).
    pub period: f64,
    /// Sample interval (s).
    pub dt: f64,
    /// Number of cycles (the paper's is 10).
    pub cycles: usize,
    /// Standard deviation of the Gaussian noise added to each sample (rad).
    pub noise: f64,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig {
            amplitude: 10f64.to_radians(),
            torso: 30f64.to_radians(),
            period: 1.2,
            dt: 0.01,
            cycles: 10,
            noise: 1f64.to_radians(),
        }
    }
}

/// A demonstration: sample times and, per channel (left leg, right leg, torso), the noisy and
/// the noise-free series (rad), each of length `t.len()`.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Sample times `k dt` (s).
    pub t: Vec<f64>,
    /// Noisy channels `[left, right, torso]`.
    pub noisy: Vec<Vec<f64>>,
    /// Noise-free channels.
    pub clean: Vec<Vec<f64>>,
}

/// Generate the demonstration of `cfg` with noise drawn from `Rng::new(seed)`.
pub fn make_demonstration(cfg: &DemoConfig, seed: u64) -> Result<Demonstration> {
    for (name, v) in [("amplitude", cfg.amplitude), ("torso", cfg.torso)] {
        if !v.is_finite() {
            return Err(Error::invalid(name, format!("must be finite, got {v}")));
        }
    }
    for (name, v) in [("period", cfg.period), ("dt", cfg.dt)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                name,
                format!("must be finite and > 0, got {v}"),
            ));
        }
    }
    if !(cfg.noise.is_finite() && cfg.noise >= 0.0) {
        return Err(Error::invalid(
            "noise",
            format!("must be finite and >= 0, got {}", cfg.noise),
        ));
    }
    if cfg.cycles == 0 {
        return Err(Error::invalid("cycles", "must be >= 1, got 0"));
    }
    let n = (cfg.cycles as f64 * cfg.period / cfg.dt).round() as usize;
    if n < 8 {
        return Err(Error::invalid(
            "dt",
            format!("gives only {n} samples (need >= 8), got {}", cfg.dt),
        ));
    }
    let t: Vec<f64> = (0..n).map(|k| k as f64 * cfg.dt).collect();
    let left: Vec<f64> = t
        .iter()
        .map(|t| cfg.amplitude * (2.0 * PI * t / cfg.period).sin())
        .collect();
    let right: Vec<f64> = left.iter().map(|v| -v).collect();
    let torso = vec![cfg.torso; n];
    let clean = vec![left, right, torso];
    let mut rng = Rng::new(seed);
    let noisy = clean
        .iter()
        .map(|c| c.iter().map(|v| v + cfg.noise * rng.normal()).collect())
        .collect();
    Ok(Demonstration { t, noisy, clean })
}
