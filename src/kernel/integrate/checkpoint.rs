//! Checkpoints of a kernel run: everything a [`Simulation`] holds that the scene does not
//! give, so that a run rebuilt from its scene and restored goes on bit for bit as if it had
//! never stopped.
//!
//! Saved between two steps (after a step's closing half kick): positions, the rotation's
//! half-angle rotor and whole turns, angular momenta, synchronised velocities, the loads of
//! the last evaluation and its pair energy, the image counts, the work tallies with their
//! previous-step terms, the step count, the friction springs and the force field's memory
//! (memory order and Verlet anchors: the order in which pairs are summed and when the list is
//! rebuilt). The bodies, the law and its parameters are the scene's and are not saved; the
//! checkpoint keeps the reference angles and the time step to refuse a different scene.

use nalgebra::Vector2;

use super::Simulation;
use crate::kernel::error::KernelError;
use crate::kernel::forces::{FieldMemory, WorkTally};
use crate::kernel::history::Spring;

/// Format version of [`SimulationCheckpoint`].
pub const CHECKPOINT_VERSION: u32 = 1;

/// The dynamic state of a kernel run (see the module doc), with public plain fields.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationCheckpoint {
    /// Format version ([`CHECKPOINT_VERSION`]).
    pub version: u32,
    /// Steps taken.
    pub step: u64,
    /// Time step of the run.
    pub dt: f64,
    /// Reference angle of each body (the scene's θ).
    pub theta0: Vec<f64>,
    /// Centre of each body.
    pub center: Vec<[f64; 2]>,
    /// Unit rotation (cos φ, sin φ) of each body.
    pub rot: Vec<[f64; 2]>,
    /// Half-angle rotor of each body.
    pub rotor: Vec<[f64; 2]>,
    /// Whole turns of each body.
    pub turns: Vec<i64>,
    /// Angular momentum of each body.
    pub angmom: Vec<f64>,
    /// Velocity of each body.
    pub velocity: Vec<[f64; 2]>,
    /// Angular velocity of each body.
    pub omega: Vec<f64>,
    /// Total force (pair + gravity) of the last evaluation on each body.
    pub force: Vec<[f64; 2]>,
    /// Total torque of the last evaluation on each body.
    pub torque: Vec<f64>,
    /// Pair energy of the last evaluation.
    pub energy: f64,
    /// Image counts (empty in open space).
    pub image: Vec<[i32; 2]>,
    /// Work tallies.
    pub work: WorkTally,
    /// Friction springs.
    pub springs: Vec<Spring>,
    /// The force field's memory order and Verlet anchors.
    pub memory: FieldMemory,
}

fn pair(v: Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

fn vec2(a: [f64; 2]) -> Vector2<f64> {
    Vector2::new(a[0], a[1])
}

impl Simulation {
    /// The run's dynamic state (see the module doc).
    pub fn checkpoint(&self) -> SimulationCheckpoint {
        let (poses, twists) = (&self.poses, &self.twists);
        SimulationCheckpoint {
            version: CHECKPOINT_VERSION,
            step: self.step_count(),
            dt: self.dt,
            theta0: self.theta0.clone(),
            center: poses.iter().map(|p| pair(p.center)).collect(),
            rot: poses.iter().map(|p| pair(p.rot)).collect(),
            rotor: self.rotor.iter().map(|&r| pair(r)).collect(),
            turns: self.turns.clone(),
            angmom: self.angmom.clone(),
            velocity: twists.iter().map(|t| pair(t.velocity)).collect(),
            omega: twists.iter().map(|t| t.omega).collect(),
            force: self.force.iter().map(|&f| pair(f)).collect(),
            torque: self.torque.clone(),
            energy: self.energy,
            image: self.image.clone(),
            work: self.work.clone(),
            springs: self.field.springs().springs().to_vec(),
            memory: self.field.memory(),
        }
    }

    /// Restores `cp` into this run, which must have been built from the same scene (same
    /// bodies, reference angles and time step). Refused with [`KernelError::Checkpoint`],
    /// nothing changed, when the checkpoint does not fit: another version, another number of
    /// bodies, other reference angles or dt, a non-finite value.
    pub fn restore(&mut self, cp: &SimulationCheckpoint) -> Result<(), KernelError> {
        let bad = |detail: String| Err(KernelError::Checkpoint(detail));
        if cp.version != CHECKPOINT_VERSION {
            return bad(format!(
                "version {} (this build reads {CHECKPOINT_VERSION})",
                cp.version
            ));
        }
        let n = self.len();
        let lengths = [
            ("theta0", cp.theta0.len()),
            ("center", cp.center.len()),
            ("rot", cp.rot.len()),
            ("rotor", cp.rotor.len()),
            ("turns", cp.turns.len()),
            ("angmom", cp.angmom.len()),
            ("velocity", cp.velocity.len()),
            ("omega", cp.omega.len()),
            ("force", cp.force.len()),
            ("torque", cp.torque.len()),
        ];
        for (what, len) in lengths {
            if len != n {
                return bad(format!("{what}: {len} values for {n} bodies"));
            }
        }
        let periodic = self.field.periodic().is_some();
        if cp.image.len() != if periodic { n } else { 0 } {
            return bad(format!(
                "{} image counts for {n} bodies ({})",
                cp.image.len(),
                if periodic {
                    "periodic box"
                } else {
                    "open space"
                }
            ));
        }
        if cp.dt.to_bits() != self.dt.to_bits() {
            return bad(format!("dt {} (this run has {})", cp.dt, self.dt));
        }
        if let Some(k) = (0..n).find(|&k| cp.theta0[k].to_bits() != self.theta0[k].to_bits()) {
            return bad(format!(
                "body {k}: reference angle {} (this run's scene has {})",
                cp.theta0[k], self.theta0[k]
            ));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let flat = |v: &[[f64; 2]]| v.iter().flatten().copied().collect::<Vec<f64>>();
        for (what, ok) in [
            ("center", finite(&flat(&cp.center))),
            ("rot", finite(&flat(&cp.rot))),
            ("rotor", finite(&flat(&cp.rotor))),
            ("angmom", finite(&cp.angmom)),
            ("velocity", finite(&flat(&cp.velocity))),
            ("omega", finite(&cp.omega)),
            ("force", finite(&flat(&cp.force))),
            ("torque", finite(&cp.torque)),
            ("energy", cp.energy.is_finite()),
            ("work", cp.work.is_finite()),
        ] {
            if !ok {
                return bad(format!("{what}: a value is not finite"));
            }
        }
        if cp.work.terms() > n {
            return bad(format!("{} work terms for {n} bodies", cp.work.terms()));
        }
        // The field first: it checks the memory and changes nothing if it is refused.
        self.field.restore_memory(&cp.memory)?;
        self.field.springs_mut().set(cp.springs.iter().copied());
        for (k, im) in cp.image.iter().enumerate() {
            self.field.set_image(k, *im);
        }
        self.step = cp.step;
        for k in 0..n {
            self.poses[k].center = vec2(cp.center[k]);
            self.poses[k].rot = vec2(cp.rot[k]);
            self.rotor[k] = vec2(cp.rotor[k]);
            self.twists[k].velocity = vec2(cp.velocity[k]);
            self.twists[k].omega = cp.omega[k];
            self.force[k] = vec2(cp.force[k]);
        }
        self.turns.clone_from(&cp.turns);
        self.angmom.clone_from(&cp.angmom);
        self.torque.clone_from(&cp.torque);
        self.energy = cp.energy;
        self.image.clone_from(&cp.image);
        self.work = cp.work.clone();
        Ok(())
    }
}
