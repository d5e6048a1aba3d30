//! Time integration as LAMMPS `fix nve/body` + `fix enforce2d` do it, in 2D.

use nalgebra::Vector2;

use super::body::{Body, BodyState, Pose, Twist};
use super::error::KernelError;
use super::forces::{ForceField, Forces, WorkTally};
use super::params::ParamError;

/// How orientations advance each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RotationRule {
    /// LAMMPS's Richardson quaternion update reduced exactly to 2D (not an exact rotation by
    /// ω·dt; the error is O((ω·dt)³)).
    #[default]
    Richardson,
    /// Rapier 0.36's linearised rotation: the unit complex z ← normalize(z·(1 + i·ω·dt)), a turn
    /// by atan(ω·dt).
    Linearized,
}

mod checkpoint;
pub use checkpoint::{SimulationCheckpoint, CHECKPOINT_VERSION};

/// A kernel run: bodies, their states and the force field, stepped by velocity Verlet with
/// half-step velocities in the damping, exactly as LAMMPS `fix nve/body`.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Static bodies (as given; the integrator and the force field keep their own copies of
    /// what they need, so changing these after construction has no effect on the run).
    pub bodies: Vec<Body>,
    /// Mass, inertia and fixed flag per body: the integrator's compact copy.
    inertia: Vec<Inertia>,
    /// The force stage.
    pub field: ForceField,
    /// Time step: finite and > 0 ([`Self::set_dt`] checks it; a value assigned here
    /// directly is not).
    pub dt: f64,
    /// Gravity (acceleration) on every non-fixed body.
    pub gravity: Vector2<f64>,
    /// Orientation rule.
    pub rotation: RotationRule,
    step: u64,
    poses: Vec<Pose>,
    twists: Vec<Twist>,
    /// Half-angle rotor (cos φ/2, sin φ/2) of the Richardson rule.
    rotor: Vec<Vector2<f64>>,
    theta0: Vec<f64>,
    /// Whole turns of the rotation φ since the start, in units of 2π (φ = 2·arg(rotor) +
    /// turns·2π); counted when the half-angle rotor crosses the negative real axis, so the
    /// continuous angle needs no atan2 per step.
    turns: Vec<i64>,
    /// Angular momentum about z (LAMMPS integrates L, not ω).
    angmom: Vec<f64>,
    /// In a periodic box (the force field's), the periods each body has been wrapped by since
    /// the scene's positions (LAMMPS's image flags); empty in open space.
    image: Vec<[i32; 2]>,
    force: Vec<Vector2<f64>>,
    torque: Vec<f64>,
    energy: f64,
    /// Work of the j_a excess and of damping + friction, integrated as LAMMPS does.
    work: WorkTally,
}

impl Simulation {
    /// Starts a run from `states`; `field` must have been built for `bodies` with the states'
    /// angles as reference. Computes the initial forces.
    ///
    /// # Panics
    /// With the message of the error [`Self::try_new`] returns for the same arguments
    /// (mismatched lengths, dt not finite and > 0, an invalid body, state, parameter or
    /// friction history): use `try_new` to handle them.
    pub fn new(
        bodies: Vec<Body>,
        states: &[BodyState],
        field: ForceField,
        dt: f64,
        gravity: Vector2<f64>,
        rotation: RotationRule,
    ) -> Self {
        Self::try_new(bodies, states, field, dt, gravity, rotation)
            .unwrap_or_else(|e| panic!("Simulation::new: {e}"))
    }

