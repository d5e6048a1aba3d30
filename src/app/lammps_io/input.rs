//! `read_input`: the commands of a LAMMPS input script that describe a rounded-polygon run
//! (`pair_style body/rounded/polygon`, `pair_coeff`, `timestep`, `fix gravity`, `variable`,
//! `read_data`, `run`, `units`, `dimension`, `boundary`, `atom_style`, `fix`/`unfix`); every
//! other command is listed as ignored.
//!
//! Commands are processed in order, as LAMMPS executes them, with LAMMPS's line rules (see
//! [`super::script`]). What a handled command holds that this reader cannot interpret is an
//! error naming the line; an ignored command is only recorded (and a `$` reference in it
//! that cannot be substituted only gives a warning).

use super::numbers::{parse_float, parse_int};
use super::script::{logical_lines, split_words, strip_comment, Var, Variables};
use super::Warning;

/// A value and the input line (1-based, the first physical line of the command) that set it.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting<T> {
    /// The value.
    pub value: T,
    /// The line of the command.
    pub line: usize,
}

/// `atom_style body rounded/polygon Nmin Nmax`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AtomStyle {
    /// Smallest vertex count of a body.
    pub nmin: u32,
    /// Largest vertex count of a body (LAMMPS 22 Jul 2025 crashes on a body with more).
    pub nmax: u32,
}

/// `pair_style body/rounded/polygon c_n c_t mu delta_ua cutoff [history]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairStyle {
    /// Normal damping.
    pub c_n: f64,
    /// Tangential damping.
    pub c_t: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Contact-length scale as written (LAMMPS replaces a negative value by 1).
    pub delta_ua: f64,
    /// Cohesion range in surface separation (`cut_inner`).
    pub cutoff: f64,
    /// The `history` keyword (LAMMPS develop; the 22 Jul 2025 binary ignores it).
    pub history: bool,
    /// Line of the command.
    pub line: usize,
}

/// One side of `pair_coeff`: `N`, `*`, `*N`, `N*` or `M*N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeRange {
    /// Lowest type (>= 1).
    pub lo: u32,
    /// Highest type, or `None` for "up to the number of atom types".
    pub hi: Option<u32>,
}

impl TypeRange {
    /// The inclusive range for `ntypes` atom types, or `None` when it does not fit in 1..=ntypes
    /// (as LAMMPS's "Numeric index is out of bounds").
    pub fn bounds(&self, ntypes: u32) -> Option<(u32, u32)> {
        let hi = self.hi.unwrap_or(ntypes);
        (self.lo >= 1 && self.lo <= hi && hi <= ntypes).then_some((self.lo, hi))
    }
}

impl std::fmt::Display for TypeRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.lo, self.hi) {
            (1, None) => write!(f, "*"),
            (lo, None) => write!(f, "{lo}*"),
            (1, Some(hi)) if hi != 1 => write!(f, "*{hi}"),
            (lo, Some(hi)) if lo == hi => write!(f, "{lo}"),
            (lo, Some(hi)) => write!(f, "{lo}*{hi}"),
        }
    }
}

/// `pair_coeff I J k_n k_na [k_t]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCoeff {
    /// Types I (after LAMMPS's swap of two plain numbers written high-low).
    pub i: TypeRange,
    /// Types J.
    pub j: TypeRange,
    /// Normal stiffness.
    pub k_n: f64,
    /// Cohesive stiffness.
    pub k_na: f64,
    /// Tangential stiffness (LAMMPS develop `history`; ignored by 22 Jul 2025).
    pub k_t: Option<f64>,
    /// Line of the command.
    pub line: usize,
}

/// The coefficients of one type pair i <= j once every `pair_coeff` has been applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TypePairCoeff {
    /// Lower type.
    pub i: u32,
    /// Higher type (>= i).
    pub j: u32,
    /// Normal stiffness.
    pub k_n: f64,
    /// Cohesive stiffness.
    pub k_na: f64,
    /// Tangential stiffness if given.
    pub k_t: Option<f64>,
    /// Line of the `pair_coeff` that set it last.
    pub line: usize,
}

/// The direction argument of `fix gravity`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GravityDirection {
    /// `vector x y z` (LAMMPS in 2D normalises (x, y) and ignores z).
    Vector {
        /// x component.
        x: f64,
        /// y component.
        y: f64,
        /// z component (ignored in 2D).
        z: f64,
    },
    /// `spherical phi theta` in degrees (in 2D: direction (sin theta, cos theta); phi ignored).
    Spherical {
        /// Azimuth (ignored in 2D).
        phi: f64,
        /// Polar angle.
        theta: f64,
    },
    /// `chute angle` in degrees (in 2D: direction (sin(180 - a), cos(180 - a))).
    Chute {
        /// Chute angle.
        angle: f64,
    },
}

/// `fix ID group gravity MAG ...`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gravity {
    /// Magnitude (acceleration; force = mass · magnitude · unit direction).
    pub magnitude: f64,
    /// Direction.
    pub direction: GravityDirection,
}

impl Gravity {
    /// The 2D acceleration LAMMPS 22 Jul 2025 applies (`fix_gravity.cpp` set_acceleration,
    /// dimension 2), in the same floating-point operations.
    pub fn acceleration_2d(&self) -> [f64; 2] {
        let degree2rad = std::f64::consts::PI / 180.0;
        let (xg, yg) = match self.direction {
            GravityDirection::Vector { x, y, .. } => {
                let length = (x * x + y * y).sqrt();
                (x / length, y / length)
            }
            GravityDirection::Spherical { theta, .. } => {
                ((degree2rad * theta).sin(), (degree2rad * theta).cos())
            }
            GravityDirection::Chute { angle } => {
                let theta = 180.0 - angle;
                ((degree2rad * theta).sin(), (degree2rad * theta).cos())
            }
        };
        [self.magnitude * xg, self.magnitude * yg]
    }
}

/// What a `fix` does, for the styles this reader knows.
#[derive(Debug, Clone, PartialEq)]
pub enum FixStyle {
    /// `gravity`.
    Gravity(Gravity),
    /// `nve/body`: the integrator the project reproduces.
    NveBody,
    /// `enforce2d`.
    Enforce2d,
    /// Any other style, with its arguments (after the style name).
    Other {
        /// Style name.
        style: String,
        /// Arguments.
        args: Vec<String>,
    },
}

/// A fix that is defined at the end of the script (after `unfix` and redefinitions).
#[derive(Debug, Clone, PartialEq)]
pub struct Fix {
    /// Fix ID.
    pub id: String,
    /// Group ID.
    pub group: String,
    /// Style and arguments.
    pub style: FixStyle,
    /// Line of the (last) definition.
    pub line: usize,
}

/// What a `group NAME id|type ...` command selects: inclusive ranges of atom IDs or types.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GroupSelection {
    /// `id` followed by `N`, `A:B` or `A:B:C` items.
    Ids(Vec<IdRange>),
    /// `type` followed by the same items, over atom types.
    Types(Vec<IdRange>),
    /// Any other group style (`region`, `subtract`, `id <`, ...): not evaluated.
    Other(String),
}

