//! The plugin on `rapier2d-f64`.
//!
//! # Drop into a Rapier project
//! ```
//! use rapier2d_f64::prelude::*;
//! use rapier_dem::kernel::{PairCoeff, PairStyle, RoundedPolygon};
//! use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut bodies = RigidBodySet::new();
//! let mut colliders = ColliderSet::new();
//! let mut dem = DemStage::new(
//!     PairStyle { c_n: 0.1, c_t: 0.1, mu: 0.1, delta_ua: 0.5, cutoff: 0.1 },
//!     PairCoeff { k_n: 100.0, k_na: 2.0 },
//! )?;
//! // A wall and a grain: ordinary Rapier bodies, each with a DEM collider.
//! dem.insert_body(&mut bodies, &mut colliders, RigidBodyBuilder::fixed(),
//!                 DemCollider::new(RoundedPolygon::rectangle(20.0, 0.5, 0.05)?, 1.0))?;
//! let grain = dem.insert_body(&mut bodies, &mut colliders,
//!                             RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.9)),
//!                             DemCollider::new(RoundedPolygon::regular(6, 0.5, 0.05)?, 1.0))?;
//! // Ordinary Rapier objects keep working next to the grains.
//! let ball = bodies.insert(RigidBodyBuilder::dynamic().translation(Vector::new(3.0, 2.0)));
//! colliders.insert_with_parent(ColliderBuilder::ball(0.3), ball, &mut bodies);
//!
//! let params = dem_integration_parameters(1e-3); // one substep, no CCD, no speed cap
//! let gravity = Vector::new(0.0, -9.81);
//! let (mut pipeline, mut islands) = (PhysicsPipeline::new(), IslandManager::new());
//! let (mut broad_phase, mut narrow_phase) = (BroadPhaseBvh::new(), NarrowPhase::new());
//! let (mut impulse_joints, mut multibody_joints) = (ImpulseJointSet::new(), MultibodyJointSet::new());
//! let (mut soft_bodies, mut ccd) = (SoftBodySet::new(), CCDSolver::new());
//! for _ in 0..100 {
//!     // was: pipeline.step(gravity, &params, ..., &(), &());
//!     dem.step(&mut pipeline, gravity, &params, &mut islands, &mut broad_phase,
//!              &mut narrow_phase, &mut bodies, &mut colliders, &mut impulse_joints,
//!              &mut multibody_joints, &mut soft_bodies, &mut ccd, &(), &())?;
//!     for c in dem.contacts() {
//!         let _force_on_body1 = c.normal_force + c.tangential_force; // force chains
//!     }
//! }
//! assert!(bodies[grain.body].translation().y < 0.9);
//! # Ok(())
//! # }
//! ```
//!
// One source compiled once per precision (see `plugin_modules!`), on purpose.
#![allow(clippy::unnecessary_cast, clippy::duplicate_mod)]

use rapier2d_f64 as rapier;

plugin_modules!();
