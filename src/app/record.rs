//! The `record` verb: a scene file run as `run` does, recorded to a Rerun `.rrd` file.

use std::io::IsTerminal as _;
use std::path::PathBuf;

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
    let mut rec = Recorder::create_with(&run.out, &run.app_id, &info, options)?;
    let bar = progress_bar(spec.steps, run.progress);
    let logged = |n: u64| n % every == 0 || n == spec.steps;
    match run.engine {
        Engine::Kernel => {
            let mut sim = kernel_simulation(scene, spec.dt, run.options.contacts);
            rec.log_simulation(&sim)?;
            for n in 1..=spec.steps {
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
                bar.inc(1);
            }
        }
        Engine::Rapier => record_rapier_f64(scene, spec, &mut rec, &bar, &logged)?,
        Engine::RapierF32 => record_rapier_f32(scene, spec, &mut rec, &bar, &logged)?,
    }
    bar.finish_and_clear();
    rec.finish()
}

macro_rules! rapier_runner {
    ($feature:literal, $name:ident, $world:ident, $fill:ident, $engine:literal) => {
        #[cfg(feature = $feature)]
        fn $name(
            scene: &Scene,
            spec: RunSpec,
            rec: &mut Recorder,
            bar: &indicatif::ProgressBar,
            logged: &dyn Fn(u64) -> bool,
        ) -> Result<(), RecordError> {
            use crate::rapier::DemSettings;
            let settings = DemSettings {
                record_contacts: rec.options().contacts,
                ..DemSettings::default()
            };
            let engine = |e: crate::rapier::DemError| match e {
                crate::rapier::DemError::NonFinite { index, .. }
                | crate::rapier::DemError::NonFiniteInput { index, .. } => {
                    RecordError::Engine(format!("bodies[{index}]: engine {}: {e}", $engine))
                }
                e => RecordError::Engine(format!("engine {}: {e}", $engine)),
            };
            let mut world =
                crate::app::$world::SceneWorld::new(scene, spec.dt, settings).map_err(engine)?;
            let mut buf = FrameBuffer::default();
            let mut log = |world: &mut crate::app::$world::SceneWorld, rec: &mut Recorder| {
                let (g, dt) = (world.gravity, world.params.dt);
                buf.$fill(&mut world.stage, &world.bodies, g, dt)
                    .map_err(engine)?;
                // Kinetic energy from the scene's bodies (walls by the scene's flag).
                buf.compute_kinetic(&scene.bodies);
                rec.log(&buf.frame())
            };
            // Frame 0 is the state as given, as `run` reports it (exact also in f32, whose
            // Rapier state is rounded): the kernel's view of the scene before any step.
            rec.log_simulation(&kernel_simulation(scene, spec.dt, rec.options().contacts))?;
            for n in 1..=spec.steps {
                world.step().map_err(engine)?;
                if logged(n) {
                    log(&mut world, rec)?;
                }
                bar.inc(1);
            }
            Ok(())
        }

        #[cfg(not(feature = $feature))]
        fn $name(
            _: &Scene,
            _: RunSpec,
            _: &mut Recorder,
            _: &indicatif::ProgressBar,
            _: &dyn Fn(u64) -> bool,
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
