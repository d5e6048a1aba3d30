//! Rerun `.rrd` recordings of DEM runs (feature `rerun`, Rerun SDK 0.36.3).
//!
//! A [`Recorder`] is fed plain [`Frame`]s, so kernel and Rapier runs record alike:
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use rapier_dem::kernel::RotationRule;
//! use rapier_dem::record::{rerun::Recorder, SceneInfo};
//! # let scene: rapier_dem::scene::Scene = todo!();
//! let mut sim = scene.simulation(1e-3, RotationRule::Richardson);
//! sim.field.record_contacts = true; // contacts of the next evaluations
//! let info = SceneInfo::from_scene(&scene, 1e-3, "my scene");
//! let mut rec = Recorder::create("recordings/my.rrd", "rapier-dem", &info)?;
//! for n in 0..=1000 {
//!     if n % 10 == 0 {
//!         rec.log_simulation(&sim)?; // one line per snapshot
//!     }
//!     sim.step();
//! }
//! rec.finish()?;
//! # Ok(()) }
//! ```
//! In a Rapier loop with a DEM stage: `SceneInfo::from_rapier_f64(&dem, &bodies, dt, text)` and
//! one `recorder.log_rapier_f64(&mut dem, &bodies, gravity, dt)?` per snapshot (likewise
//! `_f32`); a whole scene file: [`record_scene_file`] (the `record` verb).
//!
//! # What a recording holds
//! Every entity holds all bodies as instances of one archetype (never one entity per body: the
//! viewer slows down past a few hundred entities). Positions are f32 (what Rerun stores).
//! Timelines: `step` (sequence) and `sim_time` (duration, seconds; stored in ns).
//!
//! | entity | archetype | per frame | content |
//! |---|---|---|---|
//! | `/` | `TextDocument` | static | the scene parameters (Markdown) and the arrow scales used |
//! | `bodies/outlines` | `LineStrips2D` | strips | non-fixed polygons and rods, input order: the core polygon, closed (a rod: its segment); strip radius = rounded radius (static), so the band's outer edge is the exact rounded shape; a sharp body (radius 0) gets a 1-point-wide line; colour by type (static) |
//! | `bodies/disks` | `Points2D` | positions | non-fixed disks (one vertex), input order; radius = rounded radius (static): a filled disk of the exact size (a closed strip cannot draw a disk) |
//! | `bodies/centers` | `Points2D` | positions | every body, exactly one instance per body in input order (walls included) |
//! | `bodies/velocities` | `Arrows2D` | origins, vectors | every body in input order, vector = velocity × velocity scale |
//! | `contacts/forces` | `Arrows2D` | origins, vectors, colours | applied interactions: origin = contact point (the middle of the gap between the two rounded surfaces), vector = force on the first body × force scale; colour by regime: repulsive overlap (separation < 0, orange) or cohesive zone (separation ≥ 0, blue) |
//! | `walls/outlines`, `walls/disks` | `LineStrips2D`, `Points2D` | static | fixed bodies (they never move), grey |
//! | `energy/kinetic_translational`, `energy/kinetic_rotational`, `energy/pair`, `energy/total`, `energy/work_ja`, `energy/work_diss` (corrected law; 0 for `lammps-2025`) | `Scalars` | one value | one series each |
//! | `stats/contacts`, `stats/max_overlap` | `Scalars` | one value | number of applied interactions, largest overlap |
//! | `scales/velocity`, `scales/force` | `Scalars` | one value | the arrow scales of the frame ([`auto_scale`] unless set) |
//! | `bodies`, `contacts`, `walls` | `Transform3D` | static | scale (1, −1, 1): Rerun's 2D view draws y downwards, the flip draws y upwards (the logged positions are the simulation's) |
//!
//! Scalars are buffered and sent in columns (`send_columns`) every 512 frames and at
//! [`Recorder::finish`]. The default blueprint ([`blueprint`]) shows the 2D view and the energy
//! plot side by side. [`read_recording`] reads a file back with Rerun's own decoder.