/// `A:B:C` (every C-th value from A to B), `A:B` (C = 1) or `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IdRange {
    /// First value.
    pub first: u64,
    /// Last value (inclusive).
    pub last: u64,
    /// Stride (>= 1).
    pub stride: u64,
}

impl IdRange {
    /// Whether `v` is selected.
    pub fn contains(&self, v: u64) -> bool {
        v >= self.first && v <= self.last && (v - self.first) % self.stride == 0
    }
}

/// A group: the union of every `group NAME ...` command for that name, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Group {
    /// Group ID.
    pub name: String,
    /// The selections added to it.
    pub selections: Vec<GroupSelection>,
    /// Line of the first command.
    pub line: usize,
}

/// A command this reader does not interpret.
#[derive(Debug, Clone, PartialEq)]
pub struct IgnoredCommand {
    /// Line of the command.
    pub line: usize,
    /// Command name.
    pub name: String,
    /// Its arguments after substitution (or as written when substitution failed).
    pub args: Vec<String>,
    /// Why ignoring it may matter (it changes the system or the flow of the script), if so.
    pub note: Option<&'static str>,
}

/// `run N [pre yes|no] [post yes|no]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    /// Steps.
    pub steps: u64,
    /// Line of the command.
    pub line: usize,
}

/// The relevant content of a LAMMPS input script.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InputScript {
    /// File name used in messages.
    pub file: String,
    /// `units` (LAMMPS default `lj`).
    pub units: Option<Setting<String>>,
    /// `dimension` (2 when given; 3 is refused).
    pub dimension: Option<Setting<u32>>,
    /// `boundary x y z` as written (`p`, `f`, `s`, `m` or a two-letter lo/hi pair).
    pub boundary: Option<Setting<[String; 3]>>,
    /// `atom_style body rounded/polygon Nmin Nmax`.
    pub atom_style: Option<Setting<AtomStyle>>,
    /// `read_data FILE` (the path as written).
    pub read_data: Option<Setting<String>>,
    /// The last `pair_style`.
    pub pair_style: Option<PairStyle>,
    /// Every `pair_coeff` in order (expand with [`InputScript::pair_coeff_table`]).
    pub pair_coeffs: Vec<PairCoeff>,
    /// The last `timestep`.
    pub timestep: Option<Setting<f64>>,
    /// The fixes defined at the end of the script, in definition order.
    pub fixes: Vec<Fix>,
    /// The groups defined by `group` commands (besides `all`).
    pub groups: Vec<Group>,
    /// Every `run`, in order.
    pub runs: Vec<Run>,
    /// Commands not interpreted, in order.
    pub ignored: Vec<IgnoredCommand>,
    /// Things the caller may want to tell the user.
    pub warnings: Vec<Warning>,
}

/// Why an input script cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {kind}")]
pub struct InputError {
    /// File name.
    pub file: String,
    /// Line (1-based; the first physical line of a continued command).
    pub line: usize,
    /// What is wrong.
    pub kind: InputErrorKind,
}

/// What is wrong in an input script.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputErrorKind {
    /// A quote is not closed or not followed by white space.
    #[error("{0}")]
    Quote(String),
    /// A `$` reference cannot be substituted.
    #[error("cannot substitute: {0}")]
    Substitution(String),
    /// A `variable` command is invalid.
    #[error("variable: {0}")]
    Variable(String),
    /// A handled command has the wrong number of arguments.
    #[error("{command}: expected {expected}, got {got} argument(s)")]
    ArgCount {
        /// Command.
        command: String,
        /// What it takes.
        expected: &'static str,
        /// How many were given.
        got: usize,
    },
    /// An argument is not a valid number.
    #[error("{command}: {what}: expected {expected}, got `{word}`")]
    BadNumber {
        /// Command.
        command: String,
        /// Which argument.
        what: String,
        /// "a finite number", "an integer", ...
        expected: &'static str,
        /// The word.
        word: String,
    },
    /// A value out of its valid range.
    #[error("{command}: {message}")]
    OutOfRange {
        /// Command.
        command: String,
        /// What is wrong.
        message: String,
    },
    /// A style or keyword of a handled command that this reader does not support.
    #[error("{command}: {message}")]
    Unsupported {
        /// Command.
        command: String,
        /// What is not supported.
        message: String,
    },
    /// `pair_coeff` type ranges that do not fit the data file's atom types, or pairs left unset.
    #[error("pair_coeff: {0}")]
    PairCoeff(String),
}

fn default_note(name: &str) -> Option<&'static str> {
    Some(match name {
        "replicate" => "replicates the system: the data file alone does not describe the run",
        "velocity" => "sets velocities that the data file does not hold",
        "create_atoms" | "delete_atoms" | "displace_atoms" | "set" | "change_box"
        | "read_restart" | "read_dump" | "create_box" | "mass" | "region" | "lattice"
        | "reset_atoms" | "fix_modify" => {
            "changes the system or which bodies a fix acts on; not followed"
        }
        "include" | "jump" | "label" | "next" | "if" | "loop" | "clear" | "python" => {
            "changes the flow of the script; not followed"
        }
        "newton" => "pair body/rounded/polygon requires newton_pair on",
        "minimize" | "rerun" => "a run that is not a dynamics run; not followed",
        "run_style" => "the project integrates with the Verlet run style only",
        _ => return None,
    })
}

/// Commands whose absence from the handled list would silently change physics: a `$`
/// reference that fails inside one of these is an error, not a warning.
const HANDLED: &[&str] = &[
    "variable",
    "group",
    "pair_style",
    "pair_coeff",
    "timestep",
    "fix",
    "unfix",
    "read_data",
    "run",
    "units",
    "dimension",
    "boundary",
    "atom_style",
];

/// The largest number of atom types [`InputScript::pair_coeff_table`] lists pairs for.
pub const MAX_TYPES_TABLE: u32 = 4096;

const UNITS: &[&str] = &[
    "lj", "real", "metal", "si", "cgs", "electron", "micro", "nano",
];

/// LAMMPS's default time step for a units style (`units` documentation).
pub fn default_timestep(units: &str) -> Option<f64> {
    Some(match units {
        "lj" => 0.005,
        "real" => 1.0,
        "metal" => 0.001,
        "si" | "cgs" => 1.0e-8,
        "electron" => 0.001,
        "micro" => 2.0,
        "nano" => 0.00045,
        _ => return None,
    })
}

struct Reader {
    script: InputScript,
    vars: Variables,
    line: usize,
    after_run: Option<usize>,
}

type Res<T> = Result<T, InputErrorKind>;

fn arg_count(command: &str, args: &[String], ok: bool, expected: &'static str) -> Res<()> {
    if ok {
        Ok(())
    } else {
        Err(InputErrorKind::ArgCount {
            command: command.into(),
            expected,
            got: args.len(),
        })
    }
}

fn number(command: &str, what: &str, word: &str) -> Res<f64> {
    parse_float(word).ok_or_else(|| InputErrorKind::BadNumber {
        command: command.into(),
        what: what.into(),
        expected: "a finite number",
        word: word.into(),
    })
}

