#!/usr/bin/env bash
# A raw week-long 30 Hz .gt3x to wear and intensity minutes per day, two ways, timed in
# the same run and checked to give the same numbers:
#   vestib:  `vestib epochs FILE.gt3x --per-epoch --out-dir DIR` (reads the .gt3x,
#            ActiGraph counts in 60 s epochs, Troiano 2008 non-wear on axis 1, Troiano
#            cut points, minutes per day);
#   peer:    pygt3x (read) + agcounts (60 s counts) + numpy/pandas (the same Troiano
#            non-wear and cut points, minutes per day), in a venv this script makes.
# See BENCHMARKS.md, "Raw GT3X to minutes per day: vestib vs pygt3x + agcounts + pandas".
#
#   bench/chain_vs_peer.sh            # from the repository root (or anywhere)
#
# Environment:
#   PEER_VENV   the venv (default ${XDG_CACHE_HOME:-~/.cache}/vestib/chain-venv), created
#               with the pinned versions below if it lacks any of them
#   PEER_RUNS   peer runs, median reported (default 3)
#   VESTIB_RUNS vestib runs, median reported (default 5)
#   CPU         the core both run on, `taskset -c CPU` (default 0; empty: no pinning)
#   DAYS        days of data (default 7)
#   CARGO_TARGET_DIR  honoured, as everywhere
#
# Each run is a whole process (`/usr/bin/time`: wall, user and system CPU seconds) on
# one core, with BLAS/OpenMP threads at 1: the CPU ratio is per core. The peer also
# reports its stages (imports, read, counts, minutes and days). The script fails unless
# every minute's three axis counts, wear flag and intensity, and every day's minutes,
# wear minutes, validity and intensity minutes are identical between the two.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${PEER_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/vestib/chain-venv}"
PEER_RUNS="${PEER_RUNS:-3}"
VESTIB_RUNS="${VESTIB_RUNS:-5}"
CPU="${CPU-0}"
DAYS="${DAYS:-7}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
# The peer chain, pinned (agcounts imports mne's filter module when it is there).
PINS=(pygt3x==0.7.1 agcounts==0.2.6 numpy==2.4.6 scipy==1.17.1 pandas==3.1.2 mne==1.13.2)
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (apt-get install -y time)" >&2; exit 1; }

if ! "$VENV/bin/python" - "${PINS[@]}" 2>/dev/null <<'EOF'
import sys
from importlib.metadata import version
sys.exit(any(version(p.split("==")[0]) != p.split("==")[1] for p in sys.argv[1:]))
EOF
then
    echo "creating venv $VENV with ${PINS[*]} ..." >&2
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet "${PINS[@]}"
fi
PY="$VENV/bin/python"

WORK="$(mktemp -d "${TMPDIR:-/tmp}/chain-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
GT3X="$WORK/week.gt3x"

echo "building the release binary and the file writer ..." >&2
(cd "$ROOT" && cargo build --quiet --release -p vestib --bin vestib \
    && cargo build --quiet --release -p vestib --features testdata --example chain_week_gt3x)
VESTIB="$TARGET/release/vestib"
echo "writing $DAYS days at 30 Hz into $GT3X ..." >&2
"$TARGET/release/examples/chain_week_gt3x" "$GT3X" "$DAYS" >&2

cat >"$WORK/peer.py" <<'EOF'
"""pygt3x + agcounts + pandas: a raw .gt3x to wear and intensity minutes per day."""
import time

t0 = time.perf_counter()
import sys

import numpy as np
import pandas as pd
from agcounts.extract import get_counts
from pygt3x.reader import FileReader

t1 = time.perf_counter()
path, out = sys.argv[1], sys.argv[2]
with FileReader(path) as reader:
    acc = reader.to_pandas()
rate = reader.info.sample_rate
t2 = time.perf_counter()

# pygt3x gives float32 X, Y, Z (k / 256 is exact in it); agcounts takes float64.
counts = get_counts(acc[["X", "Y", "Z"]].to_numpy(dtype=np.float64), freq=rate, epoch=60)
t3 = time.perf_counter()
assert (counts == np.round(counts)).all()
counts = counts.astype(np.int64)

# ActiLife's axes from X, Y, Z data: Axis1 = Y, Axis2 = X, Axis3 = Z.
axis1, axis2, axis3 = counts[:, 1], counts[:, 0], counts[:, 2]