use std::collections::{BTreeMap, BTreeSet};
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::archetypes::{Arrows2D, LineStrips2D, Points2D, Scalars, SeriesLines, TextDocument};
use rerun::blueprint::{
    Blueprint, Horizontal, Spatial2DView, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::arrow::array::{
    ArrayRef, FixedSizeListArray, Float32Array, ListArray, UInt32Array,
};
use rerun::external::arrow::buffer::{OffsetBuffer, ScalarBuffer};
use rerun::external::arrow::datatypes::{DataType, Field};
use rerun::{
    ComponentDescriptor, RecordingStream, RecordingStreamBuilder, RecordingStreamError,
    SerializedComponentBatch, TimeColumn,
};

use super::{Frame, FrameBuffer, SceneInfo};
use crate::cli::Engine;
use crate::kernel::{RotationRule, Simulation};
use crate::scene::{RunSpec, Scene, SceneError};

/// Sequence timeline: the step number.
pub const TIMELINE_STEP: &str = "step";
/// Duration timeline: simulated time in seconds (Rerun stores nanoseconds).
pub const TIMELINE_TIME: &str = "sim_time";
/// Entity of the rounded-polygon outlines of the non-fixed, non-disk bodies.
pub const ENTITY_OUTLINES: &str = "bodies/outlines";
/// Entity of the non-fixed disks.
pub const ENTITY_DISKS: &str = "bodies/disks";
/// Entity of the body centres: one instance per body, input order.
pub const ENTITY_CENTERS: &str = "bodies/centers";
/// Entity of the velocity arrows: one instance per body, input order.
pub const ENTITY_VELOCITIES: &str = "bodies/velocities";
/// Entity of the contacts: arrows from the contact points along the force on the first body.
pub const ENTITY_CONTACT_FORCES: &str = "contacts/forces";
/// Entity of the fixed polygons and rods (static).
pub const ENTITY_WALLS: &str = "walls/outlines";
/// Entity of the fixed disks (static).
pub const ENTITY_WALL_DISKS: &str = "walls/disks";
/// Translational kinetic energy series.
pub const ENTITY_KE_TRANS: &str = "energy/kinetic_translational";
/// Rotational kinetic energy series.
pub const ENTITY_KE_ROT: &str = "energy/kinetic_rotational";
/// Pair potential energy series.
pub const ENTITY_PE: &str = "energy/pair";
/// Total energy series.
pub const ENTITY_TOTAL: &str = "energy/total";
/// Work of the j_a excess series (corrected law).
pub const ENTITY_WORK_JA: &str = "energy/work_ja";
/// Work of damping and friction series (corrected law).
pub const ENTITY_WORK_DISS: &str = "energy/work_diss";
/// Number of applied interactions series.
pub const ENTITY_NUM_CONTACTS: &str = "stats/contacts";
/// Largest overlap series.
pub const ENTITY_MAX_OVERLAP: &str = "stats/max_overlap";
/// Scale of the velocity arrows (arrow = velocity × scale), per frame.
pub const ENTITY_VELOCITY_SCALE: &str = "scales/velocity";
/// Scale of the contact force arrows (arrow = force × scale), per frame.
pub const ENTITY_FORCE_SCALE: &str = "scales/force";

/// The scalar series, in the order of [`Recorder`]'s buffers.
const SERIES: [(&str, &str, u32); 10] = [
    (ENTITY_KE_TRANS, "kinetic (translational)", 0xE6_55_1E_FF),
    (ENTITY_KE_ROT, "kinetic (rotational)", 0xF2_B1_34_FF),
    (ENTITY_PE, "pair potential", 0x2E_86_C1_FF),
    (ENTITY_TOTAL, "total", 0x1D_1D_1D_FF),
    (ENTITY_WORK_JA, "work of j_a", 0x8E_44_AD_FF),
    (
        ENTITY_WORK_DISS,
        "work of damping + friction",
        0x7F_8C_8D_FF,
    ),
    (ENTITY_NUM_CONTACTS, "contacts", 0x6C_3F_A8_FF),
    (ENTITY_MAX_OVERLAP, "max overlap", 0xC0_39_2B_FF),
    (ENTITY_VELOCITY_SCALE, "velocity arrow scale", 0x2C_A0_2C_FF),
    (ENTITY_FORCE_SCALE, "force arrow scale", 0x1F_77_B4_FF),
];

/// Frames of scalars buffered before they are sent as columns.
const SCALAR_FLUSH_FRAMES: usize = 512;

/// Colours by body type (type t uses entry (t − 1) mod 8), RGBA.
const TYPE_COLORS: [u32; 8] = [
    0x4C_72_B0_FF,
    0xDD_84_52_FF,
    0x55_A8_68_FF,
    0xC4_4E_52_FF,
    0x81_72_B3_FF,
    0x93_78_60_FF,
    0xDA_8B_C3_FF,
    0x8C_8C_8C_FF,
];
const WALL_COLOR: u32 = 0x70_70_70_FF;
const VELOCITY_COLOR: u32 = 0x2C_A0_2C_FF;
/// Repulsive overlap (separation < 0).
const REPULSIVE_COLOR: u32 = 0xFF_7F_0E_FF;
/// Cohesive zone (0 ≤ separation ≤ cutoff).
const COHESIVE_COLOR: u32 = 0x1F_77_B4_FF;
/// Radius of the centre dots, in UI points (negative = UI points in Rerun).
const CENTER_RADIUS_UI: f32 = -2.0;
/// Line radius of a sharp body (rounded radius 0), in UI points.
const SHARP_RADIUS_UI: f32 = -1.0;

/// An error while recording or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The output directory could not be created.
    #[error("{path}: cannot create the directory: {source}")]
    Io {
        /// Directory.
        path: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The recording file could not be created.
    #[error("{path}: cannot create the recording: {source}")]
    Create {
        /// File.
        path: String,
        /// Rerun's error.
        source: RecordingStreamError,
    },
    /// Rerun refused data.
    #[error("recording: {0}")]
    Stream(#[from] RecordingStreamError),
    /// The data could not be converted to Arrow.
    #[error("recording: {0}")]
    Serialize(String),
    /// A frame does not match the scene.
    #[error("frame at step {step} has {got} bodies, the scene has {expected}")]
    BodyCount {
        /// Step of the frame.
        step: u64,
        /// Bodies of the scene.
        expected: usize,
        /// Bodies of the frame.
        got: usize,
    },
    /// A frame holds a non-finite number.
    #[error("frame at step {step}: {what} is not finite (the state blew up: reduce dt?)")]
    NonFinite {
        /// Step of the frame.
        step: u64,
        /// Which quantity.
        what: String,
    },
    /// Writing the file failed at the end.
    #[error("{path}: cannot finish the recording: {message}")]
    Flush {
        /// File.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A recording could not be read back.
    #[error("{path}: cannot read the recording: {message}")]
    Read {
        /// File.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An invalid option.
    #[error("{0}")]
    Invalid(String),
    /// The engine failed or is not available.
    #[error("{0}")]
    Engine(String),
}

/// Options of a [`Recorder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Velocity arrow = velocity × this; `None`: automatic ([`auto_scale`]).
    pub velocity_scale: Option<f64>,
    /// Force arrow = force × this; `None`: automatic ([`auto_scale`]).
    pub force_scale: Option<f64>,
    /// Log velocity arrows.
    pub velocities: bool,
    /// Log contact points and force arrows.
    pub contacts: bool,
    /// Send the default blueprint (2D view and energy plot side by side).
    pub blueprint: bool,
    /// Playback speed of the blueprint's `step` timeline, in steps per second (`None`: 30).
    pub playback_fps: Option<f64>,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            velocity_scale: None,
            force_scale: None,
            velocities: true,
            contacts: true,
            blueprint: true,
            playback_fps: None,
        }
    }
}

/// What a finished recording contains.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RecordSummary {
    /// The file written.
    pub path: String,
    /// Frames logged.
    pub frames: u64,
    /// Steps of the last frame.
    pub last_step: u64,
    /// Size of the file in bytes.
    pub bytes: u64,
    /// Wall time spent in [`Recorder::log`] (building and handing over the data), seconds.
    pub log_seconds: f64,
}

