//! Runners: a scene's forces, and its run through the kernel integrator, as the plain output
//! structs of the `forces` and `run` verbs (`Engine`, `Snapshot`, `RunOutput`).

use serde::Serialize;

use super::checkpoint::{CheckpointError, Checkpointing, EngineState};
use super::scene::{RunSpec, Scene};
use crate::kernel::{KernelError, RotationRule, Simulation};

/// Which integrator a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// The standalone kernel integrator.
    Kernel,
    /// Rapier, f64.
    Rapier,
    /// Rapier, f32.
    RapierF32,
}

impl Engine {
    /// The name the CLI gives it (`--engine`): `kernel`, `rapier`, `rapier-f32`.
    pub fn name(self) -> &'static str {
        match self {
            Engine::Kernel => "kernel",
            Engine::Rapier => "rapier",
            Engine::RapierF32 => "rapier-f32",
        }
    }
}

/// Forces output of one body.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize, PartialEq)]
pub struct BodyForce {
    /// Force x.
    pub fx: f64,
    /// Force y.
    pub fy: f64,
    /// Torque z.
    pub tz: f64,
}

/// Output of `forces`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct ForcesOutput {
    /// Total pair energy.
    pub pe: f64,
    /// Per body, input order.
    pub bodies: Vec<BodyForce>,
}

/// One body of a snapshot.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize, PartialEq)]
pub struct BodySnapshot {
    /// Centre.
    pub center: [f64; 2],
    /// Continuous angle.
    pub theta: f64,
    /// Synchronised velocity.
    pub velocity: [f64; 2],
    /// Angular velocity.
    pub omega: f64,
    /// In a periodic box, the periods the body has been wrapped by (its unwrapped centre is
    /// `center` + image·L, LAMMPS's image flags); absent in open space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<[i32; 2]>,
}

/// One snapshot of `run`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Snapshot {
    /// Step number.
    pub step: u64,
    /// step · dt.
    pub time: f64,
    /// Pair energy.
    pub pe: f64,
    /// Kinetic energy of the non-fixed bodies.
    pub ke: f64,
    /// Work of the j_a excess (corrected law only; absent for `lammps-2025`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w_ja: Option<f64>,
    /// Work of damping and friction (corrected law only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w_diss: Option<f64>,
    /// Bodies, input order.
    pub bodies: Vec<BodySnapshot>,
}

/// Output of `run`.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct RunOutput {
    /// Snapshots: step 0, every `snapshot_every`, and the last step.
    pub snapshots: Vec<Snapshot>,
}

/// Kernel forces of a scene as given.
pub fn forces_of(scene: &Scene) -> ForcesOutput {
    let mut field = scene.force_field(0.0);
    let (states, _) = scene.wrapped_states();
    let poses: Vec<_> = states
        .iter()
        .map(|s| crate::kernel::Pose::at(s.center))
        .collect();
    let twists: Vec<_> = states
        .iter()
        .map(|s| crate::kernel::Twist {
            velocity: s.velocity,
            omega: s.omega,
        })
        .collect();
    let f = field.compute(&poses, &twists);
    ForcesOutput {
        pe: f.energy,
        bodies: f
            .force
            .iter()
            .zip(&f.torque)
            .map(|(f, &t)| BodyForce {
                fx: f.x,
                fy: f.y,
                tz: t,
            })
            .collect(),
    }
}

/// A snapshot of a kernel simulation.
pub fn snapshot(sim: &Simulation) -> Snapshot {
    Snapshot {
        step: sim.step_count(),
        time: sim.time(),
        pe: sim.pair_energy(),
        ke: sim.kinetic_energy(),
        w_ja: sim.field.model.has_work_tallies().then(|| sim.work_ja()),
        w_diss: sim.field.model.has_work_tallies().then(|| sim.work_diss()),
        bodies: sim
            .states()
            .iter()
            .enumerate()
            .map(|(k, s)| BodySnapshot {
                center: [s.center.x, s.center.y],
                theta: s.theta,
                velocity: [s.velocity.x, s.velocity.y],
                omega: s.omega,
                image: sim.field.periodic().map(|_| sim.image(k)),
            })
            .collect(),
    }
}

/// Runs a kernel simulation and collects the snapshots of the `run` contract. A run that
/// blows up goes on with non-finite numbers: [`try_run_kernel`] stops it instead.
pub fn run_kernel(
    scene: &Scene,
    steps: u64,
    dt: f64,
    every: u64,
    rotation: RotationRule,
) -> RunOutput {
    kernel_snapshots(scene, steps, dt, every, rotation, false).expect("unchecked runs do not fail")
}

