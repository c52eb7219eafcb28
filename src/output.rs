//! Writing result files atomically (to be written).
