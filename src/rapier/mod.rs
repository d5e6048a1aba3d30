//! The Rapier 0.36 plugin: DEM rounded polygons inside an ordinary Rapier 2D world.
//!
//! One source (the files in `plugin/`) is compiled once per precision, as Rapier builds `rapier2d` and
//! `rapier2d-f64` from one tree: [`f64`](mod@f64) (feature `f64`, `rapier2d-f64`) and [`f32`](mod@f32) (feature
//! `f32`, `rapier2d`). The features are additive; the kernel stays f64 in both.
//!
//! # How it works
//! - A [`f64::DemStage`] holds the registry of DEM colliders (a kernel
//!   [`RoundedPolygon`](crate::kernel::RoundedPolygon), mass, moment of inertia, type) in
//!   registration order. Pair roles follow that order (i = the lower index), as in the kernel.
//! - Its hooks ([`f64::DemHooks`]) return `None` from `filter_contact_pair` for every DEM–DEM
//!   pair (walls included): Rapier computes no manifold and applies no impulse, but the pair
//!   stays in `NarrowPhase::contact_pairs` (verified in `tests/rapier_plugin.rs`). Pairs of a
//!   DEM collider with an ordinary collider keep Rapier's normal contact (or go to the user's
//!   own hooks, chained with [`f64::DemStage::hooks_with`]).
//! - Once per step the stage reads the current poses and velocities of the DEM bodies,
//!   computes the kernel forces and adds them to the user's own forces and torques for the
//!   step (the user's are given back after it: `user_force()` reads what the user set). Then
//!   Rapier steps. With one solver substep Rapier's integration is semi-implicit Euler, which with
//!   the half-kick start is exactly LAMMPS's velocity-Verlet position sequence.
//! - Candidate pairs come from the kernel's own Verlet list over the grains' current centres,
//!   rebuilt whenever a grain has moved more than half the skin since the last build (a
//!   teleport too): no pair of the kernel's geometric rule (centre distance ≤ bounding_i +
//!   bounding_j + cutoff) is ever missed, whatever Rapier's prediction distance. Rapier's
//!   narrow-phase pairs are one step old and depend on the colliders' AABB margins; they are
//!   checked against the kernel in the tests ([`f64::DemStage::check_narrow_phase`]) but
//!   never relied on. DEM colliders keep a zero contact skin, so that their ordinary Rapier
//!   contacts with non-DEM colliders have no gap.
//! - Fixed and kinematic bodies with DEM colliders are walls: the kernel uses their Rapier
//!   velocity and gives them no force (infinite mass).
//!
//! # Precision and cost
//! - f64, [`DemRotation::Richardson`]: a Rapier run equals a kernel run to round-off (7e-13
//!   over 1,000 steps of dense packings, both laws) and the LAMMPS trajectories to 1.6e-12
//!   (`tests/rapier_plugin.rs`, asserted at 100× these).
//!   [`DemRotation::Rapier`] equals the kernel's `RotationRule::Linearized` to 5e-13.
//! - f32: Rapier stores positions in f32, so each step rounds x + dt·v to an ulp of |x|;
//!   deviations from the kernel grow with the coordinates (1e-4 over 1,000 steps near the
//!   origin, 0.2 over 2,000 steps on a 40-unit lattice).
//! - Cost: the kernel's force evaluation plus Rapier's step; the Richardson rotation adds
//!   Rapier's handling of one user-set rotation per grain and step (0.5 µs per grain).
//!
//! # Drop into a Rapier project
//! The user's loop changes by one call: `dem.step(...)` replaces `pipeline.step(...)`, with the
//! user's hooks as an argument (chained after the DEM hooks). See the example on [`f64`](mod@f64) (a doc
//! test, compiled with the `f64` feature).
//!
//! # Settings and why
//! Every Rapier setting the stage changes, with its reason, is in the table "What the plugin
//! sets, and why" of the crate's README; [`f64::DemStage::unregister`] gives each back.
//!
//! # Modules
//! `stage` (the law, settings and registry), `registry` (registration, unregistration,
//! removal), `step` (the force stage of a step), `query` (forces, contacts, states),
//! `events` (DEM pair events), `shape` (the conversion to and from parry shapes), `snapshot`
//! (serde, feature `serde`), `hooks`, `contact`, `collider`, `convert`.

mod common;
#[cfg(any(feature = "f64", feature = "f32"))]
pub(crate) use common::{half_turn_crossing, richardson_step, rot_of_rotor, unwrap_angle};
pub use common::{CandidateReport, DemEnergies, DemError, DemRotation, DemSettings};

/// The plugin's modules, compiled once per precision from the files in `plugin/` (as Rapier
/// builds `rapier2d` and `rapier2d-f64` from one tree); each file reaches the precision's
/// Rapier crate as `super::rapier`.
macro_rules! plugin_modules {
    () => {
        #[path = "plugin/collider.rs"]
        mod collider;
        #[path = "plugin/contact.rs"]
        mod contact;
        #[path = "plugin/convert.rs"]
        mod convert;
        #[path = "plugin/events.rs"]
        mod events;
        #[path = "plugin/hooks.rs"]
        mod hooks;
        #[path = "plugin/query.rs"]
        mod query;
        #[path = "plugin/registry.rs"]
        mod registry;
        #[path = "plugin/shape.rs"]
        pub mod shape;
        #[cfg(feature = "serde")]
        #[path = "plugin/snapshot.rs"]
        mod snapshot;
        #[path = "plugin/stage.rs"]
        mod stage;
        #[path = "plugin/step.rs"]
        mod step;

        pub use collider::{DemCollider, DemForce, DemHandle, GrainKey};
        pub use contact::{DemContact, DemContactId, DemEvent, DemPair};
        pub use convert::{configure_integration_parameters, dem_integration_parameters};
        // Used by the application's scene runner (feature `cli`).
        #[cfg_attr(not(feature = "cli"), allow(unused_imports))]
        pub(crate) use convert::{real, to64, vec_real};
        pub use hooks::DemHooks;
        pub use shape::collider_shape;
        pub use stage::DemStage;
    };
}

#[cfg(feature = "f64")]
pub mod f64;

#[cfg(feature = "f32")]
pub mod f32;
