//! Seeded imperfections over many casts (`gelcad simulate --seeds N`): the same design run
//! with `simulate.scatter`'s seed, seed + 1, … in parallel, and the spread of every
//! observable's final value over them — how far a result is the design's and how far the
//! particular gel's (docs/physics.md §5.1: the square arches in an unpredictable direction).

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::Serialize;

use super::{Silent, SimError, SimResult, simulate_shared};
use crate::design::LoadedDesign;
use crate::field::FieldCache;

/// One observable over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    pub mean: f64,
    /// Sample standard deviation (0 for one seed).
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

/// The study: each seed's final values and each observable's spread.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedStudy {
    pub design: String,
    pub seeds: Vec<u64>,
    /// Final value of every series, per seed (in `seeds` order).
    pub finals: Vec<BTreeMap<String, f64>>,
    pub spread: BTreeMap<String, Spread>,
    /// Fraction of the seeds that ended turned over (`turned_over` ≠ 0), when the model has it.
    pub turned_over_rate: Option<f64>,
}

/// Runs `loaded` with `count` seeds from its `simulate.scatter.seed` on, in seed order whatever
/// the thread count. `first` is the run of `loaded` itself (that first seed) when the caller
/// has it already (`gelcad simulate` and `compare` write its files), so it is not run twice.
pub fn study(
    loaded: &LoadedDesign,
    count: u64,
    first: Option<&SimResult>,
) -> Result<SeedStudy, SimError> {
    let scatter = loaded.design.simulate.scatter.unwrap_or_default();
    let seeds: Vec<u64> = (0..count).map(|k| scatter.seed.wrapping_add(k)).collect();
    let skip = usize::from(first.is_some()).min(seeds.len());
    // Scatter changes the gel, never the electrodes: one field for every seed.
    let fields = FieldCache::new();
    let rest: Vec<SimResult> = seeds[skip..]
        .par_iter()
        .map(|&seed| {
            let mut one = loaded.clone();
            one.design.simulate.scatter = Some(crate::design::Scatter { seed, ..scatter });
            simulate_shared(&one, &fields, &Silent)
        })
        .collect::<Result<_, _>>()?;
    let finals: Vec<BTreeMap<String, f64>> = first
        .into_iter()
        .take(skip)
        .chain(&rest)
        .map(|r| {
            r.series
                .iter()
                .filter_map(|(k, v)| v.last().map(|x| (k.clone(), *x)))
                .collect()
        })
        .collect();
    let mut spread = BTreeMap::new();
    for name in finals
        .first()
        .map(|f| f.keys().cloned().collect::<Vec<_>>())
        .unwrap_or_default()
    {
        let xs: Vec<f64> = finals
            .iter()
            .filter_map(|f| f.get(&name).copied())
            .collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = if xs.len() > 1 {
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        spread.insert(
            name,
            Spread {
                mean,
                std: var.sqrt(),
                min: xs.iter().copied().fold(f64::INFINITY, f64::min),
                max: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            },
        );
    }
    let turned_over_rate = finals
        .iter()
        .map(|f| f.get("turned_over").map(|&t| (t != 0.0) as u8 as f64))
        .collect::<Option<Vec<f64>>>()
        .map(|t| t.iter().sum::<f64>() / t.len().max(1) as f64);
    Ok(SeedStudy {
        design: loaded.design.name.clone(),
        seeds,
        finals,
        spread,
        turned_over_rate,
    })
}

impl SeedStudy {
    /// One row per seed: seed, then every observable's final value.
    pub fn csv(&self) -> String {
        let names: Vec<&String> = self.spread.keys().collect();
        let mut out = format!(
            "seed,{}\n",
            names
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(",")
        );
        for (seed, f) in self.seeds.iter().zip(&self.finals) {
            let row: Vec<String> = names
                .iter()
                .map(|n| f.get(*n).map(|x| format!("{x}")).unwrap_or_default())
                .collect();
            out += &format!("{seed},{}\n", row.join(","));
        }
        out
    }
}
