//! A scene file stepped through Rapier: the world a scene builds (`SceneWorld`) and the
//! `run --engine rapier[-f32]` runner. Compiled once per Rapier precision (`super::rapier` is
//! that precision's Rapier crate, `super::plugin` the plugin on it).

use super::plugin::{dem_integration_parameters, real, to64, vec_real, DemCollider, DemStage};
use super::rapier::dynamics::{
    CCDSolver, ImpulseJointSet, IntegrationParameters, IslandManager, MultibodyJointSet,
    RigidBodySet, SoftBodySet,
};
use super::rapier::geometry::{BroadPhaseBvh, ColliderSet, NarrowPhase};
use super::rapier::math::Vector;
use super::rapier::pipeline::PhysicsPipeline;

use crate::app::checkpoint::{Checkpointing, EngineState};
use crate::app::run::{snapshot, BodySnapshot, RunFailure, RunOutput, Snapshot};
use crate::app::scene::{RunSpec, Scene};
use crate::kernel::BodyState;
use crate::rapier::{DemError, DemSettings};

/// A scene stepped through Rapier: the world, the stage and the run settings.
pub struct SceneWorld {
    /// The DEM stage.
    pub stage: DemStage,
    /// Rapier bodies (input order = registration order).
    pub bodies: RigidBodySet,
    /// Rapier colliders.
    pub colliders: ColliderSet,
    /// Integration parameters (DEM settings).
    pub params: IntegrationParameters,
    /// Gravity, as Rapier gravity.
    pub gravity: Vector,
    /// The pipeline.
    pub pipeline: PhysicsPipeline,
    /// Islands.
    pub islands: IslandManager,
    /// Broad phase.
    pub broad_phase: BroadPhaseBvh,
    /// Narrow phase.
    pub narrow_phase: NarrowPhase,
    /// Impulse joints (empty).
    pub impulse_joints: ImpulseJointSet,
    /// Multibody joints (empty).
    pub multibody_joints: MultibodyJointSet,
    /// Soft bodies (empty).
    pub soft_bodies: SoftBodySet,
    /// CCD solver (unused).
    pub ccd: CCDSolver,
}

impl SceneWorld {
    /// Builds a Rapier world for a validated scene: fixed bodies become Rapier fixed bodies,
    /// the others dynamic; gravity is Rapier gravity.
    pub fn new(scene: &Scene, dt: f64, settings: DemSettings) -> Result<Self, DemError> {
        let mut stage =
            DemStage::try_with_table(scene.model, scene.style, scene.coeffs.clone(), settings)?;
        stage.set_friction_history(scene.history.clone())?;
        stage.set_periodic_box(scene.periodic);
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        // In a periodic box the centres start wrapped into it, as LAMMPS's read_data does.
        let (states, images) = scene.wrapped_states();
        for (b, s) in scene.bodies.iter().zip(&states) {
            let builder = if b.fixed {
                super::rapier::dynamics::RigidBodyBuilder::fixed()
            } else {
                super::rapier::dynamics::RigidBodyBuilder::dynamic()
                    .linvel(vec_real(s.velocity))
                    .angvel(real(s.omega))
            };
            let builder = builder
                .translation(vec_real(s.center))
                .rotation(real(s.theta))
                .can_sleep(false);
            let grain = DemCollider::new(b.shape.clone(), b.mass)
                .izz(b.izz)
                .body_type(b.body_type)
                .angle(s.theta);
            stage.insert_body(&mut bodies, &mut colliders, builder, grain)?;
        }
        stage.set_images(&images);
        Ok(Self {
            stage,
            bodies,
            colliders,
            params: dem_integration_parameters(real(dt)),
            gravity: vec_real(scene.gravity),
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
        })
    }

    /// One step like [`Self::step`], timing its three parts: the DEM force stage, Rapier's
    /// `PhysicsPipeline::step`, and the rotation update (for `rapier-dem bench`).
    pub fn step_timed(&mut self) -> Result<[std::time::Duration; 3], DemError> {
        self.steps_timed(1).map(|(t, _)| t)
    }

