//! The DEM stage: its law and settings, the registered grains, and the force field it keeps
//! up to date in place as grains come and go.

use nalgebra::Vector2;

use super::rapier::dynamics::RigidBodyHandle;
use super::rapier::geometry::{ColliderHandle, ColliderSet};
use super::rapier::pipeline::PhysicsHooks;

use super::collider::{DemHandle, GrainKey};
use super::contact::DemEvent;
use super::convert::vec64;
use super::events::EventState;
use super::hooks::DemHooks;
use super::registry::{ColliderLookup, Entry};
use crate::kernel::{
    FieldMemory,
    Body, CoeffTable, ForceField, FrictionHistory, HistoryStore, Model, PairCoeff, PairStyle,
    PeriodicBox, Pose, Twist, WorkTally,
};
use crate::rapier::{DemError, DemSettings};

/// The DEM force stage: a registry of DEM colliders and, once per step, the kernel's forces on
/// them from the current poses and velocities, applied through Rapier on top of the user's
/// own forces.
///
/// Candidate pairs come from the kernel's own Verlet list over the grains' current centres
/// (rebuilt whenever a grain moved more than half the skin since the last build, teleports
/// included), so no pair of the kernel's geometric rule is ever missed; Rapier's narrow-phase
/// pairs can be checked against it with [`DemStage::check_narrow_phase`]. Pair roles follow the
/// registration order (i = the lower index), as in the kernel.
///
/// Grains are named by [`GrainKey`]s: their rigid-body handle, their DEM collider handle,
/// their [`DemHandle`], or (the fast path) their registration index, which shifts down when
/// an earlier grain is unregistered. Registering, unregistering or removing grains and
/// changing coefficients or settings update the force field in place: every friction spring
/// of the pairs that remain is kept.
#[derive(Debug, Clone)]
pub struct DemStage {
    pub(super) model: Model,
    pub(super) style: PairStyle,
    pub(super) coeffs: CoeffTable,
    pub(super) settings: DemSettings,
    pub(super) entries: Vec<Entry>,
    pub(super) lookup: ColliderLookup,
    pub(super) field: Option<ForceField>,
    /// Friction springs while no force field exists (before the first evaluation, after a
    /// restore), keyed by grain ids.
    pub(super) kept_springs: HistoryStore,
    /// The Verlet anchors of a restored stage's force field, applied when the field is built
    /// again (so that the list is the one the saved field had).
    pub(super) kept_memory: Option<FieldMemory>,
    /// Id of the next registered grain.
    pub(super) next_id: u64,
    /// The periodic box, if any.
    pub(super) periodic: Option<PeriodicBox>,
    pub(super) poses: Vec<Pose>,
    pub(super) twists: Vec<Twist>,
    pub(super) history: Option<FrictionHistory>,
    pub(super) evaluated: bool,
    /// Whether the last evaluation describes the current state (no step or change since).
    pub(super) fresh: bool,
    /// Time since the last evaluation, by which friction-history springs advance at the next.
    pub(super) pending_dt: f64,
    pub(super) steps: u64,
    /// Work of the corrected law's non-conservative forces (w_ja, w_diss).
    pub(super) work: WorkTally,
    /// The interacting pairs of the last evaluations and their events.
    pub(super) events: EventState,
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

    /// [`Self::with_table`] with the style, the coefficients and the settings checked
    /// ([`PairStyle::validate`], [`CoeffTable::validate`], [`DemSettings::validate`]).
    pub fn try_with_table(
        model: Model,
        style: PairStyle,
        coeffs: CoeffTable,
        settings: DemSettings,
    ) -> Result<Self, DemError> {
        style.validate()?;
        coeffs.validate()?;
        settings.validate()?;
        Ok(Self::with_table(model, style, coeffs, settings))
    }

