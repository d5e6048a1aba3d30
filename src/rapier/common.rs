//! Precision-independent parts of the plugin: errors, settings, rotation helpers.
#![cfg_attr(not(any(feature = "f64", feature = "f32")), allow(dead_code))]

use crate::kernel::{BodyError, CoeffError, HistoryError, KernelError, ParamError, ShapeError};

/// Why the stage refused a request or could not step. Handles are given as raw
/// `(index, generation)` parts, the same for both precisions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemError {
    /// The shape is not a valid rounded polygon.
    #[error("bad shape: {0}")]
    Shape(#[from] ShapeError),
    /// Rapier/parry cannot build a collider for the shape.
    #[error("bad shape: {0}")]
    BadShape(String),
    /// Mass, inertia or type out of range.
    #[error("bad body: {0}")]
    Body(#[from] BodyError),
    /// A law parameter (or gravity, or a setting) out of range.
    #[error("bad parameter: {0}")]
    Param(#[from] ParamError),
    /// A pair coefficient out of range, or a bad type.
    #[error("bad pair coefficient: {0}")]
    Coeff(#[from] CoeffError),
    /// Friction-history parameters out of range.
    #[error("bad friction history: {0}")]
    History(#[from] HistoryError),
    /// The kernel refused the grains (see the message).
    #[error("{0}")]
    Kernel(KernelError),
    /// No such rigid body in the set.
    #[error("unknown rigid body {0:?}")]
    UnknownBody((u32, u32)),
    /// No such collider in the set.
    #[error("unknown collider {0:?}")]
    UnknownCollider((u32, u32)),
    /// A collision-group bit outside 0–31.
    #[error("collision-group bit must be in 0..=31, got {0}")]
    BadGroup(u8),
    /// The collider has no parent body.
    #[error("collider {0:?} has no parent body")]
    NoParent((u32, u32)),
    /// The body already has a DEM collider.
    #[error("rigid body {0:?} already has a DEM collider")]
    AlreadyRegistered((u32, u32)),
    /// A registered body is no longer in the set (unregister it before removing it).
    #[error("registered rigid body {0:?} is missing from the set")]
    MissingBody((u32, u32)),
    /// No grain with this registration index.
    #[error("no DEM grain with index {0}")]
    UnknownIndex(usize),
    /// Velocities were asked before any force evaluation.
    #[error("no force evaluation yet: call evaluate first")]
    NotEvaluated,
    /// dt not finite and > 0.
    #[error("time step must be finite and > 0, got {0}")]
    BadTimeStep(f64),
    /// A grain's state or force is not finite (the run blew up, or the grain was placed
    /// beyond what the precision holds, e.g. |x| > 3.4e38 in f32). Nothing was applied.
    #[error("grain {index} (rigid body {body:?}) has a non-finite {what} at step {step} (the state blew up: reduce dt?)")]
    NonFinite {
        /// Registration index of the grain.
        index: usize,
        /// Its rigid body, as raw `(index, generation)` parts.
        body: (u32, u32),
        /// What is not finite: `position`, `rotation`, `velocity`, `angular velocity`,
        /// `force`, `torque` or `kinetic energy` (finite velocities whose energy overflows).
        what: &'static str,
        /// Steps taken by the stage when it was found.
        step: u64,
    },
    /// The pair energy or a work tally of the evaluation is not finite (the coefficients,
    /// overlaps or velocities overflow) although every force is; nothing was applied.
    #[error("the {what} is not finite at step {step} (the coefficients or the state overflow)")]
    NonFiniteEnergy {
        /// `pair energy`, `work of the j_a excess`, `work of damping and friction` or `contact
        /// force` (a recorded contact with a non-finite number).
        what: &'static str,
        /// Steps taken by the stage when it was found.
        step: u64,
    },
    /// A body to be registered has a non-finite state in Rapier's precision (f32 holds no
    /// magnitude above 3.4e38); nothing was inserted.
    #[error("grain {index} would have a non-finite {what} (f32 holds no magnitude above 3.4e38)")]
    NonFiniteInput {
        /// The registration index it would have had.
        index: usize,
        /// What is not finite: `position`, `rotation`, `velocity` or `angular velocity`.
        what: &'static str,
    },
    /// A handle (or index) that names no registered grain.
    #[error("{0} is not a registered DEM grain")]
    NotAGrain(String),
    /// A parry shape with no rounded-polygon form (compound, mesh, half-space, ...).
    #[error("a {0} shape has no rounded-polygon form (supported: ball, capsule, segment, cuboid, round cuboid, triangle, round triangle, convex polygon, round convex polygon)")]
    UnsupportedShape(String),
    /// The grain's body has locked axes.
    #[error("a DEM grain's body must have no locked axes (the law gives it a force and a torque)")]
    LockedAxes,
    /// Another collider of the body has mass: Rapier's mass of the body would not be the
    /// grain's.
    #[error("collider {collider:?} on the grain's body has mass {mass}: give it density 0 (the grain's mass is the body's)")]
    MassiveCollider {
        /// The other collider, as raw `(index, generation)` parts.
        collider: (u32, u32),
        /// Its mass.
        mass: f64,
    },
    /// The collider's shape (at its offset from the body) is not the grain's.
    #[error("collider {collider:?} does not match the DEM grain: {detail}")]
    ShapeMismatch {
        /// The collider, as raw `(index, generation)` parts.
        collider: (u32, u32),
        /// What differs.
        detail: String,
    },
    /// `DemSettings::dem_group` changed while grains are registered.
    #[error(
        "dem_group can only change while no grain is registered (it is applied at registration)"
    )]
    GroupChange,
    /// A saved world or stage that cannot be restored (undecodable, or inconsistent).
    #[error("cannot restore: {0}")]
    Restore(String),
    /// The given angle does not match the body's Rapier rotation.
    #[error("angle {given} does not match the body's rotation ({rapier} rad)")]
    AngleMismatch {
        /// The angle given.
        given: f64,
        /// The angle of Rapier's rotation.
        rapier: f64,
    },
}

impl From<KernelError> for DemError {
    fn from(e: KernelError) -> Self {
        match e {
            KernelError::Param(p) => DemError::Param(p),
            KernelError::Coeff(c) => DemError::Coeff(c),
            KernelError::History(h) => DemError::History(h),
            KernelError::Body { source, .. } => DemError::Body(source),
            KernelError::NonFiniteEnergy { what, step } => DemError::NonFiniteEnergy { what, step },
            e => DemError::Kernel(e),
        }
    }
}

impl DemSettings {
    /// Checks the settings: a Verlet skin, if given, finite and >= 0; the collision-group bit
    /// in 0–31. (`threads` 0 counts as 1.)
    pub fn validate(&self) -> Result<(), DemError> {
        if let Some(skin) = self.verlet_skin {
            if !(skin.is_finite() && skin >= 0.0) {
                return Err(DemError::Param(ParamError {
                    name: "verlet_skin",
                    value: skin,
                    rule: "finite and >= 0",
                }));
            }
        }
        match self.dem_group {
            Some(bit) if bit > 31 => Err(DemError::BadGroup(bit)),
            _ => Ok(()),
        }
    }
}

/// How the orientation of dynamic DEM bodies advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum DemRotation {
    /// After each Rapier step the rotation is set by LAMMPS's Richardson rule with the step's
    /// angular velocity (kernel `RotationRule::Richardson`): equals LAMMPS to round-off.
    #[default]
    Richardson,
    /// Rapier's own linearised rotation (a turn by atan(ω·dt) per step; kernel
    /// `RotationRule::Linearized`).
    Rapier,
}

/// Settings of a DEM stage.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DemSettings {
    /// Rotation rule of dynamic grains.
    pub rotation: DemRotation,
    /// Verlet skin of the candidate list; `None` = 0.2 × the mean bounding radius.
    pub verlet_skin: Option<f64>,
    /// Whether the per-contact forces of the last step are kept (`contacts()`).
    pub record_contacts: bool,
    /// Threads of the kernel's pair loop (1 = the calling thread; results are bitwise
    /// identical for any count; needs the crate's `parallel` feature to have an effect).
    pub threads: usize,
    /// Collision-group bit (0–31) reserved for DEM colliders: a grain's collider gets that
    /// group as its only membership and loses it from its filter, so Rapier's broad phase
    /// never pairs two grains (they then cost Rapier nothing; the stage's own Verlet list
    /// finds them). Other colliders touch grains as long as their filter has the bit (the
    /// default filter has every bit). `None` leaves collision groups alone: DEM pairs then
    /// reach Rapier's narrow phase and the hook turns them off. Applied when a grain is
    /// registered.
    pub dem_group: Option<u8>,
}

