//! Reading a recording back with Rerun's own decoder.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use rerun::archetypes::{LineStrips2D, Points2D, Scalars, TextDocument};

use super::*;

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
    let mut out = RecordingContents::default();
    read_into(path.as_ref(), &mut out)?;
    Ok(out)
}

/// [`read_recording`] of a recording in parts ([`crate::record::parts`]): every finished part
/// of `base` (`base`, `base-0001`, ...), in order, read into one [`RecordingContents`]; a
/// frame logged again in a later part replaces the earlier one.
pub fn read_recording_parts(base: impl AsRef<Path>) -> Result<RecordingContents, RecordError> {
    let mut out = RecordingContents::default();
    for part in crate::record::parts::PartNames::new(base.as_ref()).present() {
        read_into(&part, &mut out)?;
    }
    Ok(out)
}

fn read_into(path: &Path, out: &mut RecordingContents) -> Result<(), RecordError> {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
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
    Ok(())
}
