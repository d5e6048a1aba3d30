//! Checkpoint files of `run` and `record`: the whole state of an interrupted run, written
//! atomically, from which `--resume` goes on to print (or record) exactly what the
//! uninterrupted run would have.
//!
//! A file is `RDEMCKPT`, the payload's length (u64, little endian), the payload (CBOR of
//! [`CheckpointFile`]: exact floats) and its FNV-1a 64 checksum (u64, little endian). It is
//! written to `FILE.tmp`, synced, and renamed over `FILE` (then the directory is synced), so
//! `FILE` is always a whole checkpoint: the last one, or the one before while a new one is
//! being written. A run resumed from it must be the same run: the digest of its inputs (scene
//! file, `--in`/`--params`, engine, steps, dt, snapshot interval) is checked.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::run::Snapshot;
use crate::kernel::SimulationCheckpoint;
use crate::record::parts::PartsMark;

/// Format version of [`CheckpointFile`].
pub const VERSION: u32 = 1;
const MAGIC: &[u8; 8] = b"RDEMCKPT";

/// Why a checkpoint cannot be written or used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    #[error("{path}: {what}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What was being done.
        what: &'static str,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file is not a whole checkpoint of this format.
    #[error("{path}: not a rapier-dem checkpoint: {detail}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// The checkpoint is of another run (other inputs, engine or version).
    #[error("{path}: {detail}")]
    Mismatch {
        /// The file.
        path: String,
        /// What differs.
        detail: String,
    },
}

/// The state of one engine in a checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum EngineState {
    /// The kernel integrator's state.
    Kernel(Box<SimulationCheckpoint>),
    /// A Rapier world (sets, parameters and the DEM stage), CBOR-encoded.
    Rapier(#[serde(with = "bytes")] Vec<u8>),
}

/// A checkpoint: the run's identity, its output so far and its engine's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CheckpointFile {
    /// Format version ([`VERSION`]).
    pub version: u32,
    /// Digest of the run's inputs ([`RunIdentity::digest`]).
    pub digest: u64,
    /// Engine name (`kernel`, `rapier`, `rapier-f32`).
    pub engine: String,
    /// Steps taken.
    pub step: u64,
    /// The `run` snapshots of the steps before `step` (the one of `step`, if due, is taken
    /// after the resume).
    pub snapshots: Vec<Snapshot>,
    /// For `record`: where the recording (in parts) goes on.
    pub recording: Option<PartsMark>,
    /// The engine's state after step `step`.
    pub state: EngineState,
}

mod bytes {
    //! Byte vectors as CBOR byte strings (compact) rather than arrays of integers.
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(v)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Vec<u8>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a byte string")
            }
            fn visit_bytes<E: serde::de::Error>(self, v: &[u8]) -> Result<Vec<u8>, E> {
                Ok(v.to_vec())
            }
            fn visit_byte_buf<E: serde::de::Error>(self, v: Vec<u8>) -> Result<Vec<u8>, E> {
                Ok(v)
            }
        }
        d.deserialize_byte_buf(Visit)
    }
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// What makes two runs the same run: the bytes of their inputs and the run settings that
/// change the output (not the thread count: results are bitwise the same for any).
#[derive(Debug, Clone, Default)]
pub struct RunIdentity {
    parts: Vec<Vec<u8>>,
}

impl RunIdentity {
    /// Adds a named input (a file's bytes, an option's value).
    pub fn add(&mut self, name: &str, value: &[u8]) -> &mut Self {
        let mut part = name.as_bytes().to_vec();
        part.push(0);
        part.extend_from_slice(value);
        self.parts.push(part);
        self
    }

    /// Adds the contents of a file (or, if it cannot be read, its name: loading it fails
    /// later with a proper error).
    pub fn add_file(&mut self, name: &str, path: &str) -> &mut Self {
        match std::fs::read(path) {
            Ok(bytes) => self.add(name, &bytes),
            Err(_) => self.add(name, path.as_bytes()),
        }
    }

    /// The digest of everything added, in order.
    pub fn digest(&self) -> u64 {
        self.parts.iter().fold(FNV_OFFSET, |h, p| {
            let h = fnv1a(&(p.len() as u64).to_le_bytes(), h);
            fnv1a(p, h)
        })
    }
}

