//! Design files: the TOML schema, material presets, `--set` overrides and validation, with
//! errors that name the file, line, column and key.
//!
//! Loading runs in one direction: bytes → UTF-8 → TOML table → overrides applied → typed
//! [`Design`] → value checks ([`validate`]) → the later stages' pre-flight checks, which the
//! caller passes in (`pipeline::preflight`: geometry, field, model, mold) because this module
//! sits below them. Every stage reports into the same [`Diagnostic`] form, at the key.

mod electrodes;
pub mod error;
pub mod material;
mod overrides;
mod schema;
mod shipped;
pub(crate) mod tagged;
pub mod validate;

use std::path::Path;

pub use electrodes::PlateBox;
pub use error::{DesignError, Diagnostic, Location};
pub use material::{ActiveTerm, Material, MaterialSpec, Preset, Swelling};
pub use overrides::Override;
pub use schema::*;
pub use shipped::{SHIPPED, shipped};
pub use validate::{Checker, Problem};

/// A check that needs a later stage (the gel's geometry, the field solver, the model, the
/// mold): it runs on a design whose values parsed, after the value checks, and reports into the
/// same [`Checker`] so that its problems point at their keys like any other.
pub type Preflight<'a> = dyn Fn(&Design, &mut Checker) + 'a;

/// The design `gelcad run` uses when given none, compiled into the binary: the cross of the
/// book's "cuts" rule under a cathode of the 4 × 4 matrix, which domes as the book's did, cast
/// after cast (docs/VALIDATION.md "Scorecard": cross-stable; cross-dome at 1 and 0.5 mm). The
/// starfish somersault, the book's signature scene, does not turn over in gelcad yet, so it is
/// not the default.
pub const DEFAULT_DESIGN: (&str, &str) = (
    "cross-plate.toml",
    include_str!("../../designs/cross-plate.toml"),
);

/// A design read and checked, with what it was made from.
#[derive(Debug, Clone)]
pub struct LoadedDesign {
    pub design: Design,
    /// The resolved material (preset with overrides applied).
    pub material: Material,
    /// Where the design came from (a path, or `<embedded cross-plate.toml>`).
    pub source: String,
    /// The `--set` arguments applied, as given.
    pub overrides: Vec<String>,
}

/// Reads the design file at `path` and checks its values (no later-stage pre-flight: see
/// [`load_file_with`]).
pub fn load_file(path: &Path, overrides: &[Override]) -> Result<LoadedDesign, DesignError> {
    load_file_with(path, overrides, &|_, _| {})
}

/// Reads the design file at `path`, checks its values, then runs `preflight`.
pub fn load_file_with(
    path: &Path,
    overrides: &[Override],
    preflight: &Preflight<'_>,
) -> Result<LoadedDesign, DesignError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| DesignError::Io {
        path: name.clone(),
        source,
    })?;
    load_bytes_with(&name, &bytes, overrides, preflight)
}

/// The embedded default design, with `preflight` after the value checks.
pub fn load_default_with(
    overrides: &[Override],
    preflight: &Preflight<'_>,
) -> Result<LoadedDesign, DesignError> {
    let name = format!("<embedded {}>", DEFAULT_DESIGN.0);
    load_bytes_with(&name, DEFAULT_DESIGN.1.as_bytes(), overrides, preflight)
}

/// Reads a design from bytes and checks its values; `name` is used in messages.
pub fn load_bytes(
    name: &str,
    bytes: &[u8],
    overrides: &[Override],
) -> Result<LoadedDesign, DesignError> {
    load_bytes_with(name, bytes, overrides, &|_, _| {})
}

/// [`load_bytes`], then `preflight`: every problem of both is reported at its key.
pub fn load_bytes_with(
    name: &str,
    bytes: &[u8],
    overrides: &[Override],
    preflight: &Preflight<'_>,
) -> Result<LoadedDesign, DesignError> {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let valid = &bytes[..e.valid_up_to()];
            // Safe: the prefix up to valid_up_to is UTF-8 by definition.
            let prefix = std::str::from_utf8(valid).unwrap_or("");
            return Err(DesignError::Invalid(vec![Diagnostic {
                location: error::location_of(name, prefix, prefix.len()..prefix.len()),
                key: None,
                message: "the file is not valid UTF-8 text".into(),
            }]));
        }
    };
    let index = error::SpanIndex::new(
        name,
        text,
        overrides
            .iter()
            .map(|o| (o.path.clone(), o.argument.clone()))
            .collect(),
    );
    let mut table: toml::Table = match toml::from_str(text) {
        Ok(t) => t,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let message = format!("invalid TOML: {}", e.message().trim());
            return Err(DesignError::Invalid(vec![
                index.at_span(span, None, message),
            ]));
        }
    };
    for o in overrides {
        o.apply(&mut table).map_err(|message| {
            DesignError::Invalid(vec![Diagnostic {
                location: Location::Override {
                    file: name.to_string(),
                    argument: o.argument.clone(),
                },
                key: Some(error::display_path(&o.path)),
                message,
            }])
        })?;
    }
    let mut design: Design =
        serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let message = e.inner().message().to_string();
            DesignError::Invalid(vec![error::from_serde(
                &index,
                &e.path().to_string(),
                &message,
            )])
        })?;
    let mut checker = Checker::default();
    // A polarity string becomes its steps before the steps are checked (docs/design-format.md).
    validate::check_symbols(&design, &mut checker);
    if checker.is_clean() {
        design.program.expand_symbols();
        validate::check_values(&design, &mut checker);
        preflight(&design, &mut checker);
    }
    let problems = checker.into_problems();
    if !problems.is_empty() {
        return Err(DesignError::Invalid(
            problems
                .into_iter()
                .map(|p| index.at_path(&p.path, p.message))
                .collect(),
        ));
    }
    Ok(LoadedDesign {
        material: design.material.resolve(),
        design,
        source: name.to_string(),
        overrides: overrides.iter().map(|o| o.argument.clone()).collect(),
    })
}
