//! mold (to be written).
