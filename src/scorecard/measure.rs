//! What the scorecard's judges read off a result: a series at a time or its extremes, and the
//! shape of the final snapshot (end heights, the highest point on each side). Errors instead of
//! panics: a judge that cannot read what it needs makes its row an error, not a crash.

use crate::sim::SimResult;

type Read<T> = Result<T, String>;

/// The series `name` of `r`.
pub fn series<'a>(r: &'a SimResult, name: &str) -> Read<&'a [f64]> {
    r.series
        .get(name)
        .map(Vec::as_slice)
        .ok_or_else(|| format!("{}: no series `{name}`", r.design))
}

/// The last value of `name`.
pub fn last(r: &SimResult, name: &str) -> Read<f64> {
    series(r, name)?
        .last()
        .copied()
        .ok_or_else(|| format!("{}: `{name}` is empty", r.design))
}

/// `name` at time `t`, linear between samples; an error when the run did not reach `t`.
pub fn at(r: &SimResult, name: &str, t: f64) -> Read<f64> {
    r.value_at(name, t)
        .map_err(|e| format!("{}: {e}", r.design))
}

/// The largest value of `name` and the first time it is reached.
pub fn peak(r: &SimResult, name: &str) -> Read<(f64, f64)> {
    let s = series(r, name)?;
    Ok(s.iter()
        .zip(&r.times)
        .fold((f64::NEG_INFINITY, 0.0), |(v, tv), (&x, &t)| {
            if x > v { (x, t) } else { (v, tv) }
        }))
}

/// The first time `name` satisfies `pred`, if ever.
pub fn first_time(r: &SimResult, name: &str, pred: impl Fn(f64) -> bool) -> Read<Option<f64>> {
    let s = series(r, name)?;
    Ok(s.iter()
        .zip(&r.times)
        .find(|(x, _)| pred(**x))
        .map(|(_, t)| *t))
}

/// The value of `name` at the first sample where `center_height` reaches `height`.
pub fn at_height(r: &SimResult, height: f64, name: &str) -> Read<f64> {
    let h = series(r, "center_height")?;
    let k = h.iter().position(|&x| x >= height).ok_or_else(|| {
        format!(
            "{}: the centre never reached {height} mm (highest {:.2})",
            r.design,
            h.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        )
    })?;
    Ok(series(r, name)?[k])
}

/// A snapshot's particle positions, mm.
type Points<'a> = &'a [[f64; 3]];

/// The first and the last snapshot's points (particles keep their order).
fn first_and_last(r: &SimResult) -> Read<(Points<'_>, Points<'_>)> {
    match (r.snapshots.first(), r.snapshots.last()) {
        (Some(a), Some(b)) => Ok((&a.points, &b.points)),
        _ => Err(format!("{}: no snapshots", r.design)),
    }
}

/// Mean final height of the particles that started within 0.5 mm of the −x end and of the +x
/// end, mm.
pub fn end_heights(r: &SimResult) -> Read<(f64, f64)> {
    let (start, end) = first_and_last(r)?;
    let xs = start.iter().map(|p| p[0]);
    let (lo, hi) = (
        xs.clone().fold(f64::INFINITY, f64::min),
        xs.fold(f64::NEG_INFINITY, f64::max),
    );
    let mean = |pred: &dyn Fn(f64) -> bool| {
        let z: Vec<f64> = start
            .iter()
            .zip(end)
            .filter(|(s, _)| pred(s[0]))
            .map(|(_, e)| e[2])
            .collect();
        z.iter().sum::<f64>() / z.len().max(1) as f64
    };
    Ok((mean(&|x| x < lo + 0.5), mean(&|x| x > hi - 0.5)))
}