/// [`run_kernel`] that stops at a blow-up, naming the first body whose state is not finite
/// ([`KernelError::NonFinite`]; the state is checked after every step, see
/// [`Simulation::try_steps`]).
pub fn try_run_kernel(
    scene: &Scene,
    steps: u64,
    dt: f64,
    every: u64,
    rotation: RotationRule,
) -> Result<RunOutput, KernelError> {
    kernel_snapshots(scene, steps, dt, every, rotation, true)
}

fn kernel_snapshots(
    scene: &Scene,
    steps: u64,
    dt: f64,
    every: u64,
    rotation: RotationRule,
    checked: bool,
) -> Result<RunOutput, KernelError> {
    let spec = RunSpec {
        steps,
        dt,
        snapshot_every: every,
    };
    let run = KernelRun {
        rotation,
        checked,
        threads: 1,
    };
    run_kernel_checkpointed(scene, spec, run, &Checkpointing::none()).map_err(|e| match e {
        RunFailure::Kernel(e) => e,
        // Not reached without checkpoints; kept typed rather than a panic.
        e => KernelError::Checkpoint(e.to_string()),
    })
}

/// How [`run_kernel_checkpointed`] integrates.
#[derive(Debug, Clone, Copy)]
pub struct KernelRun {
    /// Orientation rule.
    pub rotation: RotationRule,
    /// Stop at a blow-up ([`Simulation::try_steps`]) rather than run on.
    pub checked: bool,
    /// Threads of the pair loop (results are the same for any count).
    pub threads: usize,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// The kernel refused the scene or the run blew up.
    #[error(transparent)]
    Kernel(#[from] KernelError),
    /// The Rapier engine failed.
    #[cfg(any(feature = "f64", feature = "f32"))]
    #[error(transparent)]
    Rapier(#[from] crate::rapier::DemError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The checkpoint cannot be resumed (it does not fit this run).
    #[error("cannot resume: {0}")]
    Resume(String),
}

impl RunFailure {
    /// A [`RunFailure::Resume`].
    pub fn resume(detail: impl std::fmt::Display) -> Self {
        Self::Resume(detail.to_string())
    }
}

/// The kernel run of a scene with its snapshots, writing checkpoints and resuming from one as
/// `ck` says: stretches of steps end at every snapshot and every checkpoint (a stretch is bit
/// for bit the same steps as single steps, so the checkpoints change nothing); the checkpoint
/// of step n is written before that step's snapshot, which a resumed run takes first.
pub fn run_kernel_checkpointed(
    scene: &Scene,
    spec: RunSpec,
    run: KernelRun,
    ck: &Checkpointing,
) -> Result<RunOutput, RunFailure> {
    let mut sim = scene.simulation(spec.dt, run.rotation);
    sim.field.set_threads(run.threads);
    let (mut snapshots, mut n) = (Vec::new(), 0);
    if let Some(cp) = &ck.resume {
        let EngineState::Kernel(state) = &cp.state else {
            return Err(RunFailure::resume("the checkpoint holds no kernel state"));
        };
        sim.restore(state)?;
        snapshots.clone_from(&cp.snapshots);
        n = cp.step;
    }
    let (steps, every) = (spec.steps, spec.snapshot_every.max(1));
    loop {
        if (n % every == 0 || n == steps) && snapshots.last().map(|s: &Snapshot| s.step) != Some(n)
        {
            snapshots.push(snapshot(&sim));
        }
        if n >= steps {
            break;
        }
        // Up to the next snapshot (every `every` steps, and the last step) or checkpoint.
        let next = (n / every + 1)
            .saturating_mul(every)
            .min(steps)
            .min(ck.next_after(n));
        if run.checked {
            sim.try_steps(next - n)?;
        } else {
            sim.steps(next - n);
        }
        n = next;
        if ck.due(n, steps) {
            ck.save(
                "kernel",
                n,
                &snapshots,
                None,
                EngineState::Kernel(Box::new(sim.checkpoint())),
            )?;
        }
    }
    Ok(RunOutput { snapshots })
}

/// The first body whose force or torque in `out` is not finite, and which.
pub fn first_non_finite_force(out: &ForcesOutput) -> Option<(usize, &'static str)> {
    out.bodies.iter().enumerate().find_map(|(k, b)| {
        if !(b.fx.is_finite() && b.fy.is_finite()) {
            Some((k, "force"))
        } else if !b.tz.is_finite() {
            Some((k, "torque"))
        } else {
            None
        }
    })
}
