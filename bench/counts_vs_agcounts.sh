#!/usr/bin/env bash
# ActiGraph counts of seven days of 30 Hz three-axis raw data (18 144 000 samples, 60 s
# epochs): vestib-firmware's ActivityCounter, per sample (`push`) and batched
# (`push_slice`), against agcounts (`get_counts`) on the same data in the same run.
# See BENCHMARKS.md, "Counts: seven days at 30 Hz".
#
#   bench/counts_vs_agcounts.sh            # from the repository root (or anywhere)
#
# Environment:
#   AGCOUNTS_VENV   venv to use; created with `pip install agcounts==0.2.6` if it has no
#                   agcounts (default: ${XDG_CACHE_HOME:-~/.cache}/vestib/agcounts-venv)
#   AG_RUNS         agcounts runs, median reported (default 3)
#   RUST_RUNS       vestib runs, median reported (default 5)
#   DAYS            days of data (default 7)
#   SPLIT           1: also run `firmware/examples/counts_split.rs` on the data (whether a
#                   time-split band-pass reaches the sequential state bit for bit)
#   CARGO_TARGET_DIR  honoured, as everywhere
#
# The signal is generated once (numpy, seeded) into a temporary file of little-endian
# int16 in 1e-4 g (x, y, z per sample). Both sides read it and use k / 10000.0 as float64,
# the same doubles. Only the counting is timed: `get_counts` in Python, the push loop
# (plus `finish`) in Rust (`firmware/examples/counts_file.rs`); reading and converting
# the file is not. The epoch counts of both must be identical (all epochs are compared),
# else the script fails.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${AGCOUNTS_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/vestib/agcounts-venv}"
AG_RUNS="${AG_RUNS:-3}"
RUST_RUNS="${RUST_RUNS:-5}"
DAYS="${DAYS:-7}"
RATE=30
EPOCH=60

if ! "$VENV/bin/python" -c 'import agcounts' 2>/dev/null; then
    echo "creating venv $VENV with agcounts ..." >&2
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet agcounts==0.2.6
fi
PY="$VENV/bin/python"

WORK="$(mktemp -d "${TMPDIR:-/tmp}/counts-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
RAW="$WORK/raw.i16"

echo "building the release example ..." >&2
(cd "$ROOT" && cargo build --quiet --release -p vestib-firmware --example counts_file --example counts_split)
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/counts_file"

echo "generating $DAYS days at $RATE Hz into $RAW ..." >&2
"$PY" - "$RAW" "$DAYS" "$RATE" <<'EOF'
import sys
import numpy as np

path, days, rate = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
n = days * 86400 * rate
rng = np.random.default_rng(20240607)
t = np.arange(n, dtype=np.float64) / rate
START_H = 12.0  # the recording starts at noon, so the first and last epochs are awake
hour = (t / 3600.0 + START_H) % 24.0
# Activity level per minute: asleep 23-7 h (almost still), awake otherwise, with
# random bouts of walking/running of 1-30 min; level 0..1 held over each minute.
minutes = n // (60 * rate) + 1
level_min = rng.uniform(0.0, 0.25, minutes)
bouts = rng.random(minutes) < 0.04
for start in np.flatnonzero(bouts):
    level_min[start:start + rng.integers(1, 31)] = rng.uniform(0.4, 1.0)
