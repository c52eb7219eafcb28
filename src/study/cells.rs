//! A study's finished cells on disk: one JSON file per cell under `DIR/cells/`, written
//! atomically as the cell finishes, so an interrupted study keeps every cell it completed and a
//! rerun runs only the missing (or failed) ones.
//!
//! A cell keeps what a score reads (the observables' series and the final values) and a
//! fingerprint of what made it: the design's bytes, the `--set` arguments and the gelcad
//! version. A cell whose fingerprint differs is run again.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::sim::SimResult;

/// One finished cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    pub index: usize,
    /// The cell's own `--set` arguments (its parameter values).
    pub set: Vec<String>,
    pub fingerprint: String,
    /// The model that ran (`kinematic`, `lattice`); empty when the run failed.
    pub model: String,
    pub times: Vec<f64>,
    pub series: BTreeMap<String, Vec<f64>>,
    #[serde(rename = "final")]
    pub final_values: BTreeMap<String, serde_json::Value>,
    /// The final tangent angles of the kinematic strip, root to tip (the last snapshot's
    /// `tangent_angle`: what the book's performance functions read); empty for the lattice.
    #[serde(default)]
    pub shape: Vec<f64>,
    pub warnings: Vec<String>,
    /// Why the run failed; `None` for a run that finished.
    pub error: Option<String>,
    /// Wall-clock time of the run, s (the one field that differs between identical runs; no
    /// table reads it).
    pub wall_seconds: f64,
}

impl CellRecord {
    /// The record of a finished run.
    pub fn from_result(index: usize, set: Vec<String>, fingerprint: String, r: &SimResult) -> Self {
        CellRecord {
            index,
            set,
            fingerprint,
            model: r.model.name().to_string(),
            times: r.times.clone(),
            series: r.series.clone(),
            final_values: r.final_values.clone(),
            shape: r
                .snapshots
                .last()
                .and_then(|s| s.values.get("tangent_angle"))
                .cloned()
                .unwrap_or_default(),
            warnings: r.warnings.clone(),
            error: None,
            wall_seconds: r.wall_seconds,
        }
    }

    /// The record of a run that failed with `error`.
    pub fn failed(index: usize, set: Vec<String>, fingerprint: String, error: String) -> Self {
        CellRecord {
            index,
            set,
            fingerprint,
            model: String::new(),
            times: Vec::new(),
            series: BTreeMap::new(),
            final_values: BTreeMap::new(),
            shape: Vec::new(),
            warnings: Vec::new(),
            error: Some(error),
            wall_seconds: 0.0,
        }
    }
}

/// The file of cell `index` under the study folder `dir`.
pub fn cell_path(dir: &Path, index: usize) -> PathBuf {
    dir.join("cells").join(format!("{index:06}.json"))
}

/// FNV-1a (64 bit) of the parts, separated: an identity for "the same inputs", stable across
/// platforms and Rust versions (std's hasher is neither); not a security hash. Hand-written:
/// eight lines, where a crate would add a dependency for one function.
pub fn fingerprint(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &b in part.iter().chain(&[0xff]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

/// Reads cell `index` if it is on disk, whole and of this `fingerprint`.
pub fn read_cell(dir: &Path, index: usize, fingerprint: &str) -> Option<CellRecord> {
    let bytes = std::fs::read(cell_path(dir, index)).ok()?;
    let cell: CellRecord = serde_json::from_slice(&bytes).ok()?;
    (cell.index == index && cell.fingerprint == fingerprint).then_some(cell)
}

/// Writes `cell` atomically; returns the record as read back from its bytes, so that a fresh
/// cell and one read on a rerun give the same numbers to the last bit.
pub fn write_cell(dir: &Path, cell: &CellRecord) -> Result<CellRecord, String> {
    let path = cell_path(dir, cell.index);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    let mut bytes = serde_json::to_vec(cell).map_err(|e| format!("cell {}: {e}", cell.index))?;
    bytes.push(b'\n');
    crate::output::write_atomic(&path, &bytes).map_err(|e| e.to_string())?;
    serde_json::from_slice(&bytes).map_err(|e| format!("cell {}: {e}", cell.index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprints_separate_their_parts() {
        assert_ne!(fingerprint(&[b"ab", b"c"]), fingerprint(&[b"a", b"bc"]));
        assert_eq!(fingerprint(&[b"x"]), fingerprint(&[b"x"]));
        assert_eq!(fingerprint(&[]), "cbf29ce484222325");
    }

    #[test]
    fn a_cell_round_trips_and_a_stale_one_is_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let mut c = CellRecord::failed(3, vec!["a=1".into()], "f1".into(), "boom".into());
        c.times = vec![0.0, 0.1, 1.0 / 3.0];
        let back = write_cell(dir.path(), &c).unwrap();
        assert_eq!(back, c);
        assert_eq!(read_cell(dir.path(), 3, "f1"), Some(c));
        assert_eq!(read_cell(dir.path(), 3, "f2"), None);
        assert_eq!(read_cell(dir.path(), 4, "f1"), None);
        std::fs::write(cell_path(dir.path(), 5), b"{\"index\": 5, \"se").unwrap();
        assert_eq!(read_cell(dir.path(), 5, "f1"), None);
    }
}