fn integer(command: &str, what: &str, word: &str) -> Res<i64> {
    parse_int(word).ok_or_else(|| InputErrorKind::BadNumber {
        command: command.into(),
        what: what.into(),
        expected: "an integer",
        word: word.into(),
    })
}

fn type_range(word: &str) -> Res<TypeRange> {
    let bad = || InputErrorKind::BadNumber {
        command: "pair_coeff".into(),
        what: "atom type".into(),
        expected: "a type or range (N, *, *N, N*, M*N; type labels are not supported)",
        word: word.into(),
    };
    let num = |s: &str| -> Res<u32> {
        if s.is_empty() || !s.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        let v: u32 = s.parse().map_err(|_| bad())?;
        if v == 0 {
            return Err(InputErrorKind::OutOfRange {
                command: "pair_coeff".into(),
                message: format!("atom type `{word}`: types start at 1"),
            });
        }
        Ok(v)
    };
    match word.split_once('*') {
        None => {
            let v = num(word)?;
            Ok(TypeRange { lo: v, hi: Some(v) })
        }
        Some((a, b)) => {
            let lo = if a.is_empty() { 1 } else { num(a)? };
            let hi = if b.is_empty() { None } else { Some(num(b)?) };
            if let Some(h) = hi {
                if h < lo {
                    return Err(InputErrorKind::OutOfRange {
                        command: "pair_coeff".into(),
                        message: format!("type range `{word}` is empty"),
                    });
                }
            }
            Ok(TypeRange { lo, hi })
        }
    }
}

fn gravity_args(args: &[String]) -> Res<Gravity> {
    // args: ID group gravity MAG style ...
    let cmd = "fix gravity";
    let v_ref = |w: &str, what: &str| -> Res<()> {
        if w.starts_with("v_") {
            Err(InputErrorKind::Unsupported {
                command: cmd.into(),
                message: format!(
                    "{what} `{w}`: a variable (time-dependent) value is not supported"
                ),
            })
        } else {
            Ok(())
        }
    };
    arg_count(
        cmd,
        args,
        args.len() >= 5,
        "ID group gravity MAG vector|spherical|chute ...",
    )?;
    v_ref(&args[3], "magnitude")?;
    let magnitude = number(cmd, "magnitude", &args[3])?;
    let style = args[4].as_str();
    let rest = &args[5..];
    let direction = match style {
        "vector" => {
            arg_count(
                cmd,
                args,
                rest.len() == 3,
                "ID group gravity MAG vector X Y Z",
            )?;
            for (w, what) in rest.iter().zip(["x", "y", "z"]) {
                v_ref(w, what)?;
            }
            let x = number(cmd, "x", &rest[0])?;
            let y = number(cmd, "y", &rest[1])?;
            let z = number(cmd, "z", &rest[2])?;
            if x == 0.0 && y == 0.0 {
                return Err(InputErrorKind::OutOfRange {
                    command: cmd.into(),
                    message: "vector: the direction has no x-y component (LAMMPS divides by its \
                              x-y length in 2D and applies NaN forces)"
                        .into(),
                });
            }
            GravityDirection::Vector { x, y, z }
        }
        "spherical" => {
            arg_count(
                cmd,
                args,
                rest.len() == 2,
                "ID group gravity MAG spherical PHI THETA",
            )?;
            v_ref(&rest[0], "phi")?;
            v_ref(&rest[1], "theta")?;
            GravityDirection::Spherical {
                phi: number(cmd, "phi", &rest[0])?,
                theta: number(cmd, "theta", &rest[1])?,
            }
        }
        "chute" => {
            arg_count(
                cmd,
                args,
                rest.len() == 1,
                "ID group gravity MAG chute ANGLE",
            )?;
            v_ref(&rest[0], "angle")?;
            GravityDirection::Chute {
                angle: number(cmd, "angle", &rest[0])?,
            }
        }
        other => {
            return Err(InputErrorKind::Unsupported {
                command: cmd.into(),
                message: format!("direction style `{other}` (expected vector, spherical or chute)"),
            })
        }
    };
    let g = Gravity {
        magnitude,
        direction,
    };
    if g.acceleration_2d().iter().any(|a| !a.is_finite()) {
        return Err(InputErrorKind::OutOfRange {
            command: cmd.into(),
            message: "the acceleration is not finite".into(),
        });
    }
    Ok(g)
}

impl Reader {
    fn warn(&mut self, message: String) {
        self.script.warnings.push(Warning {
            file: self.script.file.clone(),
            line: self.line,
            message,
        });
    }

    fn changed_after_run(&mut self, what: &str) {
        if let Some(run_line) = self.after_run {
            self.warn(format!(
                "{what} after the run at line {run_line}: only the final settings are kept, \
                 runs are not told apart"
            ));
        }
    }

