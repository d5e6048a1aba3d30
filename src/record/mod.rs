//! Recording runs: plain state structs that kernel and Rapier runs both fill, and (with the
//! `rerun` feature) a Rerun `.rrd` recorder fed by them.

use crate::kernel::{BodyState, ContactRecord, RoundedPolygon};

/// What does not change during a run: shapes, types, which bodies are walls, the parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneInfo {
    /// Shape of each body (body frame), input order.
    pub shapes: Vec<RoundedPolygon>,
    /// Type of each body.
    pub body_types: Vec<u32>,
    /// Fixed (wall) flag of each body.
    pub fixed: Vec<bool>,
    /// Time step.
    pub dt: f64,
    /// Human-readable description of the parameters (logged once as a text document).
    pub description: String,
    /// The periodic box, if any: drawn, and the grains that straddle it drawn at their images
    /// too, so that a periodic run looks continuous.
    pub periodic: Option<crate::kernel::PeriodicBox>,
}

/// One snapshot of a run.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// Step number.
    pub step: u64,
    /// Simulated time.
    pub time: f64,
    /// Body states, input order (theta is the absolute body-frame angle).
    pub bodies: &'a [BodyState],
    /// Interactions of the last force evaluation (may be empty).
    pub contacts: &'a [ContactRecord],
    /// Translational kinetic energy.
    pub kinetic_translational: f64,
    /// Rotational kinetic energy.
    pub kinetic_rotational: f64,
    /// Pair potential energy.
    pub pair_energy: f64,
    /// Work of the j_a excess of the cohesive force since the start (corrected law; 0 for
    /// `lammps-2025`, which has no work tallies).
    pub work_ja: f64,
    /// Work of damping and friction since the start (corrected law; 0 for `lammps-2025`).
    pub work_diss: f64,
}

impl Frame<'_> {
    /// Total energy KE + PE.
    pub fn total_energy(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational + self.pair_energy
    }

    /// Number of interactions whose force was applied.
    pub fn num_contacts(&self) -> usize {
        self.contacts.iter().filter(|c| c.applied).count()
    }

    /// Largest overlap (−separation) among the interactions, 0 if none overlaps.
    pub fn max_overlap(&self) -> f64 {
        self.contacts
            .iter()
            .map(|c| -c.separation)
            .fold(0.0, f64::max)
    }
}

pub mod parts;
#[cfg(feature = "rerun")]
pub mod rerun;

impl SceneInfo {
    /// Scene information of `bodies` (input order), with time step `dt` and a description.
    pub fn from_bodies<'a>(
        bodies: impl IntoIterator<Item = &'a crate::kernel::Body>,
        dt: f64,
        description: impl Into<String>,
    ) -> Self {
        let mut info = SceneInfo {
            shapes: Vec::new(),
            body_types: Vec::new(),
            fixed: Vec::new(),
            dt,
            description: description.into(),
            periodic: None,
        };
        for b in bodies {
            info.shapes.push(b.shape.clone());
            info.body_types.push(b.body_type);
            info.fixed.push(b.fixed);
        }
        info
    }

    /// The same with a periodic box (builder).
    pub fn with_periodic(mut self, periodic: Option<crate::kernel::PeriodicBox>) -> Self {
        self.periodic = periodic;
        self
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether there is no body.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }
}

/// Owned, reusable storage for one [`Frame`]: fill it from a kernel [`Simulation`](crate::kernel::Simulation) (or any
/// source of [`BodyState`]s) without allocating once its buffers have grown.
#[derive(Debug, Clone, Default)]
pub struct FrameBuffer {
    /// Step number.
    pub step: u64,
    /// Simulated time.
    pub time: f64,
    /// Body states, input order.
    pub bodies: Vec<BodyState>,
    /// Interactions of the last force evaluation.
    pub contacts: Vec<ContactRecord>,
    /// Translational kinetic energy.
    pub kinetic_translational: f64,
    /// Rotational kinetic energy.
    pub kinetic_rotational: f64,
    /// Pair potential energy.
    pub pair_energy: f64,
    /// Work of the j_a excess (see [`Frame::work_ja`]).
    pub work_ja: f64,
    /// Work of damping and friction (see [`Frame::work_diss`]).
    pub work_diss: f64,
}

impl FrameBuffer {
    /// Copies the current state of a kernel simulation (contacts only if
    /// `sim.field.record_contacts` is on).
    pub fn fill_from_simulation(&mut self, sim: &crate::kernel::Simulation) {
        self.step = sim.step_count();
        self.time = sim.time();
        self.bodies.clear();
        self.bodies
            .extend((0..sim.bodies.len()).map(|k| sim.state(k)));
        self.contacts.clear();
        self.contacts.extend_from_slice(&sim.pair_forces().contacts);
        let (t, r) = sim.kinetic_energy_parts();
        self.kinetic_translational = t;
        self.kinetic_rotational = r;
        self.pair_energy = sim.pair_energy();
        self.work_ja = sim.work_ja();
        self.work_diss = sim.work_diss();
    }

    /// Sets the kinetic energies from masses and moments of inertia (non-fixed bodies only),
    /// for sources that do not compute them.
    pub fn compute_kinetic<'a>(
        &mut self,
        bodies: impl IntoIterator<Item = &'a crate::kernel::Body>,
    ) {
        let (mut t, mut r) = (0.0, 0.0);
        for (b, s) in bodies.into_iter().zip(&self.bodies) {
            if !b.fixed {
                t += 0.5 * b.mass * s.velocity.norm_squared();
                r += 0.5 * b.izz * s.omega * s.omega;
            }
        }
        self.kinetic_translational = t;
        self.kinetic_rotational = r;
    }

    /// The frame view of this buffer.
    pub fn frame(&self) -> Frame<'_> {
        Frame {
            step: self.step,
            time: self.time,
            bodies: &self.bodies,
            contacts: &self.contacts,
            kinetic_translational: self.kinetic_translational,
            kinetic_rotational: self.kinetic_rotational,
            pair_energy: self.pair_energy,
            work_ja: self.work_ja,
            work_diss: self.work_diss,
        }
    }
}