    /// [`Self::new`] with every argument checked: one state per body and a field of as many
    /// bodies, dt finite and > 0, finite gravity, valid bodies ([`Body::validate`]) and finite
    /// states, the field's style, coefficients and friction history in their ranges.
    pub fn try_new(
        bodies: Vec<Body>,
        states: &[BodyState],
        field: ForceField,
        dt: f64,
        gravity: Vector2<f64>,
        rotation: RotationRule,
    ) -> Result<Self, KernelError> {
        let n = bodies.len();
        for (what, got) in [
            ("states", states.len()),
            ("force field bodies", field.len()),
        ] {
            if got != n {
                return Err(KernelError::Length {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        check_dt(dt)?;
        for g in [gravity.x, gravity.y] {
            if !g.is_finite() {
                return Err(ParamError {
                    name: "gravity",
                    value: g,
                    rule: "finite",
                }
                .into());
            }
        }
        for (index, b) in bodies.iter().enumerate() {
            b.validate()
                .map_err(|source| KernelError::Body { index, source })?;
        }
        for (index, s) in states.iter().enumerate() {
            s.validate()
                .map_err(|source| KernelError::State { index, source })?;
        }
        field.style.validate()?;
        field.coeffs.validate()?;
        if let Some(h) = &field.history {
            h.validate_for(field.model)?;
        }
        Ok(Self::start(bodies, states, field, dt, gravity, rotation))
    }

    /// Sets the time step (finite and > 0) for the next steps.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), KernelError> {
        check_dt(dt)?;
        self.dt = dt;
        Ok(())
    }

    fn start(
        bodies: Vec<Body>,
        states: &[BodyState],
        field: ForceField,
        dt: f64,
        gravity: Vector2<f64>,
        rotation: RotationRule,
    ) -> Self {
        let n = bodies.len();
        let mut sim = Self {
            field,
            dt,
            gravity,
            rotation,
            step: 0,
            poses: states.iter().map(|s| Pose::at(s.center)).collect(),
            twists: states
                .iter()
                .zip(&bodies)
                .map(|(s, b)| {
                    if b.fixed {
                        Twist::default()
                    } else {
                        Twist {
                            velocity: s.velocity,
                            omega: s.omega,
                        }
                    }
                })
                .collect(),
            rotor: vec![Vector2::new(1.0, 0.0); n],
            image: Vec::new(),
            theta0: states.iter().map(|s| s.theta).collect(),
            turns: vec![0; n],
            angmom: states
                .iter()
                .zip(&bodies)
                .map(|(s, b)| if b.fixed { 0.0 } else { b.izz * s.omega })
                .collect(),
            force: vec![Vector2::zeros(); n],
            torque: vec![0.0; n],
            energy: 0.0,
            work: WorkTally::default(),
            inertia: bodies
                .iter()
                .map(|b| Inertia {
                    mass: b.mass,
                    izz: b.izz,
                    fixed: b.fixed,
                })
                .collect(),
            bodies,
        };
        // LAMMPS stores L and derives ω = L/I, also for the first force evaluation.
        for (k, b) in sim.bodies.iter().enumerate() {
            sim.twists[k].omega = sim.angmom[k] / b.izz;
        }
        // In a periodic box the centres are wrapped into it as LAMMPS's read_data does.
        if let Some(pbox) = sim.field.periodic().copied() {
            sim.image = vec![[0, 0]; n];
            for (p, im) in sim.poses.iter_mut().zip(&mut sim.image) {
                p.center = pbox.wrap_initial(p.center, im);
            }
            for k in 0..n {
                sim.field.set_image(k, sim.image[k]);
            }
        }
        sim.field.history_dt = 0.0;
        sim.forces_and_loads(None);
        sim.work.start(sim.field.forces());
        sim.field.history_dt = dt;
        sim
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// True if there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Work done by the j_a excess of the cohesive force (corrected law), ½·dt·(F(n)+F(n+1))·v(n+½).
    pub fn work_ja(&self) -> f64 {
        self.work.w_ja
    }

    /// Work done by damping and friction (corrected law), integrated likewise.
    pub fn work_diss(&self) -> f64 {
        self.work.w_diss
    }

    /// Potential energy of gravity, −Σ m·g·x over the non-fixed bodies (0 without gravity).
    pub fn gravity_energy(&self) -> f64 {
        self.bodies
            .iter()
            .zip(&self.poses)
            .filter(|(b, _)| !b.fixed)
            .map(|(b, p)| -b.mass * self.gravity.dot(&p.center))
            .sum()
    }

    /// KE + PE + gravity's potential − w_ja − w_diss: conserved by the corrected law up to
    /// O(dt²) (PE is the pair energy).
    pub fn conserved_energy(&self) -> f64 {
        self.kinetic_energy() + self.energy + self.gravity_energy()
            - self.work.w_ja
            - self.work.w_diss
    }

    /// Heap bytes held by the run: bodies and shapes, motion state, the force stage.
    pub fn memory_bytes(&self) -> usize {
        use super::par::heap_bytes as h;
        let shapes: usize = self.bodies.iter().map(|b| h(&b.shape.vertices)).sum();
        h(&self.bodies)
            + shapes
            + h(&self.inertia)
            + h(&self.poses)
            + h(&self.twists)
            + h(&self.rotor)
            + h(&self.theta0)
            + h(&self.turns)
            + h(&self.angmom)
            + h(&self.image)
            + h(&self.force)
            + h(&self.torque)
            + self.work.memory_bytes()
            + self.field.memory_bytes()
    }

    /// Steps taken so far.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Simulated time (steps · dt).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Pair energy of the current state.
    pub fn pair_energy(&self) -> f64 {
        self.energy
    }

    /// Kinetic energy of the non-fixed bodies, translational plus rotational.
    pub fn kinetic_energy(&self) -> f64 {
        let (t, r) = self.kinetic_energy_parts();
        t + r
    }

    /// Translational and rotational kinetic energy of the non-fixed bodies.
    pub fn kinetic_energy_parts(&self) -> (f64, f64) {
        let mut parts = (0.0, 0.0);
        for (b, t) in self
            .bodies
            .iter()
            .zip(&self.twists)
            .filter(|(b, _)| !b.fixed)
        {
            parts.0 += 0.5 * b.mass * t.velocity.norm_squared();
            parts.1 += 0.5 * b.izz * t.omega * t.omega;
        }
        parts
    }

    /// Total force (pair + gravity) and torque on each body at the current state.
    pub fn loads(&self) -> (&[Vector2<f64>], &[f64]) {
        (&self.force, &self.torque)
    }

    /// Pair forces of the last evaluation, with contacts if recording is on.
    pub fn pair_forces(&self) -> &Forces {
        self.field.forces()
    }

    /// [`Self::state`] that returns [`KernelError::Index`] for a body that does not exist.
    pub fn try_state(&self, k: usize) -> Result<BodyState, KernelError> {
        if k < self.poses.len() {
            Ok(self.state(k))
        } else {
            Err(KernelError::Index {
                index: k,
                len: self.poses.len(),
            })
        }
    }

    /// Current state of body `k` (synchronised full-step velocities).
    ///
    /// # Panics
    /// If `k >= self.len()`, as slice indexing does ([`Self::try_state`] does not).
    pub fn state(&self, k: usize) -> BodyState {
        BodyState {
            center: self.poses[k].center,
            theta: self.theta0[k] + self.phi(k),
            velocity: self.twists[k].velocity,
            omega: self.twists[k].omega,
        }
    }

    /// All current states.
    pub fn states(&self) -> Vec<BodyState> {
        (0..self.bodies.len()).map(|k| self.state(k)).collect()
    }

    /// Current poses (rotation relative to the reference layout).
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// Unwrapped rotation φ of body `k` since the start.
    fn phi(&self, k: usize) -> f64 {
        let u = self.rotor[k];
        2.0 * u.y.atan2(u.x) + self.turns[k] as f64 * std::f64::consts::TAU
    }

    /// Pair forces of the current state and the total loads; with `kick_dt`, also the work
    /// tallies of the step just taken (half-step velocities, as LAMMPS's fix does) and the
    /// closing half kick, in the same pass as the loads.
    fn forces_and_loads(&mut self, kick_dt: Option<f64>) {
        self.forces(kick_dt);
        self.end_step(kick_dt, None);
    }

    /// Pair forces of the current state; with `kick_dt`, the work tallies of the step just
    /// taken.
    fn forces(&mut self, kick_dt: Option<f64>) {
        let f = self.field.compute(&self.poses, &self.twists);
        self.energy = f.energy;
        if let Some(dt) = kick_dt {
            let inertia = &self.inertia;
            self.work
                .advance(f, &self.twists, dt, |k| !inertia[k].fixed);
        }
    }

    /// Total loads of the last forces; with `kick_dt`, the closing half kick in the same pass,
    /// and with `open` also the next step's half kick, drift and rotation.
    fn end_step(&mut self, kick_dt: Option<f64>, open: Option<RotationRule>) {
        let pool = self.field.pool();
        let f = self.field.forces();
        fn some<T>(on: bool, v: &mut [T]) -> &mut [T] {
            if on {
                v
            } else {
                &mut []
            }
        }
        let (kick, moves) = (kick_dt.is_some(), kick_dt.is_some() && open.is_some());
        let g = self.gravity;
        let block = Advance {
            inertia: &self.inertia,
            pair_force: &f.force,
            pair_torque: &f.torque,
            force: &mut self.force,
            torque: &mut self.torque,
            poses: some(moves, &mut self.poses),
            twists: some(kick, &mut self.twists),
            rotor: some(moves, &mut self.rotor),
            turns: some(moves, &mut self.turns),
            angmom: some(kick, &mut self.angmom),
        };
        super::par::for_blocks(pool.as_deref(), block, &|_, b| b.run(g, kick_dt, open));
    }

    /// One velocity-Verlet step: half kick, drift, rotate, forces at (x(n+1), v(n+½)), half kick.
    pub fn step(&mut self) {
        let pool = self.field.pool();
        super::par::in_pool(pool.as_deref(), || self.steps_on_pool(1));
    }

    /// `n` steps like [`Self::step`], bit for bit, but faster: handed to the thread pool
    /// once, with its workers kept awake between steps instead of being woken for each, and
    /// each step's closing half kick done in one pass with the next step's first half.
    pub fn steps(&mut self, n: u64) {
        let pool = self.field.pool();
        super::par::in_pool_awake(pool.as_deref(), || self.steps_on_pool(n));
    }

    /// [`Self::steps`] that stops at a blow-up: after every step (and before the first) the
    /// state is checked, and the lowest-index body whose state is non-finite at the first
    /// step where any is reported ([`KernelError::NonFinite`], with that step; the step is
    /// completed, so [`Self::state`] shows it). Bit for bit the same steps as
    /// [`Self::steps`] otherwise; the check is one pass over the state per step. After the
    /// steps, a pair energy or work tally that overflowed is [`KernelError::NonFiniteEnergy`].
    pub fn try_steps(&mut self, n: u64) -> Result<(), KernelError> {
        self.check_finite()?;
        let pool = self.field.pool();
        super::par::in_pool_awake(pool.as_deref(), || self.steps_checked(n, true))?;
        self.check_energies()
    }

    /// `Ok` if the pair energy, the work tallies and the recorded contacts (those of the last
    /// evaluation, the ones a caller reads) are finite, in that order, else
    /// [`KernelError::NonFiniteEnergy`]: finite states whose energy, work or contact law
    /// overflows.
    fn check_energies(&self) -> Result<(), KernelError> {
        let what = if self.energy.is_finite() {
            // (The last evaluation's energy is `self.energy`: its check finds nothing new.)
            self.work
                .non_finite()
                .or_else(|| self.field.forces().non_finite_total())
        } else {
            Some("pair energy")
        };
        match what {
            None => Ok(()),
            Some(what) => Err(KernelError::NonFiniteEnergy {
                what,
                step: self.step,
            }),
        }
    }

    /// The first body whose position, angle, velocity or angular velocity is not finite, and
    /// which of them.
    pub fn first_non_finite(&self) -> Option<(usize, &'static str)> {
        let finite2 = |v: Vector2<f64>| v.x.is_finite() && v.y.is_finite();
        (0..self.poses.len()).find_map(|k| {
            let what = if !finite2(self.poses[k].center) {
                "position"
            } else if !finite2(self.rotor[k]) {
                "angle"
            } else if !finite2(self.twists[k].velocity) {
                "velocity"
            } else if !self.twists[k].omega.is_finite() {
                "angular velocity"
            } else {
                return None;
            };
            Some((k, what))
        })
    }

    /// True if every body's state is finite: x·0 is 0 for a finite x and NaN otherwise, so
    /// one sum of such products, without branches, tells (it cannot overflow).
    fn state_is_finite(&self) -> bool {
        let mut z = 0.0;
        for ((p, r), t) in self.poses.iter().zip(&self.rotor).zip(&self.twists) {
            let (c, v) = (p.center, t.velocity);
            z += c.x * 0.0 + c.y * 0.0 + r.x * 0.0 + r.y * 0.0;
            z += v.x * 0.0 + v.y * 0.0 + t.omega * 0.0;
        }
        z == 0.0
    }

    /// `Ok` if every body's state is finite, else [`KernelError::NonFinite`] for the first
    /// body that is not.
    pub fn check_finite(&self) -> Result<(), KernelError> {
        match self.first_non_finite() {
            None => Ok(()),
            Some((index, what)) => Err(KernelError::NonFinite {
                index,
                what,
                step: self.step,
            }),
        }
    }

    fn steps_on_pool(&mut self, n: u64) {
        let _ = self.steps_checked(n, false);
    }

    /// `n` steps; with `check`, stops after the first step that leaves a non-finite state.
    fn steps_checked(&mut self, n: u64, check: bool) -> Result<(), KernelError> {
        if n == 0 {
            return Ok(());
        }
        let (dt, rotation) = (self.dt, self.rotation);
        let pool = self.field.pool();
        let block = Motion {
            inertia: &self.inertia,
            poses: &mut self.poses,
            twists: &mut self.twists,
            rotor: &mut self.rotor,
            turns: &mut self.turns,
            angmom: &mut self.angmom,
            force: &self.force,
            torque: &self.torque,
        };
        super::par::for_blocks(pool.as_deref(), block, &|_, b| {
            b.kick_drift_rotate(dt, rotation)
        });
        self.wrap();
        self.field.history_dt = dt;
        self.forces(Some(dt));
        self.step += 1;
        for _ in 1..n {
            // Positions and half-step velocities of the step just computed (a non-finite
            // force shows in the velocities one step later).
            if check && !self.state_is_finite() && self.first_non_finite().is_some() {
                self.end_step(Some(dt), None);
                return self.check_finite();
            }
            self.end_step(Some(dt), Some(rotation));
            self.wrap();
            self.forces(Some(dt));
            self.step += 1;
        }
        self.end_step(Some(dt), None);
        if check {
            self.check_finite()
        } else {
            Ok(())
        }
    }
}

impl Simulation {
    /// In a periodic box, wraps every moving body back into it after the drift (LAMMPS's
    /// `pbc()` at each re-neighbouring, which the parity runs do every step) and counts its
    /// images; a wrap moves the centre by a period, so the Verlet list is rebuilt at the next
    /// evaluation (the images, and the roles of the pairs through the boundary, change).
    fn wrap(&mut self) {
        let Some(pbox) = self.field.periodic().copied() else {
            return;
        };
        for (k, ((p, im), b)) in self
            .poses
            .iter_mut()
            .zip(&mut self.image)
            .zip(&self.inertia)
            .enumerate()
        {
            if !b.fixed && pbox.wrap_step(&mut p.center, im) {
                self.field.set_image(k, *im);
            }
        }
    }

    /// The periods body `k` has been wrapped by (LAMMPS's image flags: its unwrapped centre is
    /// the centre + image·L); [0, 0] in open space.
    pub fn image(&self, k: usize) -> [i32; 2] {
        self.image.get(k).copied().unwrap_or([0, 0])
    }
}

fn check_dt(dt: f64) -> Result<(), KernelError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(KernelError::TimeStep(dt))
    }
}

/// Mass, moment of inertia and fixed flag of a body (the integrator's compact copy).
#[derive(Debug, Clone, Copy)]
struct Inertia {
    mass: f64,
    izz: f64,
    fixed: bool,
}

/// Pair force plus gravity, and the pair torque; zero on a fixed body.
#[inline]
fn total_load(
    b: &Inertia,
    pair_force: Vector2<f64>,
    pair_torque: f64,
    gravity: Vector2<f64>,
) -> (Vector2<f64>, f64) {
    if b.fixed {
        (Vector2::zeros(), 0.0)
    } else {
        (pair_force + gravity * b.mass, pair_torque)
    }
}

/// Half kick by `dtf` = dt/2; LAMMPS kicks the angular momentum L, ω = L/I.
#[inline]
fn half_kick(
    b: &Inertia,
    force: Vector2<f64>,
    torque: f64,
    tw: &mut Twist,
    angmom: &mut f64,
    dtf: f64,
) {
    tw.velocity += force * (dtf / b.mass);
    *angmom += dtf * torque;
    tw.omega = *angmom / b.izz;
}

/// The first half of a step for one body: half kick, then drift by dt with the kicked
/// velocity and rotation by the kicked angular velocity.
#[allow(clippy::too_many_arguments)]
#[inline]
fn open_step(
    b: &Inertia,
    force: Vector2<f64>,
    torque: f64,
    tw: &mut Twist,
    angmom: &mut f64,
    (pose, rotor, turns): (&mut Pose, &mut Vector2<f64>, &mut i64),
    dt: f64,
    rotation: RotationRule,
) {
    half_kick(b, force, torque, tw, angmom, 0.5 * dt);
    pose.center += tw.velocity * dt;
    let u_old = *rotor;
    let u = match rotation {
        RotationRule::Richardson => richardson(u_old, tw.omega * dt * 0.5),
        RotationRule::Linearized => linearized(u_old, tw.omega * dt),
    };
    *rotor = u;
    pose.rot = rot_of_rotor(u);
    *turns += half_turn_crossing(u_old, u);
}

/// The end of a step for a block of bodies, in one pass: the total loads of the new forces
/// (pair forces plus gravity, zero on fixed bodies), optionally the closing half kick
/// (`twists`, `angmom` empty otherwise), and optionally the next step's half kick, drift and
/// rotation (`poses`, `rotor`, `turns` empty otherwise); each body's arithmetic is exactly
/// that of separate passes.
struct Advance<'a> {
    inertia: &'a [Inertia],
    pair_force: &'a [Vector2<f64>],
    pair_torque: &'a [f64],
    force: &'a mut [Vector2<f64>],
    torque: &'a mut [f64],
    poses: &'a mut [Pose],
    twists: &'a mut [Twist],
    rotor: &'a mut [Vector2<f64>],
    turns: &'a mut [i64],
    angmom: &'a mut [f64],
}

super::par::split_fields!(
    Advance,
    inertia,
    [
        inertia,
        pair_force,
        pair_torque,
        force,
        torque,
        poses,
        twists,
        rotor,
        turns,
        angmom
    ]
);

impl Advance<'_> {
    /// `kick_dt`: close the step with a half kick; `open`: then start the next one.
    fn run(self, gravity: Vector2<f64>, kick_dt: Option<f64>, open: Option<RotationRule>) {
        for (k, b) in self.inertia.iter().enumerate() {
            let (f, t) = total_load(b, self.pair_force[k], self.pair_torque[k], gravity);
            self.force[k] = f;
            self.torque[k] = t;
            let Some(dt) = kick_dt.filter(|_| !b.fixed) else {
                continue;
            };
            let dtf = 0.5 * dt;
            let (tw, am) = (&mut self.twists[k], &mut self.angmom[k]);
            // Second half kick of velocity Verlet.
            half_kick(b, f, t, tw, am, dtf);
            if let Some(rotation) = open {
                let motion = (&mut self.poses[k], &mut self.rotor[k], &mut self.turns[k]);
                open_step(b, f, t, tw, am, motion, dt, rotation);
            }
        }
    }
}

