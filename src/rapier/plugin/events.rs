//! The events of DEM pairs: which pairs interact at each evaluation, the pairs that started
//! or stopped, the force-threshold events, and their delivery to a Rapier `EventHandler`.

use super::rapier::dynamics::RigidBodySet;
use super::rapier::geometry::{ColliderHandle, ColliderSet, CollisionEvent, CollisionEventFlags};
use super::rapier::math::{Real, Vector};
use super::rapier::pipeline::{ActiveEvents, EventHandler};

use super::contact::{DemContactId, DemEvent, DemPair};
use super::convert::real;
use super::registry::Entry;
use crate::kernel::ContactRecord;

/// One interacting pair of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct PairState {
    id: DemContactId,
    pair: DemPair,
    magnitude: Real,
    max_force: (Real, Real),
    /// Whether the force passed the threshold at this evaluation.
    above: bool,
    /// Whether one of the colliders asked for collision events (kept for removed grains).
    wants_collision: bool,
}

/// The interacting pairs of the evaluations and the events found between them.
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(super) struct EventState {
    /// The pairs at the last collected evaluation, by id.
    before: Vec<PairState>,
    /// The pairs of the latest evaluation, by id.
    now: Vec<PairState>,
    /// Whether `now` is newer than the last collection.
    due: bool,
    /// Pairs of unregistered grains, to end with a `removed` event.
    removed: Vec<PairState>,
    /// The events of the last collection.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub(super) events: Vec<DemEvent>,
}

impl EventState {
    /// Records the interacting pairs of an evaluation (a pair interacts when the law applied a
    /// force between its grains).
    pub(super) fn evaluated(&mut self, contacts: &[ContactRecord], entries: &[Entry]) {
        self.now.clear();
        for c in contacts.iter().filter(|c| c.applied) {
            let (Some(a), Some(b)) = (entries.get(c.body_a), entries.get(c.body_b)) else {
                continue;
            };
            let id = DemContactId::new(a.id, b.id, c.shift);
            // Body 1 of the pair is the grain of the lower id; forces are on it.
            let (first, second, sign) = if a.id <= b.id {
                (a, b, 1.0)
            } else {
                (b, a, -1.0)
            };
            let f = (c.force_normal + c.force_tangential) * sign;
            let pair = DemPair {
                id,
                collider1: first.handle.collider,
                collider2: second.handle.collider,
                body1: first.handle.body,
                body2: second.handle.body,
            };
            let m = real(f.norm());
            self.now.push(PairState {
                id,
                pair,
                magnitude: m,
                max_force: (real(f.x), real(f.y)),
                above: false,
                wants_collision: false,
            });
        }
        self.now.sort_by_key(|p| p.id);
        // One entry per pair: the magnitudes summed, the largest force kept.
        let mut merged: Vec<PairState> = Vec::with_capacity(self.now.len());
        for p in self.now.drain(..) {
            match merged.last_mut() {
                Some(q) if q.id == p.id => {
                    let norm = |f: (Real, Real)| f.0 * f.0 + f.1 * f.1;
                    if norm(p.max_force) > norm(q.max_force) {
                        q.max_force = p.max_force;
                    }
                    q.magnitude += p.magnitude;
                }
                _ => merged.push(p),
            }
        }
        self.now = merged;
        self.due = true;
    }

    /// A grain was unregistered: its pairs end (with the `removed` flag at the next
    /// collection).
    pub(super) fn grain_removed(&mut self, id: u64) {
        let of = |p: &PairState| p.id.grain1 == id || p.id.grain2 == id;
        let mut gone: Vec<PairState> = self.before.iter().filter(|p| of(p)).copied().collect();
        self.before.retain(|p| !of(p));
        self.now.retain(|p| !of(p));
        self.removed.append(&mut gone);
    }

    /// Finds the events between the last collected evaluation and the latest.
    pub(super) fn collect(&mut self, colliders: &ColliderSet) {
        self.events.clear();
        let flags = |h: ColliderHandle| colliders.get(h).map(|c| (c.active_events(), c.contact_force_event_threshold()));
        let wants_collision = |p: &DemPair| {
            [p.collider1, p.collider2].iter().any(|&h| {
                flags(h).is_some_and(|(e, _)| e.contains(ActiveEvents::COLLISION_EVENTS))
            })
        };
        for p in self.removed.drain(..) {
            if p.wants_collision {
                self.events.push(DemEvent::Stopped {
                    pair: p.pair,
                    removed: true,
                });
            }
        }
        if !self.due {
            return;
        }
        self.due = false;
        let threshold = |p: &DemPair| {
            [p.collider1, p.collider2]
                .iter()
                .map(|&h| match flags(h) {
                    Some((e, t)) if e.contains(ActiveEvents::CONTACT_FORCE_EVENTS) => t,
                    _ => Real::MAX,
                })
                .fold(Real::MAX, Real::min)
        };
        // Merge of the two sorted lists.
        let (mut i, mut j) = (0, 0);
        let (before, now) = (&self.before, &mut self.now);
        while i < before.len() || j < now.len() {
            let order = match (before.get(i), now.get(j)) {
                (Some(b), Some(n)) => b.id.cmp(&n.id),
                (Some(_), None) => std::cmp::Ordering::Less,
                _ => std::cmp::Ordering::Greater,
            };
            match order {
                std::cmp::Ordering::Less => {
                    let b = &before[i];
                    let pair = b.pair;
                    if wants_collision(&pair) || b.wants_collision {
                        self.events.push(DemEvent::Stopped {
                            pair,
                            removed: false,
                        });
                    }
                    i += 1;
                }
                order => {
                    let was_above = order == std::cmp::Ordering::Equal && before[i].above;
                    let n = &mut now[j];
                    let pair = n.pair;
                    n.wants_collision = wants_collision(&pair);
                    if order == std::cmp::Ordering::Greater && n.wants_collision {
                        self.events.push(DemEvent::Started(pair));
                    }
                    let t = threshold(&pair);
                    n.above = t < Real::MAX && n.magnitude > t;
                    if n.above {
                        self.events.push(DemEvent::Force {
                            pair,
                            total_force_magnitude: n.magnitude,
                            max_force: Vector::new(n.max_force.0, n.max_force.1),
                            started: !was_above,
                        });
                    }
                    if order == std::cmp::Ordering::Equal {
                        i += 1;
                    }
                    j += 1;
                }
            }
        }
        self.before.clone_from(&self.now);
    }

    /// Gives the started and stopped pairs of the last collection to `handler` as Rapier
    /// collision events (no Rapier contact pair exists for a DEM pair: `None`).
    pub(super) fn deliver(
        &self,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        handler: &dyn EventHandler,
    ) {
        for e in &self.events {
            let event = match *e {
                DemEvent::Started(p) => {
                    CollisionEvent::Started(p.collider1, p.collider2, CollisionEventFlags::empty())
                }
                DemEvent::Stopped { pair, removed } => CollisionEvent::Stopped(
                    pair.collider1,
                    pair.collider2,
                    if removed {
                        CollisionEventFlags::REMOVED
                    } else {
                        CollisionEventFlags::empty()
                    },
                ),
                DemEvent::Force { .. } => continue,
            };
            handler.handle_collision_event(bodies, colliders, event, None);
        }
    }
}
