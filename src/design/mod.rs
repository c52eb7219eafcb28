//! design (to be written).
