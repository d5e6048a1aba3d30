//! The `record` verb: a scene file run as `run` does, recorded to a Rerun `.rrd` file.

use std::io::IsTerminal as _;
use std::path::PathBuf;

use super::checkpoint::{Checkpointing, EngineState};
use super::run::Engine;
use super::scene::{RunSpec, Scene};
use crate::kernel::{RotationRule, Simulation};
use crate::record::rerun::*;
use crate::record::{FrameBuffer, SceneInfo};

/// Settings of [`record_scene`].
#[derive(Debug, Clone)]
pub struct RecordRun {
    /// Integrator.
    pub engine: Engine,
    /// Output file.
    pub out: PathBuf,
    /// Log every this many steps (≥ 1; `None`: the scene's `snapshot_every`).
    pub every: Option<u64>,
    /// Rerun application id.
    pub app_id: String,
    /// Title of the scene text document.
    pub title: String,
    /// Show a progress bar on stderr (only if stderr is a terminal).
    pub progress: bool,
    /// Recorder options.
    pub options: RecordOptions,
    /// Threads of the pair loop (results are the same for any count).
    pub threads: usize,
    /// Checkpoints to write and the one to resume from; with either, the recording is written
    /// in parts ([`crate::record::parts`]), one closed at every checkpoint.
    pub checkpoint: Checkpointing,
    /// Close a part every this many frames (a recording in parts even without checkpoints):
    /// a killed run loses at most that many frames.
    pub flush_every: Option<u64>,
}

impl RecordRun {
    /// Kernel engine, `every` = the scene's snapshot interval, progress bar on.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            engine: Engine::Kernel,
            out: out.into(),
            every: None,
            app_id: "rapier-dem".into(),
            title: "rapier-dem scene".into(),
            progress: true,
            options: RecordOptions::default(),
            threads: 1,
            checkpoint: Checkpointing::none(),
            flush_every: None,
        }
    }
}

fn progress_bar(steps: u64, enabled: bool) -> indicatif::ProgressBar {
    if !(enabled && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(steps);
    let style = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({per_sec}, eta {eta})",
    );
    if let Ok(style) = style {
        bar.set_style(style);
    }
    bar
}

/// The kernel simulation of `run --engine kernel` (Richardson rotation), recording contacts.
fn kernel_simulation(scene: &Scene, dt: f64, contacts: bool) -> Simulation {
    let mut field = scene.force_field(scene.default_skin());
    field.record_contacts = contacts;
    Simulation::new(
        scene.bodies.clone(),
        &scene.states,
        field,
        dt,
        scene.gravity,
        RotationRule::Richardson,
    )
}

