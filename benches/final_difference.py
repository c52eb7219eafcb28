"""The largest difference between two runs' final observables (result.json "final"), less the
solver's own counts, relative to the observable's scale (its largest magnitude, 1 mm at least).
Shared by benches/solvers.sh, benches/newton.sh and benches/speed_unchanged.sh:
    python3 benches/final_difference.py A/result.json B/result.json  ->  "1.1e-01 (tip_y a vs b)"
    python3 benches/final_difference.py A/result.json B/result.json --except tip_y
leaves the named observables out (say tip_y, the lateral tip of a body symmetric about y = 0,
whose side is a round-off choice).
"""
import json
import sys

# The solver's own work, not observables.
SOLVER_COUNTS = {"factorizations", "newton_iterations", "step_halvings", "contact_resolves",
                 "field_evaluations", "krylov_iterations"}


def largest(a, b, skip=()):
    worst, which = 0.0, "-"

    def walk(x, y, path):
        nonlocal worst, which
        if isinstance(x, dict):
            for k in x:
                if k in y and k not in SOLVER_COUNTS and k not in skip:
                    walk(x[k], y[k], f"{path}.{k}" if path else k)
        elif isinstance(x, list):
            for i, (u, v) in enumerate(zip(x, y)):
                walk(u, v, f"{path}[{i}]")
        elif isinstance(x, (int, float)) and isinstance(y, (int, float)) and not isinstance(x, bool):
            d = abs(x - y) / max(1.0, abs(x), abs(y))
            if d > worst:
                worst, which = d, f"{path} {x:.6g} vs {y:.6g}"

    walk(a, b, "")
    return f"{worst:.1e} ({which})"


if __name__ == "__main__":
    rest = sys.argv[3:]
    if len(sys.argv) < 3 or (rest and (rest[0] != "--except" or len(rest) < 2)):
        sys.exit("usage: final_difference.py A/result.json B/result.json [--except KEY ...]")
    a, b = (json.load(open(p))["final"] for p in sys.argv[1:3])
    print(largest(a, b, set(rest[1:])))
