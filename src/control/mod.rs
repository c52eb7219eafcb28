//! Control: how the voltage program of a design becomes the drive applied at each instant
//! ([`program`]), shared by every mechanical model, and the book's performance functions of a
//! strip's final shape ([`shape`]: the letters a program is searched for).

pub mod program;
pub mod shape;

pub use program::{Drive, ProgramError, ProgramRunner, ScheduledStep, Switch, schedule};
