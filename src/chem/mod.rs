//! chem (to be written).