/// The default viewer layout: the 2D view of bodies, walls and contacts on the left; the
/// energy plot, the contact statistics and the scene parameters on the right; the `step`
/// timeline, following the latest frame, played at `fps` steps per second (`None`: Rerun's
/// default, 30); side panels collapsed.
pub fn blueprint(fps: Option<f64>) -> Blueprint {
    use rerun::blueprint::components::{PanelState, PlayState};
    use rerun::blueprint::{BlueprintPanel, SelectionPanel};
    let view_2d = Spatial2DView::new("bodies")
        .with_origin("/")
        .with_contents(["+ /bodies/**", "+ /contacts/**", "+ /walls/**"]);
    let energy = TimeSeriesView::new("energy").with_origin("/energy");
    let stats = TimeSeriesView::new("contacts").with_origin("/stats");
    let text = TextDocumentView::new("scene")
        .with_origin("/")
        .with_contents(["+ /"]);
    let mut time = TimePanel::new()
        .with_timeline(TIMELINE_STEP)
        .with_play_state(PlayState::Following);
    if let Some(fps) = fps.filter(|f| f.is_finite() && *f > 0.0) {
        time = time.with_fps(fps);
    }
    Blueprint::new(
        Horizontal::new([
            view_2d.into(),
            Vertical::new([energy.into(), stats.into(), text.into()])
                .with_row_shares([3.0, 1.5, 1.5])
                .into(),
        ])
        .with_column_shares([3.0, 2.0]),
    )
    .with_time_panel(time)
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
}

/// The automatic arrow scale (Rerun cannot rescale arrows in the viewer): chosen at the first
/// frame with a non-zero maximum `max` so that the longest arrow is half the mean body radius
/// `size`, then kept while the longest arrow stays below two radii, else reset so that it is one
/// radius (arrows never grow past two radii; the scale only decreases). Returns the new scale.
/// The scale of every frame is logged as `scales/velocity` and `scales/force`.
pub fn auto_scale(current: Option<f64>, max: f64, size: f64) -> Option<f64> {
    if !(max > 0.0 && max.is_finite()) {
        return current;
    }
    match current {
        None => Some(0.5 * size / max),
        Some(s) if s * max > 2.0 * size => Some(size / max),
        keep => keep,
    }
}

/// Scalar values buffered until they are sent as columns.
#[derive(Debug, Default)]
struct ScalarColumns {
    steps: Vec<i64>,
    times: Vec<f64>,
    values: [Vec<f64>; 10],
}

/// Writes a Rerun recording of a run, one [`Frame`] per snapshot.
pub struct Recorder {
    rec: RecordingStream,
    path: PathBuf,
    info: SceneInfo,
    options: RecordOptions,
    /// Non-fixed bodies drawn as strips, input order.
    strip_bodies: Vec<usize>,
    /// Non-fixed disks, input order.
    disk_bodies: Vec<usize>,
    /// Points of all strips.
    strip_points: usize,
    mean_size: f64,
    velocity_scale: Option<f64>,
    force_scale: Option<f64>,
    scalars: ScalarColumns,
    frames: u64,
    last_step: u64,
    log_time: Duration,
    buffer: FrameBuffer,
    finished: bool,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("bodies", &self.info.len())
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

fn ser_err(e: impl std::fmt::Display) -> RecordError {
    RecordError::Serialize(e.to_string())
}

fn vec2_field() -> Arc<Field> {
    Arc::new(Field::new("item", DataType::Float32, false))
}

/// A `FixedSizeList<Float32, 2>` array (Rerun's `Vec2D`) owning `flat` (x0, y0, x1, y1, ...).
fn vec2_array(flat: Vec<f32>) -> FixedSizeListArray {
    FixedSizeListArray::new(vec2_field(), 2, Arc::new(Float32Array::from(flat)), None)
}

/// A `List<Vec2D>` array (Rerun's `LineStrip2D`): strip k = points offsets[k]..offsets[k+1].
fn strips_array(flat: Vec<f32>, offsets: Vec<i32>) -> ListArray {
    let field = Arc::new(Field::new(
        "item",
        DataType::FixedSizeList(vec2_field(), 2),
        false,
    ));
    ListArray::new(
        field,
        OffsetBuffer::new(ScalarBuffer::from(offsets)),
        Arc::new(vec2_array(flat)),
        None,
    )
}

fn batch(
    array: impl rerun::external::arrow::array::Array + 'static,
    d: ComponentDescriptor,
) -> SerializedComponentBatch {
    SerializedComponentBatch::new(Arc::new(array) as ArrayRef, d)
}

fn type_color(t: u32) -> u32 {
    TYPE_COLORS[(t.max(1) as usize - 1) % TYPE_COLORS.len()]
}

fn strip_radius(rr: f64) -> f32 {
    if rr > 0.0 {
        rr as f32
    } else {
        SHARP_RADIUS_UI
    }
}

/// Appends the space-frame core outline of body `k` (closed for 3+ vertices) to `flat`.
#[inline]
fn push_outline(
    flat: &mut Vec<f32>,
    shape: &crate::kernel::RoundedPolygon,
    s: &crate::kernel::BodyState,
) {
    let (sn, cs) = s.theta.sin_cos();
    let (cx, cy) = (s.center.x, s.center.y);
    for v in &shape.vertices {
        flat.push((cx + cs * v.x - sn * v.y) as f32);
        flat.push((cy + sn * v.x + cs * v.y) as f32);
    }
    if shape.vertices.len() >= 3 {
        let v = shape.vertices[0];
        flat.push((cx + cs * v.x - sn * v.y) as f32);
        flat.push((cy + sn * v.x + cs * v.y) as f32);
    }
}

fn strip_len(shape: &crate::kernel::RoundedPolygon) -> usize {
    let n = shape.vertices.len();
    if n >= 3 {
        n + 1
    } else {
        n
    }
}

impl Recorder {
    /// Creates `path` (and its parent directory) and writes the static part: blueprint, scene
    /// text, walls, colours and radii. `app_id` is Rerun's application id.
    pub fn create(
        path: impl AsRef<Path>,
        app_id: &str,
        info: &SceneInfo,
    ) -> Result<Self, RecordError> {
        Self::create_with(path, app_id, info, RecordOptions::default())
    }

