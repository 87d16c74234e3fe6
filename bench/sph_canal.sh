#!/usr/bin/env bash
# Wall time of the thesis' 0.5 s canal case: `sph-canal-w1` (the canal ring with its
# ampulla and sealing cupula under profile w1) at the thesis' finest resolution, 13 637
# fluid particles, on this machine's cores; median of RUNS runs, against the issue's
# aim (60 s on 2 cores) and against the reduced (lumped) model timed in the same runs.
# See BENCHMARKS.md, "SPH: the canal with ampulla and cupula".
#
#   bench/sph_canal.sh
#
# Environment: RUNS (default 3), SCENE (default sim/scenes/sph-canal-w1.toml),
# CARGO_TARGET_DIR.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${RUNS:-3}"
SCENE="${SCENE:-$ROOT/sim/scenes/sph-canal-w1.toml}"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/sph-canal.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
(cd "$ROOT" && cargo build --quiet --release -p vestib)
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/vestib"
for r in $(seq "$RUNS"); do
    "$BIN" simulate "$SCENE" --out "$WORK/out$r" --json >"$WORK/run$r.json"
done
python3 - "$WORK" "$RUNS" <<'PY' 2>/dev/null || awk_fallback=1
import json, statistics, sys
work, runs = sys.argv[1], int(sys.argv[2])
rs = [json.load(open(f"{work}/run{r}.json"))["run"] for r in range(1, runs + 1)]
wall = statistics.median(r["wall_s"] for r in rs)
red = statistics.median(r["reduced_wall_s"] for r in rs)
r = rs[0]
print(f"fluid particles {r['fluid_particles']}, wall particles {r['wall_particles']}, steps {r['steps']}")
print(f"SPH wall time, median of {runs}: {wall:.2f} s (runs: " + ", ".join(f"{x['wall_s']:.2f}" for x in rs) + ")")
print(f"ratio to the 60 s aim: {wall / 60:.2f}")
print(f"reduced model: {red * 1e3:.3f} ms; SPH / reduced: {wall / red:.3g}")
print(f"particle-updates/s: {statistics.median(x['particle_updates_per_s'] for x in rs):.3e}")
print(f"S1 discharge vs reduced model: {100 * r['error']:.2f} %; cupula volume vs reduced: {100 * r['cupula_error']:.2f} %")
print(f"largest density error {100 * r['max_density_error']:.3f} %, particles outside {r['max_particles_outside']}")
PY
if [ "${awk_fallback:-0}" = 1 ]; then
    # Without Python: the raw summaries.
    for r in $(seq "$RUNS"); do grep -E '"(wall_s|reduced_wall_s|steps|error|cupula_error)"' "$WORK/run$r.json"; done
fi
