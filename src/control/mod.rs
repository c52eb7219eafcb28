//! Control: how the voltage program of a design becomes the drive applied at each instant
//! ([`program`]), and the book's shape performance functions for fixed-ended strips
//! ([`shape`], SPEC 6.2). Shared by every mechanical model.

pub mod program;
pub mod shape;

pub use program::{Drive, ProgramError, ProgramRunner};
