// The Rapier plugin, written once for both precisions: `src/rapier/mod.rs` includes this file
// in `rapier::f64` (with `rapier` = rapier2d-f64) and in `rapier::f32` (with `rapier` =
// rapier2d). The kernel stays f64; `Real` ↔ f64 conversions happen at this boundary only.

use nalgebra::Vector2;

use rapier::dynamics::{
    CCDSolver, ImpulseJointSet, IntegrationParameters, IslandManager, MassProperties,
    MultibodyJointSet, RigidBody, RigidBodyHandle, RigidBodySet, SoftBodySet,
};
use rapier::geometry::{
    BroadPhaseBvh, ColliderBuilder, ColliderHandle, ColliderSet, Group, InteractionGroups,
    InteractionTestMode, NarrowPhase, SharedShape, SolverFlags,
};
use rapier::math::{Real, Rotation, Vector};
use rapier::pipeline::{
    ActiveHooks, ContactModificationContext, EventHandler, PairFilterContext, PhysicsHooks,
    PhysicsPipeline,
};

use crate::cli::{BodySnapshot, RunOutput, Snapshot};
use crate::kernel::{
    WorkTally,
    Body, BodyState, CoeffTable, ContactKind, ForceField, FrictionHistory, Model, PairCoeff,
    PairStyle, Pose, RoundedPolygon, Twist,
};
use crate::scene::{RunSpec, Scene};

use super::{
    half_turn_crossing, richardson_step, rot_of_rotor, unwrap_angle, CandidateReport, DemEnergies,
    DemError, DemRotation, DemSettings,
};

#[inline]
fn to64(x: Real) -> f64 {
    x as f64
}

#[inline]
fn real(x: f64) -> Real {
    x as Real
}

#[inline]
fn vec64(v: Vector) -> Vector2<f64> {
    Vector2::new(to64(v.x), to64(v.y))
}

#[inline]
fn vec_real(v: Vector2<f64>) -> Vector {
    Vector::new(real(v.x), real(v.y))
}

fn raw_body(h: RigidBodyHandle) -> (u32, u32) {
    h.into_raw_parts()
}

fn raw_collider(h: ColliderHandle) -> (u32, u32) {
    h.into_raw_parts()
}

/// Integration parameters for DEM: one solver substep (plain semi-implicit Euler, the LAMMPS
/// position sequence), CCD off, no linear speed cap; everything else Rapier's default.
pub fn dem_integration_parameters(dt: Real) -> IntegrationParameters {
    let mut p = IntegrationParameters {
        dt,
        ..IntegrationParameters::default()
    };
    configure_integration_parameters(&mut p);
    p
}

/// Applies the DEM settings to existing integration parameters (keeps `dt` and the rest).
pub fn configure_integration_parameters(p: &mut IntegrationParameters) {
    p.num_solver_iterations = 1;
    p.max_ccd_substeps = 0;
    p.normalized_max_linear_velocity = Real::MAX;
}

/// The Rapier collider shape of a rounded polygon: ball, capsule, or round convex polygon
/// (counter-clockwise, as parry needs), in the body frame.
pub fn collider_shape(shape: &RoundedPolygon) -> Result<SharedShape, DemError> {
    let rr = real(shape.rounded_radius);
    let v = &shape.vertices;
    match v.len() {
        0 => Err(DemError::BadShape("empty vertex list".into())),
        1 => Ok(SharedShape::ball(rr)),
        2 => Ok(SharedShape::capsule(vec_real(v[0]), vec_real(v[1]), rr)),
        n => {
            let mut area2 = 0.0;
            for k in 0..n {
                let (a, b) = (v[k], v[(k + 1) % n]);
                area2 += a.x * b.y - b.x * a.y;
            }
            let mut pts: Vec<Vector> = v.iter().map(|&p| vec_real(p)).collect();
            if area2 < 0.0 {
                pts.reverse();
            }
            let built = if rr > 0.0 {
                SharedShape::round_convex_polyline(pts, rr)
            } else {
                SharedShape::convex_polyline(pts)
            };
            built.ok_or_else(|| {
                DemError::BadShape(format!(
                    "parry cannot build a convex polygon from these {n} vertices (nearly collinear?)"
                ))
            })
        }
    }
}

/// What makes a collider a DEM grain: its rounded-polygon shape, mass, moment of inertia and
/// type (the kernel law is the stage's).
#[derive(Debug, Clone, PartialEq)]
pub struct DemCollider {
    /// Shape in the body frame; the body-frame origin is the centre of mass.
    pub shape: RoundedPolygon,
    /// Mass (> 0); Rapier's collider density is set to zero and this mass given to the body.
    pub mass: f64,
    /// Moment of inertia about the centre; `None` = the shape's default (rounding ignored).
    pub izz: Option<f64>,
    /// Type (>= 1), selects the pair coefficients.
    pub body_type: u32,
    /// The body's current angle, if known exactly (for example from a scene file): reported
    /// angles continue from it; must agree with the Rapier rotation.
    pub angle: Option<f64>,
}

impl DemCollider {
    /// A type-1 grain of the given shape and mass with the default moment of inertia.
    pub fn new(shape: RoundedPolygon, mass: f64) -> Self {
        Self {
            shape,
            mass,
            izz: None,
            body_type: 1,
            angle: None,
        }
    }

