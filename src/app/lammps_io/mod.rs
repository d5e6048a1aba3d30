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
//!
//! ```
//! use rapier_dem::app::lammps_io::{import_bodies, read_data, read_input, Positions};
//!
//! let data = read_data(
//!     "two disks\n\n2 atoms\n2 bodies\n1 atom types\n-5 5 xlo xhi\n-5 5 ylo yhi\n\n\
//!      Atoms # body\n\n1 1 1 1.0 0 0 0\n2 1 1 1.0 1.5 0 0\n\n\
//!      Bodies\n\n1 1 10\n1\n0 0 0.125 0 0 0\n0 0 0\n1.0\n\
//!      2 1 10\n1\n0 0 0.125 0 0 0\n0 0 0\n1.0\n",
//!     "data.disks",
//! )
//! .unwrap();
//! let bodies = import_bodies(&data, Positions::AsWritten).unwrap();
//! assert_eq!(bodies[1].center, [1.5, 0.0]);
//! assert_eq!(bodies[1].rounded_radius, 0.5);
//!
//! let script = read_input(
//!     "variable k equal 100\npair_style body/rounded/polygon 0.1 0.1 0.1 0.5 0.5\n\
//!      pair_coeff * * ${k} 2\nrun 10\n",
//!     "in.disks",
//! )
//! .unwrap();
//! assert_eq!(script.pair_coeff_table(1).unwrap()[0].k_n, 100.0);
//! ```

mod convert;
mod data;
mod expr;
mod input;
mod numbers;
mod script;
mod write;

pub use convert::{import_bodies, ConvertError, ImportedBody, Positions};
pub use data::{
    read_data, Atom, Body, BoxBounds, DataError, DataErrorKind, Header, Inertia, LammpsData,
    PLANAR_TOLERANCE, Z_TOLERANCE,
};
pub use input::{
    default_timestep, read_input, read_input_with_vars, AtomStyle, Fix, FixStyle, Gravity,
    GravityDirection, Group, GroupSelection, IdRange, IgnoredCommand, InputError, InputErrorKind,
    InputScript, PairCoeff, PairStyle, Run, Setting, TypePairCoeff, TypeRange, MAX_TYPES_TABLE,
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

/// Checks a data file against the script that reads it: every body's vertex count within the
/// script's `atom_style` Nmin..=Nmax (LAMMPS 22 Jul 2025 crashes on more vertices than Nmax),
/// image flags only in periodic dimensions (LAMMPS resets the others to 0), and
/// `pair_coeff` set for every type pair. Returns what to tell the user.
pub fn check_data_against_input(data: &LammpsData, script: &InputScript) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(style) = &script.atom_style {
        let (lo, hi) = (style.value.nmin as usize, style.value.nmax as usize);
        if let Some(a) = data
            .atoms
            .iter()
            .find(|a| !(lo..=hi).contains(&a.body.vertices.len()))
        {
            out.push(format!(
                "{}:{}: body {} has {} vertices, outside atom_style rounded/polygon {lo} {hi} \
                 ({}:{})",
                data.file,
                a.body.line,
                a.id,
                a.body.vertices.len(),
                script.file,
                style.line
            ));
        }
    }
    if let Some(b) = &script.boundary {
        for (k, axis) in ["x", "y"].into_iter().enumerate() {
            if b.value[k] != "p" {
                if let Some(a) = data.atoms.iter().find(|a| a.image[k] != 0) {
                    out.push(format!(
                        "{}:{}: atom {} has image flag i{axis} = {} but boundary {axis} is `{}` \
                         ({}:{}): LAMMPS resets it to 0",
                        data.file, a.line, a.id, a.image[k], b.value[k], script.file, b.line
                    ));
                }
            }
        }
    }
    if let Err(e) = script.pair_coeff_table(data.header.atom_types) {
        out.push(e.to_string());
    }
    out
}
