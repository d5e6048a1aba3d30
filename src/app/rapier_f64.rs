//! Scene files stepped through the plugin on `rapier2d-f64` (`run --engine rapier`).
// One source compiled once per precision (see `plugin_modules!`), on purpose.
#![allow(clippy::unnecessary_cast, clippy::duplicate_mod)]

use crate::rapier::f64 as plugin;
use rapier2d_f64 as rapier;

#[path = "world.rs"]
mod world;

pub use world::{run_scene, run_scene_checkpointed, run_scene_with, SceneWorld};
