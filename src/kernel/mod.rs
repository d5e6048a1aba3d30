//! The standalone DEM kernel: rounded polygons, the force laws, all-pairs forces and the
//! LAMMPS-equivalent integrator. Pure f64, no Rapier type.

pub mod body;
pub mod contact;
pub mod develop;
pub mod error;
pub mod forces;
pub mod history;
pub mod integrate;
pub mod lammps2025;
pub mod law;
pub mod nearest;
pub mod neighbor;
pub mod pair;
pub(crate) mod par;
pub mod params;
pub mod periodic;
pub mod shape;

pub use body::{Body, BodyError, BodyState, Pose, Twist};
pub use contact::{ContactKind, ContactRecord};
pub use develop::Corrections;
pub use error::KernelError;
pub use forces::{FieldMemory, ForceField, Forces, Reorder, WorkTally};
pub use history::{HistoryStore, Spring};
pub use integrate::{RotationRule, Simulation, SimulationCheckpoint, CHECKPOINT_VERSION};
pub use neighbor::VerletList;
pub use params::{
    CoeffError, CoeffTable, FrictionHistory, HistoryError, Model, PairCoeff, PairStyle, ParamError,
};
pub use periodic::{BoxError, PeriodicBox};
pub use shape::{RoundedPolygon, ShapeError};
