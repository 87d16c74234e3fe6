#!/usr/bin/env bash
# Binary logistic regression on 1 000 000 rows x 5 predictors: `vestib stats logit`
# against statsmodels `Logit(...).fit()` on the same CSV in the same run. See
# BENCHMARKS.md, "Logistic regression: 1 M rows x 5 predictors".
#
#   bench/logit_vs_statsmodels.sh
#
# Environment:
#   STATS_VENV   venv with numpy, pandas and statsmodels; created if missing
#                (default: ${XDG_CACHE_HOME:-~/.cache}/vestib/stats-venv)
#   RUNS         runs of each side, median reported (default 3)
#   ROWS         rows (default 1000000)
#   CARGO_TARGET_DIR  honoured
#
# Timed: vestib end to end (process wall: read + parse the CSV, fit, Hosmer-Lemeshow,
# JSON) and, from `--timings`, its fit alone; statsmodels: `pandas.read_csv` and the fit
# (`Logit(y, add_constant(X)).fit(disp=0)`, Newton, tol 1e-8) separately. The script
# fails unless the coefficients and standard errors agree to 1e-6 relative.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${STATS_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/vestib/stats-venv}"
RUNS="${RUNS:-3}"
ROWS="${ROWS:-1000000}"

if ! "$VENV/bin/python" -c 'import statsmodels, pandas' 2>/dev/null; then
    echo "creating venv $VENV with statsmodels ..." >&2
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet numpy pandas statsmodels
fi
PY="$VENV/bin/python"

WORK="$(mktemp -d "${TMPDIR:-/tmp}/logit-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
CSV="$WORK/data.csv"

echo "building vestib (release) ..." >&2
(cd "$ROOT" && cargo build --quiet --release -p vestib)
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/vestib"

echo "generating $ROWS rows ..." >&2
"$PY" - "$CSV" "$ROWS" <<'PYEOF'
import sys
import numpy as np
path, n = sys.argv[1], int(sys.argv[2])
rng = np.random.default_rng(20261214)
X = rng.normal(size=(n, 5)) * np.array([1.0, 2.0, 0.5, 3.0, 1.5]) + np.array([0, 1, -1, 2, 0])
eta = -0.3 + X @ np.array([0.4, -0.2, 0.8, 0.05, -0.3])
y = (rng.random(n) < 1 / (1 + np.exp(-eta))).astype(int)
with open(path, "w") as f:
    f.write("y,x1,x2,x3,x4,x5\n")
    np.savetxt(f, np.column_stack([y, X]), fmt=["%d"] + ["%.6f"] * 5, delimiter=",")
PYEOF

echo "statsmodels: $RUNS runs ..." >&2
"$PY" - "$CSV" "$RUNS" >"$WORK/sm.txt" <<'PYEOF'
import sys, time, json
import numpy as np, pandas as pd, statsmodels, statsmodels.api as sm
path, runs = sys.argv[1], int(sys.argv[2])
reads, fits = [], []
for _ in range(runs):
    t0 = time.perf_counter(); df = pd.read_csv(path); t1 = time.perf_counter()
    X = sm.add_constant(df[["x1", "x2", "x3", "x4", "x5"]])
    r = sm.Logit(df["y"], X).fit(disp=0)
    t2 = time.perf_counter()
    reads.append(t1 - t0); fits.append(t2 - t1)
print("read", np.median(reads)); print("fit", np.median(fits))
print("total", np.median(np.array(reads) + np.array(fits)))
print("params", json.dumps([float(v) for v in np.r_[r.params.values[1:], r.params.values[0]]]))
print("bse", json.dumps([float(v) for v in np.r_[r.bse.values[1:], r.bse.values[0]]]))
print("versions", f"statsmodels {statsmodels.__version__}, pandas {pd.__version__}, numpy {np.__version__}, Python {sys.version.split()[0]}")
PYEOF

echo "vestib: $RUNS runs ..." >&2
: >"$WORK/ve.txt"
for i in $(seq "$RUNS"); do
    s=$(date +%s.%N)
    "$BIN" stats logit "$CSV" --x x1,x2,x3,x4,x5 --y y --json --timings >"$WORK/ve.json" 2>"$WORK/ve.err"
    e=$(date +%s.%N)
    fit=$(sed -n 's/.*analysis \([0-9.]*\) s.*/\1/p' "$WORK/ve.err")
    read=$(sed -n 's/.*read \([0-9.]*\) s.*/\1/p' "$WORK/ve.err")
    echo "$(echo "$e - $s" | bc -l) $read $fit" >>"$WORK/ve.txt"
done

"$PY" - "$WORK/sm.txt" "$WORK/ve.txt" "$WORK/ve.json" "$ROWS" <<'PYEOF'
import sys, json
import numpy as np
sm = dict(l.split(" ", 1) for l in open(sys.argv[1]).read().splitlines())
ve = np.loadtxt(sys.argv[2], ndmin=2)
fit = json.load(open(sys.argv[3]))
rows = int(sys.argv[4])
b = np.array([c["b"] for c in fit["coefficients"]]); se = np.array([c["se"] for c in fit["coefficients"]])
pb = np.array(json.loads(sm["params"])); pse = np.array(json.loads(sm["bse"]))
db = np.max(np.abs(b - pb) / np.abs(pb)); dse = np.max(np.abs(se - pse) / pse)
if db > 1e-6 or dse > 1e-6:
    sys.exit(f"MISMATCH: max relative difference B {db:.2e}, SE {dse:.2e}")
smr, smf, smt = float(sm["read"]), float(sm["fit"]), float(sm["total"])
vt, vr, vf = np.median(ve[:, 0]), np.median(ve[:, 1]), np.median(ve[:, 2])
print(f"{rows} rows x 5 predictors; coefficients agree (max rel. diff B {db:.1e}, SE {dse:.1e}); {sm['versions']}")
print()
print("| step | statsmodels (s) | vestib (s) | vestib / statsmodels |")
print("|---|---:|---:|---:|")
print(f"| read the CSV | {smr:.3f} | {vr:.3f} | {vr / smr:.2f} |")
print(f"| fit (+ Hosmer-Lemeshow for vestib) | {smf:.3f} | {vf:.3f} | {vf / smf:.2f} |")
print(f"| end to end (vestib: process wall) | {smt:.3f} | {vt:.3f} | {vt / smt:.2f} |")
PYEOF
