//! The Rerun recorder: a `.rrd` file fed one plain `Frame` per snapshot.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::archetypes::{Arrows2D, LineStrips2D, Points2D, Scalars, SeriesLines, TextDocument};
use rerun::external::arrow::array::{
    ArrayRef, FixedSizeListArray, Float32Array, ListArray, UInt32Array,
};
use rerun::external::arrow::buffer::{OffsetBuffer, ScalarBuffer};
use rerun::external::arrow::datatypes::{DataType, Field};
use rerun::{
    ComponentDescriptor, RecordingStream, RecordingStreamBuilder, SerializedComponentBatch,
    TimeColumn,
};

use super::super::parts::{PartNames, PartsMark};
use super::super::{Frame, FrameBuffer, SceneInfo};
use super::*;

/// Scalar values buffered until they are sent as columns.
#[derive(Debug, Default)]
struct ScalarColumns {
    steps: Vec<i64>,
    times: Vec<f64>,
    values: [Vec<f64>; 10],
}

/// Writes a Rerun recording of a run, one [`Frame`] per snapshot.
pub struct Recorder {
    pub(super) rec: RecordingStream,
    pub(super) path: PathBuf,
    pub(super) info: SceneInfo,
    pub(super) options: RecordOptions,
    /// Non-fixed bodies drawn as strips, input order.
    pub(super) strip_bodies: Vec<usize>,
    /// Non-fixed disks, input order.
    pub(super) disk_bodies: Vec<usize>,
    /// Points of all strips.
    pub(super) strip_points: usize,
    pub(super) mean_size: f64,
    pub(super) velocity_scale: Option<f64>,
    pub(super) force_scale: Option<f64>,
    scalars: ScalarColumns,
    pub(super) frames: u64,
    pub(super) last_step: u64,
    pub(super) log_time: Duration,
    pub(super) buffer: FrameBuffer,
    pub(super) finished: bool,
    app_id: String,
    /// A recording in parts: its file names and open part.
    parts: Option<Parts>,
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
        Self::create_on(path.as_ref(), app_id, info, options, None)
    }

    /// [`Self::create_with`] with a given Rerun recording id (`None`: a new one).
    fn create_on(
        path: &Path,
        app_id: &str,
        info: &SceneInfo,
        options: RecordOptions,
        id: Option<&str>,
    ) -> Result<Self, RecordError> {
        let path = path.to_path_buf();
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
        rerun::ApplicationId::try_new(app_id)
            .map_err(|e| RecordError::Invalid(format!("application id {app_id:?}: {e}")))?;
        let rec = open_stream(&path, app_id, &options, id)?;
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
            app_id: app_id.to_string(),
            parts: None,
        };
        me.log_static()?;
        Ok(me)
    }

    /// A recording in parts (see [`crate::record::parts`]): `path` is part 0, written as
    /// `path.partial` until [`Self::close_part`] or [`Self::finish`] closes it. With
    /// `resume`, a recording that goes on from a checkpoint: the parts from
    /// `resume.next_part` on are removed and the frames go to a new part of the same Rerun
    /// recording, with the frame count and arrow scales of the mark.
    pub fn create_parts(
        path: impl AsRef<Path>,
        app_id: &str,
        info: &SceneInfo,
        options: RecordOptions,
        resume: Option<&PartsMark>,
    ) -> Result<Self, RecordError> {
        let names = PartNames::new(path.as_ref());
        let (id, part) = match resume {
            Some(m) => (m.recording_id.clone(), m.next_part),
            None => (fresh_recording_id(path.as_ref()), 0),
        };
        names.remove_from(part).map_err(|source| RecordError::Io {
            path: names.part(part).display().to_string(),
            source,
        })?;
        let mut me = Self::create_on(&names.partial(part), app_id, info, options, Some(&id))?;
        me.path = names.base.clone();
        me.parts = Some(Parts {
            names,
            index: part,
            recording_id: id,
        });
        if let Some(m) = resume {
            me.frames = m.frames;
            me.last_step = m.last_step;
            me.velocity_scale = m.velocity_scale;
            me.force_scale = m.force_scale;
        }
        Ok(me)
    }

    /// Closes the open part (its footer written, renamed to its `.rrd` name) and opens the
    /// next, which gets the static entities again; returns the mark of the new part (for a
    /// checkpoint). Not a recording in parts: flushes the file and returns `None`.
    pub fn close_part(&mut self) -> Result<Option<PartsMark>, RecordError> {
        self.flush_scalars()?;
        let Some(parts) = self.parts.as_mut() else {
            self.rec.flush_blocking().map_err(|e| RecordError::Flush {
                path: self.path.display().to_string(),
                message: e.to_string(),
            })?;
            return Ok(None);
        };
        let next = parts.index + 1;
        let rec = open_stream(
            &parts.names.partial(next),
            &self.app_id,
            &self.options,
            Some(&parts.recording_id),
        )?;
        let old = std::mem::replace(&mut self.rec, rec);
        let closing = parts.names.partial(parts.index);
        close_stream(old, &closing)?;
        rename(&closing, &parts.names.part(parts.index))?;
        parts.index = next;
        self.log_static()?;
        Ok(self.mark())
    }

    /// The mark of the open part (`None` for a single-file recording).
    pub fn mark(&self) -> Option<PartsMark> {
        self.parts.as_ref().map(|p| PartsMark {
            recording_id: p.recording_id.clone(),
            next_part: p.index,
            frames: self.frames,
            last_step: self.last_step,
            velocity_scale: self.velocity_scale,
            force_scale: self.force_scale,
        })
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
        if let Some(b) = info.periodic {
            let (lo, hi) = (b.lo.map(|v| v as f32), b.hi.map(|v| v as f32));
            let corners = vec![lo.x, lo.y, hi.x, lo.y, hi.x, hi.y, lo.x, hi.y, lo.x, lo.y];
            self.rec.log_static(
                ENTITY_BOX,
                &[
                    batch(
                        strips_array(corners, vec![0, 5]),
                        LineStrips2D::descriptor_strips(),
                    ),
                    batch(
                        UInt32Array::from(vec![0x90_90_90_FF]),
                        LineStrips2D::descriptor_colors(),
                    ),
                    batch(
                        Float32Array::from(vec![SHARP_RADIUS_UI]),
                        LineStrips2D::descriptor_radii(),
                    ),
                ],
            )?;
        }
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

    /// The images of the moving grains whose bounding circle crosses a periodic boundary:
    /// their outlines (or disks) shifted by ±L, logged every frame (possibly empty, so that
    /// old images do not linger).
    fn log_images(
        &self,
        pbox: &crate::kernel::PeriodicBox,
        frame: &Frame,
    ) -> Result<(), RecordError> {
        let l = pbox.length();
        let (mut flat, mut offsets, mut colors, mut radii) =
            (Vec::new(), vec![0i32], Vec::new(), Vec::new());
        let (mut disks, mut disk_colors, mut disk_radii) = (Vec::new(), Vec::new(), Vec::new());
        for (k, s) in frame.bodies.iter().enumerate() {
            if self.info.fixed[k] {
                continue;
            }
            let shape = &self.info.shapes[k];
            let r = shape.bounding_radius();
            let mut shifts = [[0i32; 2]; 2];
            let mut n_axis = [1usize; 2];
            for a in 0..2 {
                if !pbox.periodic[a] {
                    continue;
                }
                if s.center[a] - r < pbox.lo[a] {
                    shifts[a][1] = 1;
                    n_axis[a] = 2;
                } else if s.center[a] + r > pbox.hi[a] {
                    shifts[a][1] = -1;
                    n_axis[a] = 2;
                }
            }
            for ix in 0..n_axis[0] {
                for iy in 0..n_axis[1] {
                    if (ix, iy) == (0, 0) {
                        continue;
                    }
                    let off = nalgebra::Vector2::new(
                        shifts[0][ix] as f64 * l.x,
                        shifts[1][iy] as f64 * l.y,
                    );
                    let image = crate::kernel::BodyState {
                        center: s.center + off,
                        ..*s
                    };
                    let color = (type_color(self.info.body_types[k]) & 0xFFFF_FF00) | 0x80;
                    if shape.is_disk() {
                        disks.push(image.center.x as f32);
                        disks.push(image.center.y as f32);
                        disk_colors.push(color);
                        disk_radii.push(strip_radius(shape.rounded_radius));
                    } else {
                        push_outline(&mut flat, shape, &image);
                        offsets.push((flat.len() / 2) as i32);
                        colors.push(color);
                        radii.push(strip_radius(shape.rounded_radius));
                    }
                }
            }
        }
        self.rec.log(
            ENTITY_IMAGES,
            &[
                batch(
                    strips_array(flat, offsets),
                    LineStrips2D::descriptor_strips(),
                ),
                batch(UInt32Array::from(colors), LineStrips2D::descriptor_colors()),
                batch(Float32Array::from(radii), LineStrips2D::descriptor_radii()),
            ],
        )?;
        self.rec.log(
            ENTITY_DISK_IMAGES,
            &[
                batch(vec2_array(disks), Points2D::descriptor_positions()),
                batch(
                    UInt32Array::from(disk_colors),
                    Points2D::descriptor_colors(),
                ),
                batch(Float32Array::from(disk_radii), Points2D::descriptor_radii()),
            ],
        )?;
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
        if let Some(pbox) = self.info.periodic {
            self.log_images(&pbox, frame)?;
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

    /// The options the recorder was made with.
    pub fn options(&self) -> &RecordOptions {
        &self.options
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

    /// Sends the buffered scalars, flushes the file and closes it (a recording in parts: its
    /// last part, renamed to its `.rrd` name; `bytes` then counts every part).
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
        let parts = self.parts.take();
        // Dropping the last handle closes the file sink (and writes its footer).
        drop(self);
        let files = match parts {
            None => vec![PathBuf::from(&path)],
            Some(p) => {
                rename(&p.names.partial(p.index), &p.names.part(p.index))?;
                p.names.present()
            }
        };
        let mut bytes = 0;
        for f in files {
            bytes += std::fs::metadata(&f)
                .map(|m| m.len())
                .map_err(|e| RecordError::Flush {
                    path: f.display().to_string(),
                    message: e.to_string(),
                })?;
        }
        Ok(RecordSummary { bytes, ..summary })
    }
}

/// The parts of a recording in parts.
#[derive(Debug)]
pub(super) struct Parts {
    names: PartNames,
    /// The open part.
    index: u32,
    recording_id: String,
}

/// A Rerun file stream on `path` (application `app_id`, recording `id` or a new one).
fn open_stream(
    path: &Path,
    app_id: &str,
    options: &RecordOptions,
    id: Option<&str>,
) -> Result<RecordingStream, RecordError> {
    let app = rerun::ApplicationId::try_new(app_id)
        .map_err(|e| RecordError::Invalid(format!("application id {app_id:?}: {e}")))?;
    // Few, large chunks: per-chunk overhead (schema, row ids) would otherwise dominate the
    // file of a small scene (measured: 12 kB per frame for 35 bodies with the 200 ms tick).
    let batcher = rerun::log::ChunkBatcherConfig {
        flush_tick: Duration::from_secs(10),
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    };
    let mut builder = RecordingStreamBuilder::new(app).batcher_config(batcher);
    if let Some(id) = id {
        builder = builder.recording_id(id);
    }
    if options.blueprint {
        builder = builder.with_blueprint(blueprint(options.playback_fps));
    }
    let rec = builder.save(path).map_err(|source| RecordError::Create {
        path: path.display().to_string(),
        source,
    })?;
    // No wall-clock `log_time` timeline: recordings are deterministic and smaller.
    rec.set_log_time_enabled(false);
    Ok(rec)
}

/// Flushes and closes a stream: dropping the last handle joins the file sink's writer, which
/// writes the footer.
fn close_stream(rec: RecordingStream, path: &Path) -> Result<(), RecordError> {
    rec.flush_blocking().map_err(|e| RecordError::Flush {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    drop(rec);
    Ok(())
}

fn rename(from: &Path, to: &Path) -> Result<(), RecordError> {
    std::fs::rename(from, to).map_err(|e| RecordError::Flush {
        path: from.display().to_string(),
        message: format!("cannot rename to {}: {e}", to.display()),
    })
}

/// A recording id for a new recording in parts, unique per path and moment.
fn fresh_recording_id(path: &Path) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in path
        .to_string_lossy()
        .bytes()
        .chain(nanos.to_le_bytes())
        .chain(std::process::id().to_le_bytes())
    {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    format!("rapier-dem-{h:016x}")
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
