//! Rhythmic motor primitives and the three-link biped of Calandra et al. (2014), Section 3.2.
//!
//! - [`primitive`]: the rhythmic dynamic movement primitive of eq. 11 (phase oscillator,
//!   normalized von Mises basis, fixed-step RK4 rollout) and the imitation error of eq. 12.
//! - [`frequency`]: period, baseline and amplitude of a demonstration by a refined periodogram.
//! - [`lwr`]: the classical fits of the weights (locally weighted regression, global least
//!   squares) from a demonstration.
//! - [`demo`]: the paper's demonstration (two legs sinusoidal, equal and opposite, torso
//!   constant, Gaussian noise).
//! - [`biped`]: the Westervelt/Grizzle three-link biped with torso (swing-phase dynamics, the
//!   5-DOF rigid impact map with leg swap, energy, angular momentum).
//! - [`controller`]: input-output linearization of the two hip torques onto RMP references,
//!   phased by the stance-leg angle.
//! - [`walk`]: a walking episode (steps, falls, recorded trajectories).
//!
//! Angles are in radians, times in seconds, lengths in metres, masses in kilograms.

pub mod biped;
pub mod controller;
pub mod demo;
pub mod frequency;
pub mod lwr;
pub mod primitive;
pub mod walk;

pub use bo_core::{Error, Result};
