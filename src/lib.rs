//! gelcad: design, simulate and mould electroactive polymer gel robots.
//!
//! The pipeline, one module per stage, imports running one way — a module uses only those
//! above it in this list (docs/ARCHITECTURE.md):
//!
//! ```text
//! design    the file format: schema, presets, --set overrides, value checks, errors at keys
//! geometry  outlines, cuts, thickness laws, placement, the body's lattice mesh
//! field     voltages → potential and current density anywhere in the solution
//! chem      current density → adsorption α (the law and its integrators)
//! control   the program: which drive is applied when, `until` events
//! body      α (+ gravity, buoyancy, drag, contact) → shape: the kinematic chain, the lattice
//! sim       the one time loop: model choice, field once per run, SimResult
//! fit       identification and calibration from observations (runs sim)
//! mold      the design's gel → mold parts, checks, STL
//! report    every picture and file format: result.json, CSV, plots, field figures, VTK
//! pipeline  loading with every stage's pre-flight; `gelcad run`'s stages
//! scorecard every observation of the book on the shipped designs, judged on one table
//! study     parameter studies: a design over a grid of its numbers, resumable, scored, mapped
//! ```
//!
//! `num` (numbers in messages) and `output` (atomic files) serve them all.
pub mod body;
pub mod chem;
pub mod control;
pub mod design;
pub mod field;
pub mod fit;
pub mod geometry;
pub mod mold;
pub mod num;
pub mod output;
pub mod pipeline;
pub mod report;
pub mod scorecard;
pub mod sim;
pub mod study;