    /// Sets the moment of inertia (builder).
    pub fn izz(mut self, izz: f64) -> Self {
        self.izz = Some(izz);
        self
    }

    /// Sets the type (builder).
    pub fn body_type(mut self, body_type: u32) -> Self {
        self.body_type = body_type;
        self
    }

    /// Sets the exact current angle (builder).
    pub fn angle(mut self, angle: f64) -> Self {
        self.angle = Some(angle);
        self
    }

    fn kernel_body(&self) -> Result<Body, DemError> {
        // The fields are public: validate the shape again.
        RoundedPolygon::new(self.shape.vertices.clone(), self.shape.rounded_radius)?;
        let izz = self
            .izz
            .unwrap_or_else(|| self.shape.default_izz(self.mass));
        let b = Body {
            shape: self.shape.clone(),
            mass: self.mass,
            izz,
            body_type: self.body_type,
            fixed: false,
        };
        b.validate()?;
        Ok(b)
    }
}

/// The handles of a registered DEM grain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DemHandle {
    /// The Rapier body.
    pub body: RigidBodyHandle,
    /// Its DEM collider.
    pub collider: ColliderHandle,
}

/// One interaction of the last force evaluation, with Rapier handles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemContact {
    /// Kind of interaction.
    pub kind: ContactKind,
    /// Collider owning `point1` (the vertex owner for vertex–edge).
    pub collider1: ColliderHandle,
    /// The other collider.
    pub collider2: ColliderHandle,
    /// Body of `collider1`.
    pub body1: RigidBodyHandle,
    /// Body of `collider2`.
    pub body2: RigidBodyHandle,
    /// Point on body 1's core (vertex or disk centre).
    pub point1: Vector,
    /// Point on body 2's core (vertex, foot point on the edge, or disk centre).
    pub point2: Vector,
    /// Surface separation (negative = overlap).
    pub separation: Real,
    /// Normal part of the force on body 1 (zero if not applied).
    pub normal_force: Vector,
    /// Tangential part of the force on body 1 (zero if not applied).
    pub tangential_force: Vector,
    /// Whether the law applied this interaction's force.
    pub applied: bool,
}

#[derive(Debug, Clone)]
struct Entry {
    handle: DemHandle,
    body: Body,
    /// Registration angle: the reference layout of the kernel vertices.
    theta0: f64,
    /// (cos, sin) of the registration rotation as Rapier held it.
    z0: Vector2<f64>,
    /// Half-angle rotor of the rotation since registration (Richardson rule).
    rotor: Vector2<f64>,
    /// (cos φ, sin φ): rotation since registration, as the forces see it.
    rot: Vector2<f64>,
    /// Whole turns of the rotation since registration, in units of 2π (φ = 2·arg(rotor) +
    /// turns·2π; see [`Entry::phi`]).
    turns: i64,
    /// The rotation the stage last wrote to (or read from) Rapier.
    written: (Real, Real),
    /// Whether the half-kick start has been applied.
    started: bool,
    dynamic: bool,
}

/// The half-angle rotor h with h² = `r` (a unit complex) nearest `near`: the continuous
/// square root, without trigonometry. (1 + cos φ, sin φ) and (sin φ, 1 − cos φ) are both
/// parallel to the half-angle direction; the one without cancellation is used.
fn half_angle_nearest(r: Vector2<f64>, near: Vector2<f64>) -> Vector2<f64> {
    let h = if r.x >= 0.0 {
        Vector2::new(1.0 + r.x, r.y)
    } else {
        Vector2::new(r.y, 1.0 - r.x)
    };
    let h = h * (1.0 / h.norm());
    if h.dot(&near) < 0.0 {
        -h
    } else {
        h
    }
}

impl Entry {
    /// Unwrapped rotation since registration.
    fn phi(&self) -> f64 {
        2.0 * self.rotor.y.atan2(self.rotor.x) + self.turns as f64 * std::f64::consts::TAU
    }
}

/// Which colliders (and bodies) are DEM grains, by arena index: O(1) lookups for the hooks
/// and for registration.
#[derive(Debug, Clone, Default)]
struct ColliderLookup {
    /// (generation, DEM index) per collider arena index; u32::MAX = not DEM.
    slots: Vec<(u32, u32)>,
    /// The same per rigid-body arena index.
    bodies: Vec<(u32, u32)>,
}

impl ColliderLookup {
    fn get(&self, h: ColliderHandle) -> Option<usize> {
        let (i, g) = raw_collider(h);
        match self.slots.get(i as usize) {
            Some(&(gen, k)) if gen == g && k != u32::MAX => Some(k as usize),
            _ => None,
        }
    }

    fn get_body(&self, h: RigidBodyHandle) -> Option<usize> {
        let (i, g) = raw_body(h);
        match self.bodies.get(i as usize) {
            Some(&(gen, k)) if gen == g && k != u32::MAX => Some(k as usize),
            _ => None,
        }
    }

    /// Adds grain `k` (O(1): registration stays linear in the number of grains).
    fn insert(&mut self, k: usize, handle: DemHandle) {
        fn put(slots: &mut Vec<(u32, u32)>, (i, g): (u32, u32), k: usize) {
            let i = i as usize;
            if slots.len() <= i {
                slots.resize(i + 1, (0, u32::MAX));
            }
            slots[i] = (g, k as u32);
        }
        put(&mut self.slots, raw_collider(handle.collider), k);
        put(&mut self.bodies, raw_body(handle.body), k);
    }

