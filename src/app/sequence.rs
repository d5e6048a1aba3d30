//! The `sequence` verb: a list of states of one scene evaluated in order, friction springs and
//! work tallies carried from one state to the next as over time steps (the LAMMPS-develop
//! oracle's `sequence` mode), so that force histories compare without an integrator.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::run::BodyForce;
use super::scene::{Scene, SceneError, SceneFile};
use crate::kernel::{Pose, Twist, WorkTally};

/// The time step of a sequence whose scene gives none: LAMMPS's `units lj` default, as the
/// oracle uses.
pub const DEFAULT_SEQUENCE_DT: f64 = 0.005;

/// One body of one state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateBody {
    /// Centre.
    pub center: [f64; 2],
    /// Absolute angle (default 0).
    #[serde(default)]
    pub theta: Option<f64>,
    /// Velocity (default 0; the half-step velocity when states come from an integrator).
    #[serde(default)]
    pub velocity: Option<[f64; 2]>,
    /// Angular velocity (default 0).
    #[serde(default)]
    pub omega: Option<f64>,
}

/// A sequence file: `{"scene", "states", "setup_first"}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceFile {
    /// The scene (its bodies' states are replaced by each state in turn).
    pub scene: SceneFile,
    /// The states, one body list each (all with the scene's number of bodies).
    pub states: Vec<Vec<StateBody>>,
    /// Whether the first state is a setup evaluation (springs unloaded, no work; default
    /// true), as LAMMPS's `run` setup.
    #[serde(default)]
    pub setup_first: Option<bool>,
}

/// One frame of the output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceFrame {
    /// Pair energy.
    pub pe: f64,
    /// Forces and torques, input order.
    pub bodies: Vec<BodyForce>,
    /// Work of the j_a excess since the first state (0 for `lammps-2025`).
    pub w_ja: f64,
    /// Work of damping and friction since the first state (0 for `lammps-2025`).
    pub w_diss: f64,
}

/// Output of `sequence`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceOutput {
    /// One frame per state.
    pub frames: Vec<SequenceFrame>,
}

/// Evaluates the states of a sequence in order (`file` names it in error messages).
pub fn run_sequence(seq: &SequenceFile, file: &str) -> Result<SequenceOutput, SceneError> {
    let scene = Scene::from_file(&seq.scene, file)?;
    let invalid = |path: String, message: String| SceneError::Invalid {
        file: file.to_string(),
        path,
        message,
    };
    let dt = match seq.scene.dt {
        Some(dt) if dt.is_finite() && dt > 0.0 => dt,
        Some(dt) => {
            return Err(invalid(
                "scene.dt".into(),
                format!("must be finite and > 0, got {dt}"),
            ))
        }
        None => DEFAULT_SEQUENCE_DT,
    };
    let n = scene.bodies.len();
    let mut field = scene.force_field(scene.default_skin());
    let mut work = WorkTally::default();
    let mut frames = Vec::with_capacity(seq.states.len());
    let mut poses = vec![Pose::at(Vector2::zeros()); n];
    let mut twists = vec![Twist::default(); n];
    for (k, state) in seq.states.iter().enumerate() {
        if state.len() != n {
            return Err(invalid(
                format!("states[{k}]"),
                format!("has {} bodies, the scene has {n}", state.len()),
            ));
        }
        for (b, s) in state.iter().enumerate() {
            let at = |key: &str| format!("states[{k}][{b}].{key}");
            let finite = |key: &str, v: f64| {
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(invalid(at(key), format!("{v} is not a finite number")))
                }
            };
            let center = Vector2::new(
                finite("center", s.center[0])?,
                finite("center", s.center[1])?,
            );
            let phi = finite("theta", s.theta.unwrap_or(0.0))? - scene.states[b].theta;
            poses[b] = Pose {
                center,
                rot: Vector2::new(phi.cos(), phi.sin()),
            };
            let v = s.velocity.unwrap_or([0.0, 0.0]);
            twists[b] = if scene.bodies[b].fixed {
                Twist::default()
            } else {
                Twist {
                    velocity: Vector2::new(finite("velocity", v[0])?, finite("velocity", v[1])?),
                    omega: finite("omega", s.omega.unwrap_or(0.0))?,
                }
            };
        }
        let setup = k == 0 && seq.setup_first.unwrap_or(true);
        field.history_dt = if setup { 0.0 } else { dt };
        let f = field.compute(&poses, &twists);
        if setup {
            work.start(f);
        } else {
            work.advance(f, &twists, dt, |_| true);
        }
        frames.push(SequenceFrame {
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
            w_ja: work.w_ja,
            w_diss: work.w_diss,
        });
    }
    Ok(SequenceOutput { frames })
}