def troiano_nonwear(c, min_len=60, spike_max=100, spike_tolerance=2):
    """Troiano 2008 / NCI: a run of >= 60 zero minutes, allowing up to 2 consecutive
    minutes of 1-100 counts inside; the period ends at its last zero minute."""
    nonwear = np.zeros(len(c), dtype=bool)
    first = last = None
    spikes = 0
    for i, v in enumerate(c.tolist()):
        if first is None:
            if v == 0:
                first = last = i
        elif v == 0:
            last, spikes = i, 0
        elif v <= spike_max and spikes < spike_tolerance:
            spikes += 1
        else:
            if last - first + 1 >= min_len:
                nonwear[first : last + 1] = True
            first, spikes = None, 0
    if first is not None and last - first + 1 >= min_len:
        nonwear[first : last + 1] = True
    return nonwear


# Minute i starts 60 i s after the first record's second (the device's local clock).
start = pd.Timestamp(int(np.floor(acc.index[0])), unit="s")
clock = start + pd.to_timedelta(60 * np.arange(len(counts)), unit="s")
minutes = pd.DataFrame(
    {
        "clock": clock.strftime("%Y-%m-%d %H:%M:%S"),
        "local_date": clock.strftime("%Y-%m-%d"),
        "axis1": axis1,
        "axis2": axis2,
        "axis3": axis3,
        "wear": (~troiano_nonwear(axis1)).astype(int),
        # Troiano 2008 cut points on axis 1: light 100, moderate 2020, vigorous 5999.
        "intensity": np.select(
            [axis1 >= 5999, axis1 >= 2020, axis1 >= 100],
            ["vigorous", "moderate", "light"],
            "sedentary",
        ),
    }
)
worn = minutes[minutes.wear == 1]
per_class = pd.crosstab(worn.local_date, worn.intensity).reindex(
    columns=["sedentary", "light", "moderate", "vigorous"], fill_value=0
)
days = minutes.groupby("local_date").agg(
    minutes=("axis1", "size"), wear_minutes=("wear", "sum")
)
days = days.join(per_class.add_suffix("_min")).fillna(0).astype(int)
days.insert(2, "valid", np.where(days.wear_minutes >= 8 * 60, "true", "false"))
days.index.name = "date"
minutes.to_csv(f"{out}/minutes.csv", index=False)
days.to_csv(f"{out}/days.csv")
t4 = time.perf_counter()
print(f"stages import {t1 - t0:.3f} read {t2 - t1:.3f} counts {t3 - t2:.3f} days {t4 - t3:.3f}")
print(f"samples {len(acc)} minutes {len(minutes)} days {len(days)}")
EOF

cat >"$WORK/compare.py" <<'EOF'
"""Fails unless vestib's and the peer's minutes and days are identical."""
import sys

import pandas as pd

vdir, pdir = sys.argv[1], sys.argv[2]
vm = pd.read_csv(f"{vdir}/week.minutes.csv", dtype=str)
pm = pd.read_csv(f"{pdir}/minutes.csv", dtype=str)
cols = ["clock", "local_date", "axis1", "axis2", "axis3", "wear", "intensity"]
vd = pd.read_csv(f"{vdir}/days.csv", dtype=str)
pd_ = pd.read_csv(f"{pdir}/days.csv", dtype=str)
dcols = ["date", "minutes", "wear_minutes", "valid", "sedentary_min", "light_min",
         "moderate_min", "vigorous_min"]
bad = []
if len(vm) != len(pm):
    bad.append(f"minutes: vestib {len(vm)}, peer {len(pm)}")
else:
    for c in cols:
        diff = (vm[c] != pm[c]).sum()
        if diff:
            i = (vm[c] != pm[c]).idxmax()
            bad.append(f"minutes.{c}: {diff} differ, first at {i}: vestib {vm[c][i]!r}, peer {pm[c][i]!r}")
if len(vd) != len(pd_) or not (vd[dcols].values == pd_[dcols].values).all():
    bad.append("days differ:\n" + vd[dcols].to_string() + "\n" + pd_[dcols].to_string())
if bad:
    print("MISMATCH\n" + "\n".join(bad))
    sys.exit(1)
tot = [int(vm[c].astype(int).sum()) for c in ("axis1", "axis2", "axis3")]
print(f"identical: {len(vm)} minutes (axis totals {tot[0]} {tot[1]} {tot[2]}, "
      f"{int(vm.wear.astype(int).sum())} worn), {len(vd)} days")
