//! Rerun `.rrd` recordings of DEM runs (feature `rerun`, Rerun SDK 0.36.3).
//!
//! A [`Recorder`] is fed plain [`Frame`](crate::record::Frame)s, so kernel and Rapier runs record alike:
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use rapier_dem::record::{rerun::Recorder, SceneInfo};
//! # let mut sim: rapier_dem::kernel::Simulation = todo!();
//! sim.field.record_contacts = true; // contacts of the next evaluations
//! let info = SceneInfo::from_bodies(&sim.bodies, sim.dt, "my scene");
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
//! `_f32`); a whole scene file: `rapier_dem::app::record::record_scene` (the `record` verb).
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
//! | `walls/box` | `LineStrips2D` | static | the periodic box, if any (dashed grey outline) |
//! | `bodies/images`, `bodies/disk_images` | `LineStrips2D`, `Points2D` | strips / positions | the images (shifted by ±L on each periodic axis) of the grains whose bounding circle crosses a periodic boundary, so that a periodic run looks continuous; colour by type, translucent |
//! | `energy/kinetic_translational`, `energy/kinetic_rotational`, `energy/pair`, `energy/total`, `energy/work_ja`, `energy/work_diss` (corrected law; 0 for `lammps-2025`) | `Scalars` | one value | one series each |
//! | `stats/contacts`, `stats/max_overlap` | `Scalars` | one value | number of applied interactions, largest overlap |
//! | `scales/velocity`, `scales/force` | `Scalars` | one value | the arrow scales of the frame ([`auto_scale`] unless set) |
//! | `bodies`, `contacts`, `walls` | `Transform3D` | static | scale (1, −1, 1): Rerun's 2D view draws y downwards, the flip draws y upwards (the logged positions are the simulation's) |
//!
//! Scalars are buffered and sent in columns (`send_columns`) every 512 frames and at
//! [`Recorder::finish`]. The default blueprint ([`blueprint`]) shows the 2D view and the energy
//! plot side by side. [`read_recording`] reads a file back with Rerun's own decoder.

mod adapters;
mod readback;
mod recorder;

pub use readback::{read_recording, read_recording_parts, ByEntityStep, RecordingContents};
pub use recorder::Recorder;

use rerun::blueprint::{
    Blueprint, Horizontal, Spatial2DView, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::RecordingStreamError;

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
/// Entity of the images of the grains that straddle a periodic boundary (outlines).
pub const ENTITY_IMAGES: &str = "bodies/images";
/// Entity of the images of the disks that straddle a periodic boundary.
pub const ENTITY_DISK_IMAGES: &str = "bodies/disk_images";
/// Entity of the periodic box (static).
pub const ENTITY_BOX: &str = "walls/box";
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
