//! `rapier-dem soak SCENE.json`: a long run of a scene, checked as it goes (made for the
//! settled 1,000-grain cohesive pile with friction history of
//! `benches/soak/pile_1000.json`, written by `examples/soak_pile.rs`).
//!
//! The run stops at the first non-finite state (every engine checks each step), samples the
//! energy balance E = KE + PE + PE_gravity − w_ja − w_diss every `every` steps (PE_gravity
//! = −Σ m·g·x over the moving bodies; the work terms are zero for `lammps-2025`), and reads
//! the process's resident memory (`VmRSS`) at step 1,000 and at the end.

use std::time::Instant;

use serde::Serialize;

use super::cli::CliError;
use super::run::Engine;
use super::scene::Scene;
use crate::kernel::RotationRule;

/// What a soak runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoakSpec {
    /// Engine: the kernel integrator or Rapier (f64 or f32) with the DEM stage.
    pub engine: Engine,
    /// Steps to run (`None`: the scene's `steps`).
    pub steps: Option<u64>,
    /// Energy sampling interval in steps (≥ 1).
    pub every: u64,
    /// Progress lines on stderr every this many steps (0: none).
    pub progress: u64,
}

impl Default for SoakSpec {
    fn default() -> Self {
        Self {
            engine: Engine::Kernel,
            steps: None,
            every: 100,
            progress: 0,
        }
    }
}

/// Resident memory of the soak process, in kB (`VmRSS` of `/proc/self/status`).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct SoakMemory {
    /// At step 1,000 (or at the end of a shorter run).
    pub step_1000_kb: u64,
    /// At the end of the run.
    pub end_kb: u64,
    /// end / step 1,000.
    pub ratio: f64,
    /// Peak resident memory of the process (`VmHWM`).
    pub peak_kb: u64,
}

/// The energy balance of a soak: E = KE + PE + PE_gravity − w_ja − w_diss, with PE_gravity
/// = −Σ m·g·x over the moving grains.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct SoakEnergy {
    /// E at step 0.
    pub e0: f64,
    /// E at the end.
    pub end: f64,
    /// Largest |E(t) − E(0)| over the samples (every `every` steps and the last step).
    pub drift_abs: f64,
    /// The step of that largest deviation.
    pub drift_step: u64,
    /// The normalisation of `drift_rel`: KE(0) + |PE(0)| + max_t |PE_gravity(t) −
    /// PE_gravity(0)|, the energy the balance's terms hold or exchange (for a settled pile:
    /// its contacts' elastic and cohesive energy).
    pub scale: f64,
    /// drift_abs / scale.
    pub drift_rel: f64,
    /// Kinetic energy at the end.
    pub ke_end: f64,
    /// Pair energy at the end.
    pub pe_end: f64,
    /// PE_gravity(end) − PE_gravity(0).
    pub pe_gravity_change: f64,
    /// Work of the j_a excess at the end.
    pub w_ja_end: f64,
    /// Work of damping and friction at the end.
    pub w_diss_end: f64,
}

/// The report of `rapier-dem soak` (one JSON object).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SoakReport {
    /// "kernel", "rapier" or "rapier-f32".
    pub engine: &'static str,
    /// The scene file.
    pub scene: String,
    /// Moving bodies.
    pub grains: usize,
    /// Fixed bodies.
    pub walls: usize,
    /// Steps run.
    pub steps: u64,
    /// Time step.
    pub dt: f64,
    /// Energy sampling interval.
    pub every: u64,
    /// Every state and every energy sample was finite (a blow-up is an error instead).
    pub finite: bool,
    /// Resident memory.
    pub memory: SoakMemory,
    /// Energy balance.
    pub energy: SoakEnergy,
    /// Friction springs held at the end.
    pub springs_end: usize,
    /// Wall-clock seconds of the run (setup excluded).
    pub seconds: f64,
    /// bodies · steps / seconds.
    pub body_steps_per_s: f64,
}

