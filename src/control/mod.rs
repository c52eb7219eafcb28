//! Control: how the voltage program of a design becomes the drive applied at each instant
//! ([`program`]), shared by every mechanical model, and the book's performance functions of a
//! strip's final shape ([`shape`]: the letters a program is searched for), and the controller
//! that chooses a step's polarity from the observed tip ([`tip`]).

pub mod program;
pub mod shape;
pub mod tip;

pub use program::{Drive, ProgramError, ProgramRunner, ScheduledStep, Switch, schedule};
