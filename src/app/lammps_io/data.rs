//! `read_data`: LAMMPS data files of `atom_style body rounded/polygon` (header, `Atoms`,
//! `Bodies`, `Velocities`).
//!
//! The layout is LAMMPS 22 Jul 2025's (checked against the binary):
//! - the first line is a title; header lines follow (`#` starts a comment, blank lines are
//!   skipped); the first line that is not a header line starts the sections;
//! - `Atoms` lines are `atom-ID atom-type bodyflag mass x y z [ix iy iz]` (all lines with or all
//!   without image flags); `Velocities` lines are `atom-ID vx vy vz lx ly lz`, `l` being the
//!   angular momentum; a `Bodies` entry is `atom-ID Ninteger Ndouble` then the integer values
//!   (`N`, the vertex count) then the double values (`ixx iyy izz ixy ixz iyz`, the 3·N vertex
//!   displacements from the centre of mass, all in the space frame, then the rounded
//!   *diameter*), each group a whitespace stream over as many lines as needed that ends at the
//!   end of a line;
//! - a section keyword may carry a style comment (`Atoms # body`); LAMMPS discards the line
//!   after a keyword (normally blank).
//!
//! This reader accepts a little more than LAMMPS and says so in [`LammpsData::warnings`]:
//! sections in any order (LAMMPS wants `Atoms` before `Velocities` and `Bodies`), blank and
//! comment lines inside sections and comments after body values (LAMMPS fails on them), and a
//! data line right after a keyword (LAMMPS would drop it). It refuses what the project cannot
//! represent: point particles (bodyflag 0), a non-zero z, 3D inertia (ixz, iyz) or vertices
//! (z), tilted boxes, and every section and header count other than those above.

use std::collections::HashMap;

use super::numbers::{is_float_syntax, parse_count, parse_float, parse_int};
use super::Warning;

/// Relative size below which ixz, iyz and vertex z components count as rounding noise (LAMMPS
/// `write_data` writes ~1e-16 there after its principal-axes round trip).
pub const PLANAR_TOLERANCE: f64 = 1e-10;

/// LAMMPS's limit on |z| of an atom in a 2D data file (`Read_data atom z coord is non-zero`).
pub const Z_TOLERANCE: f64 = 1e-12;

/// The box (LAMMPS default -0.5..0.5 on an axis the header does not give).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxBounds {
    /// xlo, ylo, zlo.
    pub lo: [f64; 3],
    /// xhi, yhi, zhi.
    pub hi: [f64; 3],
}

impl BoxBounds {
    /// hi - lo on `axis` (0 = x, 1 = y, 2 = z).
    pub fn length(&self, axis: usize) -> f64 {
        self.hi[axis] - self.lo[axis]
    }
}

/// The header values.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// `N atoms`.
    pub atoms: u64,
    /// `N bodies`.
    pub bodies: u64,
    /// `N atom types`.
    pub atom_types: u32,
    /// The box.
    pub bounds: BoxBounds,
    /// Line of `N atoms`, if present.
    pub atoms_line: Option<usize>,
    /// Line of `N bodies`, if present.
    pub bodies_line: Option<usize>,
}

/// The inertia tensor of a `Bodies` entry, in the space frame, about the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// ixx.
    pub ixx: f64,
    /// iyy.
    pub iyy: f64,
    /// izz: the moment LAMMPS integrates a 2D body's rotation with.
    pub izz: f64,
    /// ixy.
    pub ixy: f64,
    /// ixz (0 for a 2D body).
    pub ixz: f64,
    /// iyz (0 for a 2D body).
    pub iyz: f64,
}

/// One `Bodies` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Inertia tensor.
    pub inertia: Inertia,
    /// Vertex displacements from the centre of mass, space frame (x, y, z) as written.
    pub vertices: Vec<[f64; 3]>,
    /// The rounded diameter (twice the rounded radius).
    pub diameter: f64,
    /// Line of the entry's `atom-ID Ninteger Ndouble` header.
    pub line: usize,
}

/// One atom (a body particle) with its body and velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    /// atom-ID.
    pub id: u64,
    /// atom-type (1..=atom types).
    pub atom_type: u32,
    /// Mass.
    pub mass: f64,
    /// Centre of mass (x, y, z) as written (z = 0).
    pub position: [f64; 3],
    /// Image flags (0 when the file has none).
    pub image: [i32; 3],
    /// Velocity (0 without a Velocities section).
    pub velocity: [f64; 3],
    /// Angular momentum (0 without a Velocities section).
    pub angmom: [f64; 3],
    /// The body.
    pub body: Body,
    /// Line in the Atoms section.
    pub line: usize,
    /// Line in the Velocities section, if any.
    pub velocity_line: Option<usize>,
}

/// A data file of `atom_style body rounded/polygon`.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsData {
    /// File name used in messages.
    pub file: String,
    /// The title (first line).
    pub title: String,
    /// Header values.
    pub header: Header,
    /// The atoms in the order of the Atoms section (LAMMPS's initial local order).
    pub atoms: Vec<Atom>,
    /// Whether the Atoms lines carry image flags.
    pub image_flags: bool,
    /// Whether the file has a Velocities section.
    pub velocities: bool,
    /// What LAMMPS would do differently, or values that are dropped.
    pub warnings: Vec<Warning>,
}

impl LammpsData {
    /// The atom with ID `id`.
    pub fn atom(&self, id: u64) -> Option<&Atom> {
        self.atoms.iter().find(|a| a.id == id)
    }
}

/// Why a data file cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {kind}")]
pub struct DataError {
    /// File name.
    pub file: String,
    /// Line (1-based).
    pub line: usize,
    /// What is wrong.
    pub kind: DataErrorKind,
}

