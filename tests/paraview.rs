//! The run's ParaView files read back by an independent reader: Python's `meshio` reads each
//! `snapshots/body-NNN.vtu` and the standard library's XML parser the `body.pvd` collection; the
//! points, quads, face tags, α, surface strain, velocity and times must be the result's own.
//!
//! The Python comes from `GELCAD_PYTHON` (`./.ci/test` makes a virtual environment with meshio
//! and sets it); without it the test fails and says so.

mod support;

use std::process::Command;

const READER: &str = r#"
import json, sys, os
import xml.etree.ElementTree as ET
import meshio
folder = sys.argv[1]
out = []
for ds in ET.parse(os.path.join(folder, "body.pvd")).getroot().iter("DataSet"):
    m = meshio.read(os.path.join(folder, ds.get("file")))
    quads = [c for c in m.cells if c.type == "quad"]
    out.append({
        "time": float(ds.get("timestep")),
        "points": m.points.tolist(),
        "quads": quads[0].data.tolist(),
        "point_data": {k: v.tolist() for k, v in m.point_data.items()},
        "face_tag": m.cell_data["face_tag"][0].tolist(),
    })
json.dump(out, sys.stdout)
"#;

fn python() -> String {
    std::env::var("GELCAD_PYTHON").unwrap_or_else(|_| {
        panic!(
            "set GELCAD_PYTHON to a Python with meshio: ./.ci/test makes one \
             (python3 -m venv DIR && DIR/bin/pip install meshio)"
        )
    })
}

#[test]
fn meshio_reads_the_snapshots_as_the_result_has_them() {
    let dir = tempfile::tempdir().unwrap();
    let design = support::design("free-a-minus.toml");
    let o = support::gelcad(
        &[
            "run",
            &design,
            "--set",
            "program.step[0].duration=6",
            "--set",
            "simulate.snapshot_interval=2",
            "--out",
            "r",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", support::stderr(&o));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("r/result.json")).unwrap()).unwrap();
    let read = Command::new(python())
        .args([
            "-c",
            READER,
            dir.path().join("r/snapshots").to_str().unwrap(),
        ])
        .output()
        .expect("GELCAD_PYTHON runs");
    assert!(
        read.status.success(),
        "meshio could not read the files: {}",
        String::from_utf8_lossy(&read.stderr)
    );
    let frames: Vec<serde_json::Value> = serde_json::from_slice(&read.stdout).unwrap();
    let snaps = r["snapshots"].as_array().unwrap();
    assert_eq!(frames.len(), snaps.len());
    assert_eq!(frames.len(), 4, "snapshots at 0, 2, 4, 6 s");
    let f64s = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let points = |v: &serde_json::Value| -> Vec<[f64; 3]> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let p = f64s(p);
                [p[0], p[1], p[2]]
            })
            .collect()
    };
    let mut previous: Option<(f64, Vec<[f64; 3]>)> = None;
    for (frame, snap) in frames.iter().zip(snaps) {
        let t = snap["time"].as_f64().unwrap();
        // The collection gives times to the microsecond (summed 0.1 s steps are not exact).
        assert!(
            (frame["time"].as_f64().unwrap() - t).abs() < 1e-6,
            "time {t}"
        );
        let x = points(&snap["points"]);
        assert_eq!(points(&frame["points"]), x, "points at {t} s");
        let quads = frame["quads"].as_array().unwrap();
        assert!(!quads.is_empty());
        assert!(
            quads
                .iter()
                .flat_map(|q| q.as_array().unwrap())
                .all(|n| (n.as_u64().unwrap() as usize) < x.len())
        );
        assert_eq!(frame["face_tag"].as_array().unwrap().len(), quads.len());
        for name in ["alpha", "surface_strain"] {
            assert_eq!(
                f64s(&frame["point_data"][name]),
                f64s(&snap["values"][name]),
                "{name} at {t} s"
            );
        }
        let v = points(&frame["point_data"]["velocity"]);
        match &previous {
            None => assert!(v.iter().all(|v| *v == [0.0; 3])),
            Some((t0, x0)) => {
                for ((v, p), q) in v.iter().zip(&x).zip(x0) {
                    for c in 0..3 {
                        let expected = (p[c] - q[c]) / (t - t0);
                        assert!((v[c] - expected).abs() <= 1e-12 * expected.abs().max(1.0));
                    }
                }
            }
        }
        previous = Some((t, x));
    }
    // The body rises under the central cathode: the last frame's velocity points up somewhere.
    let last = points(&frames[3]["point_data"]["velocity"]);
    assert!(last.iter().any(|v| v[2] > 1e-3), "no particle rising");
}