/// Resident (`VmRSS`) and peak (`VmHWM`) memory of this process in kB, if known.
pub fn resident_kb() -> Option<(u64, u64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        line.split_whitespace().nth(1)?.parse().ok()
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// One energy sample: (KE, PE, PE_gravity, w_ja, w_diss).
type Sample = [f64; 5];

/// What an engine gives the soak loop.
trait SoakEngine {
    /// Advances `n` steps (stopping at a blow-up).
    fn advance(&mut self, n: u64) -> Result<(), CliError>;
    /// The energy terms of the current state.
    fn sample(&mut self) -> Result<Sample, CliError>;
    /// Friction springs held.
    fn springs(&self) -> usize;
}

struct KernelSoak(crate::kernel::Simulation);

impl SoakEngine for KernelSoak {
    fn advance(&mut self, n: u64) -> Result<(), CliError> {
        self.0
            .try_steps(n)
            .map_err(|e| CliError::NonFinite(format!("soak: {e}")))
    }
    fn sample(&mut self) -> Result<Sample, CliError> {
        let s = &self.0;
        Ok([
            s.kinetic_energy(),
            s.pair_energy(),
            s.gravity_energy(),
            s.work_ja(),
            s.work_diss(),
        ])
    }
    fn springs(&self) -> usize {
        self.0.field.springs().len()
    }
}

/// The soak loop through one Rapier precision's `SceneWorld`.
#[cfg(any(feature = "f64", feature = "f32"))]
macro_rules! rapier_soak {
    ($name:ident, $precision:ident) => {
        struct $name {
            world: crate::app::$precision::SceneWorld,
            states: Vec<crate::kernel::BodyState>,
            gravity: nalgebra::Vector2<f64>,
        }

        impl SoakEngine for $name {
            fn advance(&mut self, n: u64) -> Result<(), CliError> {
                self.world
                    .steps_timed(n)
                    .map(|_| ())
                    .map_err(|e| CliError::NonFinite(format!("soak: {e}")))
            }
            fn sample(&mut self) -> Result<Sample, CliError> {
                let w = &mut self.world;
                let err = |e: crate::rapier::DemError| CliError::NonFinite(format!("soak: {e}"));
                let e = w
                    .stage
                    .energies(&w.bodies, w.gravity, w.params.dt)
                    .map_err(err)?;
                w.stage
                    .states_into(&w.bodies, w.gravity, w.params.dt, &mut self.states)
                    .map_err(err)?;
                let mut pe_g = 0.0;
                for (k, s) in self.states.iter().enumerate() {
                    if let Some(b) = w.stage.body(k).filter(|b| !b.fixed) {
                        pe_g -= b.mass * self.gravity.dot(&s.center);
                    }
                }
                let (w_ja, w_diss) = w.stage.work();
                Ok([e.translational + e.rotational, e.pair, pe_g, w_ja, w_diss])
            }
            fn springs(&self) -> usize {
                self.world.stage.springs().len()
            }
        }
    };
}

#[cfg(feature = "f64")]
rapier_soak!(RapierSoak, rapier_f64);
#[cfg(feature = "f32")]
rapier_soak!(RapierF32Soak, rapier_f32);

/// `rapier-dem soak SCENE.json [--engine E] [--steps N] [--every K] [--progress P]`: runs the
/// scene and reports steps, finiteness, resident memory at step 1,000 and at the end, and the
/// drift of the energy balance.
pub fn soak(path: &str, spec: SoakSpec) -> Result<SoakReport, CliError> {
    if spec.every == 0 {
        return Err(CliError::Usage("--every must be >= 1".into()));
    }
    let scene = Scene::from_path(path)?;
    let run = scene.run_spec(path)?;
    let steps = spec.steps.unwrap_or(run.steps);
    let dt = run.dt;
    let grains = scene.bodies.iter().filter(|b| !b.fixed).count();
    let rapier_err = |e: crate::rapier::DemError| CliError::Usage(format!("{path}: {e}"));
    let mut engine: Box<dyn SoakEngine> = match spec.engine {
        Engine::Kernel => Box::new(KernelSoak(scene.simulation(dt, RotationRule::Richardson))),
        #[cfg(feature = "f64")]
        Engine::Rapier => Box::new(RapierSoak {
            world: crate::app::rapier_f64::SceneWorld::new(&scene, dt, Default::default())
                .map_err(rapier_err)?,
            states: Vec::new(),
            gravity: scene.gravity,
        }),
        #[cfg(feature = "f32")]
        Engine::RapierF32 => Box::new(RapierF32Soak {
            world: crate::app::rapier_f32::SceneWorld::new(&scene, dt, Default::default())
                .map_err(rapier_err)?,
            states: Vec::new(),
            gravity: scene.gravity,
        }),
        #[allow(unreachable_patterns)]
        _ => {
            return Err(CliError::EngineUnavailable(
                "this engine (build with features f64/f32)",
            ))
        }
    };
    let energy = |s: &Sample| s[0] + s[1] + s[2] - s[3] - s[4];
    let check = |s: &Sample, step: u64| -> Result<(), CliError> {
        if s.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(CliError::NonFinite(format!(
                "soak: a non-finite energy at step {step}: {s:?}"
            )))
        }
    };
    let s0 = engine.sample()?;
    check(&s0, 0)?;
    let e0 = energy(&s0);
    let mut pe_g_change = 0.0f64;
    let (mut drift_abs, mut drift_step) = (0.0f64, 0u64);
    let mut rss_1000 = None;
    let mut last = s0;
    let t0 = Instant::now();
    let mut n = 0u64;
    while n < steps {
        // Up to the next sample, stopping at step 1,000 (memory) and at progress lines.
        let mut stretch = (spec.every - n % spec.every).min(steps - n);
        if n < 1000 {
            stretch = stretch.min(1000 - n);
        }
        if spec.progress > 0 {
            stretch = stretch.min(spec.progress - n % spec.progress);
        }
        engine.advance(stretch)?;
        n += stretch;
        if n == 1000 {
            rss_1000 = resident_kb().map(|(rss, _)| rss);
        }
        if n % spec.every == 0 || n == steps {
            let s = engine.sample()?;
            check(&s, n)?;
            let d = (energy(&s) - e0).abs();
            if d > drift_abs {
                (drift_abs, drift_step) = (d, n);
            }
            pe_g_change = pe_g_change.max((s[2] - s0[2]).abs());
            last = s;
        }
        if spec.progress > 0 && n % spec.progress == 0 {
            let rss = resident_kb().map_or(0, |(r, _)| r);
            eprintln!(
                "soak: step {n}: E - E0 = {:.3e}, max |E - E0| = {drift_abs:.3e} (step {drift_step}), ke {:.4e}, springs {}, rss {rss} kB, {:.0} s",
                energy(&last) - e0,
                last[0],
                engine.springs(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    let (end_kb, peak_kb) = resident_kb().unwrap_or((0, 0));
    let step_1000_kb = rss_1000.unwrap_or(end_kb);
    let scale = s0[0] + s0[1].abs() + pe_g_change;
    let name = spec.engine.name();
    Ok(SoakReport {
        engine: name,
        scene: path.to_string(),
        grains,
        walls: scene.bodies.len() - grains,
        steps,
        dt,
        every: spec.every,
        finite: true,
        memory: SoakMemory {
            step_1000_kb,
            end_kb,
            ratio: end_kb as f64 / step_1000_kb.max(1) as f64,
            peak_kb,
        },
        energy: SoakEnergy {
            e0,
            end: energy(&last),
            drift_abs,
            drift_step,
            scale,
            drift_rel: if scale > 0.0 { drift_abs / scale } else { 0.0 },
            ke_end: last[0],
            pe_end: last[1],
            pe_gravity_change: last[2] - s0[2],
            w_ja_end: last[3],
            w_diss_end: last[4],
        },
        springs_end: engine.springs(),
        seconds,
        body_steps_per_s: (scene.bodies.len() as f64 * steps as f64) / seconds.max(1e-12),
    })
}

/// [`soak`] as the CLI prints it: the report as one JSON object.
pub fn soak_json(path: &str, spec: SoakSpec) -> Result<String, CliError> {
    let report = soak(path, spec)?;
    Ok(serde_json::to_string(&report).expect("plain data serialises"))
}