/// What is wrong in a data file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataErrorKind {
    /// The file is empty.
    #[error("empty file (a data file starts with a title line)")]
    Empty,
    /// A header line this reader does not know.
    #[error("unknown header line `{0}` (known: N atoms, N bodies, N atom types, lo hi xlo xhi, ylo yhi, zlo zhi, and zero bond/angle/dihedral/improper counts)")]
    UnknownHeader(String),
    /// A header line that is refused.
    #[error("header `{text}`: {reason}")]
    RefusedHeader {
        /// The line.
        text: String,
        /// Why.
        reason: String,
    },
    /// A header keyword given twice.
    #[error("header `{keyword}` given twice (first at line {first_line})")]
    DuplicateHeader {
        /// Keyword.
        keyword: String,
        /// Line of the first one.
        first_line: usize,
    },
    /// A header value that is not a number of the right kind.
    #[error("header `{text}`: {what} must be {expected}")]
    BadHeaderValue {
        /// The line.
        text: String,
        /// Which value.
        what: String,
        /// The expected form.
        expected: &'static str,
    },
    /// A box with lo >= hi.
    #[error("box {axis}lo {lo} is not below {axis}hi {hi}")]
    BadBox {
        /// Axis letter.
        axis: char,
        /// lo.
        lo: f64,
        /// hi.
        hi: f64,
    },
    /// A section keyword this reader does not know.
    #[error("unknown section `{0}` (a body data file has Atoms, Bodies and Velocities)")]
    UnknownSection(String),
    /// A known section that is not supported.
    #[error("section `{name}`: {reason}")]
    UnsupportedSection {
        /// Section.
        name: String,
        /// Why.
        reason: String,
    },
    /// A section given twice.
    #[error("section `{name}` given twice (first at line {first_line})")]
    DuplicateSection {
        /// Section.
        name: String,
        /// Line of the first one.
        first_line: usize,
    },
    /// `Atoms # style` with another style than body.
    #[error("Atoms section of style `{0}`: only atom_style body (rounded/polygon) is read")]
    AtomStyle(String),
    /// A data line where a section keyword was expected.
    #[error("`{found}` where a section keyword was expected{hint}")]
    ExpectedSection {
        /// The line.
        found: String,
        /// What probably went wrong.
        hint: String,
    },
    /// A section ended (end of file or a new keyword) before its count was reached.
    #[error("the {section} section ends here after {got} of {expected} {unit}{hint}")]
    SectionTooShort {
        /// Section.
        section: &'static str,
        /// Entries read.
        got: u64,
        /// Entries expected.
        expected: u64,
        /// "atoms", "bodies", ...
        unit: &'static str,
        /// Where the count comes from.
        hint: String,
    },
    /// A line with the wrong number of values.
    #[error("{section} line has {got} values, expected {expected}")]
    ColumnCount {
        /// Section.
        section: &'static str,
        /// Values found.
        got: usize,
        /// What was expected.
        expected: String,
    },
    /// A value that is not a number of the right kind.
    #[error("{section}: {what}: expected {expected}, got `{word}`")]
    BadValue {
        /// Section.
        section: &'static str,
        /// Which value.
        what: String,
        /// The expected form.
        expected: &'static str,
        /// The word.
        word: String,
    },
    /// An atom ID given twice in a section.
    #[error("{section}: atom {id} given twice (first at line {first_line})")]
    DuplicateId {
        /// Section.
        section: &'static str,
        /// Atom ID.
        id: u64,
        /// Line of the first one.
        first_line: usize,
    },
    /// An atom ID not in the Atoms section.
    #[error("{section}: atom {id} is not in the Atoms section")]
    UnknownAtom {
        /// Section.
        section: &'static str,
        /// Atom ID.
        id: u64,
    },
    /// An atom type outside 1..=atom types.
    #[error("atom {id}: type {atom_type} is outside 1..={ntypes} (header `atom types`)")]
    AtomType {
        /// Atom ID.
        id: u64,
        /// Its type.
        atom_type: i64,
        /// Number of types.
        ntypes: u32,
    },
    /// bodyflag 0: a point particle.
    #[error("atom {0}: bodyflag 0 (a point particle) is not supported: every atom must be a rounded-polygon body")]
    PointParticle(u64),
    /// bodyflag other than 0 or 1.
    #[error("atom {id}: bodyflag {flag} (must be 1)")]
    BodyFlag {
        /// Atom ID.
        id: u64,
        /// Its flag.
        flag: i64,
    },
    /// A mass <= 0.
    #[error("atom {id}: mass {mass} must be > 0")]
    Mass {
        /// Atom ID.
        id: u64,
        /// Its mass.
        mass: f64,
    },
    /// z or the z image flag not zero in a 2D file.
    #[error("atom {id}: {what} = {value} must be 0 in a 2D data file")]
    NotPlanar {
        /// Atom ID.
        id: u64,
        /// "z" or "iz".
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// `bodies` in the header differs from the number of body atoms.
    #[error(
        "the header says {header} bodies, the Atoms section has {atoms} atoms with bodyflag 1"
    )]
    BodyCount {
        /// From the header.
        header: u64,
        /// From the Atoms section.
        atoms: u64,
    },
    /// A required section is missing.
    #[error("no {section} section for the header's {count} {unit}")]
    MissingSection {
        /// Section.
        section: &'static str,
        /// Count.
        count: u64,
        /// Unit.
        unit: &'static str,
    },
    /// An atom has no Bodies entry.
    #[error("atom {0} has no Bodies entry")]
    MissingBody(u64),
    /// Ninteger is not 1.
    #[error("body {id}: Ninteger = {ninteger}, a rounded polygon has exactly 1 integer (N, the vertex count)")]
    BodyIntegers {
        /// Atom ID.
        id: u64,
        /// Ninteger.
        ninteger: u64,
    },
    /// N < 1.
    #[error("body {id}: N = {n} vertices (must be >= 1)")]
    VertexCount {
        /// Atom ID.
        id: u64,
        /// N.
        n: i64,
    },
    /// Ndouble is not 6 + 3N + 1.
    #[error("body {id}: Ndouble = {got}, but N = {n} vertices need 6 + 3·{n} + 1 = {expected} (inertia, vertices, diameter)")]
    DoubleCount {
        /// Atom ID.
        id: u64,
        /// N.
        n: u64,
        /// 6 + 3N + 1.
        expected: u64,
        /// Ndouble.
        got: u64,
    },
    /// A body value line that holds more values than remained.
    #[error("body {id}: this line has {got} {group} values where {remaining} remained (each group must end at the end of a line, as LAMMPS reads it)")]
    TooManyValues {
        /// Atom ID.
        id: u64,
        /// "integer" or "double".
        group: &'static str,
        /// Values on the line.
        got: usize,
        /// Values that remained.
        remaining: u64,
    },
    /// A body's values stop before their count.
    #[error("body {id}: its {group} values stop after {got} of {expected} (end of file or a new section)")]
    TruncatedBody {
        /// Atom ID.
        id: u64,
        /// "integer" or "double".
        group: &'static str,
        /// Values read.
        got: u64,
        /// Values expected.
        expected: u64,
    },
    /// ixz or iyz not zero.
    #[error("body {id}: inertia ixz = {ixz}, iyz = {iyz}: a 2D body needs z as a principal axis (both 0)")]
    Inertia3d {
        /// Atom ID.
        id: u64,
        /// ixz.
        ixz: f64,
        /// iyz.
        iyz: f64,
    },
    /// izz unusable.
    #[error("body {id}: izz = {izz}: {reason}")]
    Izz {
        /// Atom ID.
        id: u64,
        /// izz.
        izz: f64,
        /// Why.
        reason: &'static str,
    },
    /// A vertex with z != 0.
    #[error("body {id}: vertex {index} has z = {z} (a 2D body has z = 0)")]
    VertexZ {
        /// Atom ID.
        id: u64,
        /// Vertex index (0-based).
        index: usize,
        /// z.
        z: f64,
    },
    /// A disk vertex off the centre.
    #[error(
        "body {id}: the single vertex of a disk must be at the centre (0 0 0), got ({x}, {y})"
    )]
    DiskVertex {
        /// Atom ID.
        id: u64,
        /// x.
        x: f64,
        /// y.
        y: f64,
    },
    /// A negative diameter.
    #[error("body {id}: rounded diameter {diameter} must be >= 0")]
    Diameter {
        /// Atom ID.
        id: u64,
        /// The diameter.
        diameter: f64,
    },
}

