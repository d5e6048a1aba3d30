//! The plugin on `rapier2d-f64`.
//!
//! # A grain from a Rapier shape, named by its handle, with a force of your own
//! ```
//! use rapier2d_f64::prelude::*;
//! use rapier_dem::kernel::{PairCoeff, PairStyle, RoundedPolygon};
//! use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemStage};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let (mut bodies, mut colliders) = (RigidBodySet::new(), ColliderSet::new());
//! let mut dem = DemStage::new(
//!     PairStyle { c_n: 50.0, c_t: 1.0, mu: 0.3, delta_ua: 0.5, cutoff: 0.05 },
//!     PairCoeff { k_n: 1e4, k_na: 0.0 },
//! )?;
//! let floor = DemCollider::new(RoundedPolygon::rectangle(10.0, 0.5, 0.05)?, 1.0);
//! dem.insert_body(&mut bodies, &mut colliders, RigidBodyBuilder::fixed(), floor)?;
//! // The grain is made from a parry shape; a buoyancy-like force of your own acts on it.
//! let grain = DemCollider::from_shape(&SharedShape::round_cuboid(0.3, 0.2, 0.05), 1.0)?;
//! let h = dem.insert_body(&mut bodies, &mut colliders,
//!                         RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.6)), grain)?;
//! bodies[h.body].add_force(Vector::new(0.0, 4.0), true);
//!
//! let params = dem_integration_parameters(1e-3);
//! let gravity = Vector::new(0.0, -10.0);
//! let (mut pipeline, mut islands) = (PhysicsPipeline::new(), IslandManager::new());
//! let (mut broad_phase, mut narrow_phase) = (BroadPhaseBvh::new(), NarrowPhase::new());
//! let (mut joints, mut multibody) = (ImpulseJointSet::new(), MultibodyJointSet::new());
//! let (mut soft, mut ccd) = (SoftBodySet::new(), CCDSolver::new());
//! for _ in 0..3000 {
//!     dem.step(&mut pipeline, gravity, &params, &mut islands, &mut broad_phase,
//!              &mut narrow_phase, &mut bodies, &mut colliders, &mut joints,
//!              &mut multibody, &mut soft, &mut ccd, &(), &())?;
//! }
//! // At rest the floor carries the weight less your force: m·g − 4 = 6.
//! let f = dem.force(h.body)?;
//! assert!((f.force.y - 6.0).abs() < 1e-6, "{:?}", f.force);
//! assert_eq!(bodies[h.body].user_force(), Vector::new(0.0, 4.0)); // yours, as you set it
//! # Ok(())
//! # }
//! ```
//!
// One source compiled once per precision (see `plugin_modules!`), on purpose.
#![allow(clippy::unnecessary_cast, clippy::duplicate_mod)]

use rapier2d_f64 as rapier;

plugin_modules!();
