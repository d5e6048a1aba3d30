//! The Rapier 0.36 plugin: DEM rounded polygons inside an ordinary Rapier 2D world.
//!
//! One source (`stage.rs`) is compiled once per precision, as Rapier builds `rapier2d` and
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
//!   computes the kernel forces and writes them as user forces and torques (`reset_forces`,
//!   `add_force`, `add_torque`: the stage owns the user force of DEM bodies). Then Rapier
//!   steps. With one solver substep Rapier's integration is semi-implicit Euler, which with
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
//! | setting | value | why |
//! |---|---|---|
//! | `IntegrationParameters::num_solver_iterations` | 1 | one substep = semi-implicit Euler, v ← v + dt·F/m then x ← x + dt·v: the LAMMPS position sequence (4 substeps differ by O(dt²), 5.9e-3 measured) |
//! | `IntegrationParameters::max_ccd_substeps` | 0 | CCD off world-wide (Rapier otherwise sweeps fast bodies against fixed colliders and clamps their motion) |
//! | `IntegrationParameters::normalized_max_linear_velocity` | `Real::MAX` | no speed cap (default 400·length_unit) |
//! | body `allow_fast_rotation` | true | no per-step rotation cap (π/4 per step by default) |
//! | body `can_sleep` | false (thresholds −1) | a sleeping grain would get no force |
//! | body CCD, soft CCD | off, 0 | as above |
//! | body linear/angular damping | 0 | the law's damping is the only dissipation |
//! | collider density | 0 | Rapier's mass of a round shape ignores the border radius |
//! | body additional mass properties | `MassProperties::new(0, m, izz)` | explicit mass and inertia, centre of mass at the body-frame origin |
//! | collider contact skin | 0 | DEM pairs never reach the solver; a skin would leave a gap in contacts with ordinary colliders |
//! | DEM–DEM pairs (walls included) | `filter_contact_pair` → `None` | no Rapier response and no manifold (3× cheaper than `Some(SolverFlags::empty())`); the pair stays in `contact_pairs()` |
//! | DEM–ordinary pairs | Rapier's contact (or the user's hooks) | grains rest on, push and are pushed by ordinary bodies |
//! | user force / torque of grains | reset, then the DEM force each step | `add_force` persists until `reset_forces`; the stage owns these two |
//! | first step of a grain | ½F(0), ½ of Rapier's gravity cancelled | velocity-Verlet half-kick start: u(1) = v(½) |
//! | reported velocity | u(n) + ½dt·F(n)/m, ω likewise | LAMMPS's synchronised full-step velocity |
//! | rotation | `DemRotation::Richardson` (default): set after each step by LAMMPS's Richardson rule | equals LAMMPS to round-off; `DemRotation::Rapier` keeps Rapier's own atan(ω·dt) rule (= kernel `RotationRule::Linearized`) and is cheaper |
//! | gravity | Rapier gravity | Rapier adds m·g·gravity_scale to the force, as the kernel adds m·g |
//! | candidate pairs | the kernel's Verlet list over the grains' centres (skin 0.2 × mean bounding radius), rebuilt when a grain moved more than half the skin | never misses a pair of the kernel's rule; Rapier's own pairs are one step old and are only cross-checked (`check_narrow_phase`) |
//! | fixed / kinematic bodies with DEM colliders | walls | the kernel uses their Rapier velocity and gives them no force |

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
