//! gelcad: design, simulate and mould electroactive polymer gel robots.
//!
//! The pipeline, one module per arrow (see ARCHITECTURE.md):
//!
//! ```text
//! design file ─► design::Design ─► sim::Scene
//!                                    ├─ field:  voltages → current density at surface points
//!                                    ├─ chem:   current density → adsorption α per surface element
//!                                    ├─ body:   α (+ gravity, buoyancy, drag, contact) → shape
//!                                    └─ control: observations → next voltages
//!                                  ─► sim::SimResult ─► report (JSON, CSV, PNG, VTK)
//! design::Design ─► mold ─► STL + manufacturability report
//! ```
pub mod body;
pub mod chem;
pub mod control;
pub mod design;
pub mod field;
pub mod geometry;
pub mod mold;
pub mod num;
pub mod output;
pub mod pipeline;
pub mod report;
pub mod sim;