const SUPPORTED_SECTIONS: &[&str] = &["Atoms", "Velocities", "Bodies"];

const OTHER_SECTIONS: &[&str] = &[
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "BondBond Coeffs",
    "BondAngle Coeffs",
    "MiddleBondTorsion Coeffs",
    "EndBondTorsion Coeffs",
    "AngleTorsion Coeffs",
    "AngleAngleTorsion Coeffs",
    "BondBond13 Coeffs",
    "AngleAngle Coeffs",
    "UreyBradley Coeffs",
    "Atom Type Labels",
    "Bond Type Labels",
    "Angle Type Labels",
    "Dihedral Type Labels",
    "Improper Type Labels",
];

/// The data part of a line (before `#`) and whether a comment followed.
fn split_comment(line: &str) -> (&str, Option<&str>) {
    match line.find('#') {
        Some(k) => (&line[..k], Some(&line[k + 1..])),
        None => (line, None),
    }
}

/// Whether a line holds nothing but white space and comments.
fn is_blank(line: &str) -> bool {
    split_comment(line).0.trim().is_empty()
}

/// Whether a line looks like a section keyword rather than data (data starts with a number).
fn looks_like_keyword(content: &str) -> bool {
    content
        .trim_start()
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic())
}

/// One value of a body's stream, with the line it is on.
struct Token<'a> {
    line: usize,
    word: &'a str,
}

struct Parser<'a> {
    file: String,
    lines: Vec<&'a str>,
    pos: usize,
    warnings: Vec<Warning>,
}

type Res<T> = Result<T, DataError>;

impl<'a> Parser<'a> {
    fn err(&self, line: usize, kind: DataErrorKind) -> DataError {
        DataError {
            file: self.file.clone(),
            line,
            kind,
        }
    }

    fn warn(&mut self, line: usize, message: String) {
        self.warnings.push(Warning {
            file: self.file.clone(),
            line,
            message,
        });
    }

    /// The 1-based number of the current line.
    fn line_no(&self) -> usize {
        self.pos + 1
    }

    /// The last line number of the file (for end-of-file errors).
    fn last_line(&self) -> usize {
        self.lines.len().max(1)
    }

