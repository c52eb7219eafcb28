//! field (to be written).