/// Runs a scene as `rapier-dem run` does and records step 0, every `every` steps and the last
/// step. The body centres are `bodies/centers`, one instance per body in input order.
pub fn record_scene(
    scene: &Scene,
    spec: RunSpec,
    run: &RecordRun,
) -> Result<RecordSummary, RecordError> {
    let every = run.every.unwrap_or(spec.snapshot_every);
    if every < 1 {
        return Err(RecordError::Invalid(format!(
            "--every must be >= 1, got {every}"
        )));
    }
    engine_available(run.engine)?;
    let info = scene_info(scene, spec.dt, &run.title);
    let options = RecordOptions {
        playback_fps: run.options.playback_fps.or(Some(30.0 * every as f64)),
        ..run.options
    };
    let ck = &run.checkpoint;
    if run.flush_every == Some(0) {
        return Err(RecordError::Invalid("--flush-every must be >= 1".into()));
    }
    let resume = ck.resume.as_ref();
    let mut rec = if ck.path.is_some() || resume.is_some() || run.flush_every.is_some() {
        let mark = match resume {
            None => None,
            Some(cp) => Some(cp.recording.as_ref().ok_or_else(|| {
                RecordError::Invalid("the checkpoint holds no recording (written by run?)".into())
            })?),
        };
        Recorder::create_parts(&run.out, &run.app_id, &info, options, mark)?
    } else {
        Recorder::create_with(&run.out, &run.app_id, &info, options)?
    };
    let bar = progress_bar(spec.steps, run.progress);
    let logged = |n: u64| n % every == 0 || n == spec.steps;
    let rolls = Rolls {
        every: run.flush_every,
    };
    match run.engine {
        Engine::Kernel => {
            let mut sim = kernel_simulation(scene, spec.dt, run.options.contacts);
            sim.field.set_threads(run.threads);
            let first = match resume {
                Some(cp) => {
                    let EngineState::Kernel(state) = &cp.state else {
                        return Err(RecordError::Invalid(
                            "the checkpoint holds no kernel state".into(),
                        ));
                    };
                    sim.restore(state)
                        .map_err(|e| RecordError::Invalid(e.to_string()))?;
                    bar.inc(cp.step);
                    cp.step + 1
                }
                None => {
                    rec.log_simulation(&sim)?;
                    1
                }
            };
            for n in first..=spec.steps {
                // Contact records only for the force evaluations that are logged (the forces
                // are the same either way; collecting records costs time).
                sim.field.record_contacts = run.options.contacts && logged(n);
                sim.step();
                if let Err(e @ crate::kernel::KernelError::NonFinite { index, .. }) =
                    sim.check_finite()
                {
                    return Err(RecordError::Engine(format!("bodies[{index}]: {e}")));
                }
                if logged(n) {
                    rec.log_simulation(&sim)?;
                }
                // The kernel's state does not change when it is logged: its checkpoint comes
                // after the frame (whose contacts a restored run could not give again).
                if ck.due(n, spec.steps) {
                    let mark = rec.close_part()?;
                    ck.save(
                        "kernel",
                        n,
                        &[],
                        mark,
                        EngineState::Kernel(Box::new(sim.checkpoint())),
                    )
                    .map_err(checkpoint_error)?;
                } else if logged(n) && rolls.flush_due(rec.frames()) {
                    rec.close_part()?;
                }
                bar.inc(1);
            }
        }
        Engine::Rapier => record_rapier_f64(scene, spec, run, &mut rec, &bar, &logged, &rolls)?,
        Engine::RapierF32 => record_rapier_f32(scene, spec, run, &mut rec, &bar, &logged, &rolls)?,
    }
    bar.finish_and_clear();
    rec.finish()
}

/// When a recording in parts closes a part besides the checkpoints.
struct Rolls {
    /// Every this many frames.
    every: Option<u64>,
}

impl Rolls {
    /// After `frames` frames.
    fn flush_due(&self, frames: u64) -> bool {
        self.every.is_some_and(|k| frames % k == 0)
    }
}

fn checkpoint_error(e: super::checkpoint::CheckpointError) -> RecordError {
    RecordError::Invalid(e.to_string())
}

macro_rules! rapier_runner {
    ($feature:literal, $name:ident, $world:ident, $fill:ident, $engine:literal) => {
        #[cfg(feature = $feature)]
        fn $name(
            scene: &Scene,
            spec: RunSpec,
            run: &RecordRun,
            rec: &mut Recorder,
            bar: &indicatif::ProgressBar,
            logged: &dyn Fn(u64) -> bool,
            rolls: &Rolls,
        ) -> Result<(), RecordError> {
            use crate::rapier::DemSettings;
            let settings = DemSettings {
                record_contacts: rec.options().contacts,
                threads: run.threads,
                ..DemSettings::default()
            };
            let ck = &run.checkpoint;
            let engine = |e: crate::rapier::DemError| match e {
                crate::rapier::DemError::NonFinite { index, .. }
                | crate::rapier::DemError::NonFiniteInput { index, .. } => {
                    RecordError::Engine(format!("bodies[{index}]: engine {}: {e}", $engine))
                }
                e => RecordError::Engine(format!("engine {}: {e}", $engine)),
            };
            use crate::app::$world::SceneWorld;
            let mut buf = FrameBuffer::default();
            let mut log = |world: &mut SceneWorld, rec: &mut Recorder| {
                let (g, dt) = (world.gravity, world.params.dt);
                buf.$fill(&mut world.stage, &world.bodies, g, dt)
                    .map_err(engine)?;
                // Kinetic energy from the scene's bodies (walls by the scene's flag).
                buf.compute_kinetic(&scene.bodies);
                rec.log(&buf.frame())
            };
            let (mut world, first) = match &ck.resume {
                Some(cp) => {
                    let EngineState::Rapier(bytes) = &cp.state else {
                        return Err(RecordError::Invalid(
                            "the checkpoint holds no Rapier world".into(),
                        ));
                    };
                    let mut world = SceneWorld::restore(bytes, run.threads)
                        .map_err(|e| RecordError::Invalid(format!("cannot resume: {e}")))?;
                    // The frame of the checkpoint's step (its evaluation is part of the run).
                    if logged(cp.step) {
                        log(&mut world, rec)?;
                    }
                    bar.inc(cp.step);
                    (world, cp.step + 1)
                }
                None => {
                    let world = SceneWorld::new(scene, spec.dt, settings).map_err(engine)?;
                    // Frame 0 is the state as given, as `run` reports it (exact also in f32,
                    // whose Rapier state is rounded): the kernel's view of the scene before
                    // any step.
                    rec.log_simulation(&kernel_simulation(scene, spec.dt, rec.options().contacts))?;
                    (world, 1)
                }
            };
            for n in first..=spec.steps {
                world.step().map_err(engine)?;
                // Before the frame, whose evaluation advances the springs and the tallies.
                if ck.due(n, spec.steps) {
                    let mark = rec.close_part()?;
                    let bytes = world
                        .save()
                        .map_err(|e| RecordError::Invalid(format!("checkpoint: {e}")))?;
                    ck.save($engine, n, &[], mark, EngineState::Rapier(bytes))
                        .map_err(checkpoint_error)?;
                }
                if logged(n) {
                    log(&mut world, rec)?;
                    if !ck.due(n, spec.steps) && rolls.flush_due(rec.frames()) {
                        rec.close_part()?;
                    }
                }
                bar.inc(1);
            }
            Ok(())
        }

        #[cfg(not(feature = $feature))]
        fn $name(
            _: &Scene,
            _: RunSpec,
            _: &RecordRun,
            _: &mut Recorder,
            _: &indicatif::ProgressBar,
            _: &dyn Fn(u64) -> bool,
            _: &Rolls,
        ) -> Result<(), RecordError> {
            Err(RecordError::Engine(format!(
                "engine {} is not available in this build (build with feature {})",
                $engine, $feature
            )))
        }
    };
}

