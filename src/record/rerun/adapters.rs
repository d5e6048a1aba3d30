//! Adapters that fill a frame from a kernel `Simulation` or a Rapier world with a DEM stage.

use super::super::{FrameBuffer, SceneInfo};
use super::*;
use crate::kernel::Simulation;

impl Recorder {
    /// Logs the current state of a kernel simulation (contacts if `sim.field.record_contacts`
    /// was on for the last step; turning it on only before the steps that are logged saves
    /// the cost of collecting contact records at the others).
    pub fn log_simulation(&mut self, sim: &Simulation) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.buffer);
        buf.fill_from_simulation(sim);
        let r = self.log(&buf.frame());
        self.buffer = buf;
        r
    }
}

macro_rules! rapier_adapter {
    ($feature:literal, $module:ident, $rapier:ident, $fill:ident, $log:ident, $info:ident) => {
        #[cfg(feature = $feature)]
        impl FrameBuffer {
            /// Evaluates the stage's forces at the current Rapier state and copies the
            /// synchronised states, contacts and energies (grains in registration order).
            pub fn $fill(
                &mut self,
                stage: &mut crate::rapier::$module::DemStage,
                bodies: &$rapier::dynamics::RigidBodySet,
                gravity: $rapier::math::Vector,
                dt: $rapier::math::Real,
            ) -> Result<(), crate::rapier::DemError> {
                stage.evaluate(bodies)?;
                self.step = stage.step_count();
                self.time = self.step as f64 * dt as f64;
                self.bodies.clear();
                for k in 0..stage.len() {
                    self.bodies.push(stage.state(k, bodies, gravity, dt)?);
                }
                self.contacts.clear();
                self.contacts.extend_from_slice(stage.contact_records());
                self.pair_energy = stage.pair_energy();
                (self.work_ja, self.work_diss) = stage.work();
                self.compute_kinetic((0..stage.len()).filter_map(|k| stage.body(k)));
                Ok(())
            }
        }

        #[cfg(feature = $feature)]
        impl SceneInfo {
            /// Scene information of a DEM stage's grains (registration order); grains on
            /// non-dynamic Rapier bodies count as walls.
            pub fn $info(
                stage: &crate::rapier::$module::DemStage,
                bodies: &$rapier::dynamics::RigidBodySet,
                dt: f64,
                description: impl Into<String>,
            ) -> Self {
                let mut info = SceneInfo::from_bodies(
                    (0..stage.len()).filter_map(|k| stage.body(k)),
                    dt,
                    description,
                );
                for (k, fixed) in info.fixed.iter_mut().enumerate() {
                    if let Some(h) = stage.handle(k) {
                        *fixed = bodies.get(h.body).is_none_or(|b| !b.is_dynamic());
                    }
                }
                info.with_periodic(stage.periodic().copied())
            }
        }

        #[cfg(feature = $feature)]
        impl Recorder {
            /// Logs the current state of a Rapier world with a DEM stage: one line per
            /// snapshot in a Rapier loop (evaluates the forces of the current state, as the
            /// stage's `state` needs).
            pub fn $log(
                &mut self,
                stage: &mut crate::rapier::$module::DemStage,
                bodies: &$rapier::dynamics::RigidBodySet,
                gravity: $rapier::math::Vector,
                dt: $rapier::math::Real,
            ) -> Result<(), RecordError> {
                let mut buf = std::mem::take(&mut self.buffer);
                let r = buf
                    .$fill(stage, bodies, gravity, dt)
                    .map_err(|e| RecordError::Engine(e.to_string()))
                    .and_then(|()| self.log(&buf.frame()));
                self.buffer = buf;
                r
            }
        }
    };
}

rapier_adapter!(
    "f64",
    f64,
    rapier2d_f64,
    fill_from_rapier_f64,
    log_rapier_f64,
    from_rapier_f64
);
rapier_adapter!(
    "f32",
    f32,
    rapier2d,
    fill_from_rapier_f32,
    log_rapier_f32,
    from_rapier_f32
);