impl Default for DemSettings {
    fn default() -> Self {
        Self {
            rotation: DemRotation::Richardson,
            verlet_skin: None,
            record_contacts: true,
            threads: 1,
            dem_group: Some(31),
        }
    }
}

/// Result of checking Rapier's narrow-phase pairs against the kernel's candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CandidateReport {
    /// Pairs in the kernel's Verlet list.
    pub kernel_candidates: usize,
    /// Pairs with at least one interaction within the cutoff in the last evaluation.
    pub interacting: usize,
    /// DEM–DEM pairs in Rapier's narrow phase.
    pub rapier_pairs: usize,
    /// Interacting pairs Rapier does not list.
    pub missing_in_rapier: usize,
}

/// Energies of a DEM state (dynamic grains only; walls and kinematic bodies excluded).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DemEnergies {
    /// Σ ½·m·|v|² with synchronised velocities.
    pub translational: f64,
    /// Σ ½·izz·ω² with synchronised angular velocities.
    pub rotational: f64,
    /// Pair energy of the law.
    pub pair: f64,
}

impl DemEnergies {
    /// Kinetic energy, translational plus rotational.
    pub fn kinetic(&self) -> f64 {
        self.translational + self.rotational
    }

    /// Kinetic plus pair energy.
    pub fn total(&self) -> f64 {
        self.kinetic() + self.pair
    }
}

// The rotation rules are the kernel's own, so both engines turn bodies identically.
#[cfg(any(feature = "f64", feature = "f32"))]
pub(crate) use crate::kernel::integrate::{
    half_turn_crossing, richardson as richardson_step, rot_of_rotor, unwrap_angle,
};