/// The motion state of a block of bodies, for the two halves of a step.
struct Motion<'a> {
    inertia: &'a [Inertia],
    poses: &'a mut [Pose],
    twists: &'a mut [Twist],
    rotor: &'a mut [Vector2<f64>],
    turns: &'a mut [i64],
    angmom: &'a mut [f64],
    force: &'a [Vector2<f64>],
    torque: &'a [f64],
}

super::par::split_fields!(
    Motion,
    inertia,
    [inertia, poses, twists, rotor, turns, angmom, force, torque]
);

impl Motion<'_> {
    /// First half of a step: half kick, drift, rotation.
    fn kick_drift_rotate(self, dt: f64, rotation: RotationRule) {
        for (k, b) in self.inertia.iter().enumerate() {
            if b.fixed {
                continue;
            }
            let motion = (&mut self.poses[k], &mut self.rotor[k], &mut self.turns[k]);
            let (tw, am) = (&mut self.twists[k], &mut self.angmom[k]);
            open_step(
                b,
                self.force[k],
                self.torque[k],
                tw,
                am,
                motion,
                dt,
                rotation,
            );
        }
    }
}

#[inline]
fn normalize(u: Vector2<f64>) -> Vector2<f64> {
    // LAMMPS multiplies by 1/sqrt(sum of squares).
    u * (1.0 / u.norm_squared().sqrt())
}

