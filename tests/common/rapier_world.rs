//! A Rapier 2D world (f64) as a user's project holds one, with a DEM stage, for the plugin's
//! API tests (no application layer: these run with `--no-default-features --features f64`).
#![allow(dead_code)]

use rapier2d_f64::prelude::*;
use rapier_dem::kernel::{FrictionHistory, Model, PairCoeff, PairStyle, RoundedPolygon};
use rapier_dem::rapier::f64::{dem_integration_parameters, DemCollider, DemHandle, DemStage};
use rapier_dem::rapier::DemError;

/// Every set Rapier's pipeline steps.
pub struct World {
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub islands: IslandManager,
    pub broad_phase: BroadPhaseBvh,
    pub narrow_phase: NarrowPhase,
    pub impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    pub soft_bodies: SoftBodySet,
    pub ccd: CCDSolver,
    pub pipeline: PhysicsPipeline,
    pub params: IntegrationParameters,
    pub gravity: Vector,
}

impl World {
    /// An empty world with the DEM integration parameters.
    pub fn new(dt: f64, gravity: Vector) -> Self {
        Self {
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            pipeline: PhysicsPipeline::new(),
            params: dem_integration_parameters(dt),
            gravity,
        }
    }

    /// One step through the stage, with the user's event handler.
    pub fn step_with(
        &mut self,
        dem: &mut DemStage,
        events: &dyn EventHandler,
    ) -> Result<(), DemError> {
        dem.step(
            &mut self.pipeline,
            self.gravity,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            events,
        )
    }

    /// One step through the stage.
    pub fn step(&mut self, dem: &mut DemStage) -> Result<(), DemError> {
        self.step_with(dem, &())
    }

    /// `DemStage::remove_body` with this world's sets: the grain `key` and its body go.
    pub fn remove_grain(
        &mut self,
        dem: &mut DemStage,
        key: impl rapier_dem::rapier::f64::GrainKey,
    ) -> Result<RigidBody, DemError> {
        dem.remove_body(
            key,
            &mut self.bodies,
            &mut self.islands,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
        )
    }

    /// A grain of `shape` and mass `m` at `at`, dynamic.
    pub fn grain(
        &mut self,
        dem: &mut DemStage,
        shape: RoundedPolygon,
        m: f64,
        at: Vector,
    ) -> DemHandle {
        dem.insert_body(
            &mut self.bodies,
            &mut self.colliders,
            RigidBodyBuilder::dynamic().translation(at),
            DemCollider::new(shape, m),
        )
        .unwrap()
    }

    /// A fixed DEM wall: a rectangle `w` × `h` (rounding 0.05) centred at `at`.
    pub fn wall(&mut self, dem: &mut DemStage, w: f64, h: f64, at: Vector) -> DemHandle {
        dem.insert_body(
            &mut self.bodies,
            &mut self.colliders,
            RigidBodyBuilder::fixed().translation(at),
            DemCollider::new(RoundedPolygon::rectangle(w, h, 0.05).unwrap(), 1.0),
        )
        .unwrap()
    }
}

/// The law's parameters of these tests: k_n = 1e4, damped, frictional, cohesive unless
/// `k_na` is 0.
pub fn style(c_n: f64) -> PairStyle {
    PairStyle {
        c_n,
        c_t: 5.0,
        mu: 0.5,
        delta_ua: 0.5,
        cutoff: 0.05,
    }
}

/// A `fraige` stage (the default law) with friction history.
pub fn stage(c_n: f64, k_na: f64) -> DemStage {
    let mut dem =
        DemStage::with_model(Model::Fraige, style(c_n), PairCoeff { k_n: 1e4, k_na }).unwrap();
    dem.set_friction_history(Some(FrictionHistory::default()))
        .unwrap();
    dem
}