    fn header(&mut self) -> Res<Header> {
        let mut h = Header {
            atoms: 0,
            bodies: 0,
            atom_types: 0,
            bounds: BoxBounds {
                lo: [-0.5; 3],
                hi: [0.5; 3],
            },
            atoms_line: None,
            bodies_line: None,
        };
        let mut seen: HashMap<String, usize> = HashMap::new();
        while self.pos < self.lines.len() {
            let raw = self.lines[self.pos];
            let line = self.line_no();
            let content = split_comment(raw).0.trim();
            if content.is_empty() {
                self.pos += 1;
                continue;
            }
            let words: Vec<&str> = content.split_whitespace().collect();
            if !is_float_syntax(words[0]) {
                break; // the first section keyword
            }
            let text = content.to_string();
            let keyword = words
                .iter()
                .filter(|w| !is_float_syntax(w))
                .copied()
                .collect::<Vec<_>>()
                .join(" ");
            if let Some(&first_line) = seen.get(&keyword) {
                return Err(self.err(
                    line,
                    DataErrorKind::DuplicateHeader {
                        keyword,
                        first_line,
                    },
                ));
            }
            let count = |what: &str| -> Res<u64> {
                parse_count(words[0]).ok_or_else(|| {
                    self.err(
                        line,
                        DataErrorKind::BadHeaderValue {
                            text: text.clone(),
                            what: what.to_string(),
                            expected: "a count (digits only)",
                        },
                    )
                })
            };
            let float = |k: usize, what: &str| -> Res<f64> {
                parse_float(words[k]).ok_or_else(|| {
                    self.err(
                        line,
                        DataErrorKind::BadHeaderValue {
                            text: text.clone(),
                            what: what.to_string(),
                            expected: "a finite number",
                        },
                    )
                })
            };
            let refused = |reason: &str| {
                self.err(
                    line,
                    DataErrorKind::RefusedHeader {
                        text: text.clone(),
                        reason: reason.to_string(),
                    },
                )
            };
            let rest: Vec<&str> = words[1..].to_vec();
            match rest.as_slice() {
                ["atoms"] => {
                    h.atoms = count("the atom count")?;
                    h.atoms_line = Some(line);
                }
                ["bodies"] => {
                    h.bodies = count("the body count")?;
                    h.bodies_line = Some(line);
                }
                ["atom", "types"] => {
                    let n = count("the number of atom types")?;
                    h.atom_types = u32::try_from(n)
                        .ok()
                        .filter(|&n| n <= i32::MAX as u32)
                        .ok_or_else(|| refused("too many atom types"))?;
                }
                ["bonds" | "angles" | "dihedrals" | "impropers"]
                | ["bond" | "angle" | "dihedral" | "improper", "types"]
                | ["extra", "bond" | "angle" | "dihedral" | "improper" | "special", "per", "atom"] => {
                    if count("the count")? != 0 {
                        return Err(refused("atom_style body has no molecular topology"));
                    }
                }
                ["ellipsoids" | "lines" | "triangles"] => {
                    return Err(refused("not allowed with atom_style body"));
                }
                [_, axis @ ("xlo" | "ylo" | "zlo"), hi_kw] if words.len() == 4 => {
                    let a = match *axis {
                        "xlo" => 0,
                        "ylo" => 1,
                        _ => 2,
                    };
                    let want = ["xhi", "yhi", "zhi"][a];
                    if *hi_kw != want {
                        return Err(self.err(line, DataErrorKind::UnknownHeader(text)));
                    }
                    let lo = float(0, axis)?;
                    let hi = float(1, want)?;
                    if lo >= hi {
                        return Err(self.err(
                            line,
                            DataErrorKind::BadBox {
                                axis: ['x', 'y', 'z'][a],
                                lo,
                                hi,
                            },
                        ));
                    }
                    if !(hi - lo).is_finite() {
                        return Err(refused("the box length is not finite"));
                    }
                    h.bounds.lo[a] = lo;
                    h.bounds.hi[a] = hi;
                }
                [_, _, "xy", "xz", "yz"] => {
                    let tilt = [float(0, "xy")?, float(1, "xz")?, float(2, "yz")?];
                    if tilt.iter().any(|&t| t != 0.0) {
                        return Err(refused("a triclinic (tilted) box is not supported"));
                    }
                    self.warn(
                        line,
                        "zero tilt factors: LAMMPS makes the box triclinic, this reader treats it \
                         as orthogonal"
                            .into(),
                    );
                }
                _ => return Err(self.err(line, DataErrorKind::UnknownHeader(text))),
            }
            seen.insert(keyword, line);
            self.pos += 1;
        }
        Ok(h)
    }

    /// Skips blank and comment lines; true if a line remains.
    fn skip_blank(&mut self) -> bool {
        while self.pos < self.lines.len() && is_blank(self.lines[self.pos]) {
            self.pos += 1;
        }
        self.pos < self.lines.len()
    }

    /// Warns if the line after a section keyword holds data (LAMMPS discards that line).
    fn after_keyword(&mut self, name: &str) {
        if self.pos >= self.lines.len() {
            return;
        }
        let next = self.lines[self.pos];
        if is_blank(next) {
            self.pos += 1;
            return;
        }
        let line = self.line_no();
        let shown = split_comment(next).0.trim().to_string();
        self.warn(
            line,
            format!(
                "the line after `{name}` is not blank: LAMMPS discards that line (`{shown}`), \
                 this reader reads it"
            ),
        );
    }

    /// The next non-blank line of a section: its number, its words and whether it had a
    /// comment. `None` at the end of the file or at a section keyword.
    fn entry(
        &mut self,
        section: &str,
        inner_blank: &mut bool,
    ) -> Option<(usize, Vec<&'a str>, bool)> {
        loop {
            if self.pos >= self.lines.len() {
                return None;
            }
            let raw = self.lines[self.pos];
            let (content, comment) = split_comment(raw);
            if content.trim().is_empty() {
                if !*inner_blank {
                    *inner_blank = true;
                    let line = self.line_no();
                    self.warn(
                        line,
                        format!(
                            "blank or comment line inside the {section} section: LAMMPS counts \
                             it as an entry and fails"
                        ),
                    );
                }
                self.pos += 1;
                continue;
            }
            if looks_like_keyword(content) {
                return None;
            }
            let line = self.line_no();
            self.pos += 1;
            return Some((
                line,
                content.split_whitespace().collect(),
                comment.is_some(),
            ));
        }
    }