    /// [`Self::create`] with options.
    pub fn create_with(
        path: impl AsRef<Path>,
        app_id: &str,
        info: &SceneInfo,
        options: RecordOptions,
    ) -> Result<Self, RecordError> {
        let path = path.as_ref().to_path_buf();
        let n = info.len();
        if info.body_types.len() != n || info.fixed.len() != n {
            return Err(RecordError::Invalid(format!(
                "scene info: {} shapes, {} types, {} fixed flags",
                n,
                info.body_types.len(),
                info.fixed.len()
            )));
        }
        for (what, v) in [
            ("velocity_scale", options.velocity_scale),
            ("force_scale", options.force_scale),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(RecordError::Invalid(format!(
                        "{what} must be finite, got {v}"
                    )));
                }
            }
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| RecordError::Io {
                path: dir.display().to_string(),
                source,
            })?;
        }
        let app = rerun::ApplicationId::try_new(app_id)
            .map_err(|e| RecordError::Invalid(format!("application id {app_id:?}: {e}")))?;
        // Few, large chunks: per-chunk overhead (schema, row ids) would otherwise dominate the
        // file of a small scene (measured: 12 kB per frame for 35 bodies with the 200 ms tick).
        let batcher = rerun::log::ChunkBatcherConfig {
            flush_tick: Duration::from_secs(10),
            ..rerun::log::ChunkBatcherConfig::DEFAULT
        };
        let mut builder = RecordingStreamBuilder::new(app).batcher_config(batcher);
        if options.blueprint {
            builder = builder.with_blueprint(blueprint(options.playback_fps));
        }
        let rec = builder.save(&path).map_err(|source| RecordError::Create {
            path: path.display().to_string(),
            source,
        })?;
        // No wall-clock `log_time` timeline: recordings are deterministic and smaller.
        rec.set_log_time_enabled(false);
        let mut strip_bodies = Vec::new();
        let mut disk_bodies = Vec::new();
        let mut strip_points = 0;
        for (k, shape) in info.shapes.iter().enumerate() {
            if info.fixed[k] {
                continue;
            }
            if shape.is_disk() {
                disk_bodies.push(k);
            } else {
                strip_bodies.push(k);
                strip_points += strip_len(shape);
            }
        }
        let mean_size = if n == 0 {
            1.0
        } else {
            info.shapes.iter().map(|s| s.bounding_radius()).sum::<f64>() / n as f64
        };
        let mut me = Self {
            rec,
            path,
            info: info.clone(),
            options,
            strip_bodies,
            disk_bodies,
            strip_points,
            mean_size: if mean_size > 0.0 && mean_size.is_finite() {
                mean_size
            } else {
                1.0
            },
            velocity_scale: options.velocity_scale,
            force_scale: options.force_scale,
            scalars: ScalarColumns::default(),
            frames: 0,
            last_step: 0,
            log_time: Duration::ZERO,
            buffer: FrameBuffer::default(),
            finished: false,
        };
        me.log_static()?;
        Ok(me)
    }

    fn log_static(&mut self) -> Result<(), RecordError> {
        self.log_text()?;
        let info = &self.info;
        let rec = &self.rec;
        // Rerun's 2D view draws y downwards (rerun#1387): flip the drawn entities, not the data.
        for parent in ["bodies", "contacts", "walls"] {
            rec.log_static(
                parent,
                &rerun::archetypes::Transform3D::from_scale([1.0, -1.0, 1.0]),
            )?;
        }
        // Moving bodies: colours and radii never change, so they are static.
        let strip_colors: Vec<u32> = self
            .strip_bodies
            .iter()
            .map(|&k| type_color(info.body_types[k]))
            .collect();
        let strip_radii: Vec<f32> = self
            .strip_bodies
            .iter()
            .map(|&k| strip_radius(info.shapes[k].rounded_radius))
            .collect();
        if !self.strip_bodies.is_empty() {
            rec.log_static(
                ENTITY_OUTLINES,
                &[
                    batch(
                        UInt32Array::from(strip_colors),
                        LineStrips2D::descriptor_colors(),
                    ),
                    batch(
                        Float32Array::from(strip_radii),
                        LineStrips2D::descriptor_radii(),
                    ),
                ],
            )?;
        }
        if !self.disk_bodies.is_empty() {
            let colors: Vec<u32> = self
                .disk_bodies
                .iter()
                .map(|&k| type_color(info.body_types[k]))
                .collect();
            let radii: Vec<f32> = self
                .disk_bodies
                .iter()
                .map(|&k| {
                    let r = info.shapes[k].rounded_radius;
                    if r > 0.0 {
                        r as f32
                    } else {
                        CENTER_RADIUS_UI
                    }
                })
                .collect();
            rec.log_static(
                ENTITY_DISKS,
                &[
                    batch(UInt32Array::from(colors), Points2D::descriptor_colors()),
                    batch(Float32Array::from(radii), Points2D::descriptor_radii()),
                ],
            )?;
        }
        let center_colors: Vec<u32> = (0..info.len())
            .map(|k| {
                if info.fixed[k] {
                    WALL_COLOR
                } else {
                    0x20_20_20_FF
                }
            })
            .collect();
        rec.log_static(
            ENTITY_CENTERS,
            &[
                batch(
                    UInt32Array::from(center_colors),
                    Points2D::descriptor_colors(),
                ),
                batch(
                    Float32Array::from(vec![CENTER_RADIUS_UI]),
                    Points2D::descriptor_radii(),
                ),
            ],
        )?;
        if self.options.velocities {
            rec.log_static(
                ENTITY_VELOCITIES,
                &[
                    batch(
                        UInt32Array::from(vec![VELOCITY_COLOR]),
                        Arrows2D::descriptor_colors(),
                    ),
                    batch(
                        Float32Array::from(vec![35.0f32]),
                        Arrows2D::descriptor_draw_order(),
                    ),
                ],
            )?;
        }
        if self.options.contacts {
            // Above the outlines (LineStrips2D draw at 20 by default).
            rec.log_static(
                ENTITY_CONTACT_FORCES,
                &[batch(
                    Float32Array::from(vec![40.0f32]),
                    Arrows2D::descriptor_draw_order(),
                )],
            )?;
        }
        // Series names and colours. (Walls are logged, static, with the first frame: their pose
        // is not known before.)
        for &(entity, name, color) in SERIES.iter() {
            rec.log_static(
                entity,
                &SeriesLines::new()
                    .with_names([name])
                    .with_colors([rerun::components::Color::from_u32(color)]),
            )?;
        }
        Ok(())
    }

    fn log_walls(&self, frame: &Frame) -> Result<(), RecordError> {
        let info = &self.info;
        let (mut flat, mut offsets, mut radii, mut disks, mut disk_radii) =
            (Vec::new(), vec![0i32], Vec::new(), Vec::new(), Vec::new());
        for (k, s) in frame.bodies.iter().enumerate() {
            if !info.fixed[k] {
                continue;
            }
            let shape = &info.shapes[k];
            if shape.is_disk() {
                disks.push(s.center.x as f32);
                disks.push(s.center.y as f32);
                disk_radii.push(if shape.rounded_radius > 0.0 {
                    shape.rounded_radius as f32
                } else {
                    CENTER_RADIUS_UI
                });
            } else {
                push_outline(&mut flat, shape, s);
                offsets.push((flat.len() / 2) as i32);
                radii.push(strip_radius(shape.rounded_radius));
            }
        }
        if radii.is_empty() && disks.is_empty() {
            return Ok(());
        }
        if !radii.is_empty() {
            self.rec.log_static(
                ENTITY_WALLS,
                &[
                    batch(
                        strips_array(flat, offsets),
                        LineStrips2D::descriptor_strips(),
                    ),
                    batch(Float32Array::from(radii), LineStrips2D::descriptor_radii()),
                    batch(
                        UInt32Array::from(vec![WALL_COLOR]),
                        LineStrips2D::descriptor_colors(),
                    ),
                ],
            )?;
        }
        if !disks.is_empty() {
            self.rec.log_static(
                ENTITY_WALL_DISKS,
                &[
                    batch(vec2_array(disks), Points2D::descriptor_positions()),
                    batch(Float32Array::from(disk_radii), Points2D::descriptor_radii()),
                    batch(
                        UInt32Array::from(vec![WALL_COLOR]),
                        Points2D::descriptor_colors(),
                    ),
                ],
            )?;
        }
        Ok(())
    }

    /// The root text document: the scene description and how it is drawn.
    fn log_text(&self) -> Result<(), RecordError> {
        let info = &self.info;
        let mut text = info.description.clone();
        if text.trim().is_empty() {
            text = format!("# rapier-dem\n\n{} bodies, dt = {}\n", info.len(), info.dt);
        }
        let fmt = |s: Option<f64>, e: &str| {
            s.map_or(format!("the automatic scale of `{e}`"), |s| {
                format!("{s:.4e}")
            })
        };
        text.push_str(&format!(
            "\n## Drawing\n\n- y is drawn upwards (the 2D entities carry a y-flip transform)\n\
             - outlines: the core polygon, line radius = rounded radius; disks filled; walls grey\n\
             - velocity arrow = velocity × {}\n- contact arrow = force on the first body × {}, from the \
             contact point; orange = repulsive overlap (separation < 0), blue = cohesive zone \
             (separation ≥ 0)\n",
            fmt(self.options.velocity_scale, ENTITY_VELOCITY_SCALE),
            fmt(self.options.force_scale, ENTITY_FORCE_SCALE)
        ));
        self.rec.log_static(
            "/",
            &TextDocument::new(text).with_media_type(rerun::components::MediaType::markdown()),
        )?;
        Ok(())
    }

    /// Logs one snapshot at `frame.step` / `frame.time`. The frame must have one state per body
    /// of the scene, in input order; every number must be finite.
    pub fn log(&mut self, frame: &Frame) -> Result<(), RecordError> {
        let start = Instant::now();
        let n = self.info.len();
        let step = frame.step;
        if frame.bodies.len() != n {
            return Err(RecordError::BodyCount {
                step,
                expected: n,
                got: frame.bodies.len(),
            });
        }
        let energies = [
            ("kinetic_translational", frame.kinetic_translational),
            ("kinetic_rotational", frame.kinetic_rotational),
            ("pair_energy", frame.pair_energy),
            ("time", frame.time),
        ];
        for (what, v) in energies {
            if !v.is_finite() {
                return Err(RecordError::NonFinite {
                    step,
                    what: what.into(),
                });
            }
        }
        let (mut vmax, mut centers) = (0.0f64, Vec::with_capacity(2 * n));
        for (k, s) in frame.bodies.iter().enumerate() {
            let ok = s.center.x.is_finite()
                && s.center.y.is_finite()
                && s.theta.is_finite()
                && s.velocity.x.is_finite()
                && s.velocity.y.is_finite()
                && s.omega.is_finite();
            if !ok {
                return Err(RecordError::NonFinite {
                    step,
                    what: format!("state of body {k}"),
                });
            }
            centers.push(s.center.x as f32);
            centers.push(s.center.y as f32);
            if !self.info.fixed[k] {
                vmax = vmax.max(s.velocity.norm_squared());
            }
        }
        let vmax = vmax.sqrt();
        if self.frames == 0 {
            self.log_walls(frame)?;
        }

        self.rec.set_time_sequence(TIMELINE_STEP, step as i64);
        self.rec.set_duration_secs(TIMELINE_TIME, frame.time);

        // Centres (and the velocity origins, sharing the same Arrow buffer).
        let centers = vec2_array(centers);
        self.rec.log(
            ENTITY_CENTERS,
            &[batch(centers.clone(), Points2D::descriptor_positions())],
        )?;
        if self.options.velocities {
            if self.options.velocity_scale.is_none() {
                self.velocity_scale = auto_scale(self.velocity_scale, vmax, self.mean_size);
            }
            let scale = self.velocity_scale.unwrap_or(1.0);
            let mut vectors = Vec::with_capacity(2 * n);
            for s in frame.bodies {
                vectors.push((s.velocity.x * scale) as f32);
                vectors.push((s.velocity.y * scale) as f32);
            }
            self.rec.log(
                ENTITY_VELOCITIES,
                &[
                    batch(centers, Arrows2D::descriptor_origins()),
                    batch(vec2_array(vectors), Arrows2D::descriptor_vectors()),
                ],
            )?;
        }
        // Outlines of the moving polygons and rods.
        if !self.strip_bodies.is_empty() {
            let mut flat = Vec::with_capacity(2 * self.strip_points);
            let mut offsets = Vec::with_capacity(self.strip_bodies.len() + 1);
            offsets.push(0i32);
            for &k in &self.strip_bodies {
                push_outline(&mut flat, &self.info.shapes[k], &frame.bodies[k]);
                offsets.push((flat.len() / 2) as i32);
            }
            self.rec.log(
                ENTITY_OUTLINES,
                &[batch(
                    strips_array(flat, offsets),
                    LineStrips2D::descriptor_strips(),
                )],
            )?;
        }
        if !self.disk_bodies.is_empty() {
            let mut flat = Vec::with_capacity(2 * self.disk_bodies.len());
            for &k in &self.disk_bodies {
                flat.push(frame.bodies[k].center.x as f32);
                flat.push(frame.bodies[k].center.y as f32);
            }
            self.rec.log(
                ENTITY_DISKS,
                &[batch(vec2_array(flat), Points2D::descriptor_positions())],
            )?;
        }
        // Contacts: always logged (possibly empty) so that old contacts do not linger.
        if self.options.contacts {
            if self.options.force_scale.is_none() {
                let fmax = frame
                    .contacts
                    .iter()
                    .filter(|c| c.applied)
                    .map(|c| (c.force_normal + c.force_tangential).norm())
                    .fold(0.0, f64::max);
                self.force_scale = auto_scale(self.force_scale, fmax, self.mean_size);
            }
            let scale = self.force_scale.unwrap_or(1.0);
            let m = frame.contacts.iter().filter(|c| c.applied).count();
            let (mut points, mut vectors, mut colors) = (
                Vec::with_capacity(2 * m),
                Vec::with_capacity(2 * m),
                Vec::with_capacity(m),
            );
            for c in frame.contacts.iter().filter(|c| c.applied) {
                let rr = |k: usize| self.info.shapes.get(k).map_or(0.0, |s| s.rounded_radius);
                let d = c.point_b - c.point_a;
                let dist = d.norm();
                let p = if dist > 0.0 {
                    let u = d / dist;
                    let pa = c.point_a + u * rr(c.body_a);
                    let pb = c.point_b - u * rr(c.body_b);
                    (pa + pb) * 0.5
                } else {
                    c.point_a
                };
                let f = (c.force_normal + c.force_tangential) * scale;
                points.push(p.x as f32);
                points.push(p.y as f32);
                vectors.push(f.x as f32);
                vectors.push(f.y as f32);
                colors.push(if c.separation < 0.0 {
                    REPULSIVE_COLOR
                } else {
                    COHESIVE_COLOR
                });
            }
            let points = vec2_array(points);
            let colors = UInt32Array::from(colors);
            self.rec.log(
                ENTITY_CONTACT_FORCES,
                &[
                    batch(points, Arrows2D::descriptor_origins()),
                    batch(vec2_array(vectors), Arrows2D::descriptor_vectors()),
                    batch(colors, Arrows2D::descriptor_colors()),
                ],
            )?;
        }
        // Scalars, sent in columns.
        let s = &mut self.scalars;
        s.steps.push(step as i64);
        s.times.push(frame.time);
        let values = [
            frame.kinetic_translational,
            frame.kinetic_rotational,
            frame.pair_energy,
            frame.total_energy(),
            frame.work_ja,
            frame.work_diss,
            frame.num_contacts() as f64,
            frame.max_overlap(),
            self.velocity_scale.unwrap_or(1.0),
            self.force_scale.unwrap_or(1.0),
        ];
        for (buf, v) in s.values.iter_mut().zip(values) {
            buf.push(v);
        }
        if s.steps.len() >= SCALAR_FLUSH_FRAMES {
            self.flush_scalars()?;
        }
        self.frames += 1;
        self.last_step = step;
        self.log_time += start.elapsed();
        Ok(())
    }

    fn flush_scalars(&mut self) -> Result<(), RecordError> {
        let s = &mut self.scalars;
        if s.steps.is_empty() {
            return Ok(());
        }
        for (buf, &(entity, _, _)) in s.values.iter_mut().zip(SERIES.iter()) {
            let columns = Scalars::new(buf.drain(..))
                .columns_of_unit_batches()
                .map_err(ser_err)?;
            self.rec.send_columns(
                entity,
                [
                    TimeColumn::new_sequence(TIMELINE_STEP, s.steps.iter().copied()),
                    TimeColumn::new_duration_secs(TIMELINE_TIME, s.times.iter().copied()),
                ],
                columns,
            )?;
        }
        s.steps.clear();
        s.times.clear();
        Ok(())
    }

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

    /// Frames logged so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Wall time spent in [`Self::log`] so far.
    pub fn log_time(&self) -> Duration {
        self.log_time
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The underlying Rerun stream (to log more entities of your own).
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Sends the buffered scalars, flushes the file and closes it.
    pub fn finish(mut self) -> Result<RecordSummary, RecordError> {
        self.finished = true;
        self.flush_scalars()?;
        let path = self.path.display().to_string();
        self.rec.flush_blocking().map_err(|e| RecordError::Flush {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let summary = RecordSummary {
            path: path.clone(),
            frames: self.frames,
            last_step: self.last_step,
            bytes: 0,
            log_seconds: self.log_time.as_secs_f64(),
        };
        // Dropping the last handle closes the file sink (and writes its footer).
        drop(self);
        let bytes = std::fs::metadata(&path)
            .map(|m| m.len())
            .map_err(|e| RecordError::Flush {
                path: path.clone(),
                message: e.to_string(),
            })?;
        Ok(RecordSummary { bytes, ..summary })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if !self.finished {
            // Best effort: a recorder dropped without `finish` still writes its scalars.
            let _ = self.flush_scalars();
            let _ = self.rec.flush_blocking();
        }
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
                info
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

/// Settings of [`record_scene`].
#[derive(Debug, Clone)]
pub struct RecordRun {
    /// Integrator.
    pub engine: Engine,
    /// Output file.
    pub out: PathBuf,
    /// Log every this many steps (≥ 1; `None`: the scene's `snapshot_every`).
    pub every: Option<u64>,
    /// Rerun application id.
    pub app_id: String,
    /// Title of the scene text document.
    pub title: String,
    /// Show a progress bar on stderr (only if stderr is a terminal).
    pub progress: bool,
    /// Recorder options.
    pub options: RecordOptions,
}

impl RecordRun {
    /// Kernel engine, `every` = the scene's snapshot interval, progress bar on.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            engine: Engine::Kernel,
            out: out.into(),
            every: None,
            app_id: "rapier-dem".into(),
            title: "rapier-dem scene".into(),
            progress: true,
            options: RecordOptions::default(),
        }
    }
}

fn progress_bar(steps: u64, enabled: bool) -> indicatif::ProgressBar {
    if !(enabled && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(steps);
    let style = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({per_sec}, eta {eta})",
    );
    if let Ok(style) = style {
        bar.set_style(style);
    }
    bar
}

/// The kernel simulation of `run --engine kernel` (Richardson rotation), recording contacts.
fn kernel_simulation(scene: &Scene, dt: f64, contacts: bool) -> Simulation {
    let mut field = scene.force_field(scene.default_skin());
    field.record_contacts = contacts;
    Simulation::new(
        scene.bodies.clone(),
        &scene.states,
        field,
        dt,
        scene.gravity,
        RotationRule::Richardson,
    )
}

/// Runs a scene as `rapier-dem run` does and records step 0, every `every` steps and the last
/// step. The body centres are `bodies/centers`, one instance per body in input order.
pub fn record_scene(
    scene: &Scene,
    spec: RunSpec,
    run: &RecordRun,
) -> Result<RecordSummary, RecordError> {
    let every = run.every.unwrap_or(spec.snapshot_every);
    if every < 1 {
        return Err(RecordError::Invalid(format!(
            "--every must be >= 1, got {every}"
        )));
    }
    engine_available(run.engine)?;
    let info = SceneInfo::from_scene(scene, spec.dt, &run.title);
    let options = RecordOptions {
        playback_fps: run.options.playback_fps.or(Some(30.0 * every as f64)),
        ..run.options
    };
    let mut rec = Recorder::create_with(&run.out, &run.app_id, &info, options)?;
    let bar = progress_bar(spec.steps, run.progress);
    let logged = |n: u64| n % every == 0 || n == spec.steps;
    match run.engine {
        Engine::Kernel => {
            let mut sim = kernel_simulation(scene, spec.dt, run.options.contacts);
            rec.log_simulation(&sim)?;
            for n in 1..=spec.steps {
                // Contact records only for the force evaluations that are logged (the forces
                // are the same either way; collecting records costs time).
                sim.field.record_contacts = run.options.contacts && logged(n);
                sim.step();
                if logged(n) {
                    rec.log_simulation(&sim)?;
                }
                bar.inc(1);
            }
        }
        Engine::Rapier => record_rapier_f64(scene, spec, &mut rec, &bar, &logged)?,
        Engine::RapierF32 => record_rapier_f32(scene, spec, &mut rec, &bar, &logged)?,
    }
    bar.finish_and_clear();
    rec.finish()
}

macro_rules! rapier_runner {
    ($feature:literal, $name:ident, $module:ident, $fill:ident, $engine:literal) => {
        #[cfg(feature = $feature)]
        fn $name(
            scene: &Scene,
            spec: RunSpec,
            rec: &mut Recorder,
            bar: &indicatif::ProgressBar,
            logged: &dyn Fn(u64) -> bool,
        ) -> Result<(), RecordError> {
            use crate::rapier::DemSettings;
            let settings = DemSettings {
                record_contacts: rec.options.contacts,
                ..DemSettings::default()
            };
            let engine = |e: crate::rapier::DemError| {
                RecordError::Engine(format!("engine {}: {e}", $engine))
            };
            let mut world = crate::rapier::$module::SceneWorld::new(scene, spec.dt, settings)
                .map_err(engine)?;
            let mut buf = FrameBuffer::default();
            let mut log = |world: &mut crate::rapier::$module::SceneWorld, rec: &mut Recorder| {
                let (g, dt) = (world.gravity, world.params.dt);
                buf.$fill(&mut world.stage, &world.bodies, g, dt)
                    .map_err(engine)?;
                // Kinetic energy from the scene's bodies (walls by the scene's flag).
                buf.compute_kinetic(&scene.bodies);
                rec.log(&buf.frame())
            };
            // Frame 0 is the state as given, as `run` reports it (exact also in f32, whose
            // Rapier state is rounded): the kernel's view of the scene before any step.
            rec.log_simulation(&kernel_simulation(scene, spec.dt, rec.options.contacts))?;
            for n in 1..=spec.steps {
                world.step().map_err(engine)?;
                if logged(n) {
                    log(&mut world, rec)?;
                }
                bar.inc(1);
            }
            Ok(())
        }

        #[cfg(not(feature = $feature))]
        fn $name(
            _: &Scene,
            _: RunSpec,
            _: &mut Recorder,
            _: &indicatif::ProgressBar,
            _: &dyn Fn(u64) -> bool,
        ) -> Result<(), RecordError> {
            Err(RecordError::Engine(format!(
                "engine {} is not available in this build (build with feature {})",
                $engine, $feature
            )))
        }
    };
}

rapier_runner!(
    "f64",
    record_rapier_f64,
    f64,
    fill_from_rapier_f64,
    "rapier"
);
rapier_runner!(
    "f32",
    record_rapier_f32,
    f32,
    fill_from_rapier_f32,
    "rapier-f32"
);

/// Whether an engine is compiled in (checked before the output file is created).
fn engine_available(engine: Engine) -> Result<(), RecordError> {
    let missing = match engine {
        Engine::Kernel => None,
        Engine::Rapier => (!cfg!(feature = "f64")).then_some(("rapier", "f64")),
        Engine::RapierF32 => (!cfg!(feature = "f32")).then_some(("rapier-f32", "f32")),
    };
    match missing {
        None => Ok(()),
        Some((name, feature)) => Err(RecordError::Engine(format!(
            "engine {name} is not available in this build (build with feature {feature})"
        ))),
    }
}

/// Reads a scene file, runs it and records it (the `record` verb).
pub fn record_scene_file(path: &str, run: &RecordRun) -> Result<RecordSummary, RecordError> {
    let scene = Scene::from_path(path)?;
    let spec = scene.run_spec(path)?;
    let title = if run.title == RecordRun::new("").title {
        format!("rapier-dem scene `{path}`")
    } else {
        run.title.clone()
    };
    record_scene(
        &scene,
        spec,
        &RecordRun {
            title,
            ..run.clone()
        },
    )
}

/// Values by entity path, then by step.
pub type ByEntityStep<T> = BTreeMap<String, BTreeMap<i64, T>>;

/// The content of a recording as read back by Rerun's own decoder (`re_log_encoding`): every
/// `Points2D` position column and every `Scalars` series of the recording store, by step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordingContents {
    /// Entity paths of the recording store (with a leading `/`).
    pub entities: BTreeSet<String>,
    /// Temporal `Points2D` positions: entity → step → positions.
    pub points: ByEntityStep<Vec<[f32; 2]>>,
    /// `Scalars`: entity → step → value.
    pub scalars: ByEntityStep<f64>,
    /// `LineStrips2D` strips: entity → step → strips (points).
    pub strips: ByEntityStep<Vec<Vec<[f32; 2]>>>,
    /// Static `TextDocument`s: entity → text.
    pub texts: BTreeMap<String, String>,
    /// `sim_time` (ns) of each step.
    pub sim_time_ns: BTreeMap<i64, i64>,
    /// Whether the file holds a blueprint store.
    pub has_blueprint: bool,
}

fn entity_key(entity: &str) -> String {
    if entity.starts_with('/') {
        entity.to_string()
    } else {
        format!("/{entity}")
    }
}

impl RecordingContents {
    /// Body centres (`bodies/centers`) at `step`.
    pub fn centers(&self, step: i64) -> Option<&[[f32; 2]]> {
        self.points
            .get(&entity_key(ENTITY_CENTERS))?
            .get(&step)
            .map(|v| &v[..])
    }

    /// Value of a scalar series at `step`.
    pub fn scalar(&self, entity: &str, step: i64) -> Option<f64> {
        self.scalars.get(&entity_key(entity))?.get(&step).copied()
    }

    /// Steps at which `bodies/centers` was logged.
    pub fn steps(&self) -> Vec<i64> {
        self.points
            .get(&entity_key(ENTITY_CENTERS))
            .map_or_else(Vec::new, |m| m.keys().copied().collect())
    }
}

/// Reads a `.rrd` file back with Rerun's decoder (the recording store; blueprints are noted).
pub fn read_recording(path: impl AsRef<Path>) -> Result<RecordingContents, RecordError> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    let path = path.as_ref();
    let err = |message: String| RecordError::Read {
        path: path.display().to_string(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let step_tl: rerun::TimelineName = TIMELINE_STEP.into();
    let time_tl: rerun::TimelineName = TIMELINE_TIME.into();
    let positions = Points2D::descriptor_positions().component;
    let scalars = Scalars::descriptor_scalars().component;
    let strips = LineStrips2D::descriptor_strips().component;
    let text = TextDocument::descriptor_text().component;
    let mut out = RecordingContents::default();
    for msg in DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.map_err(|e| err(e.to_string()))?;
        let LogMsg::ArrowMsg(store, arrow) = msg else {
            continue;
        };
        if store.is_blueprint() {
            out.has_blueprint = true;
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| err(e.to_string()))?;
        let entity = chunk.entity_path().to_string();
        out.entities.insert(entity.clone());
        if chunk.is_static() {
            for s in chunk.iter_slices::<String>(text) {
                if let Some(t) = s.first() {
                    out.texts.insert(entity.clone(), t.to_string());
                }
            }
            continue;
        }
        if let (Some(st), Some(tt)) = (
            chunk.timelines().get(&step_tl),
            chunk.timelines().get(&time_tl),
        ) {
            for (s, t) in st.times().zip(tt.times()) {
                out.sim_time_ns.insert(s.as_i64(), t.as_i64());
            }
        }
        let rows = chunk
            .iter_component_indices(step_tl, positions)
            .zip(chunk.iter_slices::<[f32; 2]>(positions));
        for ((t, _), p) in rows {
            out.points
                .entry(entity.clone())
                .or_default()
                .insert(t.as_i64(), p.to_vec());
        }
        let rows = chunk
            .iter_component_indices(step_tl, scalars)
            .zip(chunk.iter_slices::<f64>(scalars));
        for ((t, _), v) in rows {
            if let Some(&v) = v.first() {
                out.scalars
                    .entry(entity.clone())
                    .or_default()
                    .insert(t.as_i64(), v);
            }
        }
        let rows = chunk
            .iter_component_indices(step_tl, strips)
            .zip(chunk.iter_slices::<&[[f32; 2]]>(strips));
        for ((t, _), s) in rows {
            let s: Vec<Vec<[f32; 2]>> = s.iter().map(|strip| strip.to_vec()).collect();
            out.strips
                .entry(entity.clone())
                .or_default()
                .insert(t.as_i64(), s);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rerun::external::arrow::array::Array as _;
    use rerun::Loggable as _;

    #[test]
    fn arrow_types_match_rerun() {
        assert_eq!(
            strips_array(vec![0.0; 4], vec![0, 2]).data_type(),
            &rerun::components::LineStrip2D::arrow_datatype()
        );
        assert_eq!(
            vec2_array(vec![0.0; 4]).data_type(),
            &rerun::components::Position2D::arrow_datatype()
        );
        assert_eq!(
            vec2_array(vec![0.0; 4]).data_type(),
            &rerun::components::Vector2D::arrow_datatype()
        );
    }
}