/// Reads a checkpoint and checks that it is whole and of `digest`'s run on `engine`.
pub fn read(path: &Path, digest: u64, engine: &str) -> Result<CheckpointFile, CheckpointError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: name.clone(),
        what: "cannot read the checkpoint",
        source,
    })?;
    let format = |detail: String| CheckpointError::Format {
        path: name.clone(),
        detail,
    };
    if bytes.len() < 24 || &bytes[..8] != MAGIC {
        return Err(format("no RDEMCKPT header".into()));
    }
    let len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
    if len != bytes.len() as u64 - 24 {
        return Err(format(format!(
            "payload of {len} bytes announced, {} present (torn or edited)",
            bytes.len() - 24
        )));
    }
    let payload = &bytes[16..bytes.len() - 8];
    let sum = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().expect("8 bytes"));
    if fnv1a(payload, FNV_OFFSET) != sum {
        return Err(format("checksum mismatch (corrupted or edited)".into()));
    }
    let file: CheckpointFile =
        ciborium::from_reader(payload).map_err(|e| format(format!("undecodable: {e}")))?;
    let mismatch = |detail: String| CheckpointError::Mismatch {
        path: name.clone(),
        detail,
    };
    if file.version != VERSION {
        return Err(mismatch(format!(
            "checkpoint version {} (this build reads {VERSION})",
            file.version
        )));
    }
    if file.engine != engine {
        return Err(mismatch(format!(
            "checkpoint of engine {}, resumed with engine {engine}",
            file.engine
        )));
    }
    if file.digest != digest {
        return Err(mismatch(
            "checkpoint of another run (the scene, its LAMMPS inputs, steps, dt or \
             snapshot_every differ)"
                .into(),
        ));
    }
    Ok(file)
}

/// Writes `file` to `path` atomically (see the module doc).
pub fn write(path: &Path, file: &CheckpointFile) -> Result<(), CheckpointError> {
    let name = path.display().to_string();
    let io = |what: &'static str| {
        let name = name.clone();
        move |source| CheckpointError::Io {
            path: name,
            what,
            source,
        }
    };
    let mut payload = Vec::new();
    ciborium::into_writer(file, &mut payload).map_err(|e| CheckpointError::Format {
        path: name.clone(),
        detail: format!("cannot encode: {e}"),
    })?;
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(".tmp");
    let tmp = PathBuf::from(tmp_name);
    {
        let mut f = std::fs::File::create(&tmp).map_err(io("cannot create the temporary file"))?;
        f.write_all(MAGIC)
            .and_then(|_| f.write_all(&(payload.len() as u64).to_le_bytes()))
            .and_then(|_| f.write_all(&payload))
            .and_then(|_| f.write_all(&fnv1a(&payload, FNV_OFFSET).to_le_bytes()))
            .and_then(|_| f.sync_all())
            .map_err(io("cannot write the temporary file"))?;
    }
    std::fs::rename(&tmp, path).map_err(io("cannot rename the temporary file over it"))?;
    // The rename itself is durable once the directory is synced.
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// When `run` and `record` write checkpoints, and the one they resume from.
#[derive(Debug, Clone, Default)]
pub struct Checkpointing {
    /// Where to write checkpoints (`None`: none).
    pub path: Option<PathBuf>,
    /// Write one every this many steps (≥ 1 when `path` is set), never at the last step.
    pub every: u64,
    /// The checkpoint to go on from.
    pub resume: Option<CheckpointFile>,
    /// The run's identity ([`RunIdentity::digest`]).
    pub digest: u64,
}

impl Checkpointing {
    /// No checkpoints, no resume.
    pub fn none() -> Self {
        Self::default()
    }

    /// Whether a checkpoint is due after step `n` of a run of `steps`.
    pub fn due(&self, n: u64, steps: u64) -> bool {
        self.path.is_some() && self.every > 0 && n % self.every == 0 && n < steps
    }

    /// The next step after `n` at which a checkpoint is due (or `u64::MAX`).
    pub fn next_after(&self, n: u64) -> u64 {
        if self.path.is_none() || self.every == 0 {
            return u64::MAX;
        }
        (n / self.every + 1).saturating_mul(self.every)
    }

    /// Writes the checkpoint of step `n`.
    pub fn save(
        &self,
        engine: &str,
        n: u64,
        snapshots: &[Snapshot],
        recording: Option<PartsMark>,
        state: EngineState,
    ) -> Result<(), CheckpointError> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        write(
            path,
            &CheckpointFile {
                version: VERSION,
                digest: self.digest,
                engine: engine.to_string(),
                step: n,
                snapshots: snapshots.to_vec(),
                recording,
                state,
            },
        )
    }
}
