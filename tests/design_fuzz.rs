//! Mutation fuzzing of the shipped designs (issue [foundation] item 8): random keys, types,
//! values, truncations and invalid UTF-8 must never panic, and `gelcad check` must exit 0 or 2.
//!
//! Deterministic: a fixed-seed xorshift generator, so a failure reproduces; the failing input is
//! printed in full.

use std::path::Path;
use std::process::Command;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*: plenty for picking mutations, and reproducible.
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const VALUES: &[&str] = &[
    "0",
    "-1",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "3",
    "17",
    "100000",
    "2.5",
    "\"\"",
    "\"x\"",
    "\"rectangle\"",
    "\"float\"",
    "\"lattice\"",
    "true",
    "[]",
    "[1.0]",
    "[1.0, 2.0]",
    "[1.0, 2.0, 3.0]",
    "[[0.0, 1.0]]",
    "{}",
    "{ kind = \"free\" }",
    "{ kind = \"star\", rays = 2, outer_radius = 1e9, inner_radius = 0.0, root_width = 1e-9 }",
    "{ kind = \"wave\", mean = 1.0, top = { axis = \"radial\", ditches = 0, ditch_depth = 2.0, \
     ridge_height = 0.0, ditch_radius = 0.0, ridge_radius = 1e9 } }",
    "{ kind = \"polygon\", points = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]] }",
    "{ kind = \"circle\", radius = 1e-12 }",
    "{ on = \"held\", x_axis = \"+z\", normal = \"+z\" }",
    "{ on = \"held\", x_axis = [0.0, 0.0, 0.0] }",
    "1979-05-27T07:32:00Z",
];

const KEYS: &[&str] = &[
    "name",
    "kind",
    "length",
    "width",
    "value",
    "duration",
    "voltages",
    "default",
    "model",
    "dt",
    "gap",
    "count",
    "height",
    "rows",
    "cols",
    "size",
    "center",
    "outline",
    "thickness",
    "fixture",
    "placement",
    "swelling",
    "adsorption",
    "dissociation",
    "repeat",
    "until",
    "waveform",
    "cuts",
    "add",
    "radius",
    "points",
    "axis",
    "ditches",
    "zzz",
    "step",
    "plate",
    "obstacles",
];

/// One random mutation of `text` (as bytes: some mutations break UTF-8 on purpose).
fn mutate(rng: &mut Rng, text: &str) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.is_empty() {
        return format!("{} = {}\n", rng.pick(KEYS), rng.pick(VALUES)).into_bytes();
    }
    let line = rng.below(lines.len());
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    match rng.below(9) {
        0 => {
            // Replace the value of an assignment.
            if let Some((k, _)) = out[line].split_once('=') {
                out[line] = format!("{k}= {}", rng.pick(VALUES));
            }
        }
        1 => {
            // Insert a random key in a random place.
            out.insert(line, format!("{} = {}", rng.pick(KEYS), rng.pick(VALUES)));
        }
        2 => {
            // Truncate at a random byte (possibly inside a UTF-8 sequence).
            let mut bytes = text.as_bytes().to_vec();
            let at = rng.below(bytes.len());
            bytes.truncate(at);
            return bytes;
        }
        3 => {
            // Invalid UTF-8 at a random position.
            let mut bytes = text.as_bytes().to_vec();
            let at = rng.below(bytes.len());
            bytes.insert(at, *rng.pick(&[0xff_u8, 0xc3, 0x80, 0xfe]));
            return bytes;
        }
        4 => {
            out.remove(line);
        }
        5 => {
            let dup = out[line].clone();
            out.insert(line, dup);
        }
        6 => {
            // Misspell a key.
            if let Some((k, v)) = out[line].clone().split_once('=') {
                let mut k: Vec<char> = k.chars().collect();
                if k.len() > 2 {
                    let i = rng.below(k.len() - 1);
                    k.swap(i, i + 1);
                }
                out[line] = format!("{}={v}", k.into_iter().collect::<String>());
            }
        }
        7 => {
            // Replace a number inside the line by another value.
            let l = out[line].clone();
            if let Some(pos) = l.find(|c: char| c.is_ascii_digit()) {
                let end = l[pos..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map_or(l.len(), |e| pos + e);
                out[line] = format!("{}{}{}", &l[..pos], rng.pick(VALUES), &l[end..]);
            }
        }
        _ => {
            // Several mutations at once.
            let once = String::from_utf8_lossy(&mutate(rng, text)).into_owned();
            return mutate(rng, &once);
        }
    }
    (out.join("\n") + "\n").into_bytes()
}

fn shipped_designs() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect()
}

/// Loads one mutation of a shipped design: Ok(true) accepted, Ok(false) rejected with a
/// rendered error, Err the failure to report.
fn load_mutation(designs: &[(String, String)], case: u64) -> Result<bool, String> {
    // Each case has its own generator, so the cases are the same whichever thread runs them.
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ case.wrapping_mul(0xd1b5_4a32_d192_ed03));
    rng.next();
    let (name, text) = rng.pick(designs).clone();
    let bytes = mutate(&mut rng, &text);
    let outcome = std::panic::catch_unwind(|| {
        gelcad::pipeline::load_bytes(&name, &bytes, &[])
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    match outcome {
        Ok(Ok(())) => Ok(true),
        Ok(Err(msg)) if !msg.starts_with("error: ") => {
            Err(format!("case {case}: unrendered error {msg}"))
        }
        Ok(Err(msg)) if msg.contains("NaN") && !msg.contains("nan") => {
            Err(format!("case {case}: {msg}"))
        }
        Ok(Err(_)) => Ok(false),
        Err(_) => Err(format!(
            "case {case}: panic on a mutation of {name}:\n{}",
            String::from_utf8_lossy(&bytes)
        )),
    }
}

#[test]
fn ten_thousand_mutations_never_panic() {
    let designs = shipped_designs();
    assert!(
        designs.len() >= 20,
        "expected the book's designs in designs/"
    );
    // Loading runs the pre-flight (meshing): the cases are shared out over the cores.
    const CASES: u64 = 10_000;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let outcomes: Vec<Result<bool, String>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| {
                let designs = &designs;
                scope.spawn(move || {
                    (t..CASES)
                        .step_by(threads as usize)
                        .map(|case| load_mutation(designs, case))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| {
                w.join()
                    .expect("a fuzz worker panicked outside catch_unwind")
            })
            .collect()
    });
    let (mut accepted, mut rejected) = (0, 0);
    for outcome in outcomes {
        match outcome {
            Ok(true) => accepted += 1,
            Ok(false) => rejected += 1,
            Err(failure) => panic!("{failure}"),
        }
    }
    // The mutations must exercise both paths, or the test proves nothing.
    assert!(
        accepted > 500 && rejected > 3000,
        "accepted {accepted}, rejected {rejected}"
    );
}

#[test]
fn check_exits_0_or_2_on_mutations() {
    let designs = shipped_designs();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut codes = [0usize; 3];
    for case in 0..60 {
        let (_, text) = rng.pick(&designs).clone();
        let path = dir.path().join(format!("case{case}.toml"));
        std::fs::write(&path, mutate(&mut rng, &text)).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_gelcad"))
            .args(["check", "-q"])
            .arg(&path)
            .output()
            .unwrap();
        let code = out.status.code().expect("gelcad was killed by a signal");
        assert!(
            code == 0 || code == 2,
            "case {case}: exit {code}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        if code == 2 {
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(stderr.contains(&format!("case{case}.toml")), "{stderr}");
        }
        codes[code as usize] += 1;
    }
    assert!(codes[0] > 0 && codes[2] > 0, "{codes:?}");
}