    fn variable(&mut self, args: &[String]) -> Res<()> {
        let bad = |m: String| InputErrorKind::Variable(m);
        if args.len() < 2 {
            return Err(bad(format!(
                "expected NAME STYLE VALUE..., got {} argument(s)",
                args.len()
            )));
        }
        let name = args[0].as_str();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad(format!(
                "`{name}`: a variable name holds only letters, digits and underscores"
            )));
        }
        let style = args[1].as_str();
        let values = &args[2..];
        let existing = self.vars.style_of(name);
        let redefine = |new: &str| -> Res<()> {
            match &existing {
                Some(old) if old != new => Err(bad(format!(
                    "cannot redefine variable {name} of style {old} with style {new}"
                ))),
                _ => Ok(()),
            }
        };
        match style {
            "delete" => {
                if !values.is_empty() {
                    return Err(bad(format!("{name} delete takes no values")));
                }
                self.vars.delete(name);
            }
            "index" => {
                if values.is_empty() {
                    return Err(bad(format!("{name} index: missing value(s)")));
                }
                // LAMMPS skips an index variable that already exists (so -var overrides it).
                if !self.vars.contains(name) {
                    self.vars.set(name, Var::Index(values.to_vec()));
                }
            }
            "string" => {
                if values.len() != 1 {
                    return Err(bad(format!(
                        "{name} string takes exactly one value (quote it if it has spaces), got {}",
                        values.len()
                    )));
                }
                redefine("string")?;
                let value = self
                    .vars
                    .substitute(&values[0])
                    .map_err(InputErrorKind::Substitution)?;
                self.vars.set(name, Var::Str(value));
            }
            "equal" => {
                if values.is_empty() {
                    return Err(bad(format!("{name} equal: missing formula")));
                }
                redefine("equal")?;
                self.vars.set(name, Var::Equal(values.join(" ")));
            }
            "internal" => {
                if values.len() != 1 {
                    return Err(bad(format!("{name} internal takes exactly one value")));
                }
                redefine("internal")?;
                let x = number("variable", "internal value", &values[0])?;
                self.vars.set(name, Var::Internal(x));
            }
            "loop" | "world" | "universe" | "uloop" | "getenv" | "file" | "atomfile" | "format"
            | "python" | "timer" | "atom" | "vector" => {
                if !(matches!(style, "loop" | "world" | "universe" | "uloop")
                    && self.vars.contains(name))
                {
                    redefine(style)?;
                    self.vars.set(name, Var::Unsupported(style.to_string()));
                }
                self.warn(format!(
                    "variable {name}: style {style} is not evaluated by this reader; using it in \
                     a handled command is an error"
                ));
            }
            other => return Err(bad(format!("{name}: unknown variable style `{other}`"))),
        }
        Ok(())
    }

    fn pair_style(&mut self, args: &[String]) -> Res<()> {
        let cmd = "pair_style";
        if args.is_empty() {
            return Err(InputErrorKind::ArgCount {
                command: cmd.into(),
                expected: "body/rounded/polygon c_n c_t mu delta_ua cutoff [history]",
                got: 0,
            });
        }
        if args[0] != "body/rounded/polygon" {
            return Err(InputErrorKind::Unsupported {
                command: cmd.into(),
                message: format!("style `{}` (only body/rounded/polygon is read)", args[0]),
            });
        }
        let a = &args[1..];
        arg_count(
            "pair_style body/rounded/polygon",
            a,
            a.len() >= 5,
            "c_n c_t mu delta_ua cutoff [history]",
        )?;
        let names = ["c_n", "c_t", "mu", "delta_ua", "cutoff"];
        let mut v = [0.0; 5];
        for ((slot, name), word) in v.iter_mut().zip(names).zip(a) {
            *slot = number(cmd, name, word)?;
        }
        let mut history = false;
        for w in &a[5..] {
            if w == "history" && !history {
                history = true;
            } else {
                return Err(InputErrorKind::Unsupported {
                    command: cmd.into(),
                    message: format!("keyword `{w}` (only `history` follows the cutoff)"),
                });
            }
        }
        for (k, name) in [(0, "c_n"), (1, "c_t"), (2, "mu"), (4, "cutoff")] {
            if v[k] < 0.0 {
                self.warn(format!("pair_style: {name} = {} is negative", a[k]));
            }
        }
        if v[3] < 0.0 {
            self.warn(format!(
                "pair_style: delta_ua = {} is negative: LAMMPS replaces it by 1",
                a[3]
            ));
        } else if v[3] == 0.0 {
            self.warn("pair_style: delta_ua = 0 makes LAMMPS's forces non-finite".into());
        }
        if history {
            self.warn(
                "pair_style: `history` is a LAMMPS develop keyword; LAMMPS 22 Jul 2025 ignores it"
                    .into(),
            );
        }
        self.changed_after_run("pair_style");
        if self.script.pair_style.is_some() {
            // A new pair_style discards the coefficients of the previous one.
            self.script.pair_coeffs.clear();
        }
        self.script.pair_style = Some(PairStyle {
            c_n: v[0],
            c_t: v[1],
            mu: v[2],
            delta_ua: v[3],
            cutoff: v[4],
            history,
            line: self.line,
        });
        Ok(())
    }

    fn pair_coeff(&mut self, args: &[String]) -> Res<()> {
        let cmd = "pair_coeff";
        if self.script.pair_style.is_none() {
            return Err(InputErrorKind::OutOfRange {
                command: cmd.into(),
                message: "pair_coeff before pair_style".into(),
            });
        }
        arg_count(
            cmd,
            args,
            (4..=5).contains(&args.len()),
            "I J k_n k_na [k_t]",
        )?;
        let mut i = type_range(&args[0])?;
        let mut j = type_range(&args[1])?;
        // LAMMPS swaps two plain type numbers written high-low (`pair_coeff 2 1`).
        let plain = !args[0].contains('*') && !args[1].contains('*');
        if plain && i.lo > j.lo {
            std::mem::swap(&mut i, &mut j);
        }
        let k_n = number(cmd, "k_n", &args[2])?;
        let k_na = number(cmd, "k_na", &args[3])?;
        let k_t = match args.get(4) {
            Some(w) => {
                let k = number(cmd, "k_t", w)?;
                if k < 0.0 {
                    return Err(InputErrorKind::OutOfRange {
                        command: cmd.into(),
                        message: format!("k_t = {w} is negative"),
                    });
                }
                self.warn(
                    "pair_coeff: k_t (5th value) is used by LAMMPS develop `history` only; \
                     LAMMPS 22 Jul 2025 ignores it"
                        .into(),
                );
                Some(k)
            }
            None => None,
        };
        self.changed_after_run("pair_coeff");
        self.script.pair_coeffs.push(PairCoeff {
            i,
            j,
            k_n,
            k_na,
            k_t,
            line: self.line,
        });
        Ok(())
    }

    fn fix(&mut self, args: &[String]) -> Res<()> {
        arg_count("fix", args, args.len() >= 3, "ID group style [args]")?;
        let (id, group, style) = (&args[0], &args[1], args[2].as_str());
        let style = match style {
            "gravity" => FixStyle::Gravity(gravity_args(args)?),
            "nve/body" => {
                arg_count("fix nve/body", args, args.len() == 3, "ID group nve/body")?;
                FixStyle::NveBody
            }
            "enforce2d" => {
                arg_count("fix enforce2d", args, args.len() == 3, "ID group enforce2d")?;
                FixStyle::Enforce2d
            }
            other => FixStyle::Other {
                style: other.to_string(),
                args: args[3..].to_vec(),
            },
        };
        if matches!(style, FixStyle::Gravity(_)) {
            self.changed_after_run("fix gravity");
        }
        let fix = Fix {
            id: id.clone(),
            group: group.clone(),
            style,
            line: self.line,
        };
        // A fix with an existing ID replaces it, as in LAMMPS.
        match self.script.fixes.iter_mut().find(|f| f.id == fix.id) {
            Some(old) => *old = fix,
            None => self.script.fixes.push(fix),
        }
        Ok(())
    }

    fn unfix(&mut self, args: &[String]) -> Res<()> {
        arg_count("unfix", args, args.len() == 1, "ID")?;
        let before = self.script.fixes.len();
        self.script.fixes.retain(|f| f.id != args[0]);
        if self.script.fixes.len() == before {
            return Err(InputErrorKind::OutOfRange {
                command: "unfix".into(),
                message: format!("no fix with ID `{}`", args[0]),
            });
        }
        self.changed_after_run("unfix");
        Ok(())
    }

    fn group(&mut self, args: &[String]) -> Res<()> {
        let cmd = "group";
        arg_count(cmd, args, args.len() >= 2, "ID style args")?;
        let name = &args[0];
        if name == "all" {
            return Err(InputErrorKind::OutOfRange {
                command: cmd.into(),
                message: "group `all` cannot be redefined".into(),
            });
        }
        let style = args[1].as_str();
        let items = &args[2..];
        let ranges = |items: &[String]| -> Option<Vec<IdRange>> {
            let mut out = Vec::new();
            for it in items {
                let parts: Vec<&str> = it.split(':').collect();
                let num = |w: &str| -> Option<u64> {
                    (!w.is_empty() && w.bytes().all(|c| c.is_ascii_digit()))
                        .then(|| w.parse().ok())
                        .flatten()
                };
                let r = match parts.as_slice() {
                    [n] => {
                        let n = num(n)?;
                        IdRange {
                            first: n,
                            last: n,
                            stride: 1,
                        }
                    }
                    [a, b] => IdRange {
                        first: num(a)?,
                        last: num(b)?,
                        stride: 1,
                    },
                    [a, b, c] => IdRange {
                        first: num(a)?,
                        last: num(b)?,
                        stride: num(c)?,
                    },
                    _ => return None,
                };
                if r.stride == 0 || r.first > r.last {
                    return None;
                }
                out.push(r);
            }
            Some(out)
        };
        let selection = match style {
            "id" | "type" => match ranges(items) {
                Some(r) if !r.is_empty() => {
                    if style == "id" {
                        GroupSelection::Ids(r)
                    } else {
                        GroupSelection::Types(r)
                    }
                }
                _ => {
                    let logical = items.first().is_some_and(|w| {
                        matches!(w.as_str(), "<" | "<=" | ">" | ">=" | "==" | "!=" | "<>")
                    });
                    if !logical {
                        return Err(InputErrorKind::BadNumber {
                            command: cmd.into(),
                            what: format!("{style} list"),
                            expected: "values N, A:B or A:B:C with A <= B",
                            word: items.join(" "),
                        });
                    }
                    GroupSelection::Other(format!("{style} {}", items.join(" ")))
                }
            },
            "delete" | "clear" => {
                self.script.groups.retain(|g| &g.name != name);
                return Ok(());
            }
            other => GroupSelection::Other(format!("{other} {}", items.join(" "))),
        };
        if let GroupSelection::Other(what) = &selection {
            self.warn(format!(
                "group {name}: `{what}` is not evaluated; fixes on this group cannot be resolved"
            ));
        }
        let line = self.line;
        match self.script.groups.iter_mut().find(|g| &g.name == name) {
            Some(g) => g.selections.push(selection),
            None => self.script.groups.push(Group {
                name: name.clone(),
                selections: vec![selection],
                line,
            }),
        }
        Ok(())
    }

    fn run(&mut self, args: &[String]) -> Res<()> {
        let cmd = "run";
        arg_count(cmd, args, !args.is_empty(), "N [pre yes|no] [post yes|no]")?;
        let n = integer(cmd, "N", &args[0])?;
        if !(0..=i64::from(i32::MAX)).contains(&n) {
            return Err(InputErrorKind::OutOfRange {
                command: cmd.into(),
                message: format!("N = {n} is outside 0..={} (LAMMPS's limit)", i32::MAX),
            });
        }
        let mut k = 1;
        while k < args.len() {
            match (args[k].as_str(), args.get(k + 1).map(String::as_str)) {
                ("pre" | "post", Some("yes" | "no")) => k += 2,
                (kw, _) => {
                    return Err(InputErrorKind::Unsupported {
                        command: cmd.into(),
                        message: format!(
                            "keyword `{kw}` (only `pre yes|no` and `post yes|no` are read)"
                        ),
                    })
                }
            }
        }
        self.script.runs.push(Run {
            steps: n as u64,
            line: self.line,
        });
        self.after_run.get_or_insert(self.line);
        Ok(())
    }

    fn command(&mut self, name: &str, args: &[String]) -> Res<()> {
        let line = self.line;
        match name {
            "variable" => self.variable(args)?,
            "pair_style" => self.pair_style(args)?,
            "pair_coeff" => self.pair_coeff(args)?,
            "fix" => self.fix(args)?,
            "unfix" => self.unfix(args)?,
            "run" => self.run(args)?,
            "group" => self.group(args)?,
            "timestep" => {
                arg_count(name, args, args.len() == 1, "DT")?;
                let dt = number(name, "dt", &args[0])?;
                if dt <= 0.0 {
                    return Err(InputErrorKind::OutOfRange {
                        command: name.into(),
                        message: format!("dt = {} must be > 0", args[0]),
                    });
                }
                self.changed_after_run("timestep");
                self.script.timestep = Some(Setting { value: dt, line });
            }
            "units" => {
                arg_count(name, args, args.len() == 1, "STYLE")?;
                if !UNITS.contains(&args[0].as_str()) {
                    return Err(InputErrorKind::Unsupported {
                        command: name.into(),
                        message: format!("unknown units style `{}`", args[0]),
                    });
                }
                if args[0] != "lj" {
                    self.warn(format!(
                        "units {}: the project works in LJ units (force = mass · acceleration, \
                         no unit conversion)",
                        args[0]
                    ));
                }
                self.script.units = Some(Setting {
                    value: args[0].clone(),
                    line,
                });
            }
            "dimension" => {
                arg_count(name, args, args.len() == 1, "2")?;
                let d = integer(name, "N", &args[0])?;
                if d != 2 {
                    return Err(InputErrorKind::Unsupported {
                        command: name.into(),
                        message: format!(
                            "dimension {d}: rounded polygons (atom_style body rounded/polygon) are 2D"
                        ),
                    });
                }
                self.script.dimension = Some(Setting { value: 2, line });
            }
            "boundary" => {
                arg_count(name, args, args.len() == 3, "X Y Z")?;
                for a in args {
                    let ok = match a.len() {
                        1 => matches!(a.as_str(), "p" | "f" | "s" | "m"),
                        2 => a.chars().all(|c| matches!(c, 'f' | 's' | 'm')),
                        _ => false,
                    };
                    if !ok {
                        return Err(InputErrorKind::Unsupported {
                            command: name.into(),
                            message: format!("`{a}` is not p, f, s, m or a lo/hi pair of f, s, m"),
                        });
                    }
                }
                if args[2] != "p" {
                    return Err(InputErrorKind::Unsupported {
                        command: name.into(),
                        message: format!(
                            "z boundary `{}`: a 2D run needs a periodic z (LAMMPS refuses it too)",
                            args[2]
                        ),
                    });
                }
                self.script.boundary = Some(Setting {
                    value: [args[0].clone(), args[1].clone(), args[2].clone()],
                    line,
                });
            }
            "atom_style" => {
                let ok = args.len() == 4 && args[0] == "body" && args[1] == "rounded/polygon";
                if !ok {
                    return Err(InputErrorKind::Unsupported {
                        command: name.into(),
                        message: format!(
                            "`{}`: only `atom_style body rounded/polygon Nmin Nmax` is read",
                            args.join(" ")
                        ),
                    });
                }
                let nmin = integer(name, "Nmin", &args[2])?;
                let nmax = integer(name, "Nmax", &args[3])?;
                if nmin < 1 || nmin > nmax || nmax > i64::from(u32::MAX) {
                    return Err(InputErrorKind::OutOfRange {
                        command: name.into(),
                        message: format!("need 1 <= Nmin <= Nmax, got {nmin} {nmax}"),
                    });
                }
                if nmin == 2 {
                    self.warn(
                        "atom_style: Nmin = 2 makes LAMMPS 22 Jul 2025 crash once a rod is \
                         present (Nmin = 1 behaves the same otherwise)"
                            .into(),
                    );
                }
                self.script.atom_style = Some(Setting {
                    value: AtomStyle {
                        nmin: nmin as u32,
                        nmax: nmax as u32,
                    },
                    line,
                });
            }
            "read_data" => {
                arg_count(name, args, !args.is_empty(), "FILE")?;
                if args.len() > 1 {
                    return Err(InputErrorKind::Unsupported {
                        command: name.into(),
                        message: format!("keyword `{}` (only `read_data FILE` is read)", args[1]),
                    });
                }
                if let Some(first) = &self.script.read_data {
                    return Err(InputErrorKind::Unsupported {
                        command: name.into(),
                        message: format!(
                            "a second read_data (the first is at line {}): LAMMPS needs `add`, \
                             which is not supported",
                            first.line
                        ),
                    });
                }
                self.script.read_data = Some(Setting {
                    value: args[0].clone(),
                    line,
                });
            }
            _ => self.script.ignored.push(IgnoredCommand {
                line,
                name: name.to_string(),
                args: args.to_vec(),
                note: default_note(name),
            }),
        }
        Ok(())
    }
}

