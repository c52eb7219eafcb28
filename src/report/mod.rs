//! Turning results into files people open: result.json, CSV time series and PNG plots.
//!
//! Everything here returns bytes; `output::Artifacts` decides when they reach the disk.

mod plot;

pub use plot::{plot_series, plot_snapshots, register_font};

use crate::sim::SimResult;

/// `result.json`: the result contract of ARCHITECTURE.md, schema in docs/result-format.md.
pub fn result_json(result: &SimResult) -> Vec<u8> {
    let mut bytes = serde_json::to_vec_pretty(result).unwrap_or_else(|e| {
        // Serialising plain data with string keys cannot fail; say so loudly if it ever does.
        format!("{{\"error\": \"serialising the result failed: {e}\"}}").into_bytes()
    });
    bytes.push(b'\n');
    bytes
}

/// `series.csv`: one row per time, one column per observable (header `t,<names...>`).
pub fn series_csv(result: &SimResult) -> Vec<u8> {
    let names: Vec<&String> = result.series.keys().collect();
    let mut out = String::from("t");
    for n in &names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for (k, t) in result.times.iter().enumerate() {
        out.push_str(&format!("{t}"));
        for n in &names {
            out.push_str(&format!(",{}", result.series[*n][k]));
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// `snapshots.csv`: every snapshot point (`t,index,x,y,z,<values...>`).
pub fn snapshots_csv(result: &SimResult) -> Vec<u8> {
    let mut names: Vec<&String> = Vec::new();
    for s in &result.snapshots {
        for n in s.values.keys() {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let mut out = String::from("t,index,x,y,z");
    for n in &names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for s in &result.snapshots {
        for (i, p) in s.points.iter().enumerate() {
            out.push_str(&format!("{},{i},{},{},{}", s.time, p[0], p[1], p[2]));
            for n in &names {
                match s.values.get(*n).and_then(|v| v.get(i)) {
                    Some(v) => out.push_str(&format!(",{v}")),
                    None => out.push(','),
                }
            }
            out.push('\n');
        }
    }
    out.into_bytes()
}
