//! Recordings in parts (crash-safe `.rrd` files): where each part of a recording lives and
//! what a resumed recording needs to go on. Plain data, no Rerun type.
//!
//! Part 0 is the file asked for (`run.rrd`), part k ≥ 1 is `run-000k.rrd` beside it. A part
//! is written as `NAME.partial` and renamed to `NAME` once Rerun has closed it (its footer
//! written), so every `.rrd` of a recording is always a whole file: a process killed while
//! recording loses the frames of its open part only.

use std::path::PathBuf;

/// The file names of a recording in parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PartNames {
    /// Part 0, the path asked for.
    pub base: PathBuf,
}

impl PartNames {
    /// The parts of the recording `base`.
    pub fn new(base: impl Into<PathBuf>) -> Self {
        Self { base: base.into() }
    }

    /// The finished name of part `k`.
    pub fn part(&self, k: u32) -> PathBuf {
        if k == 0 {
            return self.base.clone();
        }
        let stem = self
            .base
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = self
            .base
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        self.base.with_file_name(format!("{stem}-{k:04}{ext}"))
    }

    /// The name of part `k` while it is being written.
    pub fn partial(&self, k: u32) -> PathBuf {
        let mut name = self.part(k).into_os_string();
        name.push(".partial");
        PathBuf::from(name)
    }

    /// The finished parts present, in order (stops at the first missing index).
    pub fn present(&self) -> Vec<PathBuf> {
        (0..)
            .map(|k| self.part(k))
            .take_while(|p| p.exists())
            .collect()
    }

    /// Removes part `from` and every later part, finished or not (the frames after a
    /// checkpoint that a resumed run records again).
    pub fn remove_from(&self, from: u32) -> std::io::Result<()> {
        let mut k = from;
        loop {
            let (done, open) = (self.part(k), self.partial(k));
            let (a, b) = (done.exists(), open.exists());
            if !a && !b {
                return Ok(());
            }
            for (p, there) in [(done, a), (open, b)] {
                if there {
                    std::fs::remove_file(&p)?;
                }
            }
            k += 1;
        }
    }
}

/// What a recording in parts has reached, for a checkpoint: a resumed recording removes the
/// parts from `next_part` on and goes on in a new part `next_part` of the same Rerun
/// recording, with the same frame count and arrow scales.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PartsMark {
    /// Rerun recording id shared by every part (the viewer merges them into one recording).
    pub recording_id: String,
    /// The part the next frames go to (every part before it is closed).
    pub next_part: u32,
    /// Frames logged so far.
    pub frames: u64,
    /// Step of the last frame.
    pub last_step: u64,
    /// Velocity arrow scale in use.
    pub velocity_scale: Option<f64>,
    /// Force arrow scale in use.
    pub force_scale: Option<f64>,
}
