//! Figures of a field on a plane: potential map with contours, current arrows, electrodes.