    /// `n` steps like [`Self::step_timed`], handed to the DEM thread pool (if any) once
    /// rather than once per step; returns the summed split and the number of candidate pairs
    /// evaluated.
    pub fn steps_timed(&mut self, n: u64) -> Result<([std::time::Duration; 3], u64), DemError> {
        if !(self.params.dt.is_finite() && self.params.dt > 0.0) {
            return Err(DemError::BadTimeStep(to64(self.params.dt)));
        }
        let mut parts = [std::time::Duration::ZERO; 3];
        let mut evals = 0u64;
        let mut done = 0;
        let mut one = |w: &mut Self| -> Result<(), DemError> {
            let t = w.step_timed_here()?;
            for (sum, part) in parts.iter_mut().zip(t) {
                *sum += part;
            }
            evals += w.stage.candidate_pairs().len() as u64;
            Ok(())
        };
        // The pool exists once the force field does (the first evaluation makes it).
        if !self.stage.has_field() && n > 0 {
            one(self)?;
            done = 1;
        }
        // On a DEM pool, the steps run on it and its other workers keep polling through
        // Rapier's serial step, so the force stage's parallel loops find them awake (a
        // sleeping vCPU is slow to wake).
        let pool = self.stage.pool();
        crate::kernel::par::in_pool_awake(pool.as_deref(), || {
            for _ in done..n {
                one(self)?;
            }
            Ok::<(), DemError>(())
        })?;
        Ok((parts, evals))
    }

    fn step_timed_here(&mut self) -> Result<[std::time::Duration; 3], DemError> {
        let t0 = std::time::Instant::now();
        self.stage.prepare_step(&mut self.bodies, self.gravity)?;
        let t1 = std::time::Instant::now();
        let hooks = self.stage.hooks();
        self.pipeline.step(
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
            &hooks,
            &(),
        );
        let t2 = std::time::Instant::now();
        self.stage.finish_step(&mut self.bodies, self.params.dt)?;
        let t3 = std::time::Instant::now();
        Ok([t1 - t0, t2 - t1, t3 - t2])
    }

    /// One DEM step through Rapier (force stage, pipeline step, rotation update).
    pub fn step(&mut self) -> Result<(), DemError> {
        self.step_timed().map(|_| ())
    }

    /// Synchronised states of all grains (evaluates the forces of the current state).
    pub fn states(&mut self) -> Result<Vec<BodyState>, DemError> {
        self.stage.evaluate(&self.bodies)?;
        (0..self.stage.len())
            .map(|k| {
                self.stage
                    .state(k, &self.bodies, self.gravity, self.params.dt)
            })
            .collect()
    }

    /// A `run` snapshot of the current state.
    pub fn snapshot(&mut self) -> Result<Snapshot, DemError> {
        let states = self.states()?;
        let mut ke = 0.0;
        for (k, s) in states.iter().enumerate() {
            let Some(b) = self.stage.body(k) else {
                continue;
            };
            if b.fixed {
                continue;
            }
            ke += 0.5 * b.mass * s.velocity.norm_squared() + 0.5 * b.izz * s.omega * s.omega;
        }
        let step = self.stage.step_count();
        Ok(Snapshot {
            step,
            time: step as f64 * to64(self.params.dt),
            pe: self.stage.pair_energy(),
            ke,
            w_ja: self
                .stage
                .model()
                .has_work_tallies()
                .then_some(self.stage.work().0),
            w_diss: self
                .stage
                .model()
                .has_work_tallies()
                .then_some(self.stage.work().1),
            bodies: states
                .iter()
                .enumerate()
                .map(|(k, s)| BodySnapshot {
                    center: [s.center.x, s.center.y],
                    theta: s.theta,
                    velocity: [s.velocity.x, s.velocity.y],
                    omega: s.omega,
                    image: self.stage.periodic().map(|_| self.stage.image(k)),
                })
                .collect(),
        })
    }
}

/// What a checkpoint holds of a Rapier world: Rapier's own sets and parameters (serde of the
/// Rapier crate; the pipeline is scratch) and the DEM stage's snapshot.
#[derive(serde::Serialize, serde::Deserialize)]
struct SavedWorld {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    params: IntegrationParameters,
    gravity: Vector,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    stage: DemStage,
}

