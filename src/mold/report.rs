//! `mold.json`: what was written, the cavity's volume against the gel's, and every check with
//! its outcome, where it fails and the largest tool that would pass.

use serde::Serialize;

use super::manufacture::{Check, Status};
use super::mesh::Bounds;
use super::{MoldSet, VOLUME_TOLERANCE, mold_kind_name};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartReport {
    pub name: String,
    /// File name in the output folder; absent when withheld (`--strict` with a failed check).
    pub file: Option<String>,
    pub role: String,
    pub triangles: usize,
    pub vertices: usize,
    pub bytes: usize,
    pub volume_mm3: f64,
    pub bounds: Bounds,
    /// The validity check (closed, manifold, oriented, no degenerate triangles) passed.
    pub valid_solid: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CavityReport {
    pub volume_mm3: f64,
    /// Gel volume (swollen) / (sx sy sz).
    pub expected_mm3: f64,
    pub gel_volume_mm3: f64,
    pub relative_error: f64,
    pub tolerance: f64,
    pub thinnest_mm: f64,
    pub thickest_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MoldReport {
    pub design: String,
    pub source: String,
    pub kind: &'static str,
    pub kind_reason: String,
    /// Swelling factors used, [x, y, z]: the cavity is the gel divided by these.
    pub swelling: [f64; 3],
    pub tool_radius_mm: f64,
    pub wall_mm: f64,
    pub min_wall_mm: f64,
    pub surface_resolution_mm: f64,
    pub printer_resolution_mm: Option<f64>,
    /// Coordinates: mold frame, mm, assembled; the gel's mid plane at z = 0.
    pub block: Bounds,
    pub parts: Vec<PartReport>,
    pub cavity: CavityReport,
    pub orientation_mark: String,
    /// No check failed (warnings allowed).
    pub passed: bool,
    pub failed: Vec<String>,
    pub warnings: Vec<String>,
    pub checks: Vec<Check>,
}

impl MoldReport {
    pub fn new(set: &MoldSet, sizes: &[usize], files_written: bool) -> MoldReport {
        let parts = set
            .parts
            .iter()
            .chain(std::iter::once(&set.cavity))
            .zip(sizes)
            .map(|(p, &bytes)| PartReport {
                name: p.name.clone(),
                file: files_written.then(|| p.file.clone()),
                role: p.role.clone(),
                triangles: p.check.triangles,
                vertices: p.check.vertices,
                bytes,
                volume_mm3: p.check.volume,
                bounds: p.mesh.bounds(),
                valid_solid: p.check.ok(),
            })
            .collect();
        let names = |s: Status| {
            set.checks
                .iter()
                .filter(|c| c.status == s)
                .map(|c| c.name.clone())
                .collect::<Vec<_>>()
        };
        let v = set.cavity.check.volume;
        MoldReport {
            design: set.design.clone(),
            source: set.source.clone(),
            kind: mold_kind_name(set.kind),
            kind_reason: set.kind_reason.clone(),
            swelling: set.swelling,
            tool_radius_mm: set.tool_radius,
            wall_mm: set.wall,
            min_wall_mm: set.min_wall,
            surface_resolution_mm: set.surface_resolution,
            printer_resolution_mm: set.printer_resolution,
            block: Bounds {
                min: set.block_min,
                max: set.block_max,
            },
            parts,
            cavity: CavityReport {
                volume_mm3: v,
                expected_mm3: set.expected_cavity_volume,
                gel_volume_mm3: set.gel_volume,
                relative_error: (v - set.expected_cavity_volume) / set.expected_cavity_volume,
                tolerance: VOLUME_TOLERANCE,
                thinnest_mm: set.cavity_thickness.0,
                thickest_mm: set.cavity_thickness.1,
            },
            orientation_mark: set.orientation_mark.clone(),
            passed: names(Status::Failed).is_empty(),
            failed: names(Status::Failed),
            warnings: names(Status::Warning),
            checks: set.checks.clone(),
        }
    }

    pub fn to_json(&self) -> Vec<u8> {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into());
        s.push('\n');
        s.into_bytes()
    }

    /// A few lines for stderr: the parts, the cavity volume, and each check that did not pass.
    pub fn summary(&self) -> String {
        let mut out = format!(
            "{}: {} mold ({})\n",
            self.design, self.kind, self.kind_reason
        );
        for p in &self.parts {
            out.push_str(&format!(
                "  {:<12} {:>7} triangles {:>9} bytes  {:>10.3} mm³\n",
                p.file.as_deref().unwrap_or("(withheld)"),
                p.triangles,
                p.bytes,
                p.volume_mm3
            ));
        }
        out.push_str(&format!(
            "  cavity {:.3} mm³, expected {:.3} mm³ ({:+.3} %)\n",
            self.cavity.volume_mm3,
            self.cavity.expected_mm3,
            100.0 * self.cavity.relative_error
        ));
        for c in &self.checks {
            let tag = match c.status {
                Status::Passed => continue,
                Status::Failed => "FAILED",
                Status::Warning => "warning",
            };
            out.push_str(&format!("  {tag}: {}: {}\n", c.name, c.message));
            for l in c.locations.iter().take(3) {
                out.push_str(&format!("      at {l}\n"));
            }
            if let Some(t) = c.largest_tool {
                if c.status == Status::Failed {
                    out.push_str(&format!(
                        "      largest tool that works: radius {t:.3} mm\n"
                    ));
                }
            }
        }
        out
    }
}