    /// A stage with a given law, per type pair table and settings, unchecked:
    /// [`Self::try_with_table`] checks them now; otherwise the first evaluation (or step)
    /// returns the error of a parameter out of range.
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
            kept_springs: HistoryStore::default(),
            kept_memory: None,
            next_id: 0,
            periodic: None,
            poses: Vec::new(),
            twists: Vec::new(),
            history: None,
            evaluated: false,
            fresh: false,
            pending_dt: 0.0,
            steps: 0,
            work: WorkTally::default(),
            events: EventState::default(),
        }
    }

    /// The force law.
    pub fn model(&self) -> Model {
        self.model
    }

    /// The pair-style parameters.
    pub fn style(&self) -> &PairStyle {
        &self.style
    }

    /// The per type pair coefficients.
    pub fn coeffs(&self) -> &CoeffTable {
        &self.coeffs
    }

    /// The settings.
    pub fn settings(&self) -> &DemSettings {
        &self.settings
    }

    /// Changes the settings, checked ([`DemSettings::validate`]); takes effect at the next
    /// evaluation, springs kept. `dem_group` is applied at registration, so it can only change
    /// while no grain is registered ([`DemError::GroupChange`]). A refused change changes
    /// nothing.
    pub fn set_settings(&mut self, settings: DemSettings) -> Result<(), DemError> {
        settings.validate()?;
        if settings.dem_group != self.settings.dem_group && !self.entries.is_empty() {
            return Err(DemError::GroupChange);
        }
        let skin_changed = settings.verlet_skin != self.settings.verlet_skin;
        let old = std::mem::replace(&mut self.settings, settings);
        let skin = self.skin();
        if let Some(f) = self.field.as_mut() {
            if skin_changed {
                // The default skin of grains whose size overflows is not finite: refused.
                if let Err(e) = f.set_skin(skin) {
                    self.settings = old;
                    return Err(e.into());
                }
            }
            f.record_contacts = settings.record_contacts;
            f.set_threads(settings.threads);
        }
        self.fresh = false;
        Ok(())
    }

    /// Sets the friction history (`lammps-develop`, `fraige`; ignored by the 2025 law), checked
    /// ([`FrictionHistory::validate_for`]: stiffnesses finite and >= 0); a refused one changes
    /// nothing. The springs of the pairs that touch are kept.
    pub fn set_friction_history(
        &mut self,
        history: Option<FrictionHistory>,
    ) -> Result<(), DemError> {
        if let Some(h) = &history {
            h.validate_for(self.model)?;
        }
        if let Some(f) = self.field.as_mut() {
            f.set_history(history.clone())?;
        }
        self.history = history;
        self.fresh = false;
        Ok(())
    }

    /// Sets the coefficients of the type pair (i, j), any types >= 1 (the table grows by one
    /// entry, not by the largest type squared); refuses type 0 and values out of range
    /// ([`DemError::Coeff`]), changing nothing. Springs are kept.
    pub fn set_pair_coeff(&mut self, i: u32, j: u32, coeff: PairCoeff) -> Result<(), DemError> {
        let mut table = self.coeffs.clone();
        table.reserve_types(i.max(j) as usize);
        table.try_set(i, j, coeff)?;
        if let Some(f) = self.field.as_mut() {
            f.set_coeffs(table.clone())?;
        }
        self.coeffs = table;
        self.fresh = false;
        Ok(())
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

    /// Whether `key` names a registered grain.
    pub fn contains(&self, key: impl GrainKey) -> bool {
        key.index_in(self).is_some()
    }

    /// The handles of the grain `key` names (with an index: the grain registered `k`-th
    /// among those still registered).
    pub fn handle(&self, key: impl GrainKey) -> Option<DemHandle> {
        key.index_in(self).map(|k| self.entries[k].handle)
    }

    /// The handles of every grain, in registration order.
    pub fn handles(&self) -> impl ExactSizeIterator<Item = DemHandle> + '_ {
        self.entries.iter().map(|e| e.handle)
    }

    /// Registration index of a DEM collider (indices shift when an earlier grain goes).
    pub fn index_of_collider(&self, collider: ColliderHandle) -> Option<usize> {
        self.lookup.get(collider)
    }

    /// Registration index of a DEM body (indices shift when an earlier grain goes).
    pub fn index_of_body(&self, body: RigidBodyHandle) -> Option<usize> {
        self.lookup.get_body(body)
    }

    /// The kernel body (shape, mass, izz, type) of the grain `key` names.
    pub fn body(&self, key: impl GrainKey) -> Option<&Body> {
        key.index_in(self).map(|k| &self.entries[k].body)
    }

    /// The stable id of the grain `key` names: the key of its friction springs, kept while
    /// the grain stays registered whatever else is registered or removed.
    pub fn grain_id(&self, key: impl GrainKey) -> Option<u64> {
        key.index_in(self).map(|k| self.entries[k].id)
    }

    /// The friction springs of the last evaluation, keyed by grain ids ([`Self::grain_id`]).
    pub fn springs(&self) -> &HistoryStore {
        self.field
            .as_ref()
            .map_or(&self.kept_springs, |f| f.springs())
    }

    /// Work done since the first step by the j_a excess of the cohesive force and by damping
    /// and friction (corrected law; zero for `lammps-2025`): KE + PE − w_ja − w_diss is
    /// conserved.
    pub fn work(&self) -> (f64, f64) {
        (self.work.w_ja, self.work.w_diss)
    }

    /// The events of the pairs of grains found by the last step (or by
    /// [`Self::emit_events`]): pairs that started or stopped interacting, and pairs whose
    /// force passed their colliders' contact-force-event threshold. Like Rapier's own events,
    /// they are produced for pairs with at least one collider whose `ActiveEvents` asks for
    /// them (`COLLISION_EVENTS` for started/stopped, `CONTACT_FORCE_EVENTS` for forces); they
    /// need `DemSettings::record_contacts` (on by default).
    pub fn events(&self) -> &[DemEvent] {
        &self.events.events
    }

    /// Hooks for `PhysicsPipeline::step` when stepping by hand
    /// ([`Self::prepare_step`], step, [`Self::finish_step`]).
    pub fn hooks(&self) -> DemHooks<'_> {
        DemHooks {
            lookup: &self.lookup,
            inner: &(),
        }
    }

    /// Hooks that chain `inner` (the user's own hooks, or another stage's) for every pair
    /// that is not a pair of this stage's grains.
    pub fn hooks_with<'a>(&'a self, inner: &'a dyn PhysicsHooks) -> DemHooks<'a> {
        DemHooks {
            lookup: &self.lookup,
            inner,
        }
    }

    /// Puts the grains in a periodic box (`None`: open space): DEM pairs across a periodic
    /// boundary come from the kernel's periodic list (with the roles LAMMPS gives them), and
    /// after each step a dynamic grain that left the box is teleported back by a period
    /// (`set_translation`: Rapier updates its broad phase for it, about the cost of a user
    /// moving a body), its image count kept ([`Self::image`]). Ordinary Rapier colliders do
    /// not see the images: a collider within reach of a periodic boundary meets grains only on
    /// its own side ([`Self::periodic_reach_violations`] lists them). The grains already
    /// registered are wrapped into the box at the next step. Evaluations and steps refuse
    /// (`DemError::Param`) a box that is not valid or whose periodic length is below 1/64 of
    /// the grains' interaction reach (2 × the largest bounding radius + the cutoff).
    pub fn set_periodic_box(&mut self, pbox: Option<PeriodicBox>) {
        self.periodic = pbox.filter(|b| b.any_periodic());
        if let Some(f) = self.field.as_mut() {
            f.set_periodic(self.periodic);
        }
        self.fresh = false;
    }

    /// The periodic box, if any.
    pub fn periodic(&self) -> Option<&PeriodicBox> {
        self.periodic.as_ref()
    }

    /// The periods the grain `key` names has been wrapped by since registration (LAMMPS's
    /// image flags); [0, 0] in open space or for a key that names no grain.
    pub fn image(&self, key: impl GrainKey) -> [i32; 2] {
        key.index_in(self).map_or([0, 0], |k| self.entries[k].image)
    }

    /// Sets the image counts of the grains (registration order; for a world built from a
    /// scene whose centres were wrapped into the box first).
    pub fn set_images(&mut self, images: &[[i32; 2]]) {
        for (k, (e, &im)) in self.entries.iter_mut().zip(images).enumerate() {
            e.image = im;
            if let Some(f) = self.field.as_mut() {
                f.set_image(k, im);
            }
        }
        self.fresh = false;
    }

    /// The ordinary (non-DEM) colliders whose bounding box comes within the grains' reach
    /// (the largest grain's bounding radius + the cutoff) of a periodic boundary: grains across
    /// that boundary do not see them. Empty without a periodic box.
    pub fn periodic_reach_violations(&self, colliders: &ColliderSet) -> Vec<ColliderHandle> {
        let Some(pbox) = self.periodic else {
            return Vec::new();
        };
        let reach = self
            .entries
            .iter()
            .map(|e| e.body.shape.bounding_radius())
            .fold(0.0, f64::max)
            + self.style.cutoff;
        colliders
            .iter()
            .filter(|(h, _)| self.lookup.get(*h).is_none())
            .filter(|(_, c)| {
                let aabb = c.compute_aabb();
                let (lo, hi) = (vec64(aabb.mins), vec64(aabb.maxs));
                (0..2).any(|a| {
                    pbox.periodic[a] && (lo[a] < pbox.lo[a] + reach || hi[a] > pbox.hi[a] - reach)
                })
            })
            .map(|(h, _)| h)
            .collect()
    }

    /// Whether the force field exists (it is built at the first evaluation).
    #[cfg_attr(not(feature = "cli"), allow(dead_code))]
    pub(crate) fn has_field(&self) -> bool {
        self.field.is_some()
    }

    /// The thread pool of the force stage, once the field exists and if it runs on several
    /// threads.
    #[cfg_attr(not(feature = "cli"), allow(dead_code))]
    pub(crate) fn pool(&self) -> Option<std::sync::Arc<crate::kernel::par::Pool>> {
        self.field.as_ref().and_then(|f| f.pool())
    }

    /// The Verlet skin: the setting, or 0.2 × the mean bounding radius of the grains.
    fn skin(&self) -> f64 {
        self.settings.verlet_skin.unwrap_or_else(|| {
            let n = self.entries.len().max(1) as f64;
            let mean = self
                .entries
                .iter()
                .map(|e| e.body.shape.bounding_radius())
                .sum::<f64>()
                / n;
            (0.2 * mean).max(1e-3 * self.style.cutoff.max(1.0))
        })
    }

    /// The periodic box must be valid (its fields are public) and no shorter on a periodic
    /// axis than 1/64 of the grains' interaction reach, 2 × the largest bounding radius + the
    /// cutoff (as scene files: a smaller box needs too many images).
    pub(super) fn check_periodic(&self) -> Result<(), DemError> {
        let Some(b) = self.periodic else {
            return Ok(());
        };
        let bad = |value: f64, rule: &'static str| {
            Err(DemError::Param(crate::kernel::ParamError {
                name: "periodic box length",
                value,
                rule,
            }))
        };
        if PeriodicBox::new(b.lo, b.hi, b.periodic).is_err() {
            return bad(
                (b.hi - b.lo).min(),
                "finite bounds with hi > lo on both axes (PeriodicBox::new)",
            );
        }
        let reach = 2.0
            * self
                .entries
                .iter()
                .map(|e| e.body.shape.bounding_radius())
                .fold(0.0, f64::max)
            + self.style.cutoff;
        let l = b.length();
        for a in 0..2 {
            if b.periodic[a]
                && reach / l[a] > crate::kernel::periodic::MAX_IMAGES_PER_AXIS as f64
            {
                return bad(
                    l[a],
                    "at least 1/64 of the interaction reach (2 × the largest bounding radius + cutoff)",
                );
            }
        }
        Ok(())
    }

    /// Builds the force field of the registered grains (at the first evaluation, or after a
    /// restore); afterwards it is updated in place.
    pub(super) fn ensure_field(&mut self) -> Result<(), DemError> {
        if self.field.is_some() {
            return Ok(());
        }
        self.settings.validate()?;
        let bodies: Vec<Body> = self.entries.iter().map(|e| e.body.clone()).collect();
        let thetas: Vec<f64> = self.entries.iter().map(|e| e.theta0).collect();
        let mut field = ForceField::try_new(
            self.model,
            self.style,
            self.coeffs.clone(),
            &bodies,
            &thetas,
            self.skin(),
        )?;
        field.record_contacts = self.settings.record_contacts;
        // The stage reports candidate pairs by grain index: keep the memory order.
        field.reorder = crate::kernel::forces::Reorder::Never;
        field.set_history(self.history.clone())?;
        field.set_threads(self.settings.threads);
        field.set_ids(self.entries.iter().map(|e| e.id).collect());
        field.set_periodic(self.periodic);
        for (k, e) in self.entries.iter().enumerate() {
            if e.image != [0, 0] {
                field.set_image(k, e.image);
            }
        }
        *field.springs_mut() = std::mem::take(&mut self.kept_springs);
        if let Some(m) = self.kept_memory.take() {
            // Only for the grains it was saved with (a grain registered since starts anew).
            if m.anchors.len() == bodies.len() {
                field.restore_memory(&m)?;
            }
        }
        self.field = Some(field);
        self.fresh = false;
        self.poses
            .resize(self.entries.len(), Pose::at(Vector2::zeros()));
        self.twists.resize(self.entries.len(), Twist::default());
        self.poses.truncate(self.entries.len());
        self.twists.truncate(self.entries.len());
        Ok(())
    }

    /// Drops the force field, keeping its springs (it is built again at the next evaluation).
    pub(super) fn drop_field(&mut self) {
        self.kept_memory = None;
        if let Some(f) = self.field.take() {
            self.kept_springs = f.springs().clone();
        }
        self.fresh = false;
    }

    /// Adds a registered grain at the end of the registry (and of the force field).
    pub(super) fn push_entry(&mut self, e: Entry) {
        let k = self.entries.len();
        // Checked at registration: the body and its angle are valid, so this cannot fail.
        let failed = self
            .field
            .as_mut()
            .is_some_and(|f| f.push_body(&e.body, e.theta0, e.id).is_err());
        if failed {
            self.drop_field();
        }
        self.lookup.insert(k, e.handle);
        self.entries.push(e);
        if self.field.is_some() {
            self.poses.push(Pose::at(Vector2::zeros()));
            self.twists.push(Twist::default());
        }
        self.fresh = false;
    }

    /// Takes grain `k` out of the registry and the force field (the others keep their order,
    /// springs and tallies); its interacting pairs end with a `removed` event.
    pub(super) fn remove_entry(&mut self, k: usize) -> Entry {
        let e = self.entries.remove(k);
        self.lookup.rebuild(&self.entries);
        // `k` is a registration index, so this cannot fail.
        let failed = self.field.as_mut().is_some_and(|f| f.remove_body(k).is_err());
        if failed {
            self.drop_field();
        }
        for v in [&mut self.poses as &mut dyn VecRemove, &mut self.twists] {
            v.remove_at(k);
        }
        self.work.remove_body(k);
        self.events.grain_removed(e.id);
        self.fresh = false;
        e
    }
}

/// `Vec::remove` when the index exists (the pose and twist caches may be shorter).
trait VecRemove {
    fn remove_at(&mut self, k: usize);
}

impl<T> VecRemove for Vec<T> {
    fn remove_at(&mut self, k: usize) {
        if k < self.len() {
            self.remove(k);
        }
    }
}