    fn rebuild(&mut self, entries: &[Entry]) {
        self.slots.clear();
        self.bodies.clear();
        for (k, e) in entries.iter().enumerate() {
            self.insert(k, e.handle);
        }
    }
}

/// Physics hooks that turn Rapier's contact response off for DEM–DEM pairs (the stage's
/// forces act instead) and leave every other pair to Rapier, or to the user's own hooks.
///
/// DEM colliders carry `ActiveHooks::FILTER_CONTACT_PAIRS`. For a pair of two DEM colliders
/// the filter returns `None` (no manifold: measured 3× cheaper than
/// `Some(SolverFlags::empty())`, and the pair stays in `NarrowPhase::contact_pairs`). For a
/// DEM collider against an ordinary one it defers to the inner hooks if the other collider
/// asked for filtering, else applies Rapier's default rule (contacts unless both bodies are
/// non-dynamic).
pub struct DemHooks<'a> {
    lookup: &'a ColliderLookup,
    inner: &'a dyn PhysicsHooks,
}

impl DemHooks<'_> {
    /// Whether the collider is a registered DEM grain.
    pub fn is_dem(&self, collider: ColliderHandle) -> bool {
        self.lookup.get(collider).is_some()
    }
}

impl PhysicsHooks for DemHooks<'_> {
    fn filter_contact_pair(&self, ctx: &PairFilterContext) -> Option<SolverFlags> {
        let dem1 = self.is_dem(ctx.collider1);
        let dem2 = self.is_dem(ctx.collider2);
        if dem1 && dem2 {
            return None;
        }
        let wants_filter = |h: ColliderHandle| {
            ctx.colliders
                .get(h)
                .is_some_and(|c| c.active_hooks().contains(ActiveHooks::FILTER_CONTACT_PAIRS))
        };
        let other = if dem1 { ctx.collider2 } else { ctx.collider1 };
        if !(dem1 || dem2) || wants_filter(other) {
            return self.inner.filter_contact_pair(ctx);
        }
        // Rapier's default rule, which an active filter replaces: no contact between two
        // non-dynamic bodies.
        let dynamic = |b: Option<RigidBodyHandle>| {
            b.and_then(|b| ctx.bodies.get(b))
                .is_some_and(|b| b.is_dynamic())
        };
        if dynamic(ctx.rigid_body1) || dynamic(ctx.rigid_body2) {
            Some(SolverFlags::COMPUTE_RIGID_IMPULSES)
        } else {
            None
        }
    }

    fn filter_intersection_pair(&self, ctx: &PairFilterContext) -> bool {
        self.inner.filter_intersection_pair(ctx)
    }

    fn modify_solver_contacts(&self, ctx: &mut ContactModificationContext) {
        self.inner.modify_solver_contacts(ctx)
    }
}

/// The DEM force stage: a registry of DEM colliders and, once per step, the kernel's forces on
/// them from the current poses and velocities, written as Rapier user forces.
///
/// Candidate pairs come from the kernel's own Verlet list over the grains' current centres
/// (rebuilt whenever a grain moved more than half the skin since the last build, teleports
/// included), so no pair of the kernel's geometric rule is ever missed; Rapier's narrow-phase
/// pairs can be checked against it with [`DemStage::check_narrow_phase`]. Pair roles follow the
/// registration order (i = the lower index), as in the kernel.
#[derive(Debug, Clone)]
pub struct DemStage {
    model: Model,
    style: PairStyle,
    coeffs: CoeffTable,
    settings: DemSettings,
    entries: Vec<Entry>,
    lookup: ColliderLookup,
    field: Option<ForceField>,
    poses: Vec<Pose>,
    twists: Vec<Twist>,
    history: Option<FrictionHistory>,
    evaluated: bool,
    /// Whether the last evaluation describes the current state (no step since).
    fresh: bool,
    /// Time since the last evaluation, by which friction-history springs advance at the next.
    pending_dt: f64,
    steps: u64,
    /// Work of the corrected law's non-conservative forces (w_ja, w_diss).
    work: WorkTally,
}

impl DemStage {
    /// A stage with the kernel's default law (`Model::default()`), one set of coefficients for
    /// every type pair, and default settings (Richardson rotation).
    pub fn new(style: PairStyle, coeff: PairCoeff) -> Result<Self, DemError> {
        Self::with_model(Model::default(), style, coeff)
    }

    /// [`Self::new`] with a given law (e.g. `Model::Lammps2025` for LAMMPS parity).
    pub fn with_model(model: Model, style: PairStyle, coeff: PairCoeff) -> Result<Self, DemError> {
        style.validate()?;
        coeff.validate()?;
        Ok(Self::with_table(
            model,
            style,
            CoeffTable::new(1, coeff),
            DemSettings::default(),
        ))
    }

    /// Work done since the first step by the j_a excess of the cohesive force and by damping
    /// and friction (corrected law; zero for `lammps-2025`): KE + PE − w_ja − w_diss is
    /// conserved.
    pub fn work(&self) -> (f64, f64) {
        (self.work.w_ja, self.work.w_diss)
    }

