//! Conversion of a data file's atoms to neutral 2D body descriptions (centre, body-frame
//! vertices at theta = 0, rounded radius, mass, izz, velocity, omega, type, image flags).
//!
//! What LAMMPS 22 Jul 2025 does with a `Bodies` entry (checked with the binary, see
//! `tests/lammps_io.rs`): it diagonalises the space-frame inertia tensor (Jacobi, principal
//! moments sorted in decreasing order), stores the quaternion of the principal axes and the
//! vertices in that frame, and rotates them back every step. So the body starts with its
//! vertices at the data-file displacements (up to ~1e-16 of rounding), and with ixz = iyz = 0
//! z is a principal axis whose moment is exactly izz: the angular velocity it integrates is
//! lz / izz. A data file therefore has no orientation of its own: the body frame of the scene
//! at theta = 0 is the space frame of the file.

use super::data::LammpsData;

/// Where the centre of an imported body is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Positions {
    /// x, y as written in the Atoms section.
    #[default]
    AsWritten,
    /// x + ix·(xhi - xlo), y + iy·(yhi - ylo): unwrapped by the image flags.
    Unwrapped,
}

/// One body of a data file, in the terms of the project's scene description.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedBody {
    /// LAMMPS atom-ID.
    pub id: u64,
    /// Centre of mass (x, y).
    pub center: [f64; 2],
    /// Vertices relative to the centre in the body frame at theta = 0 (= the data file's
    /// space-frame displacements); `[[0, 0]]` for a disk.
    pub vertices: Vec<[f64; 2]>,
    /// Rounded radius (half the data file's diameter).
    pub rounded_radius: f64,
    /// Mass.
    pub mass: f64,
    /// Moment of inertia about the centre (the tensor's zz component).
    pub izz: f64,
    /// Velocity (vx, vy).
    pub velocity: [f64; 2],
    /// Angular velocity about +z: lz / izz.
    pub omega: f64,
    /// LAMMPS atom type (selects `pair_coeff`).
    pub body_type: u32,
    /// Image flags (ix, iy); 0 when the file has none.
    pub image: [i32; 2],
    /// Line of the atom in the data file.
    pub line: usize,
}

/// Why an atom cannot be converted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: atom {id}: {what} is not finite ({detail})")]
pub struct ConvertError {
    /// Data file name.
    pub file: String,
    /// Line of the atom.
    pub line: usize,
    /// Atom ID.
    pub id: u64,
    /// Which value.
    pub what: &'static str,
    /// How it came about.
    pub detail: String,
}

/// The bodies of `data`, in the order of its Atoms section.
pub fn import_bodies(
    data: &LammpsData,
    positions: Positions,
) -> Result<Vec<ImportedBody>, ConvertError> {
    let b = &data.header.bounds;
    data.atoms
        .iter()
        .map(|a| {
            let err = |what, detail: String| ConvertError {
                file: data.file.clone(),
                line: a.line,
                id: a.id,
                what,
                detail,
            };
            let mut center = [a.position[0], a.position[1]];
            if positions == Positions::Unwrapped {
                for (k, c) in center.iter_mut().enumerate() {
                    *c += f64::from(a.image[k]) * b.length(k);
                }
                if center.iter().any(|c| !c.is_finite()) {
                    return Err(err(
                        "the unwrapped centre",
                        format!("image flags {:?} times the box lengths", &a.image[..2]),
                    ));
                }
            }
            let izz = a.body.inertia.izz;
            let omega = a.angmom[2] / izz;
            if !omega.is_finite() {
                return Err(err("omega", format!("lz {} / izz {izz}", a.angmom[2])));
            }
            let vertices = if a.body.vertices.len() == 1 {
                vec![[0.0, 0.0]]
            } else {
                a.body.vertices.iter().map(|v| [v[0], v[1]]).collect()
            };
            Ok(ImportedBody {
                id: a.id,
                center,
                vertices,
                rounded_radius: 0.5 * a.body.diameter,
                mass: a.mass,
                izz,
                velocity: [a.velocity[0], a.velocity[1]],
                omega,
                body_type: a.atom_type,
                image: [a.image[0], a.image[1]],
                line: a.line,
            })
        })
        .collect()
}
