//! The application (feature `cli`): scene files, the runners that turn a scene into a kernel or
//! Rapier run and its snapshots, LAMMPS export, and the verbs of the command-line tool. Nothing
//! below this layer (kernel, plugin, recorder) depends on it.

pub mod checkpoint;
pub mod cli;
pub mod export;
pub mod import;
pub mod lammps_io;
#[cfg(feature = "rerun")]
pub mod record;
pub mod run;
pub mod scene;
pub mod sequence;
pub mod soak;

#[cfg(feature = "f64")]
pub mod rapier_f64;

#[cfg(feature = "f32")]
pub mod rapier_f32;
