//! Control: how the voltage program of a design becomes the drive applied at each instant
//! ([`program`]). Shared by every mechanical model.

pub mod program;

pub use program::{Drive, ProgramError, ProgramRunner};
