//! Reading LAMMPS files of a rounded-polygon run: data files of `atom_style body
//! rounded/polygon` ([`read_data`]), the relevant commands of input scripts ([`read_input`]),
//! their conversion to neutral 2D body descriptions ([`import_bodies`]) and a data-file writer
//! ([`write_data`]).
//!
//! The readers take text (the caller reads the files) and a file name for messages; every
//! error names the file, the line and what is wrong, and no input makes them panic. What
//! LAMMPS 22 Jul 2025 would do differently with an accepted file, or values that are dropped,
//! are listed as [`Warning`]s. Nothing here depends on the scene types: glue code maps an
//! [`ImportedBody`] and an [`InputScript`] to a scene.

mod convert;
mod data;
mod expr;
mod numbers;
mod script;
mod write;

pub use convert::{import_bodies, ConvertError, ImportedBody, Positions};
pub use data::{
    read_data, Atom, Body, BoxBounds, DataError, DataErrorKind, Header, Inertia, LammpsData,
    PLANAR_TOLERANCE, Z_TOLERANCE,
};
pub use write::write_data;

/// Something a reader accepted but the caller may want to report: a difference from what
/// LAMMPS 22 Jul 2025 does with the file, or a value that is dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// File name.
    pub file: String,
    /// Line (1-based).
    pub line: usize,
    /// What to tell the user.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: warning: {}", self.file, self.line, self.message)
    }
}

