//! Physics hooks that switch Rapier's own contact response off for DEM–DEM pairs.


use super::rapier::dynamics::RigidBodyHandle;
use super::rapier::geometry::{
    ColliderHandle, SolverFlags,
};
use super::rapier::pipeline::{
    ActiveHooks, ContactModificationContext, PairFilterContext, PhysicsHooks,
};

use super::registry::ColliderLookup;

/// Physics hooks that turn Rapier's contact response off for DEM–DEM pairs (the stage's
/// forces act instead) and leave every other pair to Rapier, or to the user's own hooks.
///
/// DEM colliders carry `ActiveHooks::FILTER_CONTACT_PAIRS`. For a pair of two DEM colliders
/// the filter returns `None` (no manifold: measured 3× cheaper than
/// `Some(SolverFlags::empty())`, and the pair stays in `NarrowPhase::contact_pairs`). For a
/// DEM collider against an ordinary one it defers to the inner hooks if the other collider
/// asked for filtering, else applies Rapier's default rule (contacts unless both bodies are
/// non-dynamic).
pub struct DemHooks<'a> {
    pub(super) lookup: &'a ColliderLookup,
    pub(super) inner: &'a dyn PhysicsHooks,
}

impl DemHooks<'_> {
    /// Whether the collider is a registered DEM grain.
    pub fn is_dem(&self, collider: ColliderHandle) -> bool {
        self.lookup.get(collider).is_some()
    }
}

impl PhysicsHooks for DemHooks<'_> {
    fn filter_contact_pair(&self, ctx: &PairFilterContext) -> Option<SolverFlags> {
        let dem1 = self.is_dem(ctx.collider1);
        let dem2 = self.is_dem(ctx.collider2);
        if dem1 && dem2 {
            return None;
        }
        let wants_filter = |h: ColliderHandle| {
            ctx.colliders
                .get(h)
                .is_some_and(|c| c.active_hooks().contains(ActiveHooks::FILTER_CONTACT_PAIRS))
        };
        let other = if dem1 { ctx.collider2 } else { ctx.collider1 };
        if !(dem1 || dem2) || wants_filter(other) {
            return self.inner.filter_contact_pair(ctx);
        }
        // Rapier's default rule, which an active filter replaces: no contact between two
        // non-dynamic bodies.
        let dynamic = |b: Option<RigidBodyHandle>| {
            b.and_then(|b| ctx.bodies.get(b))
                .is_some_and(|b| b.is_dynamic())
        };
        if dynamic(ctx.rigid_body1) || dynamic(ctx.rigid_body2) {
            Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
        } else {
            None
        }
    }

    fn filter_intersection_pair(&self, ctx: &PairFilterContext) -> bool {
        self.inner.filter_intersection_pair(ctx)
    }

    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        self.inner.modify_solver_contacts(ctx)
    }
}
