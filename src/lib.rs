//! # rapier-dem
//!
//! Discrete-element contacts for rounded polygons in Rapier 2D: the Fraige rounded-polygon
//! law of LAMMPS `pair_style body/rounded/polygon`, computed by a standalone f64 kernel
//! ([`kernel`]) that is validated against LAMMPS, a Rapier plugin ([`rapier`]) and Rerun
//! recordings ([`record`]).
//!
//! The layers, lowest first: [`kernel`] (f64 physics, no Rapier type) ← [`rapier`] (the plugin:
//! kernel and Rapier) ← [`record`] (Rerun logging fed plain state structs) ← `app` (scene
//! files, runners, LAMMPS export, the CLI; feature `cli`, on by default). Nothing imports
//! upwards: a Rapier user who takes only the plugin (`default-features = false, features =
//! ["f64"]`) compiles no clap, no serde_json and no scene code.
#![warn(missing_docs)]

#[cfg(feature = "cli")]
pub mod app;
pub mod kernel;
pub mod rapier;
pub mod record;

// The README's code blocks are compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(all(doctest, feature = "f64"))]
pub struct ReadmeDoctests;