    fn too_short(
        &self,
        section: &'static str,
        got: u64,
        expected: u64,
        unit: &'static str,
        hint: String,
    ) -> DataError {
        let line = if self.pos < self.lines.len() {
            self.line_no()
        } else {
            self.last_line()
        };
        self.err(
            line,
            DataErrorKind::SectionTooShort {
                section,
                got,
                expected,
                unit,
                hint,
            },
        )
    }
}

fn count_hint(header_line: Option<usize>, unit: &str) -> String {
    match header_line {
        Some(l) => format!(" (count from the header's `{unit}` at line {l})"),
        None => format!(" (the header has no `{unit}` line)"),
    }
}

struct RawAtom {
    id: u64,
    atom_type: u32,
    mass: f64,
    position: [f64; 3],
    image: [i32; 3],
    line: usize,
}

struct RawVel {
    v: [f64; 3],
    l: [f64; 3],
    line: usize,
}

/// Reads a data file of `atom_style body rounded/polygon`. `file_name` is used in messages only.
pub fn read_data(text: &str, file_name: &str) -> Result<LammpsData, DataError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut p = Parser {
        file: file_name.to_string(),
        lines: text.lines().collect(),
        pos: 0,
        warnings: Vec::new(),
    };
    if p.lines.is_empty() {
        return Err(p.err(1, DataErrorKind::Empty));
    }
    let title = p.lines[0].trim().to_string();
    p.pos = 1;
    let header = p.header()?;

    let mut atoms: Vec<RawAtom> = Vec::new();
    let mut atom_index: HashMap<u64, usize> = HashMap::new();
    let mut bodies: HashMap<u64, Body> = HashMap::new();
    let mut vels: HashMap<u64, RawVel> = HashMap::new();
    let mut section_lines: HashMap<&'static str, usize> = HashMap::new();
    let mut image_flags: Option<bool> = None;
    let mut last_section: Option<(&'static str, u64, Option<usize>, &'static str)> = None;

    while p.skip_blank() {
        let line = p.line_no();
        let raw = p.lines[p.pos];
        let (content, style) = split_comment(raw);
        let keyword = content.trim();
        let Some(&name) = SUPPORTED_SECTIONS.iter().find(|&&s| s == keyword) else {
            if OTHER_SECTIONS.contains(&keyword) {
                let reason = if keyword == "Masses" {
                    "atom_style body takes the mass of each atom from the Atoms section (LAMMPS refuses Masses too)"
                } else {
                    "not supported for atom_style body rounded/polygon by this reader"
                };
                return Err(p.err(
                    line,
                    DataErrorKind::UnsupportedSection {
                        name: keyword.to_string(),
                        reason: reason.to_string(),
                    },
                ));
            }
            if looks_like_keyword(keyword) {
                return Err(p.err(line, DataErrorKind::UnknownSection(keyword.to_string())));
            }
            let hint = match last_section {
                Some((s, n, hl, unit)) => format!(
                    ": the {s} section has more lines than its {n} {unit}{}",
                    count_hint(hl, unit)
                ),
                None => String::new(),
            };
            return Err(p.err(
                line,
                DataErrorKind::ExpectedSection {
                    found: keyword.to_string(),
                    hint,
                },
            ));
        };
        if let Some(&first_line) = section_lines.get(name) {
            return Err(p.err(
                line,
                DataErrorKind::DuplicateSection {
                    name: name.to_string(),
                    first_line,
                },
            ));
        }
        if name != "Atoms" && !section_lines.contains_key("Atoms") {
            p.warn(
                line,
                format!(
                    "{name} before Atoms: LAMMPS refuses this order (\"Must read Atoms before \
                     {name}\")"
                ),
            );
        }
        section_lines.insert(name, line);
        p.pos += 1;
        p.after_keyword(name);
        let mut inner_blank = false;
        match name {
            "Atoms" => {
                if let Some(style) = style.map(str::trim).filter(|s| !s.is_empty()) {
                    if style.split_whitespace().next() != Some("body") {
                        return Err(p.err(line, DataErrorKind::AtomStyle(style.to_string())));
                    }
                }
                last_section = Some(("Atoms", header.atoms, header.atoms_line, "atoms"));
                for k in 0..header.atoms {
                    let Some((l, w, _)) = p.entry("Atoms", &mut inner_blank) else {
                        return Err(p.too_short(
                            "Atoms",
                            k,
                            header.atoms,
                            "atoms",
                            count_hint(header.atoms_line, "atoms"),
                        ));
                    };
                    let a = parse_atom(&p, l, &w, &header, &mut image_flags)?;
                    if let Some(&first) = atom_index.get(&a.id) {
                        return Err(p.err(
                            l,
                            DataErrorKind::DuplicateId {
                                section: "Atoms",
                                id: a.id,
                                first_line: atoms[first].line,
                            },
                        ));
                    }
                    atom_index.insert(a.id, atoms.len());
                    atoms.push(a);
                }
            }
            "Velocities" => {
                last_section = Some(("Velocities", header.atoms, header.atoms_line, "atoms"));
                for k in 0..header.atoms {
                    let Some((l, w, _)) = p.entry("Velocities", &mut inner_blank) else {
                        return Err(p.too_short(
                            "Velocities",
                            k,
                            header.atoms,
                            "atoms",
                            count_hint(header.atoms_line, "atoms"),
                        ));
                    };
                    let (id, v) = parse_velocity(&p, l, &w)?;
                    if let Some(first) = vels.get(&id) {
                        return Err(p.err(
                            l,
                            DataErrorKind::DuplicateId {
                                section: "Velocities",
                                id,
                                first_line: first.line,
                            },
                        ));
                    }
                    vels.insert(id, v);
                }
            }
            _ => {
                last_section = Some(("Bodies", header.bodies, header.bodies_line, "bodies"));
                for k in 0..header.bodies {
                    let Some((id, body)) = parse_body(&mut p, &mut inner_blank)? else {
                        return Err(p.too_short(
                            "Bodies",
                            k,
                            header.bodies,
                            "bodies",
                            count_hint(header.bodies_line, "bodies"),
                        ));
                    };
                    if let Some(first) = bodies.get(&id) {
                        return Err(p.err(
                            body.line,
                            DataErrorKind::DuplicateId {
                                section: "Bodies",
                                id,
                                first_line: first.line,
                            },
                        ));
                    }
                    bodies.insert(id, body);
                }
            }
        }
    }

    // ---- cross-section checks
    let header_line = |l: Option<usize>| l.unwrap_or(1);
    if header.atoms > 0 && !section_lines.contains_key("Atoms") {
        return Err(p.err(
            header_line(header.atoms_line),
            DataErrorKind::MissingSection {
                section: "Atoms",
                count: header.atoms,
                unit: "atoms",
            },
        ));
    }
    if header.bodies > 0 && !section_lines.contains_key("Bodies") {
        return Err(p.err(
            header_line(header.bodies_line),
            DataErrorKind::MissingSection {
                section: "Bodies",
                count: header.bodies,
                unit: "bodies",
            },
        ));
    }
    if header.bodies != atoms.len() as u64 {
        return Err(p.err(
            header_line(header.bodies_line),
            DataErrorKind::BodyCount {
                header: header.bodies,
                atoms: atoms.len() as u64,
            },
        ));
    }
    let mut body_ids: Vec<(&u64, &Body)> = bodies.iter().collect();
    body_ids.sort_by_key(|(_, b)| b.line);
    for (&id, b) in body_ids {
        if !atom_index.contains_key(&id) {
            return Err(p.err(
                b.line,
                DataErrorKind::UnknownAtom {
                    section: "Bodies",
                    id,
                },
            ));
        }
    }
    let mut vel_ids: Vec<(&u64, &RawVel)> = vels.iter().collect();
    vel_ids.sort_by_key(|(_, v)| v.line);
    for (&id, v) in vel_ids {
        if !atom_index.contains_key(&id) {
            return Err(p.err(
                v.line,
                DataErrorKind::UnknownAtom {
                    section: "Velocities",
                    id,
                },
            ));
        }
    }

    let mut dropped: [(usize, Option<usize>); 3] = [(0, None); 3];
    let mut out = Vec::with_capacity(atoms.len());
    for a in atoms {
        let Some(body) = bodies.remove(&a.id) else {
            return Err(p.err(a.line, DataErrorKind::MissingBody(a.id)));
        };
        let (velocity, angmom, velocity_line) = match vels.get(&a.id) {
            Some(v) => (v.v, v.l, Some(v.line)),
            None => ([0.0; 3], [0.0; 3], None),
        };
        for (k, value) in [velocity[2], angmom[0], angmom[1]].into_iter().enumerate() {
            if value != 0.0 {
                dropped[k].0 += 1;
                dropped[k].1.get_or_insert(velocity_line.unwrap_or(a.line));
            }
        }
        out.push(Atom {
            id: a.id,
            atom_type: a.atom_type,
            mass: a.mass,
            position: a.position,
            image: a.image,
            velocity,
            angmom,
            body,
            line: a.line,
            velocity_line,
        });
    }
    for ((n, first), what) in dropped.into_iter().zip(["vz", "lx", "ly"]) {
        if let Some(line) = first {
            p.warn(
                line,
                format!(
                    "{n} atom(s) with a non-zero {what} (first here): a 2D run (fix enforce2d) \
                     zeroes it; dropped"
                ),
            );
        }
    }
    // Atoms outside the box: LAMMPS wraps them in periodic dimensions, loses them otherwise.
    if let Some(a) = out.iter().find(|a| {
        (0..2).any(|k| a.position[k] < header.bounds.lo[k] || a.position[k] >= header.bounds.hi[k])
    }) {
        let line = a.line;
        p.warn(
            line,
            format!(
                "atom {} lies outside the box: LAMMPS wraps it into the box where the boundary \
                 is periodic (changing its image flag) and loses it where it is not",
                a.id
            ),
        );
    }
    if !(header.bounds.lo[2] <= 0.0 && 0.0 < header.bounds.hi[2]) {
        p.warn(
            1,
            format!(
                "the z range {} {} does not contain z = 0",
                header.bounds.lo[2], header.bounds.hi[2]
            ),
        );
    }

    Ok(LammpsData {
        file: file_name.to_string(),
        title,
        header,
        atoms: out,
        image_flags: image_flags.unwrap_or(false),
        velocities: section_lines.contains_key("Velocities"),
        warnings: p.warnings,
    })
}