    /// The force law.
    pub fn model(&self) -> Model {
        self.model
    }

    /// A stage with a given law, per type pair table and settings (parameters checked by the
    /// caller, e.g. a validated scene).
    pub fn with_table(
        model: Model,
        style: PairStyle,
        coeffs: CoeffTable,
        settings: DemSettings,
    ) -> Self {
        Self {
            model,
            style,
            coeffs,
            settings,
            entries: Vec::new(),
            lookup: ColliderLookup::default(),
            field: None,
            poses: Vec::new(),
            twists: Vec::new(),
            history: None,
            evaluated: false,
            fresh: false,
            pending_dt: 0.0,
            steps: 0,
            work: WorkTally::default(),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &DemSettings {
        &self.settings
    }

    /// Changes the settings (takes effect at the next step).
    pub fn set_settings(&mut self, settings: DemSettings) {
        self.settings = settings;
        self.field = None;
    }

    /// Sets the friction history of the corrected law (`Model::Fraige`; ignored by the LAMMPS
    /// law). Springs start empty.
    pub fn set_friction_history(&mut self, history: Option<FrictionHistory>) {
        self.history = history;
        self.field = None;
    }

    /// Sets the coefficients of the type pair (i, j); false if a type is 0 or the values are
    /// out of range.
    pub fn set_pair_coeff(&mut self, i: u32, j: u32, coeff: PairCoeff) -> bool {
        if i == 0 || j == 0 || coeff.validate().is_err() {
            return false;
        }
        let need = i.max(j) as usize;
        if need > self.coeffs.num_types() {
            let mut t = CoeffTable::new(need, self.coeffs.get(1, 1));
            for a in 1..=self.coeffs.num_types() as u32 {
                for b in a..=self.coeffs.num_types() as u32 {
                    t.set(a, b, self.coeffs.get(a, b));
                }
            }
            self.coeffs = t;
        }
        self.coeffs.set(i, j, coeff);
        self.field = None;
        true
    }

    /// Number of registered grains.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if no grain is registered.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Steps taken through [`Self::step`] or [`Self::finish_step`].
    pub fn step_count(&self) -> u64 {
        self.steps
    }

    /// Handles of the grain with registration index `k`.
    pub fn handle(&self, k: usize) -> Option<DemHandle> {
        self.entries.get(k).map(|e| e.handle)
    }

    /// Registration index of a DEM collider.
    pub fn index_of_collider(&self, collider: ColliderHandle) -> Option<usize> {
        self.lookup.get(collider)
    }

    /// Registration index of a DEM body.
    pub fn index_of_body(&self, body: RigidBodyHandle) -> Option<usize> {
        self.lookup.get_body(body)
    }

    /// The kernel body (shape, mass, izz, type) of grain `k`.
    pub fn body(&self, k: usize) -> Option<&Body> {
        self.entries.get(k).map(|e| &e.body)
    }

    /// Hooks for `PhysicsPipeline::step` when stepping by hand
    /// ([`Self::prepare_step`], step, [`Self::finish_step`]).
    pub fn hooks(&self) -> DemHooks<'_> {
        DemHooks {
            lookup: &self.lookup,
            inner: &(),
        }
    }

    /// Hooks that chain the user's own hooks for every pair that is not DEM–DEM.
    pub fn hooks_with<'a>(&'a self, inner: &'a dyn PhysicsHooks) -> DemHooks<'a> {
        DemHooks {
            lookup: &self.lookup,
            inner,
        }
    }

    /// The collision group of DEM colliders, checked before anything is inserted.
    fn dem_group(&self) -> Result<Option<Group>, DemError> {
        match self.settings.dem_group {
            Some(bit) if bit > 31 => Err(DemError::BadGroup(bit)),
            Some(bit) => Ok(Some(Group::from_bits_retain(1u32 << bit))),
            None => Ok(None),
        }
    }

    /// Creates a body from `body` and its DEM collider, and registers them.
    pub fn insert_body(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: impl Into<RigidBody>,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        self.dem_group()?;
        let kb = grain.kernel_body()?;
        let shape = collider_shape(&grain.shape)?;
        let handle = bodies.insert(body);
        let collider =
            colliders.insert_with_parent(ColliderBuilder::new(shape).density(0.0), handle, bodies);
        self.register(bodies, colliders, handle, collider, kb, grain.angle)
    }

    /// Gives an existing body a DEM collider and registers it.
    pub fn attach(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        self.dem_group()?;
        if !bodies.contains(body) {
            return Err(DemError::UnknownBody(raw_body(body)));
        }
        if self.index_of_body(body).is_some() {
            return Err(DemError::AlreadyRegistered(raw_body(body)));
        }
        let kb = grain.kernel_body()?;
        let shape = collider_shape(&grain.shape)?;
        let collider =
            colliders.insert_with_parent(ColliderBuilder::new(shape).density(0.0), body, bodies);
        self.register(bodies, colliders, body, collider, kb, grain.angle)
    }

    /// Registers an existing collider (attached to a body, at the body-frame origin) as the DEM
    /// grain `grain`; its own Rapier shape is kept for contacts with ordinary colliders.
    pub fn register_collider(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        collider: ColliderHandle,
        grain: DemCollider,
    ) -> Result<DemHandle, DemError> {
        self.dem_group()?;
        let co = colliders
            .get(collider)
            .ok_or(DemError::UnknownCollider(raw_collider(collider)))?;
        let body = co
            .parent()
            .ok_or(DemError::NoParent(raw_collider(collider)))?;
        if self.index_of_body(body).is_some() {
            return Err(DemError::AlreadyRegistered(raw_body(body)));
        }
        let kb = grain.kernel_body()?;
        self.register(bodies, colliders, body, collider, kb, grain.angle)
    }

    fn register(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        body: RigidBodyHandle,
        collider: ColliderHandle,
        kb: Body,
        angle: Option<f64>,
    ) -> Result<DemHandle, DemError> {
        let dem_group = self.dem_group()?;
        if let Some(co) = colliders.get_mut(collider) {
            co.set_active_hooks(co.active_hooks() | ActiveHooks::FILTER_CONTACT_PAIRS);
            co.set_density(0.0);
            if let Some(g) = dem_group {
                let old = co.collision_groups();
                co.set_collision_groups(InteractionGroups::new(
                    g,
                    old.filter.difference(g),
                    InteractionTestMode::And,
                ));
            }
        }
        let rb = bodies
            .get_mut(body)
            .ok_or(DemError::UnknownBody(raw_body(body)))?;
        rb.set_additional_mass_properties(
            MassProperties::new(Vector::ZERO, real(kb.mass), real(kb.izz)),
            true,
        );
        rb.recompute_mass_properties_from_colliders(colliders);
        rb.enable_ccd(false);
        rb.set_soft_ccd_prediction(0.0);
        rb.set_allow_fast_rotation(true);
        rb.set_linear_damping(0.0);
        rb.set_angular_damping(0.0);
        let act = rb.activation_mut();
        act.normalized_linear_threshold = -1.0;
        act.angular_threshold = -1.0;
        rb.wake_up(true);
        let z = *rb.rotation();
        let z0 = Vector2::new(to64(z.re), to64(z.im));
        let from_rapier = z0.y.atan2(z0.x);
        let theta0 = match angle {
            Some(a) => {
                let d = unwrap_angle(a, from_rapier) - a;
                let tol = if (Real::EPSILON as f64) < 1e-10 {
                    1e-9
                } else {
                    1e-5
                };
                if !a.is_finite() || d.abs() > tol {
                    return Err(DemError::AngleMismatch {
                        given: a,
                        rapier: from_rapier,
                    });
                }
                a
            }
            None => from_rapier,
        };
        let dynamic = rb.is_dynamic();
        self.entries.push(Entry {
            handle: DemHandle { body, collider },
            body: Body {
                fixed: !dynamic,
                ..kb
            },
            theta0,
            z0,
            rotor: Vector2::new(1.0, 0.0),
            rot: Vector2::new(1.0, 0.0),
            turns: 0,
            written: (z.re, z.im),
            started: false,
            dynamic,
        });
        self.lookup
            .insert(self.entries.len() - 1, DemHandle { body, collider });
        self.field = None;
        Ok(DemHandle { body, collider })
    }

    /// Unregisters the grain of `body` (the Rapier body and collider stay; the collider keeps
    /// its hook flag, harmlessly). Returns false if it was not registered.
    pub fn unregister(&mut self, body: RigidBodyHandle) -> bool {
        match self.index_of_body(body) {
            Some(k) => {
                self.entries.remove(k);
                self.lookup.rebuild(&self.entries);
                self.field = None;
                true
            }
            None => false,
        }
    }

    fn ensure_field(&mut self) {
        if self.field.is_some() {
            return;
        }
        let bodies: Vec<Body> = self.entries.iter().map(|e| e.body.clone()).collect();
        let thetas: Vec<f64> = self.entries.iter().map(|e| e.theta0).collect();
        let skin = self.settings.verlet_skin.unwrap_or_else(|| {
            let n = bodies.len().max(1) as f64;
            let mean = bodies
                .iter()
                .map(|b| b.shape.bounding_radius())
                .sum::<f64>()
                / n;
            (0.2 * mean).max(1e-3 * self.style.cutoff.max(1.0))
        });
        let mut field = ForceField::new(
            self.model,
            self.style,
            self.coeffs.clone(),
            &bodies,
            &thetas,
            skin,
        );
        field.record_contacts = self.settings.record_contacts;
        // The stage reports candidate pairs by grain index: keep the memory order.
        field.reorder = crate::kernel::forces::Reorder::Never;
        field.history = self.history.clone();
        field.set_threads(self.settings.threads);
        self.field = Some(field);
        self.fresh = false;
        self.poses
            .resize(self.entries.len(), Pose::at(Vector2::zeros()));
        self.twists.resize(self.entries.len(), Twist::default());
        self.poses.truncate(self.entries.len());
        self.twists.truncate(self.entries.len());
    }

    /// Computes the kernel forces of the current Rapier state (poses and velocities) without
    /// applying them; [`Self::forces`], [`Self::contacts`] and [`Self::state`] then describe
    /// that state.
    ///
    /// Evaluating the same state again (no step, no change in Rapier since) reuses the last
    /// result, so friction-history springs advance exactly once per step.
    pub fn evaluate(&mut self, bodies: &RigidBodySet) -> Result<(), DemError> {
        self.ensure_field();
        let mut same = self.fresh;
        for (k, e) in self.entries.iter_mut().enumerate() {
            let rb = bodies
                .get(e.handle.body)
                .ok_or(DemError::MissingBody(raw_body(e.handle.body)))?;
            e.dynamic = rb.is_dynamic();
            e.body.fixed = !e.dynamic;
            let z = *rb.rotation();
            if (z.re, z.im) != e.written {
                // Rapier's rotation is authoritative (Rapier's rule, a kinematic body, or
                // a rotation the user set): the rotation since registration is z·conj(z0).
                let (c, s) = (to64(z.re), to64(z.im));
                let r = Vector2::new(c * e.z0.x + s * e.z0.y, s * e.z0.x - c * e.z0.y);
                let r = r * (1.0 / r.norm_squared().sqrt());
                let old = e.rotor;
                e.rotor = half_angle_nearest(r, old);
                e.turns += half_turn_crossing(old, e.rotor);
                e.rot = r;
                e.written = (z.re, z.im);
            }
            let pose = Pose {
                center: vec64(rb.translation()),
                rot: e.rot,
            };
            let twist = if rb.is_fixed() {
                Twist::default()
            } else {
                Twist {
                    velocity: vec64(rb.linvel()),
                    omega: to64(rb.angvel()),
                }
            };
            same &= self.poses[k] == pose && self.twists[k] == twist;
            self.poses[k] = pose;
            self.twists[k] = twist;
        }
        if same {
            return Ok(());
        }
        if let Some(field) = self.field.as_mut() {
            field.history_dt = self.pending_dt;
            field.compute(&self.poses, &self.twists);
            // Rapier's velocities are the half-step ones, v(n−½), as the tallies need.
            if self.pending_dt > 0.0 {
                let entries = &self.entries;
                self.work.advance(field.forces(), &self.twists, self.pending_dt, |k| {
                    entries.get(k).is_some_and(|e| e.dynamic)
                });
            } else {
                self.work.start(field.forces());
            }
        }
        self.pending_dt = 0.0;
        self.evaluated = true;
        self.fresh = true;
        Ok(())
    }

    /// The force stage of one step: evaluates the forces of the current state and writes them
    /// as the user force and torque of every dynamic grain (replacing what was there). The
    /// first step of a grain applies half its force (and cancels half of Rapier's gravity), the
    /// half-kick start of velocity Verlet.
    pub fn prepare_step(
        &mut self,
        bodies: &mut RigidBodySet,
        gravity: Vector,
    ) -> Result<(), DemError> {
        self.evaluate(bodies)?;
        let Some(field) = self.field.as_ref() else {
            return Ok(());
        };
        let f = field.forces();
        for (k, e) in self.entries.iter_mut().enumerate() {
            if !e.dynamic {
                continue;
            }
            let Some(rb) = bodies.get_mut(e.handle.body) else {
                return Err(DemError::MissingBody(raw_body(e.handle.body)));
            };
            let (mut force, mut torque) = (f.force[k], f.torque[k]);
            if !e.started {
                let g = vec64(gravity) * (e.body.mass * to64(rb.gravity_scale()));
                force = force * 0.5 - g * 0.5;
                torque *= 0.5;
                e.started = true;
            }
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(vec_real(force), false);
            rb.add_torque(real(torque), false);
        }
        Ok(())
    }

    /// After `PhysicsPipeline::step`: with [`DemRotation::Richardson`], replaces Rapier's
    /// rotation of every dynamic grain by the LAMMPS Richardson update with the step's angular
    /// velocity; tracks the continuous angles.
    pub fn finish_step(&mut self, bodies: &mut RigidBodySet, dt: Real) -> Result<(), DemError> {
        let dt = to64(dt);
        let richardson = self.settings.rotation == DemRotation::Richardson;
        for e in self.entries.iter_mut() {
            if !(e.dynamic && richardson) {
                if !bodies.contains(e.handle.body) {
                    return Err(DemError::MissingBody(raw_body(e.handle.body)));
                }
                continue;
            }
            let Some(rb) = bodies.get_mut(e.handle.body) else {
                return Err(DemError::MissingBody(raw_body(e.handle.body)));
            };
            let omega = to64(rb.angvel());
            let old = e.rotor;
            e.rotor = richardson_step(old, omega * dt * 0.5);
            e.turns += half_turn_crossing(old, e.rotor);
            e.rot = rot_of_rotor(e.rotor);
            let (c0, s0) = (e.z0.x, e.z0.y);
            let (c, s) = (e.rot.x, e.rot.y);
            let z = Rotation::from_cos_sin_unchecked(real(c0 * c - s0 * s), real(s0 * c + c0 * s));
            e.written = (z.re, z.im);
            rb.set_rotation(z, false);
        }
        self.steps += 1;
        self.fresh = false;
        self.pending_dt = dt;
        Ok(())
    }

    /// One DEM step through Rapier: force stage, `PhysicsPipeline::step` with the DEM hooks
    /// (chaining `hooks`), and the rotation update. Replaces the user's `pipeline.step` call.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        pipeline: &mut PhysicsPipeline,
        gravity: Vector,
        params: &IntegrationParameters,
        islands: &mut IslandManager,
        broad_phase: &mut BroadPhaseBvh,
        narrow_phase: &mut NarrowPhase,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
        soft_bodies: &mut SoftBodySet,
        ccd_solver: &mut CCDSolver,
        hooks: &dyn PhysicsHooks,
        events: &dyn EventHandler,
    ) -> Result<(), DemError> {
        if !(params.dt.is_finite() && params.dt > 0.0) {
            return Err(DemError::BadTimeStep(to64(params.dt)));
        }
        // On a DEM pool, the whole step runs on it, the other workers polling through
        // Rapier's serial step (see `SceneWorld::steps_timed`).
        let pool = self.field.as_ref().and_then(|f| f.pool());
        crate::kernel::par::in_pool_awake(pool.as_deref(), || {
            self.prepare_step(bodies, gravity)?;
            let dem_hooks = DemHooks {
                lookup: &self.lookup,
                inner: hooks,
            };
            pipeline.step(
                gravity,
                params,
                islands,
                broad_phase,
                narrow_phase,
                bodies,
                colliders,
                impulse_joints,
                multibody_joints,
                soft_bodies,
                ccd_solver,
                &dem_hooks,
                events,
            );
            self.finish_step(bodies, params.dt)
        })
    }

