//! The plugin on `rapier2d` (f32): the same API as [`super::f64`], with Rapier's f32 `Real`
//! (the kernel stays f64).
// One source compiled once per precision (see `plugin_modules!`), on purpose.
#![allow(clippy::unnecessary_cast, clippy::duplicate_mod)]

use rapier2d as rapier;

plugin_modules!();