print(vd[dcols].to_string(index=False))
EOF

PIN=()
if [ -n "$CPU" ]; then PIN=(taskset -c "$CPU"); fi
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 RAYON_NUM_THREADS=1

# timed OUTFILE CMD... -> appends "wall user sys" to OUTFILE; the command's stdout to OUTFILE.out
timed() {
    local out="$1"
    shift
    /usr/bin/time -f "%e %U %S" -o "$WORK/time" "${PIN[@]}" "$@" >"$out.out" 2>"$WORK/stderr" \
        || { cat "$WORK/stderr" "$out.out" >&2; exit 1; }
    cat "$WORK/time" >>"$out"
}

mkdir -p "$WORK/v" "$WORK/p"
: >"$WORK/vestib.t"
: >"$WORK/peer.t"
: >"$WORK/stages"
# Interleaved, so both see the same machine.
for i in $(seq 1 "$((PEER_RUNS > VESTIB_RUNS ? PEER_RUNS : VESTIB_RUNS))"); do
    if [ "$i" -le "$VESTIB_RUNS" ]; then
        timed "$WORK/vestib.t" "$VESTIB" epochs "$GT3X" --per-epoch --out-dir "$WORK/v"
        echo "vestib run $i: $(tail -1 "$WORK/vestib.t") (wall user sys, s)" >&2
    fi
    if [ "$i" -le "$PEER_RUNS" ]; then
        timed "$WORK/peer.t" "$PY" "$WORK/peer.py" "$GT3X" "$WORK/p"
        grep '^stages' "$WORK/peer.t.out" >>"$WORK/stages"
        echo "peer run $i: $(tail -1 "$WORK/peer.t") (wall user sys, s); $(grep '^stages' "$WORK/peer.t.out")" >&2
    fi
done

echo
"$PY" "$WORK/compare.py" "$WORK/v" "$WORK/p"
echo
"$PY" - "${PINS[@]}" <<'EOF'
import platform, sys
from importlib.metadata import version
print(f"Python {platform.python_version()}; " + ", ".join(
    f"{p.split('==')[0]} {version(p.split('==')[0])}" for p in sys.argv[1:]))
EOF
echo "vestib $(git -C "$ROOT" rev-parse --short HEAD), $(rustc --version | cut -d' ' -f1-2); CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), pinned to core ${CPU:-none}"
echo

# median of column COL (1 wall, 2 user, 3 sys, 4 user+sys) of FILE
median() {
    awk -v c="$2" '{v = (c == 4) ? $2 + $3 : $c; print v}' "$1" | sort -g \
        | awk '{a[NR] = $1} END {if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2}'
}
VW="$(median "$WORK/vestib.t" 1)"
VC="$(median "$WORK/vestib.t" 4)"
PW="$(median "$WORK/peer.t" 1)"
PC="$(median "$WORK/peer.t" 4)"
stage() {
    awk -v k="$1" '{for (i = 1; i < NF; i++) if ($i == k) print $(i + 1)}' "$WORK/stages" | sort -g \
        | awk '{a[NR] = $1} END {if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2}'
}
echo "peer stages, median s: imports $(stage import), read (pygt3x) $(stage read), counts (agcounts) $(stage counts), minutes and days (pandas) $(stage days)"
echo "runs (wall user sys): vestib: $(tr '\n' ';' <"$WORK/vestib.t" | sed 's/;$//; s/;/; /g')"
echo "                      peer:   $(tr '\n' ';' <"$WORK/peer.t" | sed 's/;$//; s/;/; /g')"
echo
awk -v vw="$VW" -v vc="$VC" -v pw="$PW" -v pc="$PC" -v vr="$VESTIB_RUNS" -v pr="$PEER_RUNS" 'BEGIN {
    print "| chain | runs | median wall (s) | median CPU user+sys (s) | CPU ratio to peer | speed-up per core |"
    print "|---|---:|---:|---:|---:|---:|"
    printf "| pygt3x + agcounts + pandas (peer) | %d | %.3f | %.3f | 1.000 | 1.0x |\n", pr, pw, pc
    printf "| vestib `epochs FILE.gt3x` | %d | %.3f | %.3f | %.4f | %.1fx |\n", vr, vw, vc, vc / pc, pc / vc
}'