    /// Pair forces and torques of the last evaluation (after a step: the forces that step
    /// applied), grains in registration order; `None` before the first evaluation.
    pub fn forces(&self) -> Option<&crate::kernel::Forces> {
        self.field
            .as_ref()
            .filter(|_| self.evaluated)
            .map(|f| f.forces())
    }

    /// Pair energy of the last evaluation.
    pub fn pair_energy(&self) -> f64 {
        self.forces().map_or(0.0, |f| f.energy)
    }

    /// Candidate pairs of the last evaluation, (i, j) registration indices with i < j.
    pub fn candidate_pairs(&self) -> &[(u32, u32)] {
        self.field.as_ref().map_or(&[], |f| f.neighbors().pairs())
    }

    /// How many times the candidate list was rebuilt.
    pub fn candidate_rebuilds(&self) -> u64 {
        self.field.as_ref().map_or(0, |f| f.neighbors().builds())
    }

    /// The interactions of the last evaluation (empty unless `record_contacts` is on).
    pub fn contacts(&self) -> impl Iterator<Item = DemContact> + '_ {
        let records = self.forces().map_or(&[][..], |f| &f.contacts[..]);
        records.iter().filter_map(move |c| {
            let a = self.entries.get(c.body_a)?.handle;
            let b = self.entries.get(c.body_b)?.handle;
            Some(DemContact {
                kind: c.kind,
                collider1: a.collider,
                collider2: b.collider,
                body1: a.body,
                body2: b.body,
                point1: vec_real(c.point_a),
                point2: vec_real(c.point_b),
                separation: real(c.separation),
                normal_force: vec_real(c.force_normal),
                tangential_force: vec_real(c.force_tangential),
                applied: c.applied,
            })
        })
    }

    /// The kernel contact records of the last evaluation (body indices = registration order).
    pub fn contact_records(&self) -> &[crate::kernel::ContactRecord] {
        self.forces().map_or(&[], |f| &f.contacts)
    }

    /// State of grain `k` as LAMMPS reports it: centre, continuous angle, and velocities
    /// synchronised to the full step, v(n) = u(n) + ½dt·F(n)/m (likewise ω), with F(n) from
    /// the last [`Self::evaluate`] (call it first) plus gravity. Before a grain's first step
    /// the velocities are Rapier's as given.
    pub fn state(
        &self,
        k: usize,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
    ) -> Result<BodyState, DemError> {
        let e = self.entries.get(k).ok_or(DemError::UnknownIndex(k))?;
        let rb = bodies
            .get(e.handle.body)
            .ok_or(DemError::MissingBody(raw_body(e.handle.body)))?;
        let mut velocity = vec64(rb.linvel());
        let mut omega = to64(rb.angvel());
        if rb.is_fixed() {
            velocity = Vector2::zeros();
            omega = 0.0;
        } else if e.dynamic && e.started {
            let f = self
                .forces()
                .filter(|_| self.fresh)
                .ok_or(DemError::NotEvaluated)?;
            let half = 0.5 * to64(dt);
            let g = vec64(gravity) * (e.body.mass * to64(rb.gravity_scale()));
            velocity += (f.force[k] + g) * (half / e.body.mass);
            omega += f.torque[k] * (half / e.body.izz);
        }
        Ok(BodyState {
            center: vec64(rb.translation()),
            theta: e.theta0 + e.phi(),
            velocity,
            omega,
        })
    }

    /// Synchronised states of all grains into `out` (cleared first; reuses its capacity), from
    /// the last [`Self::evaluate`].
    pub fn states_into(
        &self,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
        out: &mut Vec<BodyState>,
    ) -> Result<(), DemError> {
        out.clear();
        for k in 0..self.entries.len() {
            out.push(self.state(k, bodies, gravity, dt)?);
        }
        Ok(())
    }

    /// Energies of the current state: evaluates the forces, then sums the kinetic energy of
    /// the dynamic grains with synchronised velocities.
    pub fn energies(
        &mut self,
        bodies: &RigidBodySet,
        gravity: Vector,
        dt: Real,
    ) -> Result<DemEnergies, DemError> {
        self.evaluate(bodies)?;
        let mut e = DemEnergies {
            pair: self.pair_energy(),
            ..DemEnergies::default()
        };
        for k in 0..self.entries.len() {
            let b = &self.entries[k].body;
            if b.fixed {
                continue;
            }
            let s = self.state(k, bodies, gravity, dt)?;
            e.translational += 0.5 * b.mass * s.velocity.norm_squared();
            e.rotational += 0.5 * b.izz * s.omega * s.omega;
        }
        Ok(e)
    }

    /// Checks Rapier's narrow-phase pairs against the kernel: every pair with an interaction in
    /// the last evaluation, and at least one dynamic grain, should be a Rapier contact pair
    /// (Rapier never pairs two non-dynamic bodies). Needs `record_contacts`, and
    /// `DemSettings::dem_group: None` (with the DEM collision group Rapier lists no grain pair
    /// at all, by design).
    pub fn check_narrow_phase(&self, narrow_phase: &NarrowPhase) -> CandidateReport {
        let mut rapier_pairs: Vec<(u32, u32)> = narrow_phase
            .contact_pairs()
            .filter_map(|p| {
                let a = self.lookup.get(p.collider1)? as u32;
                let b = self.lookup.get(p.collider2)? as u32;
                Some((a.min(b), a.max(b)))
            })
            .collect();
        rapier_pairs.sort_unstable();
        rapier_pairs.dedup();
        let mut interacting: Vec<(u32, u32)> = self
            .contact_records()
            .iter()
            .filter(|c| c.separation <= self.style.cutoff)
            .filter(|c| {
                let dynamic = |k: usize| self.entries.get(k).is_some_and(|e| e.dynamic);
                dynamic(c.body_a) || dynamic(c.body_b)
            })
            .map(|c| {
                let (a, b) = (c.body_a as u32, c.body_b as u32);
                (a.min(b), a.max(b))
            })
            .collect();
        interacting.sort_unstable();
        interacting.dedup();
        let missing = interacting
            .iter()
            .filter(|p| rapier_pairs.binary_search(p).is_err())
            .count();
        CandidateReport {
            kernel_candidates: self.candidate_pairs().len(),
            interacting: interacting.len(),
            rapier_pairs: rapier_pairs.len(),
            missing_in_rapier: missing,
        }
    }
}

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
            DemStage::with_table(scene.model, scene.style, scene.coeffs.clone(), settings);
        stage.set_friction_history(scene.history.clone());
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        for (b, s) in scene.bodies.iter().zip(&scene.states) {
            let builder = if b.fixed {
                rapier::dynamics::RigidBodyBuilder::fixed()
            } else {
                rapier::dynamics::RigidBodyBuilder::dynamic()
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
    pub fn step_timed(
        &mut self,
    ) -> Result<[std::time::Duration; 3], DemError> {
        self.steps_timed(1).map(|(t, _)| t)
    }

    /// `n` steps like [`Self::step_timed`], handed to the DEM thread pool (if any) once
    /// rather than once per step; returns the summed split and the number of candidate pairs
    /// evaluated.
    pub fn steps_timed(
        &mut self,
        n: u64,
    ) -> Result<([std::time::Duration; 3], u64), DemError> {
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
        if self.stage.field.is_none() && n > 0 {
            one(self)?;
            done = 1;
        }
        // On a DEM pool, the steps run on it and its other workers keep polling through
        // Rapier's serial step, so the force stage's parallel loops find them awake (a
        // sleeping vCPU is slow to wake).
        let pool = self.stage.field.as_ref().and_then(|f| f.pool());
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
            let Some(e) = self.stage.entries.get(k) else {
                continue;
            };
            if e.body.fixed {
                continue;
            }
            ke += 0.5 * e.body.mass * s.velocity.norm_squared()
                + 0.5 * e.body.izz * s.omega * s.omega;
        }
        let step = self.stage.step_count();
        Ok(Snapshot {
            step,
            time: step as f64 * to64(self.params.dt),
            pe: self.stage.pair_energy(),
            ke,
            w_ja: (self.stage.model == Model::Fraige).then_some(self.stage.work.w_ja),
            w_diss: (self.stage.model == Model::Fraige).then_some(self.stage.work.w_diss),
            bodies: states
                .iter()
                .map(|s| BodySnapshot {
                    center: [s.center.x, s.center.y],
                    theta: s.theta,
                    velocity: [s.velocity.x, s.velocity.y],
                    omega: s.omega,
                })
                .collect(),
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
    let mut world = SceneWorld::new(scene, spec.dt, settings)?;
    // Snapshot 0 is the state as given (exact also in f32, whose Rapier state is rounded):
    // the kernel's view of the scene before any step.
    let initial = scene.simulation(spec.dt, crate::kernel::RotationRule::Richardson);
    let mut snapshots = vec![crate::cli::snapshot(&initial)];
    let every = spec.snapshot_every.max(1);
    for n in 1..=spec.steps {
        world.step()?;
        if n % every == 0 || n == spec.steps {
            snapshots.push(world.snapshot()?);
        }
    }
    Ok(RunOutput { snapshots })
}