fn parse_atom(
    p: &Parser<'_>,
    line: usize,
    w: &[&str],
    header: &Header,
    image_flags: &mut Option<bool>,
) -> Res<RawAtom> {
    let e = |kind| p.err(line, kind);
    let has_image = match (w.len(), *image_flags) {
        (7, None | Some(false)) => false,
        (10, None | Some(true)) => true,
        (n, flags) => {
            let expected = match flags {
                None => {
                    "7 (atom-ID atom-type bodyflag mass x y z) or 10 (with ix iy iz)".to_string()
                }
                Some(true) => "10, as the first Atoms line (with image flags)".to_string(),
                Some(false) => "7, as the first Atoms line (without image flags)".to_string(),
            };
            return Err(e(DataErrorKind::ColumnCount {
                section: "Atoms",
                got: n,
                expected,
            }));
        }
    };
    *image_flags = Some(has_image);
    let int = |k: usize, what: &str| -> Res<i64> {
        parse_int(w[k]).ok_or_else(|| {
            e(DataErrorKind::BadValue {
                section: "Atoms",
                what: what.to_string(),
                expected: "an integer",
                word: w[k].to_string(),
            })
        })
    };
    let float = |k: usize, what: &str| -> Res<f64> {
        parse_float(w[k]).ok_or_else(|| {
            e(DataErrorKind::BadValue {
                section: "Atoms",
                what: what.to_string(),
                expected: "a finite number",
                word: w[k].to_string(),
            })
        })
    };
    let id = atom_id(p, line, "Atoms", w[0])?;
    let t = int(1, "atom-type")?;
    if t < 1 || t > i64::from(header.atom_types) {
        return Err(e(DataErrorKind::AtomType {
            id,
            atom_type: t,
            ntypes: header.atom_types,
        }));
    }
    match int(2, "bodyflag")? {
        1 => {}
        0 => return Err(e(DataErrorKind::PointParticle(id))),
        flag => return Err(e(DataErrorKind::BodyFlag { id, flag })),
    }
    let mass = float(3, "mass")?;
    if mass <= 0.0 {
        return Err(e(DataErrorKind::Mass { id, mass }));
    }
    let position = [float(4, "x")?, float(5, "y")?, float(6, "z")?];
    if position[2].abs() > Z_TOLERANCE {
        return Err(e(DataErrorKind::NotPlanar {
            id,
            what: "z",
            value: position[2],
        }));
    }
    let mut image = [0i32; 3];
    if has_image {
        for (k, what) in [(7, "ix"), (8, "iy"), (9, "iz")] {
            let v = int(k, what)?;
            image[k - 7] = i32::try_from(v).map_err(|_| {
                e(DataErrorKind::BadValue {
                    section: "Atoms",
                    what: what.to_string(),
                    expected: "an image flag that fits a 32-bit integer",
                    word: w[k].to_string(),
                })
            })?;
        }
        if image[2] != 0 {
            return Err(e(DataErrorKind::NotPlanar {
                id,
                what: "iz",
                value: f64::from(image[2]),
            }));
        }
    }
    Ok(RawAtom {
        id,
        atom_type: t as u32,
        mass,
        position: [position[0], position[1], 0.0],
        image,
        line,
    })
}