#[inline]
fn perp(u: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-u.y, u.x)
}

/// Richardson update of the half-angle rotor with a = ω·dt/2 (design note §4.2).
#[inline]
pub fn richardson(u: Vector2<f64>, a: f64) -> Vector2<f64> {
    let full = normalize(u + perp(u) * a);
    let mut half = normalize(u + perp(u) * (0.5 * a));
    half = normalize(half + perp(half) * (0.5 * a));
    normalize(half * 2.0 - full)
}

/// Rapier's linearised turn by atan(ω·dt), applied to the half-angle rotor.
pub fn linearized(u: Vector2<f64>, w_dt: f64) -> Vector2<f64> {
    let half = 0.5 * w_dt.atan();
    let (s, c) = half.sin_cos();
    Vector2::new(c * u.x - s * u.y, s * u.x + c * u.y)
}

/// (cos φ, sin φ) of a half-angle rotor (cos φ/2, sin φ/2).
#[inline]
pub fn rot_of_rotor(u: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(u.x * u.x - u.y * u.y, 2.0 * u.x * u.y)
}

/// The half-angle rotor (cos φ/2, sin φ/2) of angle φ.
#[inline]
pub fn half_rotor(phi: f64) -> Vector2<f64> {
    let (s, c) = (0.5 * phi).sin_cos();
    Vector2::new(c, s)
}

