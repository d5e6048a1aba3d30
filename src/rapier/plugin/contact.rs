//! The contacts the stage reports (with Rapier handles) and the events of their pairs.

use super::rapier::dynamics::RigidBodyHandle;
use super::rapier::geometry::ColliderHandle;
use super::rapier::math::{Real, Vector};

use crate::kernel::ContactKind;

/// The identity of an interacting pair of grains: the stable ids of the two grains (lower
/// first, [`super::DemStage::grain_id`]) and, in a periodic box, the periods between their
/// unwrapped positions. It is the key of the pair's friction spring, so it stays the same
/// while the pair stays within range, whatever else is registered, removed or renumbered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DemContactId {
    /// The lower of the two grain ids.
    pub grain1: u64,
    /// The higher of the two grain ids.
    pub grain2: u64,
    /// Periods of `grain2`'s image as seen from `grain1` ([0, 0] in open space).
    pub shift: [i32; 2],
}

impl DemContactId {
    /// The id of the pair of grain `a` with the image of grain `b` at `shift` (as seen from
    /// `a`), in either order.
    pub fn new(a: u64, b: u64, shift: [i32; 2]) -> Self {
        if a <= b {
            Self {
                grain1: a,
                grain2: b,
                shift,
            }
        } else {
            Self {
                grain1: b,
                grain2: a,
                shift: [-shift[0], -shift[1]],
            }
        }
    }
}

/// One interaction of the last force evaluation, with Rapier handles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemContact {
    /// The pair's identity (constant while it stays within range; its spring's key).
    pub id: DemContactId,
    /// Kind of interaction.
    pub kind: ContactKind,
    /// Collider owning `point1` (the vertex owner for vertex–edge).
    pub collider1: ColliderHandle,
    /// The other collider.
    pub collider2: ColliderHandle,
    /// Body of `collider1`.
    pub body1: RigidBodyHandle,
    /// Body of `collider2`.
    pub body2: RigidBodyHandle,
    /// Unit normal from body 2 toward body 1 (a repulsive force on body 1 points along it).
    pub normal: Vector,
    /// The contact point, midway between the two rounded surfaces.
    pub point: Vector,
    /// Point on body 1's core (vertex or disk centre).
    pub point1: Vector,
    /// Point on body 2's core (vertex, foot point on the edge, or disk centre; in a periodic
    /// box, on the image of body 2 that body 1 meets).
    pub point2: Vector,
    /// Surface separation (negative = overlap).
    pub separation: Real,
    /// Normal part of the force on body 1 (zero if not applied).
    pub normal_force: Vector,
    /// Tangential part of the force on body 1 (zero if not applied).
    pub tangential_force: Vector,
    /// Whether the law applied this interaction's force.
    pub applied: bool,
}

/// The handles of the two grains of an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DemPair {
    /// The pair's identity.
    pub id: DemContactId,
    /// Collider of the grain with the lower id.
    pub collider1: ColliderHandle,
    /// Collider of the other grain.
    pub collider2: ColliderHandle,
    /// Body of `collider1`.
    pub body1: RigidBodyHandle,
    /// Body of `collider2`.
    pub body2: RigidBodyHandle,
}

/// What happened to a pair of grains in a step (see [`super::DemStage::events`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DemEvent {
    /// The pair began to interact: the law applied a force between the two grains (an
    /// overlap or the cohesive zone) and did not in the evaluation before.
    Started(DemPair),
    /// The pair stopped interacting; `removed` when one of the grains was unregistered.
    Stopped {
        /// The pair.
        pair: DemPair,
        /// Whether a grain of the pair was unregistered (its handles may be gone).
        removed: bool,
    },
    /// The sum of the magnitudes of the pair's interaction forces exceeded the smaller
    /// contact-force-event threshold of the two colliders (Rapier's rule for
    /// `ActiveEvents::CONTACT_FORCE_EVENTS`).
    Force {
        /// The pair.
        pair: DemPair,
        /// Σ |normal + tangential force| over the pair's applied interactions.
        total_force_magnitude: Real,
        /// The largest of those forces, as a vector on body 1.
        max_force: Vector,
        /// Whether the threshold was not exceeded at the evaluation before.
        started: bool,
    },
}