fn atom_id(p: &Parser<'_>, line: usize, section: &'static str, word: &str) -> Res<u64> {
    parse_int(word)
        .filter(|&v| v >= 1)
        .map(|v| v as u64)
        .ok_or_else(|| {
            p.err(
                line,
                DataErrorKind::BadValue {
                    section,
                    what: "atom-ID".into(),
                    expected: "an integer >= 1",
                    word: word.to_string(),
                },
            )
        })
}

fn parse_velocity(p: &Parser<'_>, line: usize, w: &[&str]) -> Res<(u64, RawVel)> {
    if w.len() != 7 {
        return Err(p.err(
            line,
            DataErrorKind::ColumnCount {
                section: "Velocities",
                got: w.len(),
                expected: "7 (atom-ID vx vy vz lx ly lz)".into(),
            },
        ));
    }
    let id = atom_id(p, line, "Velocities", w[0])?;
    let mut vals = [0.0; 6];
    for (k, what) in ["vx", "vy", "vz", "lx", "ly", "lz"].into_iter().enumerate() {
        vals[k] = parse_float(w[k + 1]).ok_or_else(|| {
            p.err(
                line,
                DataErrorKind::BadValue {
                    section: "Velocities",
                    what: what.into(),
                    expected: "a finite number",
                    word: w[k + 1].to_string(),
                },
            )
        })?;
    }
    Ok((
        id,
        RawVel {
            v: [vals[0], vals[1], vals[2]],
            l: [vals[3], vals[4], vals[5]],
            line,
        },
    ))
}

/// Reads `expected` values of one group of a body: whole lines until the count is reached.
fn body_group<'a>(
    p: &mut Parser<'a>,
    id: u64,
    group: &'static str,
    expected: u64,
    inner_blank: &mut bool,
) -> Res<Vec<Token<'a>>> {
    let mut out: Vec<Token<'a>> = Vec::new();
    let mut comment_warned = false;
    while (out.len() as u64) < expected {
        let Some((line, words, comment)) = p.entry("Bodies", inner_blank) else {
            let line = if p.pos < p.lines.len() {
                p.line_no()
            } else {
                p.last_line()
            };
            return Err(p.err(
                line,
                DataErrorKind::TruncatedBody {
                    id,
                    group,
                    got: out.len() as u64,
                    expected,
                },
            ));
        };
        if comment && !comment_warned {
            comment_warned = true;
            p.warn(
                line,
                format!(
                    "body {id}: a comment after body values: LAMMPS 22 Jul 2025 reads `#` as a \
                     value and fails"
                ),
            );
        }
        let remaining = expected - out.len() as u64;
        if words.len() as u64 > remaining {
            return Err(p.err(
                line,
                DataErrorKind::TooManyValues {
                    id,
                    group,
                    got: words.len(),
                    remaining,
                },
            ));
        }
        out.extend(words.into_iter().map(|word| Token { line, word }));
    }
    Ok(out)
}