/// Change of the turn count (units of 2π of the full angle) when the half-angle rotor moves
/// from `old` to `new` by less than a quarter turn: ±2 when it crosses the negative real axis,
/// where 2·atan2 of the rotor jumps by ∓4π (the sign of a zero y decides, as in atan2).
#[inline]
pub fn half_turn_crossing(old: Vector2<f64>, new: Vector2<f64>) -> i64 {
    if old.x < 0.0 && new.x < 0.0 {
        match (old.y.is_sign_negative(), new.y.is_sign_negative()) {
            (false, true) => 2,
            (true, false) => -2,
            _ => 0,
        }
    } else {
        0
    }
}

/// Re-wraps the angle `wrapped` onto the branch nearest `prev` (continuous angles).
#[inline]
pub fn unwrap_angle(prev: f64, wrapped: f64) -> f64 {
    let turns = ((prev - wrapped) / std::f64::consts::TAU).round();
    wrapped + turns * std::f64::consts::TAU
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_count_follows_the_unwrapped_angle() {
        // A rotor spun through many turns both ways: the counted angle equals the one
        // unwrapped by atan2 every step, bit for bit.
        for (omega, dt) in [(37.0, 1e-3), (-23.0, 2e-3), (5.0, 1e-2)] {
            let mut u = Vector2::new(1.0, 0.0);
            let (mut turns, mut phi) = (0i64, 0.0f64);
            for _ in 0..20_000 {
                let new = richardson(u, omega * dt * 0.5);
                turns += half_turn_crossing(u, new);
                u = new;
                phi = unwrap_angle(phi, 2.0 * u.y.atan2(u.x));
                let counted = 2.0 * u.y.atan2(u.x) + turns as f64 * std::f64::consts::TAU;
                assert_eq!(counted.to_bits(), phi.to_bits());
            }
            let expected = omega * dt * 20_000.0;
            assert!(
                (phi - expected).abs() < 1e-3 * expected.abs(),
                "{phi} vs {expected}"
            );
        }
    }
}
