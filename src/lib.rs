//! # rapier-dem
//!
//! Discrete-element contacts for rounded polygons in Rapier 2D: the Fraige rounded-polygon
//! law of LAMMPS `pair_style body/rounded/polygon`, computed by a standalone f64 kernel
//! ([`kernel`]) that is validated against the LAMMPS 22 Jul 2025 binary, and scene files
//! ([`scene`]) shared by the CLI, the tests and the LAMMPS oracle.
#![warn(missing_docs)]

pub mod cli;
pub mod export;
pub mod kernel;
pub mod lammps_io;
pub mod rapier;
pub mod record;
pub mod scene;
pub mod validation;

// The README's code blocks are compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(all(doctest, feature = "f64"))]
pub struct ReadmeDoctests;
