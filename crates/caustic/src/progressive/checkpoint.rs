//! Checkpoint files: a progressive render's full state plus what is needed to rebuild the job
//! (scene file, defines, settings), written atomically. (Implementation pending.)

use super::engine::ProgressiveState;
use super::ProgressiveSettings;
use std::path::Path;

pub const CHECKPOINT_VERSION: u32 = 1;

/// How to rebuild the job a checkpoint belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointMeta {
    /// The scene file (absolute path), or `None` for the built-in default scene.
    pub scene_path: Option<String>,
    /// FNV-1a 64 of the scene file's bytes (resume refuses a changed scene).
    pub scene_hash: u64,
    /// `-D name=value` pairs, in order.
    pub defines: Vec<(String, String)>,
    /// `--integrator` override, if any.
    pub integrator: Option<String>,
    pub settings: ProgressiveSettings,
}

/// Writes `meta` and `state` to `path` atomically (temporary file + rename).
pub fn write(path: &Path, meta: &CheckpointMeta, state: &ProgressiveState) -> std::io::Result<()> {
    let _ = (path, meta, state);
    unimplemented!()
}

/// Reads a checkpoint; errors name the file and what is wrong (magic, version, truncation).
pub fn read(path: &Path) -> Result<(CheckpointMeta, ProgressiveState), String> {
    let _ = path;
    unimplemented!()
}