rapier_runner!(
    "f64",
    record_rapier_f64,
    rapier_f64,
    fill_from_rapier_f64,
    "rapier"
);
rapier_runner!(
    "f32",
    record_rapier_f32,
    rapier_f32,
    fill_from_rapier_f32,
    "rapier-f32"
);

/// Whether an engine is compiled in (checked before the output file is created).
fn engine_available(engine: Engine) -> Result<(), RecordError> {
    let missing = match engine {
        Engine::Kernel => None,
        Engine::Rapier => (!cfg!(feature = "f64")).then_some(("rapier", "f64")),
        Engine::RapierF32 => (!cfg!(feature = "f32")).then_some(("rapier-f32", "f32")),
    };
    match missing {
        None => Ok(()),
        Some((name, feature)) => Err(RecordError::Engine(format!(
            "engine {name} is not available in this build (build with feature {feature})"
        ))),
    }
}

/// Scene information of a validated scene, with a Markdown description of its parameters.
pub fn scene_info(scene: &Scene, dt: f64, title: &str) -> SceneInfo {
    SceneInfo::from_bodies(&scene.bodies, dt, describe_scene(scene, dt, title))
        .with_periodic(scene.periodic)
}

/// A Markdown description of a scene's parameters (the text document of a recording).
pub fn describe_scene(scene: &Scene, dt: f64, title: &str) -> String {
    use std::fmt::Write as _;
    let s = &scene.style;
    let c = scene.coeffs.get(1, 1);
    let fixed = scene.bodies.iter().filter(|b| b.fixed).count();
    let disks = scene.bodies.iter().filter(|b| b.shape.is_disk()).count();
    let mut text = String::new();
    let _ = writeln!(text, "# {title}\n");
    let _ = writeln!(text, "| parameter | value |\n|---|---|");
    let _ = writeln!(text, "| model | `{}` |", scene.model.name());
    let _ = writeln!(
        text,
        "| bodies | {} ({} fixed, {} disks) |",
        scene.bodies.len(),
        fixed,
        disks
    );
    let _ = writeln!(text, "| body types | {} |", scene.coeffs.num_types());
    let _ = writeln!(text, "| dt | {dt} |");
    let _ = writeln!(
        text,
        "| gravity | ({}, {}) |",
        scene.gravity.x, scene.gravity.y
    );
    let _ = writeln!(text, "| c_n, c_t, mu | {}, {}, {} |", s.c_n, s.c_t, s.mu);
    let _ = writeln!(text, "| delta_ua, cutoff | {}, {} |", s.delta_ua, s.cutoff);
    let _ = writeln!(text, "| k_n, k_na (types 1-1) | {}, {} |", c.k_n, c.k_na);
    text
}