/// Reads the commands of an input script. `file_name` is used in messages only.
pub fn read_input(text: &str, file_name: &str) -> Result<InputScript, InputError> {
    read_input_with_vars(text, file_name, &[])
}

/// As [`read_input`], with index-style variables defined first, as `lmp -var NAME VALUE...`
/// does (so they override `variable NAME index ...` in the script).
pub fn read_input_with_vars(
    text: &str,
    file_name: &str,
    vars: &[(&str, &[&str])],
) -> Result<InputScript, InputError> {
    let mut r = Reader {
        script: InputScript {
            file: file_name.to_string(),
            ..InputScript::default()
        },
        vars: Variables::default(),
        line: 0,
        after_run: None,
    };
    for (name, values) in vars {
        r.vars.set(
            name,
            Var::Index(values.iter().map(|v| v.to_string()).collect()),
        );
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for ll in logical_lines(text) {
        r.line = ll.line;
        let err = |kind| InputError {
            file: file_name.to_string(),
            line: ll.line,
            kind,
        };
        let stripped = strip_comment(&ll.text);
        let substituted = r.vars.substitute(stripped);
        let words = match &substituted {
            Ok(s) => split_words(s).map_err(|e| err(InputErrorKind::Quote(e)))?,
            Err(e) => {
                // Find the command name in the unsubstituted text to decide how serious it is.
                let raw = split_words(stripped).map_err(|q| err(InputErrorKind::Quote(q)))?;
                let name = raw.first().cloned().unwrap_or_default();
                if HANDLED.contains(&name.as_str()) || name.contains('$') {
                    return Err(err(InputErrorKind::Substitution(e.clone())));
                }
                r.warn(format!("{name}: {e} (the command is ignored anyway)"));
                r.script.ignored.push(IgnoredCommand {
                    line: ll.line,
                    name: name.clone(),
                    args: raw[1..].to_vec(),
                    note: default_note(&name),
                });
                continue;
            }
        };
        let Some((name, args)) = words.split_first() else {
            continue;
        };
        if name == "quit" {
            r.warn("quit: the rest of the script is not read (as LAMMPS stops here)".into());
            r.script.ignored.push(IgnoredCommand {
                line: ll.line,
                name: name.clone(),
                args: args.to_vec(),
                note: None,
            });
            break;
        }
        r.command(name, args).map_err(err)?;
    }
    Ok(r.script)
}

impl InputScript {
    /// The `pair_coeff` value of every type pair i <= j for `ntypes` atom types, applying the
    /// commands in order (a later command overwrites), as LAMMPS does; an error names the
    /// `pair_coeff` whose range does not fit (or sets no pair) or, when a pair is left unset,
    /// the `pair_style` line ("All pair coeffs are not set" in LAMMPS).
    pub fn pair_coeff_table(&self, ntypes: u32) -> Result<Vec<TypePairCoeff>, InputError> {
        let err = |line, m: String| InputError {
            file: self.file.clone(),
            line,
            kind: InputErrorKind::PairCoeff(m),
        };
        let Some(style) = &self.pair_style else {
            return Err(err(0, "no pair_style in the script".into()));
        };
        if ntypes > MAX_TYPES_TABLE {
            return Err(err(
                style.line,
                format!("{ntypes} atom types: too many to list every type pair (limit {MAX_TYPES_TABLE})"),
            ));
        }
        let n = ntypes as usize;
        let mut table: Vec<Option<TypePairCoeff>> = vec![None; n * (n + 1) / 2];
        let index = |i: u32, j: u32| -> usize {
            let (i, j) = (i as usize - 1, j as usize - 1);
            i * n - i * (i + 1) / 2 + j
        };
        for c in &self.pair_coeffs {
            let (Some((ilo, ihi)), Some((jlo, jhi))) = (c.i.bounds(ntypes), c.j.bounds(ntypes))
            else {
                return Err(err(
                    c.line,
                    format!(
                        "`{} {}` does not fit the {ntypes} atom type(s) of the data file",
                        c.i, c.j
                    ),
                ));
            };
            let mut count = 0usize;
            for i in ilo..=ihi {
                for j in jlo.max(i)..=jhi {
                    table[index(i, j)] = Some(TypePairCoeff {
                        i,
                        j,
                        k_n: c.k_n,
                        k_na: c.k_na,
                        k_t: c.k_t,
                        line: c.line,
                    });
                    count += 1;
                }
            }
            if count == 0 {
                return Err(err(
                    c.line,
                    format!("`{} {}` sets no pair with I <= J", c.i, c.j),
                ));
            }
        }
        let mut out = Vec::with_capacity(table.len());
        for i in 1..=ntypes {
            for j in i..=ntypes {
                match table[index(i, j)] {
                    Some(c) => out.push(c),
                    None => {
                        return Err(err(
                            style.line,
                            format!("no pair_coeff sets the type pair {i} {j}"),
                        ))
                    }
                }
            }
        }
        Ok(out)
    }

    /// The total 2D gravity acceleration of the `fix gravity` commands defined at the end of
    /// the script that act on group `all` (LAMMPS adds them up); fixes on other groups are
    /// listed in the second value.
    pub fn gravity_2d(&self) -> ([f64; 2], Vec<&Fix>) {
        let mut g = [0.0, 0.0];
        let mut others = Vec::new();
        for f in &self.fixes {
            if let FixStyle::Gravity(grav) = &f.style {
                if f.group == "all" {
                    let a = grav.acceleration_2d();
                    g[0] += a[0];
                    g[1] += a[1];
                } else {
                    others.push(f);
                }
            }
        }
        (g, others)
    }

    /// Whether the atom `id` of type `atom_type` is in group `group`: `None` when the group
    /// is not defined or holds a selection this reader does not evaluate.
    pub fn in_group(&self, group: &str, id: u64, atom_type: u32) -> Option<bool> {
        if group == "all" {
            return Some(true);
        }
        let g = self.groups.iter().find(|g| g.name == group)?;
        let mut inside = false;
        for sel in &g.selections {
            inside |= match sel {
                GroupSelection::Ids(r) => r.iter().any(|r| r.contains(id)),
                GroupSelection::Types(r) => r.iter().any(|r| r.contains(u64::from(atom_type))),
                GroupSelection::Other(_) => return None,
            };
        }
        Some(inside)
    }

    /// The summed 2D acceleration of the `fix gravity` commands whose group holds the atom
    /// `id` of type `atom_type`; `None` when such a group cannot be evaluated.
    pub fn gravity_of(&self, id: u64, atom_type: u32) -> Option<[f64; 2]> {
        let mut g = [0.0, 0.0];
        for f in &self.fixes {
            if let FixStyle::Gravity(grav) = &f.style {
                if self.in_group(&f.group, id, atom_type)? {
                    let a = grav.acceleration_2d();
                    g[0] += a[0];
                    g[1] += a[1];
                }
            }
        }
        Some(g)
    }

    /// For each atom of `data` (in its order), whether a `fix nve/body` integrates it; the
    /// others are immovable (the scene's `fixed` bodies). `None` when a group of such a fix
    /// cannot be evaluated.
    pub fn integrated(&self, data: &super::LammpsData) -> Option<Vec<bool>> {
        let groups: Vec<&str> = self
            .fixes
            .iter()
            .filter(|f| f.style == FixStyle::NveBody)
            .map(|f| f.group.as_str())
            .collect();
        data.atoms
            .iter()
            .map(|a| {
                let mut any = false;
                for g in &groups {
                    any |= self.in_group(g, a.id, a.atom_type)?;
                }
                Some(any)
            })
            .collect()
    }

    /// The time step: the last `timestep`, else LAMMPS's default for the units (lj: 0.005).
    pub fn dt(&self) -> Option<f64> {
        match &self.timestep {
            Some(t) => Some(t.value),
            None => default_timestep(self.units.as_ref().map_or("lj", |u| u.value.as_str())),
        }
    }

    /// The sum of the steps of every `run`.
    pub fn total_steps(&self) -> u64 {
        self.runs
            .iter()
            .fold(0u64, |sum, r| sum.saturating_add(r.steps))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(s: &str) -> InputScript {
        read_input(s, "in.test").unwrap()
    }

    fn fail(s: &str) -> InputError {
        read_input(s, "in.test").unwrap_err()
    }

    #[test]
    fn handled_commands() {
        let s = read(
            "units lj\ndimension 2\nboundary p f p\natom_style body rounded/polygon 1 6\n\
             read_data data.x\npair_style body/rounded/polygon 0.1 0.2 0.3 0.5 0.4\n\
             pair_coeff * * 100 2\npair_coeff 2 1 80 1.5\ntimestep 0.001\n\
             fix 1 all nve/body\nfix 2 all enforce2d\nfix g all gravity 9.8 vector 0 -1 0\n\
             thermo 100\nrun 1000\n",
        );
        assert_eq!(s.units.as_ref().unwrap().value, "lj");
        assert_eq!(s.dimension.as_ref().unwrap().value, 2);
        assert_eq!(s.boundary.as_ref().unwrap().value[1], "f");
        assert_eq!(
            s.atom_style.as_ref().unwrap().value,
            AtomStyle { nmin: 1, nmax: 6 }
        );
        assert_eq!(s.read_data.as_ref().unwrap().value, "data.x");
        let ps = s.pair_style.unwrap();
        assert_eq!(
            (ps.c_n, ps.c_t, ps.mu, ps.delta_ua, ps.cutoff, ps.history),
            (0.1, 0.2, 0.3, 0.5, 0.4, false)
        );
        assert_eq!(s.pair_coeffs.len(), 2);
        assert_eq!(s.pair_coeffs[1].i, TypeRange { lo: 1, hi: Some(1) });
        assert_eq!(s.pair_coeffs[1].j, TypeRange { lo: 2, hi: Some(2) });
        assert_eq!(s.timestep.as_ref().unwrap().value, 0.001);
        assert_eq!(s.fixes.len(), 3);
        assert_eq!(s.gravity_2d().0, [0.0, -9.8]);
        assert_eq!(
            s.runs,
            vec![Run {
                steps: 1000,
                line: 14
            }]
        );
        assert_eq!(s.ignored.len(), 1);
        assert_eq!(s.ignored[0].name, "thermo");
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let t = s.pair_coeff_table(2).unwrap();
        assert_eq!(t.len(), 3);
        assert_eq!((t[1].i, t[1].j, t[1].k_n, t[1].line), (1, 2, 80.0, 8));
        assert_eq!((t[2].i, t[2].j, t[2].k_n), (2, 2, 100.0));
    }

    #[test]
    fn variables_as_lammps() {
        let s = read(
            "variable a equal 2\nvariable b index 3 4\nvariable b index 9\n\
             variable c equal v_a*${b}+0.5\nvariable s string '$c'\n\
             pair_style body/rounded/polygon ${a} $b $(v_c/13) ${s} 0.5\n\
             variable a equal 7\npair_coeff * * ${a} 1\nrun $(2^10)\n",
        );
        let ps = s.pair_style.unwrap();
        assert_eq!((ps.c_n, ps.c_t, ps.mu, ps.delta_ua), (2.0, 3.0, 0.5, 6.5));
        assert_eq!(s.pair_coeffs[0].k_n, 7.0);
        assert_eq!(s.runs[0].steps, 1024);
        // equal-style values reach commands through %.15g, as in LAMMPS
        let s = read("variable d equal 1/3\ntimestep ${d}\n");
        assert_eq!(s.timestep.unwrap().value, 0.333333333333333);
        let s = read("timestep $(1/3)\n");
        assert_eq!(s.timestep.unwrap().value, 1.0 / 3.0);
        // -var overrides index variables
        let s = read_input_with_vars(
            "variable steps index 100\nrun ${steps}\n",
            "in.x",
            &[("steps", &["7"])],
        )
        .unwrap();
        assert_eq!(s.runs[0].steps, 7);
    }

    #[test]
    fn errors_name_the_line() {
        let e = fail("units lj\n\npair_style body/rounded/polygon 1 1 1 1\n");
        assert_eq!(e.line, 3);
        assert!(matches!(e.kind, InputErrorKind::ArgCount { .. }), "{e}");
        assert!(e.to_string().starts_with("in.test:3: pair_style"), "{e}");
        let e = fail("pair_style body/rounded/polygon 1 1 nan 1 1\n");
        assert!(matches!(e.kind, InputErrorKind::BadNumber { .. }), "{e}");
        assert!(e.to_string().contains("mu"), "{e}");
        let e = fail("\n\nrun ${n}\n");
        assert_eq!(
            (e.line, matches!(e.kind, InputErrorKind::Substitution(_))),
            (3, true)
        );
        let e = fail("timestep 0.1 &\n  0.2\nrun 1\n");
        assert_eq!(e.line, 1);
        for (bad, line) in [
            ("pair_style lj/cut 2.5\n", 1),
            ("pair_style body/rounded/polygon 1 1 1 1 1 nohistory\n", 1),
            ("pair_coeff * * 1 1\n", 1),
            (
                "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff * * 1\n",
                2,
            ),
            (
                "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff 0 1 1 1\n",
                2,
            ),
            (
                "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff a b 1 1\n",
                2,
            ),
            (
                "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff 2*1 1 1 1\n",
                2,
            ),
            ("fix g all gravity 1 vector 0 0 1\n", 1),
            ("fix g all gravity v_g vector 0 -1 0\n", 1),
            ("fix g all gravity 1 vector 0 -1 0 disable\n", 1),
            ("fix g all gravity 1 sideways 3\n", 1),
            ("fix 1 all nve/body extra\n", 1),
            ("unfix 3\n", 1),
            ("run 1.5\n", 1),
            ("run -1\n", 1),
            ("run 10 upto\n", 1),
            ("timestep 0\n", 1),
            ("timestep -1\n", 1),
            ("dimension 3\n", 1),
            ("units furlongs\n", 1),
            ("boundary p p f\n", 1),
            ("atom_style sphere\n", 1),
            ("atom_style body rounded/polygon 3 2\n", 1),
            ("read_data a\nread_data b\n", 2),
            ("read_data a add append\n", 1),
            ("variable x string a b\n", 1),
            ("variable x index\n", 1),
            ("variable x equal 1\nvariable x string 2\n", 2),
            ("variable x frob 1\n", 1),
            ("variable 'a b' equal 1\n", 1),
            ("variable x loop 3\ntimestep $x\n", 2),
            ("variable x equal 1/0\ntimestep $x\n", 2),
            ("variable x equal step\ntimestep ${x}\n", 2),
            ("print 'abc\n", 1),
            ("print 'a'b\n", 1),
        ] {
            let e = fail(bad);
            assert_eq!(e.line, line, "{bad:?}: {e}");
        }
    }

    #[test]
    fn ignored_and_notes() {
        let s = read(
            "replicate 4 4 1\nvelocity all create ${T} 5\nprint $(temp)\nthermo_style custom step\n",
        );
        let names: Vec<_> = s.ignored.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["replicate", "velocity", "print", "thermo_style"]);
        assert!(s.ignored[0].note.is_some());
        assert!(s.ignored[3].note.is_none());
        // the failed substitutions in ignored commands are warnings
        assert_eq!(s.warnings.len(), 2, "{:?}", s.warnings);
        assert_eq!(s.warnings[0].line, 2);
        let s = read("run 1\nquit\nrun 2\n");
        assert_eq!(s.runs.len(), 1);
    }

    #[test]
    fn groups() {
        let s = read(
            "group mobile id 1 3:7:2 10:12\ngroup mobile type 4\ngroup lower id < 5\n\
             group heavy type 2:3\ngroup gone id 1\ngroup gone delete\n",
        );
        let ids: Vec<u64> = (1..=13)
            .filter(|&i| s.in_group("mobile", i, 1) == Some(true))
            .collect();
        assert_eq!(ids, [1, 3, 5, 7, 10, 11, 12]);
        assert_eq!(s.in_group("mobile", 2, 4), Some(true));
        assert_eq!(s.in_group("lower", 2, 1), None);
        assert_eq!(s.in_group("heavy", 9, 3), Some(true));
        assert_eq!(s.in_group("gone", 1, 1), None);
        assert_eq!(s.in_group("all", 99, 9), Some(true));
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        for bad in [
            "group all id 1\n",
            "group g id 3:1\n",
            "group g id x\n",
            "group g\n",
            "group g id 1:2:0\n",
        ] {
            assert_eq!(fail(bad).line, 1, "{bad}");
        }
    }

    #[test]
    fn fixes_replace_and_unfix() {
        let s = read(
            "fix g all gravity 2 vector 0 -1 0\nfix h all gravity 1 vector 1 0 0\n\
             fix g all gravity 1 vector 3 4 0\nunfix h\nfix w mobile gravity 1 chute 10\n",
        );
        let (g, others) = s.gravity_2d();
        assert_eq!(g, [0.6, 0.8]);
        assert_eq!(others.len(), 1);
        assert_eq!(s.fixes[0].line, 3);
    }

    #[test]
    fn gravity_directions_as_lammps() {
        // LAMMPS 22 Jul 2025 (2D) printed these accelerations (force / mass), magnitude 9.8.
        let g = |d| Gravity {
            magnitude: 9.8,
            direction: d,
        };
        use GravityDirection::*;
        assert_eq!(
            g(Vector {
                x: 3.0,
                y: -4.0,
                z: 0.0
            })
            .acceleration_2d(),
            [5.88, -7.840000000000001]
        );
        assert_eq!(
            g(Vector {
                x: 0.0,
                y: -1.0,
                z: 1.0
            })
            .acceleration_2d(),
            [0.0, -9.8]
        );
        assert_eq!(
            g(Spherical {
                phi: 30.0,
                theta: 45.0
            })
            .acceleration_2d(),
            [6.929646455628165, 6.929646455628166]
        );
        assert_eq!(
            g(Spherical {
                phi: 0.0,
                theta: 90.0
            })
            .acceleration_2d(),
            [9.8, 6.000769315822031e-16]
        );
        assert_eq!(
            g(Chute { angle: 10.0 }).acceleration_2d(),
            [1.7017521411359169, -9.65111597951964]
        );
        assert_eq!(
            g(Chute { angle: 0.0 }).acceleration_2d(),
            [1.2001538631644061e-15, -9.8]
        );
    }

    #[test]
    fn pair_coeff_table_checks() {
        let s = read(
            "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff 1 1 5 1\npair_coeff 1*2 2* 6 1 3\n",
        );
        // 2 types: (1 1) from line 2, (1 2) and (2 2) from line 3
        let t = s.pair_coeff_table(2).unwrap();
        let got: Vec<_> = t.iter().map(|c| (c.i, c.j, c.k_n, c.k_t, c.line)).collect();
        assert_eq!(
            got,
            [
                (1, 1, 5.0, None, 2),
                (1, 2, 6.0, Some(3.0), 3),
                (2, 2, 6.0, Some(3.0), 3)
            ]
        );
        // 3 types: i runs over 1..=2 only, so (3 3) is never set
        let e = s.pair_coeff_table(3).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.to_string().contains("3 3"), "{e}");
        let s = read("pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff 3 3 5 1\n");
        assert_eq!(s.pair_coeff_table(2).unwrap_err().line, 2);
        assert!(s.pair_coeff_table(i32::MAX as u32).is_err());
        let s = read("pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff 2 1*1 5 1\n");
        let e = s.pair_coeff_table(2).unwrap_err();
        assert!(e.to_string().contains("sets no pair"), "{e}");
        assert_eq!(e.line, 2);
        // a new pair_style discards earlier coefficients
        let s = read(
            "pair_style body/rounded/polygon 1 1 1 1 1\npair_coeff * * 5 1\n\
             pair_style body/rounded/polygon 1 1 1 1 1\n",
        );
        assert!(s.pair_coeffs.is_empty());
    }
}