impl SceneWorld {
    /// The world's state as bytes (CBOR of Rapier's sets and the DEM stage), for a checkpoint.
    pub fn save(&self) -> Result<Vec<u8>, String> {
        // Serialised by reference: a field-by-field copy would clone every set.
        #[derive(serde::Serialize)]
        struct Ref<'a> {
            bodies: &'a RigidBodySet,
            colliders: &'a ColliderSet,
            params: &'a IntegrationParameters,
            gravity: &'a Vector,
            islands: &'a IslandManager,
            broad_phase: &'a BroadPhaseBvh,
            narrow_phase: &'a NarrowPhase,
            impulse_joints: &'a ImpulseJointSet,
            multibody_joints: &'a MultibodyJointSet,
            soft_bodies: &'a SoftBodySet,
            ccd: &'a CCDSolver,
            stage: &'a DemStage,
        }
        let mut out = Vec::new();
        ciborium::into_writer(
            &Ref {
                bodies: &self.bodies,
                colliders: &self.colliders,
                params: &self.params,
                gravity: &self.gravity,
                islands: &self.islands,
                broad_phase: &self.broad_phase,
                narrow_phase: &self.narrow_phase,
                impulse_joints: &self.impulse_joints,
                multibody_joints: &self.multibody_joints,
                soft_bodies: &self.soft_bodies,
                ccd: &self.ccd,
                stage: &self.stage,
            },
            &mut out,
        )
        .map_err(|e| format!("cannot encode the Rapier world: {e}"))?;
        Ok(out)
    }

    /// A world restored from [`Self::save`]'s bytes; the stage runs on `threads` threads
    /// (results are the same for any count).
    pub fn restore(bytes: &[u8], threads: usize) -> Result<Self, String> {
        let w: SavedWorld = ciborium::from_reader(bytes)
            .map_err(|e| format!("cannot decode the Rapier world: {e}"))?;
        let mut stage = w.stage;
        stage
            .set_settings(DemSettings {
                threads,
                ..*stage.settings()
            })
            .map_err(|e| e.to_string())?;
        if stage.len() != w.bodies.len() {
            return Err(format!(
                "the Rapier world holds {} bodies, its DEM stage {} grains",
                w.bodies.len(),
                stage.len()
            ));
        }
        Ok(Self {
            stage,
            bodies: w.bodies,
            colliders: w.colliders,
            params: w.params,
            gravity: w.gravity,
            pipeline: PhysicsPipeline::new(),
            islands: w.islands,
            broad_phase: w.broad_phase,
            narrow_phase: w.narrow_phase,
            impulse_joints: w.impulse_joints,
            multibody_joints: w.multibody_joints,
            soft_bodies: w.soft_bodies,
            ccd: w.ccd,
        })
    }
}

/// `run --engine rapier[-f32]`: the scene stepped through Rapier with the DEM stage
/// (Richardson rotation, as LAMMPS), snapshots as the kernel engine gives them.
pub fn run_scene(scene: &Scene, spec: RunSpec) -> Result<RunOutput, DemError> {
    run_scene_with(scene, spec, DemSettings::default())
}

/// [`run_scene`] with explicit settings (e.g. Rapier's own rotation rule).
pub fn run_scene_with(
    scene: &Scene,
    spec: RunSpec,
    settings: DemSettings,
) -> Result<RunOutput, DemError> {
    let settings = DemSettings {
        record_contacts: false,
        ..settings
    };
    run_scene_checkpointed(scene, spec, settings, &Checkpointing::none(), "rapier").map_err(|e| {
        match e {
            RunFailure::Rapier(e) => e,
            // Not reached without checkpoints; kept typed rather than a panic.
            e => DemError::Restore(e.to_string()),
        }
    })
}

/// [`run_scene_with`] writing checkpoints and resuming from one as `ck` says (`engine`: the
/// engine's name in the checkpoint). The checkpoint of step n is written after the step and
/// before that step's snapshot (whose evaluation advances the springs and the tallies), and a
/// resumed run takes that snapshot first: the output is the uninterrupted run's, bit for bit.
pub fn run_scene_checkpointed(
    scene: &Scene,
    spec: RunSpec,
    settings: DemSettings,
    ck: &Checkpointing,
    engine: &str,
) -> Result<RunOutput, RunFailure> {
    let settings = DemSettings {
        record_contacts: false,
        ..settings
    };
    let every = spec.snapshot_every.max(1);
    let due = |n: u64| n % every == 0 || n == spec.steps;
    let (mut world, mut snapshots, first) = match &ck.resume {
        Some(cp) => {
            let EngineState::Rapier(bytes) = &cp.state else {
                return Err(RunFailure::resume("the checkpoint holds no Rapier world"));
            };
            let mut world =
                SceneWorld::restore(bytes, settings.threads).map_err(RunFailure::resume)?;
            let mut snapshots = cp.snapshots.clone();
            if due(cp.step) {
                snapshots.push(world.snapshot()?);
            }
            (world, snapshots, cp.step + 1)
        }
        None => {
            let world = SceneWorld::new(scene, spec.dt, settings)?;
            // Snapshot 0 is the state as given (exact also in f32, whose Rapier state is
            // rounded): the kernel's view of the scene before any step.
            let initial = scene.simulation(spec.dt, crate::kernel::RotationRule::Richardson);
            (world, vec![snapshot(&initial)], 1)
        }
    };
    for n in first..=spec.steps {
        world.step()?;
        if ck.due(n, spec.steps) {
            let bytes = world.save().map_err(RunFailure::resume)?;
            ck.save(engine, n, &snapshots, None, EngineState::Rapier(bytes))?;
        }
        if due(n) {
            snapshots.push(world.snapshot()?);
        }
    }
    Ok(RunOutput { snapshots })
}
