//! Wave-shaped faces: ditches and ridges of circular cross-section joined by tangent lines.
//!
//! The book milled its wave plates with arcs larger than the 0.5 mm cutter joined by lines
//! (docs/physics.md §5.2); this is that curve. Ridges stand at both ends of the face, ditches between, so a
//! face with n ditches has period L/n along its axis.

use crate::design::{Axis, WaveFace};
use crate::num::num;

/// One half period, from a ridge top (u = 0) to a ditch bottom (u = period/2).
#[derive(Debug, Clone, PartialEq)]
pub struct WaveProfile {
    pub axis: Axis,
    pub start: f64,
    pub period: f64,
    pub ditch_depth: f64,
    pub ridge_height: f64,
    pub ditch_radius: f64,
    pub ridge_radius: f64,
    /// Where the ridge arc meets the tangent line, and the line the ditch arc (u coordinates).
    ridge_end: [f64; 2],
    ditch_start: [f64; 2],
}

impl WaveProfile {
    /// The profile of `face` over `[lo, hi]` along its axis.
    pub fn new(face: &WaveFace, lo: f64, hi: f64) -> Result<WaveProfile, String> {
        if face.axis == Axis::Radial {
            return Err("a wave face varies along x or y, not radially".into());
        }
        let period = (hi - lo) / face.ditches.max(1) as f64;
        let half = 0.5 * period;
        let (rr, rd) = (face.ridge_radius, face.ditch_radius);
        let c1 = [0.0, face.ridge_height - rr];
        let c2 = [half, rd - face.ditch_depth];
        let delta = [c2[0] - c1[0], c2[1] - c1[1]];
        let dist = delta[0].hypot(delta[1]);
        if dist <= rr + rd {
            return Err(format!(
                "ditch_radius + ridge_radius = {:.3} mm is too large for ditches {:.3} mm apart \
                 with depth {} and height {} mm: the arcs overlap; use smaller radii or fewer ditches",
                num(rr + rd),
                num(period),
                num(face.ditch_depth),
                num(face.ridge_height)
            ));
        }
        // Internal common tangent: unit normal n with n·delta = rr + rd, pointing up from the
        // ridge centre toward the ditch side.
        let base = delta[1].atan2(delta[0]);
        let spread = ((rr + rd) / dist).acos();
        let n = [base + spread, base - spread]
            .into_iter()
            .map(|a| [a.cos(), a.sin()])
            .find(|n| n[1] > 0.0 && n[0] >= 0.0)
            .ok_or_else(|| "the ditch and ridge arcs have no common tangent".to_string())?;
        let ridge_end = [c1[0] + rr * n[0], c1[1] + rr * n[1]];
        let ditch_start = [c2[0] - rd * n[0], c2[1] - rd * n[1]];
        if ridge_end[0] > half || ditch_start[0] < 0.0 {
            return Err(format!(
                "ditch and ridge radii ({} and {} mm) do not fit a half period of {:.3} mm",
                num(rd),
                num(rr),
                num(half)
            ));
        }
        Ok(WaveProfile {
            axis: face.axis,
            start: lo,
            period,
            ditch_depth: face.ditch_depth,
            ridge_height: face.ridge_height,
            ditch_radius: rd,
            ridge_radius: rr,
            ridge_end,
            ditch_start,
        })
    }

    /// Outward offset of the face from its mean plane at gel-frame (x, y): + ridge, − ditch.
    pub fn offset_at(&self, x: f64, y: f64) -> f64 {
        self.offset(super::axis_coordinate(self.axis, x, y) - self.start)
    }

    /// Outward offset at distance `s` from the face's start along its axis.
    pub fn offset(&self, s: f64) -> f64 {
        let mut u = s.rem_euclid(self.period);
        if u > 0.5 * self.period {
            u = self.period - u;
        }
        let half = 0.5 * self.period;
        if u <= self.ridge_end[0] {
            let c = self.ridge_height - self.ridge_radius;
            c + (self.ridge_radius.powi(2) - u * u).max(0.0).sqrt()
        } else if u >= self.ditch_start[0] {
            let c = self.ditch_radius - self.ditch_depth;
            c - (self.ditch_radius.powi(2) - (u - half).powi(2))
                .max(0.0)
                .sqrt()
        } else {
            let t = (u - self.ridge_end[0]) / (self.ditch_start[0] - self.ridge_end[0]);
            self.ridge_end[1] + t * (self.ditch_start[1] - self.ridge_end[1])
        }
    }

    /// How far the ridge arc and the ditch arc extend along the axis from the ridge top and
    /// the ditch bottom before the tangent line takes over (molds check their radii there).
    pub fn arc_half_widths(&self) -> (f64, f64) {
        (self.ridge_end[0], 0.5 * self.period - self.ditch_start[0])
    }

    /// Positions of the ditch bottoms, as distances from the start.
    pub fn ditch_centres(&self, count: u32) -> Vec<f64> {
        (0..count).map(|k| (k as f64 + 0.5) * self.period).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate_b() -> WaveProfile {
        // docs/physics.md §5.1 (b): 13 mm, 4 ditches, depth and height 0.2 mm, radii 0.8 and 2.1 mm.
        let face = WaveFace {
            axis: Axis::X,
            ditches: 4,
            ditch_depth: 0.2,
            ridge_height: 0.2,
            ditch_radius: 0.8,
            ridge_radius: 2.1,
        };
        WaveProfile::new(&face, -6.5, 6.5).unwrap()
    }

    #[test]
    fn extremes_are_the_stated_height_and_depth() {
        let p = plate_b();
        assert!((p.offset(0.0) - 0.2).abs() < 1e-12);
        assert!((p.offset(0.5 * p.period) + 0.2).abs() < 1e-12);
        assert!((p.offset(13.0) - 0.2).abs() < 1e-9);
    }

    #[test]
    fn profile_is_continuous_with_continuous_slope() {
        let p = plate_b();
        let h = 1e-6;
        let mut prev_slope = None;
        for k in 1..2000 {
            let s = k as f64 * p.period / 2000.0;
            let slope = (p.offset(s + h) - p.offset(s - h)) / (2.0 * h);
            if let Some(prev) = prev_slope {
                let jump: f64 = slope - prev;
                assert!(jump.abs() < 0.05, "slope jump {jump} at {s}");
            }
            prev_slope = Some(slope);
        }
    }

    #[test]
    fn ditch_bottom_has_the_ditch_radius() {
        let p = plate_b();
        // Curvature of the arc at the ditch bottom from a central second difference.
        let (s, h) = (0.5 * p.period, 1e-3);
        let curv = (p.offset(s + h) - 2.0 * p.offset(s) + p.offset(s - h)) / (h * h);
        assert!((1.0 / curv - 0.8).abs() < 1e-3, "radius {}", 1.0 / curv);
    }
}