minute_hour = (np.arange(minutes) / 60.0 + START_H) % 24.0
level_min[(minute_hour >= 23.0) | (minute_hour < 7.0)] *= 0.05
level = level_min[(np.arange(n) // (60 * rate))]
step_hz = 1.6 + 0.8 * level  # cadence rises with the level
phase = 2 * np.pi * np.cumsum(step_hz) / rate
out = np.empty((n, 3), dtype=np.int16)
offsets = (0.05, -0.98, 0.12)  # gravity mostly on y
for a in range(3):
    x = (
        offsets[a]
        + level * (0.9 - 0.2 * a) * np.sin(phase * (1 + 0.5 * a) + a)
        + level * 0.3 * np.sin(2 * phase + 0.7 * a)
        + 0.02 * np.sin(2 * np.pi * (0.01 + 0.003 * a) * t)
        + rng.normal(0.0, 0.004 + 0.03 * level)
    )
    # Lying down at night: gravity moves from y to z.
    night = (hour >= 23.0) | (hour < 7.0)
    if a == 1:
        x = np.where(night, x + 0.98 - 0.1, x)
    if a == 2:
        x = np.where(night, x - 0.95, x)
    out[:, a] = np.clip(np.round(x * 10000.0), -32767, 32767).astype(np.int16)
out.astype("<i2").tofile(path)
print(f"{n} samples, {out.nbytes / 1e6:.0f} MB", file=sys.stderr)
EOF

echo "agcounts: $AG_RUNS runs ..." >&2
"$PY" - "$RAW" "$RATE" "$EPOCH" "$AG_RUNS" "$WORK/ag.u32" >"$WORK/ag.txt" <<'EOF'
import sys
import time
import numpy as np
from agcounts.extract import get_counts

path, rate, epoch, runs, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
raw = np.fromfile(path, dtype="<i2").reshape(-1, 3).astype(np.float64) / 10000.0
print(f"samples {raw.shape[0]}")
walls = []
for i in range(runs):
    start = time.perf_counter()
    counts = get_counts(raw, freq=rate, epoch=epoch)
    wall = time.perf_counter() - start
    print(f"run {i} {wall:.6f}", flush=True)
    print(f"agcounts run {i}: {wall:.3f} s", file=sys.stderr)
    walls.append(wall)
print(f"median_s {float(np.median(walls)):.6f}")
counts = np.asarray(counts).astype(np.uint32)
print(f"epochs {counts.shape[0]}")
print("total " + " ".join(str(int(v)) for v in counts.astype(np.uint64).sum(axis=0)))
print("first " + " ".join(str(int(v)) for v in counts[0]))
print("last " + " ".join(str(int(v)) for v in counts[-1]))
counts.astype("<u4").tofile(out)
EOF

field() { grep "^$2 " "$1" | cut -d' ' -f2-; }
for path in push slice; do
    echo "vestib ($path): $RUST_RUNS runs ..." >&2
    COUNTS_PATH=$path "$BIN" "$RAW" "$RATE" "$EPOCH" "$RUST_RUNS" "$WORK/$path.u32" >"$WORK/$path.txt"
    grep '^run ' "$WORK/$path.txt" | sed "s/^/vestib $path /" >&2
    for key in samples epochs total first last; do
        a="$(field "$WORK/ag.txt" "$key")"
        v="$(field "$WORK/$path.txt" "$key")"
        if [[ "$a" != "$v" ]]; then
            echo "MISMATCH ($path) in $key: agcounts '$a', vestib '$v'" >&2
            exit 1
        fi
    done
    if ! cmp -s "$WORK/ag.u32" "$WORK/$path.u32"; then
        echo "MISMATCH ($path): epoch counts differ (cmp $WORK/ag.u32 $WORK/$path.u32)" >&2
        exit 1
    fi
done

runs() { grep '^run ' "$1" | cut -d' ' -f3 | xargs printf '%.3f '; }
SAMPLES="$(field "$WORK/ag.txt" samples)"
EPOCHS="$(field "$WORK/ag.txt" epochs)"
AG_S="$(field "$WORK/ag.txt" median_s)"
PU_S="$(field "$WORK/push.txt" median_s)"
SL_S="$(field "$WORK/slice.txt" median_s)"
AG_RUNS_S="$(runs "$WORK/ag.txt")"
PU_RUNS_S="$(runs "$WORK/push.txt")"
SL_RUNS_S="$(runs "$WORK/slice.txt")"

echo
echo "$SAMPLES samples ($DAYS days at $RATE Hz), $EPOCHS epochs of $EPOCH s; all epoch counts identical (both paths)"
echo "(total per axis: $(field "$WORK/ag.txt" total); first epoch: $(field "$WORK/ag.txt" first); last: $(field "$WORK/ag.txt" last))"
echo "agcounts runs (s): ${AG_RUNS_S% }; push: ${PU_RUNS_S% }; push_slice: ${SL_RUNS_S% }"
echo
awk -v n="$SAMPLES" -v ag="$AG_S" -v pu="$PU_S" -v sl="$SL_S" -v agr="$AG_RUNS" -v ver="$RUST_RUNS" 'BEGIN {
    print "| implementation | median wall (s) | ns/sample | ratio to agcounts | speed-up |"
    print "|---|---:|---:|---:|---:|"
    printf "| agcounts 0.2.6 `get_counts` (baseline, %d runs) | %.3f | %.1f | 1.00 | 1.0x |\n", agr, ag, 1e9 * ag / n
    printf "| vestib `ActivityCounter::push` per sample (%d runs) | %.3f | %.1f | %.3f | %.1fx |\n", ver, pu, 1e9 * pu / n, pu / ag, ag / pu
    printf "| vestib `ActivityCounter::push_slice` (%d runs) | %.3f | %.1f | %.3f | %.1fx |\n", ver, sl, 1e9 * sl / n, sl / ag, ag / sl
}'
if [[ "${SPLIT:-0}" == 1 ]]; then
    echo
    "${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/counts_split" "$RAW"
fi