fn parse_body(p: &mut Parser<'_>, inner_blank: &mut bool) -> Res<Option<(u64, Body)>> {
    let Some((line, w, _)) = p.entry("Bodies", inner_blank) else {
        return Ok(None);
    };
    if w.len() != 3 {
        return Err(p.err(
            line,
            DataErrorKind::ColumnCount {
                section: "Bodies",
                got: w.len(),
                expected: "3 in a body header (atom-ID Ninteger Ndouble)".into(),
            },
        ));
    }
    let id = atom_id(p, line, "Bodies", w[0])?;
    let count = |k: usize, what: &str| -> Res<u64> {
        parse_int(w[k])
            .filter(|&v| v >= 0)
            .map(|v| v as u64)
            .ok_or_else(|| {
                p.err(
                    line,
                    DataErrorKind::BadValue {
                        section: "Bodies",
                        what: what.to_string(),
                        expected: "an integer >= 0",
                        word: w[k].to_string(),
                    },
                )
            })
    };
    let ninteger = count(1, "Ninteger")?;
    let ndouble = count(2, "Ndouble")?;
    if ninteger != 1 {
        return Err(p.err(line, DataErrorKind::BodyIntegers { id, ninteger }));
    }
    let ints = body_group(p, id, "integer", 1, inner_blank)?;
    let n_tok = &ints[0];
    let n = parse_int(n_tok.word).ok_or_else(|| {
        p.err(
            n_tok.line,
            DataErrorKind::BadValue {
                section: "Bodies",
                what: format!("body {id}: N (vertex count)"),
                expected: "an integer",
                word: n_tok.word.to_string(),
            },
        )
    })?;
    if n < 1 {
        return Err(p.err(n_tok.line, DataErrorKind::VertexCount { id, n }));
    }
    let n = n as u64;
    let expected = n
        .checked_mul(3)
        .and_then(|v| v.checked_add(7))
        .unwrap_or(u64::MAX);
    if ndouble != expected {
        return Err(p.err(
            line,
            DataErrorKind::DoubleCount {
                id,
                n,
                expected,
                got: ndouble,
            },
        ));
    }
    let toks = body_group(p, id, "double", ndouble, inner_blank)?;
    let mut vals = Vec::with_capacity(toks.len());
    for (k, t) in toks.iter().enumerate() {
        let what = match k {
            0 => "ixx".to_string(),
            1 => "iyy".to_string(),
            2 => "izz".to_string(),
            3 => "ixy".to_string(),
            4 => "ixz".to_string(),
            5 => "iyz".to_string(),
            _ if k + 1 == toks.len() => "rounded diameter".to_string(),
            _ => format!("vertex {} {}", (k - 6) / 3, ["x", "y", "z"][(k - 6) % 3]),
        };
        let v = parse_float(t.word).ok_or_else(|| {
            p.err(
                t.line,
                DataErrorKind::BadValue {
                    section: "Bodies",
                    what: format!("body {id}: {what}"),
                    expected: "a finite number",
                    word: t.word.to_string(),
                },
            )
        })?;
        vals.push(v);
    }
    let inertia = Inertia {
        ixx: vals[0],
        iyy: vals[1],
        izz: vals[2],
        ixy: vals[3],
        ixz: vals[4],
        iyz: vals[5],
    };
    let diameter = vals[vals.len() - 1];
    let vertices: Vec<[f64; 3]> = vals[6..vals.len() - 1]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let body = Body {
        inertia,
        vertices,
        diameter,
        line,
    };
    check_body(p, id, &body)?;
    Ok(Some((id, body)))
}

fn check_body(p: &Parser<'_>, id: u64, b: &Body) -> Res<()> {
    let e = |kind| p.err(b.line, kind);
    let i = &b.inertia;
    let scale = i.ixx.abs().max(i.iyy.abs()).max(i.izz.abs());
    if i.ixz.abs() > PLANAR_TOLERANCE * scale || i.iyz.abs() > PLANAR_TOLERANCE * scale {
        return Err(e(DataErrorKind::Inertia3d {
            id,
            ixz: i.ixz,
            iyz: i.iyz,
        }));
    }
    if i.izz.is_nan() || i.izz <= 0.0 {
        return Err(e(DataErrorKind::Izz {
            id,
            izz: i.izz,
            reason: "must be > 0 (the body could not rotate)",
        }));
    }
    // LAMMPS zeroes a principal moment below 1e-7 of the largest one; z is a principal axis
    // here, the others are those of the x-y block.
    let half_sum = 0.5 * (i.ixx + i.iyy);
    let radius = (0.25 * (i.ixx - i.iyy) * (i.ixx - i.iyy) + i.ixy * i.ixy).sqrt();
    let largest = i.izz.max(half_sum + radius);
    if i.izz < 1e-7 * largest {
        return Err(e(DataErrorKind::Izz {
            id,
            izz: i.izz,
            reason: "below 1e-7 of the largest principal moment: LAMMPS sets it to 0",
        }));
    }
    if b.diameter < 0.0 {
        return Err(e(DataErrorKind::Diameter {
            id,
            diameter: b.diameter,
        }));
    }
    let extent = b
        .vertices
        .iter()
        .flat_map(|v| [v[0].abs(), v[1].abs()])
        .fold(b.diameter, f64::max);
    let tol = PLANAR_TOLERANCE * extent;
    for (index, v) in b.vertices.iter().enumerate() {
        if v[2].abs() > tol {
            return Err(e(DataErrorKind::VertexZ { id, index, z: v[2] }));
        }
    }
    if let [v] = b.vertices.as_slice() {
        let tol = PLANAR_TOLERANCE * b.diameter;
        if v[0].abs() > tol || v[1].abs() > tol {
            return Err(e(DataErrorKind::DiskVertex {
                id,
                x: v[0],
                y: v[1],
            }));
        }
    }
    Ok(())
}
