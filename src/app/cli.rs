//! The verbs of the command-line tool, as library functions returning their JSON output.

use super::checkpoint::{CheckpointError, Checkpointing, RunIdentity};
use super::import::{load_scene, scene_json, ImportError, LammpsInputs};
use super::run::{
    first_non_finite_force, forces_of, run_kernel_checkpointed, Engine, KernelRun, RunFailure,
};
use super::scene::{RunSpec, Scene, SceneError};
use crate::kernel::{KernelError, RotationRule};

/// An error of a CLI verb.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The requested engine is not available in this build.
    #[error("engine {0} is not available in this build")]
    EngineUnavailable(&'static str),
    /// A command-line argument is invalid.
    #[error("{0}")]
    Usage(String),
    /// The run produced a non-finite number.
    #[error("{0}")]
    NonFinite(String),
    /// `export-lammps` failed.
    #[error(transparent)]
    Export(#[from] crate::app::export::ExportError),
    /// A LAMMPS data file (or its script or parameters) cannot become a scene.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// An output file cannot be written.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The path.
        path: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A checkpoint cannot be written or read, or is of another run.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Recording failed (feature `rerun`).
    #[cfg(feature = "rerun")]
    #[error(transparent)]
    Record(#[from] crate::record::rerun::RecordError),
}

/// The error of a run that blew up, naming the file and the body.
fn blow_up(path: &str, e: KernelError) -> CliError {
    match e {
        KernelError::NonFinite { index, .. } => {
            CliError::NonFinite(format!("{path}: bodies[{index}]: {e}"))
        }
        e => CliError::NonFinite(format!("{path}: {e}")),
    }
}

fn check_finite(what: &str, values: impl IntoIterator<Item = f64>) -> Result<(), CliError> {
    if values.into_iter().all(f64::is_finite) {
        Ok(())
    } else {
        Err(CliError::NonFinite(format!(
            "{what} produced a non-finite value (the state blew up: reduce dt?)"
        )))
    }
}

/// `rapier-dem forces SCENE.json` (or a LAMMPS data file with `--in`/`--params`).
pub fn forces(path: &str, inputs: &LammpsInputs) -> Result<String, CliError> {
    let scene = load_input(path, inputs, false)?;
    let out = forces_of(&scene);
    if let Some((index, what)) = first_non_finite_force(&out) {
        return Err(CliError::NonFinite(format!(
            "{path}: bodies[{index}]: the {what} on body {index} is non-finite (the state or \
             the coefficients overflow)"
        )));
    }
    check_finite(
        "forces",
        std::iter::once(out.pe).chain(out.bodies.iter().flat_map(|b| [b.fx, b.fy, b.tz])),
    )?;
    Ok(serde_json::to_string(&out).expect("plain data serialises"))
}

/// `rapier-dem export-lammps SCENE.json DIR [--steps S] [--model M]`.
pub fn export(
    path: &str,
    dir: &str,
    steps: Option<u64>,
    model: Option<&str>,
) -> Result<String, CliError> {
    let model = match model {
        None => None,
        Some(name) => Some(crate::kernel::Model::from_name(name).ok_or_else(|| {
            CliError::Usage(format!(
                "--model {name:?}: unknown (known: \"lammps-2025\", \"lammps-develop\")"
            ))
        })?),
    };
    Ok(super::export::export_lammps(path, dir, steps, model)?)
}

/// `rapier-dem sequence SEQ.json`: the states of a sequence file evaluated in order, springs
/// and work carried over (`{"frames": [{"pe", "bodies", "w_ja", "w_diss"}, ...]}`).
pub fn sequence(path: &str) -> Result<String, CliError> {
    use super::sequence::{run_sequence, SequenceFile};
    let text = super::scene::read_text(std::path::Path::new(path))?;
    let seq: SequenceFile = super::scene::parse_document(&text, path)?;
    let out = run_sequence(&seq, path)?;
    check_finite(
        "sequence",
        out.frames.iter().flat_map(|f| {
            [f.pe, f.w_ja, f.w_diss]
                .into_iter()
                .chain(f.bodies.iter().flat_map(|b| [b.fx, b.fy, b.tz]))
        }),
    )?;
    Ok(serde_json::to_string(&out).expect("plain data serialises"))
}

/// The long-run options of `run` and `record`: threads, checkpoints and resume.
#[derive(Debug, Clone, Default)]
pub struct LongRun {
    /// Threads of the pair loop (`None`: 1; results are bitwise the same for any count).
    pub threads: Option<usize>,
    /// `--checkpoint FILE`: where to write checkpoints.
    pub checkpoint: Option<String>,
    /// `--checkpoint-every K`: write one every K steps.
    pub checkpoint_every: Option<u64>,
    /// `--resume FILE`: the checkpoint to go on from.
    pub resume: Option<String>,
}

/// The identity of a run (see [`RunIdentity`]): the bytes of the scene (or data file) and of
/// its LAMMPS inputs, the engine, steps, dt and snapshot interval.
fn run_identity(path: &str, inputs: &LammpsInputs, engine: &str, spec: &RunSpec) -> u64 {
    let mut id = RunIdentity::default();
    id.add_file("scene", path);
    if let Some(input) = &inputs.input {
        id.add_file("in", input);
    }
    if let Some(p) = &inputs.params {
        if p.trim_start().starts_with('{') {
            id.add("params", p.as_bytes());
        } else {
            id.add_file("params", p);
        }
    }
    if let Some(m) = &inputs.model {
        id.add("model", m.as_bytes());
    }
    id.add("engine", engine.as_bytes())
        .add("steps", &spec.steps.to_le_bytes())
        .add("dt", &spec.dt.to_bits().to_le_bytes())
        .add("snapshot_every", &spec.snapshot_every.to_le_bytes());
    id.digest()
}

/// The checkpointing of a run from its options (checked: `--checkpoint` and
/// `--checkpoint-every` go together, K ≥ 1; the resumed checkpoint must be this run's).
fn checkpointing(long: &LongRun, digest: u64, engine: &str) -> Result<Checkpointing, CliError> {
    let every = match (&long.checkpoint, long.checkpoint_every) {
        (None, None) => 0,
        (Some(_), Some(k)) if k >= 1 => k,
        (Some(_), Some(k)) => {
            return Err(CliError::Usage(format!(
                "--checkpoint-every must be >= 1, got {k}"
            )))
        }
        (Some(_), None) => {
            return Err(CliError::Usage(
                "--checkpoint FILE needs --checkpoint-every K".into(),
            ))
        }
        (None, Some(_)) => {
            return Err(CliError::Usage(
                "--checkpoint-every K needs --checkpoint FILE".into(),
            ))
        }
    };
    if long.threads == Some(0) {
        return Err(CliError::Usage("--threads must be >= 1".into()));
    }
    let resume = match &long.resume {
        None => None,
        Some(file) => Some(super::checkpoint::read(
            std::path::Path::new(file),
            digest,
            engine,
        )?),
    };
    Ok(Checkpointing {
        path: long.checkpoint.as_ref().map(std::path::PathBuf::from),
        every,
        resume,
        digest,
    })
}

/// A run's failure as a CLI error naming the file (and the body of a blow-up).
fn run_failure(path: &str, e: RunFailure) -> CliError {
    match e {
        RunFailure::Kernel(e) => blow_up(path, e),
        #[cfg(any(feature = "f64", feature = "f32"))]
        RunFailure::Rapier(e) => rapier_error(path, e),
        RunFailure::Checkpoint(e) => CliError::Checkpoint(e),
        RunFailure::Resume(m) => CliError::Usage(format!("{path}: cannot resume: {m}")),
    }
}

/// `rapier-dem run SCENE.json --engine ... [--threads N] [--checkpoint FILE
/// --checkpoint-every K] [--resume FILE]` (or a LAMMPS data file with `--in`/`--params`).
pub fn run(
    path: &str,
    engine: Engine,
    inputs: &LammpsInputs,
    long: &LongRun,
) -> Result<String, CliError> {
    let scene = load_input(path, inputs, true)?;
    let spec = scene.run_spec(path)?;
    let name = engine.name();
    let ck = checkpointing(long, run_identity(path, inputs, name, &spec), name)?;
    let threads = long.threads.unwrap_or(1);
    #[cfg(any(feature = "f64", feature = "f32"))]
    let settings = crate::rapier::DemSettings {
        threads,
        ..Default::default()
    };
    let out = match engine {
        Engine::Kernel => run_kernel_checkpointed(
            &scene,
            spec,
            KernelRun {
                rotation: RotationRule::Richardson,
                checked: true,
                threads,
            },
            &ck,
        ),
        #[cfg(feature = "f64")]
        Engine::Rapier => {
            crate::app::rapier_f64::run_scene_checkpointed(&scene, spec, settings, &ck, name)
        }
        #[cfg(not(feature = "f64"))]
        Engine::Rapier => {
            return Err(CliError::EngineUnavailable(
                "rapier (build with feature f64)",
            ))
        }
        #[cfg(feature = "f32")]
        Engine::RapierF32 => {
            crate::app::rapier_f32::run_scene_checkpointed(&scene, spec, settings, &ck, name)
        }
        #[cfg(not(feature = "f32"))]
        Engine::RapierF32 => {
            return Err(CliError::EngineUnavailable(
                "rapier-f32 (build with feature f32)",
            ))
        }
    }
    .map_err(|e| run_failure(path, e))?;
    check_finite(
        "run",
        out.snapshots.iter().flat_map(|s| {
            [s.pe, s.ke]
                .into_iter()
                .chain(s.bodies.iter().flat_map(|b| {
                    [
                        b.center[0],
                        b.center[1],
                        b.theta,
                        b.velocity[0],
                        b.velocity[1],
                        b.omega,
                    ]
                }))
        }),
    )?;
    Ok(serde_json::to_string(&out).expect("plain data serialises"))
}

/// The scene of `path`: a JSON scene, or a LAMMPS data file converted with `inputs` (its
/// warnings go to stderr).
fn load_input(path: &str, inputs: &LammpsInputs, for_run: bool) -> Result<Scene, CliError> {
    let (scene, warnings) = load_scene(path, inputs, for_run)?;
    for w in warnings {
        eprintln!("rapier-dem: warning: {w}");
    }
    Ok(scene)
}

/// `rapier-dem import-lammps DATA [--in INPUT] [--params P] [--model M] [-o SCENE.json]`:
/// the scene JSON (without `out`), or a one-line summary of the file written; warnings go to
/// stderr.
pub fn import_lammps(
    data: &str,
    inputs: &LammpsInputs,
    out: Option<&str>,
) -> Result<String, CliError> {
    let imported = crate::app::import::import_lammps(data, inputs)?;
    for w in &imported.warnings {
        eprintln!("rapier-dem: warning: {w}");
    }
    let text = scene_json(&imported.scene);
    match out {
        None => Ok(text),
        Some(path) => {
            std::fs::write(path, format!("{text}\n")).map_err(|source| CliError::Write {
                path: path.to_string(),
                source,
            })?;
            Ok(format!(
                "wrote {path}: {} bodies, model {}",
                imported.scene.bodies.len(),
                imported.scene.model.as_deref().unwrap_or("fraige")
            ))
        }
    }
}

/// `rapier-dem record SCENE.json --engine ... --out FILE.rrd [--every K] [--threads N]
/// [--checkpoint FILE --checkpoint-every K] [--resume FILE] [--flush-every F]` (feature
/// `rerun`): runs as `run` does, writes the recording (in parts with checkpoints or
/// `--flush-every`) and returns a one-line JSON summary (`{"path", "frames", "last_step",
/// "bytes", "log_seconds"}`).
#[cfg(feature = "rerun")]
pub fn record(
    path: &str,
    engine: Engine,
    out: &str,
    every: Option<u64>,
    long: &LongRun,
    flush_every: Option<u64>,
) -> Result<String, CliError> {
    use super::record::{record_scene, RecordRun};
    let scene = Scene::from_path(path)?;
    let spec = scene.run_spec(path)?;
    let name = engine.name();
    let mut id = RunIdentity::default();
    id.add("verb", b"record")
        .add(
            "run",
            &run_identity(path, &LammpsInputs::default(), name, &spec).to_le_bytes(),
        )
        .add("every", &every.unwrap_or(spec.snapshot_every).to_le_bytes());
    let checkpoint = checkpointing(long, id.digest(), name)?;
    let run = RecordRun {
        engine,
        every,
        title: format!("rapier-dem scene `{path}`"),
        threads: long.threads.unwrap_or(1),
        checkpoint,
        flush_every,
        ..RecordRun::new(out)
    };
    let summary = record_scene(&scene, spec, &run).map_err(|e| match e {
        crate::record::rerun::RecordError::Engine(m) if m.starts_with("bodies[") => {
            CliError::NonFinite(format!("{path}: {m}"))
        }
        e => CliError::Record(e),
    })?;
    Ok(serde_json::to_string(&summary).expect("plain data serialises"))
}

/// Peak resident memory of this process in bytes (Linux `VmHWM`), if known.
pub fn peak_memory_bytes() -> Option<u64> {
    crate::app::soak::resident_kb().map(|(_, peak_kb)| peak_kb * 1024)
}

/// `rapier-dem bench SCENE.json --engine kernel|rapier|rapier-f32 [--threads N] [--steps S]`:
/// runs the scene and prints body-steps per second, pair evaluations per second, the split
/// of the time (force stage vs Rapier's step) and peak memory.
pub fn bench(
    path: &str,
    engine: Engine,
    steps: Option<u64>,
    threads: usize,
    rapier_rotation: bool,
) -> Result<String, CliError> {
    use std::time::{Duration, Instant};
    let scene = Scene::from_path(path)?;
    let spec = scene.run_spec(path).or_else(|e| match steps {
        // `--steps` stands in for the scene's run keys; dt falls back to 1e-3.
        Some(s) => Ok(crate::app::scene::RunSpec {
            steps: s,
            dt: scene_dt(&scene).unwrap_or(1e-3),
            snapshot_every: s.max(1),
        }),
        None => Err(e),
    })?;
    let steps = steps.unwrap_or(spec.steps).max(1);
    let n = scene.bodies.len();
    let mem_before = peak_memory_bytes().unwrap_or(0);
    let mut pair_evals = 0u64;
    let mut rebuilds: Option<u64> = None;
    let mut state_bytes: Option<usize> = None;
    #[allow(unused_mut)] // only the Rapier engines fill it
    let mut split: Option<[Duration; 3]> = None;
    // The same timed loop for both Rapier precisions (the plugin is one source per precision).
    #[cfg(any(feature = "f64", feature = "f32"))]
    macro_rules! bench_rapier {
        ($precision:ident) => {{
            // Like the kernel engine, no per-contact records (`run`/`record` keep them).
            let settings = crate::rapier::DemSettings {
                threads,
                record_contacts: false,
                rotation: if rapier_rotation {
                    crate::rapier::DemRotation::Rapier
                } else {
                    crate::rapier::DemRotation::Richardson
                },
                ..Default::default()
            };
            let mut world = crate::app::$precision::SceneWorld::new(&scene, spec.dt, settings)
                .map_err(|e| rapier_error(path, e))?;
            let t0 = Instant::now();
            let (parts, evals) = world
                .steps_timed(steps)
                .map_err(|e| rapier_error(path, e))?;
            pair_evals += evals;
            split = Some(parts);
            t0.elapsed()
        }};
    }
    let elapsed = match engine {
        Engine::Kernel => {
            let mut sim = scene.simulation(spec.dt, RotationRule::Richardson);
            sim.field.set_threads(threads);
            let t0 = Instant::now();
            let builds0 = sim.field.neighbors().builds();
            let evals0 = sim.field.pair_evaluations();
            // All steps in one hand-off to the pool (as a user's loop of `steps(n)` would),
            // stopping at a blow-up.
            sim.try_steps(steps).map_err(|e| blow_up(path, e))?;
            pair_evals += sim.field.pair_evaluations() - evals0;
            rebuilds = Some(sim.field.neighbors().builds() - builds0);
            state_bytes = Some(sim.memory_bytes());
            t0.elapsed()
        }
        #[cfg(feature = "f64")]
        Engine::Rapier => {
            bench_rapier!(rapier_f64)
        }
        #[cfg(feature = "f32")]
        Engine::RapierF32 => {
            bench_rapier!(rapier_f32)
        }
        #[allow(unreachable_patterns)]
        _ => {
            return Err(CliError::EngineUnavailable(
                "this engine (build with features f64/f32)",
            ))
        }
    };
    let secs = elapsed.as_secs_f64().max(1e-12);
    let peak = peak_memory_bytes();
    let mut out = String::new();
    use std::fmt::Write;
    let name = engine.name();
    let _ = writeln!(
        out,
        "scene: {path} ({n} bodies, model {})",
        scene.model.name()
    );
    let _ = writeln!(
        out,
        "engine: {name}, threads: {}, steps: {steps}, dt: {}",
        threads.max(1),
        spec.dt
    );
    let _ = writeln!(
        out,
        "time: {secs:.3} s ({:.3} us/step)",
        1e6 * secs / steps as f64
    );
    let _ = writeln!(
        out,
        "body-steps/s: {:.4e}",
        (n as u64 * steps) as f64 / secs
    );
    let _ = writeln!(out, "pair evaluations/s: {:.4e}", pair_evals as f64 / secs);
    if let Some(b) = rebuilds {
        let _ = writeln!(
            out,
            "Verlet list: {b} builds in {steps} steps, {:.1} pairs per body",
            pair_evals as f64 / (steps as f64 * n.max(1) as f64)
        );
    }
    if let Some([f, r, o]) = split {
        let per = |d: Duration| 1e3 * d.as_secs_f64() / steps as f64;
        let _ = writeln!(
            out,
            "split: force stage {:.4} ms/step, Rapier step {:.4} ms/step, rotation update {:.4} ms/step",
            per(f),
            per(r),
            per(o)
        );
    }
    if let Some(b) = state_bytes {
        let _ = writeln!(
            out,
            "state memory: {:.1} MB ({:.0} bytes/body: bodies, motion, force stage, Verlet list)",
            b as f64 / 1e6,
            b as f64 / n.max(1) as f64
        );
    }
    if let Some(p) = peak {
        let _ = writeln!(
            out,
            "peak memory: {:.1} MB (whole process, including the parsed JSON scene: {:.1} MB before the run)",
            p as f64 / 1e6,
            mem_before as f64 / 1e6
        );
    }
    Ok(out.trim_end().to_string())
}

fn scene_dt(scene: &Scene) -> Option<f64> {
    scene.run_spec("").ok().map(|s| s.dt)
}

/// A Rapier engine's error: a blow-up names the body (registration index = input index).
#[cfg(any(feature = "f64", feature = "f32"))]
fn rapier_error(path: &str, e: crate::rapier::DemError) -> CliError {
    match e {
        crate::rapier::DemError::NonFinite { index, .. }
        | crate::rapier::DemError::NonFiniteInput { index, .. } => {
            CliError::NonFinite(format!("{path}: bodies[{index}]: {e}"))
        }
        crate::rapier::DemError::NonFiniteEnergy { .. } => {
            CliError::NonFinite(format!("{path}: {e}"))
        }
        e => CliError::Scene(SceneError::Invalid {
            file: path.to_string(),
            path: "bodies".into(),
            message: e.to_string(),
        }),
    }
}