/// Highest final point on each side of the world plane x = `x0`, mm.
pub fn highest_each_side(r: &SimResult, x0: f64) -> Read<(f64, f64)> {
    let (_, end) = first_and_last(r)?;
    let top = |pred: &dyn Fn(f64) -> bool| {
        end.iter()
            .filter(|p| pred(p[0]))
            .map(|p| p[2])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    Ok((top(&|x| x < x0), top(&|x| x > x0)))
}

/// Lowest final z among points with |x| in [lo, hi], mm.
pub fn lowest_between(r: &SimResult, lo: f64, hi: f64) -> Read<f64> {
    let (_, end) = first_and_last(r)?;
    Ok(end
        .iter()
        .filter(|p| (lo..=hi).contains(&p[0].abs()))
        .map(|p| p[2])
        .fold(f64::INFINITY, f64::min))
}

/// Mean height, in the snapshot at time `t`, of the particles that started within 0.5 mm of
/// the body's extreme along the horizontal direction `dir` (unit), mm.
pub fn extreme_height_at(r: &SimResult, dir: [f64; 2], t: f64) -> Read<f64> {
    let (start, _) = first_and_last(r)?;
    let snap = r
        .snapshots
        .iter()
        .find(|s| (s.time - t).abs() < 1e-6)
        .ok_or_else(|| format!("{}: no snapshot at {t} s", r.design))?;
    let along = |p: &[f64; 3]| p[0] * dir[0] + p[1] * dir[1];
    let far = start.iter().map(along).fold(f64::NEG_INFINITY, f64::max);
    let z: Vec<f64> = start
        .iter()
        .zip(&snap.points)
        .filter(|(s, _)| along(s) > far - 0.5)
        .map(|(_, p)| p[2])
        .collect();
    Ok(z.iter().sum::<f64>() / z.len().max(1) as f64)
}

/// Range (max − min) over the snapshots from `from` s on of the mean height of the particles
/// whose horizontal distance from the origin lies in [lo, hi), mm.
pub fn band_swing(r: &SimResult, lo: f64, hi: f64, from: f64) -> Read<f64> {
    let band = |pts: &[[f64; 3]]| {
        let z: Vec<f64> = pts
            .iter()
            .filter(|p| (lo..hi).contains(&p[0].hypot(p[1])))
            .map(|p| p[2])
            .collect();
        z.iter().sum::<f64>() / z.len().max(1) as f64
    };
    let zs: Vec<f64> = r
        .snapshots
        .iter()
        .filter(|s| s.time >= from - 1e-9)
        .map(|s| band(&s.points))
        .collect();
    if zs.is_empty() {
        return Err(format!("{}: no snapshot from {from} s", r.design));
    }
    let max = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = zs.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(max - min)
}

/// Mean x of all particles in the first and the last snapshot, mm.
pub fn mean_x_travel(r: &SimResult) -> Read<f64> {
    let (start, end) = first_and_last(r)?;
    let mean = |p: &[[f64; 3]]| p.iter().map(|q| q[0]).sum::<f64>() / p.len().max(1) as f64;
    Ok(mean(end) - mean(start))
}

/// Times at which the series `name` changes value (the program's switches, for a drive
/// series such as `current_density`).
pub fn switch_times(r: &SimResult, name: &str) -> Read<Vec<(f64, usize)>> {
    let s = series(r, name)?;
    Ok((1..s.len().saturating_sub(1))
        .filter(|&k| s[k + 1] != s[k])
        .map(|k| (r.times[k], k))
        .collect())
}

/// The full cycles of a switched swing, from the switches of the drive series `name`: (mid
/// time, period) of each cycle, a cycle running from one switch to the next but one. The
/// first half period, from rest, is no cycle's.
pub fn cycle_periods(r: &SimResult, name: &str) -> Read<Vec<(f64, f64)>> {
    let sw = switch_times(r, name)?;
    Ok(sw
        .windows(3)
        .map(|w| (0.5 * (w[0].0 + w[2].0), w[2].0 - w[0].0))
        .collect())
}

/// A swing's cycle period at a time, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Period {
    /// Linear between the mid times of the complete cycles around the time (the first cycle's
    /// before its mid time).
    Measured(f64),
    /// No complete cycle is centred at or after the time: the swing slowed down or stopped, and
    /// the cycle still open at the run's end (from the last switch but one) is at least this
    /// long.
    AtLeast(f64),
}

/// The cycle period of the swing switched by the drive series `name` at time `t` (see
/// [`cycle_periods`] and [`Period`]).
pub fn period_at(r: &SimResult, name: &str, t: f64) -> Read<Period> {
    let cycles = cycle_periods(r, name)?;
    let (Some(first), Some(last)) = (cycles.first(), cycles.last()) else {
        return Err(format!(
            "{}: fewer than three switches of `{name}`",
            r.design
        ));
    };
    if t <= first.0 {
        return Ok(Period::Measured(first.1));
    }
    if t <= last.0 {
        let k = cycles.partition_point(|c| c.0 < t);
        let ((m0, p0), (m1, p1)) = (cycles[k - 1], cycles[k]);
        return Ok(Period::Measured(p0 + (p1 - p0) * (t - m0) / (m1 - m0)));
    }
    let sw = switch_times(r, name)?;
    let end = r.times.last().copied().unwrap_or(t);
    Ok(Period::AtLeast(end - sw[sw.len() - 2].0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::ModelKind;

    /// A square drive switching at `switches` (s), sampled every 0.5 s to `end`.
    fn drive(switches: &[f64], end: f64) -> SimResult {
        let times: Vec<f64> = (0..=(2.0 * end) as usize).map(|k| 0.5 * k as f64).collect();
        let i = times
            .iter()
            .map(|t| {
                let n = switches.iter().filter(|s| *s < t).count();
                if n % 2 == 0 { 0.3 } else { -0.3 }
            })
            .collect();
        SimResult {
            design: "square".into(),
            model: ModelKind::Kinematic,
            model_reason: String::new(),
            dt: 0.5,
            overrides: Vec::new(),
            times,
            series: [("current_density".to_string(), i)].into(),
            final_values: Default::default(),
            snapshots: Vec::new(),
            switches: Vec::new(),
            surface: None,
            warnings: Vec::new(),
            wall_seconds: 0.0,
            recording: Vec::new(),
        }
    }

    #[test]
    fn cycle_periods_interpolate_between_cycle_midpoints_and_bound_a_stall() {
        // Switches at 2, 7, 12, 19, 26, 37 s: cycles 2–12 (10 s, mid 7), 7–19 (12, mid 13),
        // 12–26 (14, mid 19), 19–37 (18, mid 28); then nothing to the end at 100 s.
        let r = drive(&[2.0, 7.0, 12.0, 19.0, 26.0, 37.0], 100.0);
        let c = cycle_periods(&r, "current_density").unwrap();
        assert_eq!(
            c,
            vec![(7.0, 10.0), (13.0, 12.0), (19.0, 14.0), (28.0, 18.0)]
        );
        assert_eq!(
            period_at(&r, "current_density", 0.0),
            Ok(Period::Measured(10.0))
        );
        assert_eq!(
            period_at(&r, "current_density", 16.0),
            Ok(Period::Measured(13.0))
        );
        assert_eq!(
            period_at(&r, "current_density", 28.0),
            Ok(Period::Measured(18.0))
        );
        // Past the last cycle's midpoint: the cycle open since 26 s has lasted 74 s.
        assert_eq!(
            period_at(&r, "current_density", 60.0),
            Ok(Period::AtLeast(74.0))
        );
        assert!(period_at(&drive(&[2.0, 7.0], 20.0), "current_density", 5.0).is_err());
    }
}
