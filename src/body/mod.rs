//! body (to be written).
