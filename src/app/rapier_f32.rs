//! Scene files stepped through the plugin on `rapier2d` (f32, `run --engine rapier-f32`).
// One source compiled once per precision (see `plugin_modules!`), on purpose.
#![allow(clippy::unnecessary_cast, clippy::duplicate_mod)]

use crate::rapier::f32 as plugin;
use rapier2d as rapier;

#[path = "world.rs"]
mod world;

pub use world::{run_scene, run_scene_checkpointed, run_scene_with, SceneWorld};
