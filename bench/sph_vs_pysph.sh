#!/usr/bin/env bash
# Particle-updates per second of vestib's SPH against PySPH on PySPH's own 2D
# Poiseuille example (pysph/examples/poiseuille.py: channel 1 x 0.4 periodic, nu = 0.01,
# Re = 0.0125, Vmax = 1.25e-4, c0 = 10 Vmax, transport-velocity scheme), same machine,
# same run. See BENCHMARKS.md, "SPH: 2D Poiseuille".
#
#   bench/sph_vs_pysph.sh
#
# Environment: PYSPH_VENV (default ${XDG_CACHE_HOME:-~/.cache}/vestib/pysph-venv, created
# with pysph if missing), NX (default "30 60" particles across; our periodic cells need the 0.4-long channel to hold 3 kernel supports, so not fewer than 30), TF (default 10, the
# example's time units), CARGO_TARGET_DIR.
#
# vestib runs the same channel (lengths read as m) with its own scheme (WCSPH, Wendland
# C2 at h = 1.5 dx, Adami walls, adaptive step) through `vestib simulate --json`, on 2
# threads; PySPH runs through bench/peer/pysph_poiseuille.py (warm compile cache, timed
# solver loop) without OpenMP and with OpenMP on 2 threads. Particle-updates/s = fluid
# particles x steps / wall time of the stepping loop; both also report the relative L2
# error of u(y) at TF against the analytic start-up series.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${PYSPH_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/vestib/pysph-venv}"
NX="${NX:-30 60}"
TF="${TF:-10}"
if ! "$VENV/bin/python" -c 'import pysph' 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet "numpy<2" "cython<3" mako pytools
    "$VENV/bin/pip" install --quiet --no-build-isolation pysph
fi
WORK="$(mktemp -d "${TMPDIR:-/tmp}/sph-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
(cd "$ROOT" && cargo build --quiet --release -p vestib)
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/vestib"
# PySPH: tau = W^2 / nu = 100, so t_end_over_tau = TF / 100.
for n in $NX; do
    cat >"$WORK/p$n.toml" <<TOML
[scene]
name = "pysph-poiseuille"
description = "PySPH's Poiseuille case"
[sph]
case = "poiseuille-2d"
width_mm = 1000.0
length_mm = 400.0
u_max_mm_s = 0.125
nu_m2_s = 0.01
particles_across = $n
t_end_over_tau = $(python3 -c "print($TF / 100)")
mach_factor = 10
samples = 1
TOML
    "$BIN" simulate "$WORK/p$n.toml" --out "$WORK/o$n" --json >"$WORK/v$n.json"
done
# shellcheck disable=SC2086
"$VENV/bin/python" "$ROOT/bench/peer/pysph_poiseuille.py" --nx $NX --threads 1 2 --tf "$TF" >"$WORK/pysph.jsonl"
python3 - "$WORK" "$NX" <<'PY'
import json, sys
work, nx = sys.argv[1], [int(n) for n in sys.argv[2].split()]
py = [json.loads(l) for l in open(f"{work}/pysph.jsonl") if l.strip()]
print("| particles across | fluid particles | solver | threads | steps | wall (s) | particle-updates/s | ratio to PySPH (2 threads) | L2 error at tf |")
print("|---:|---:|---|---:|---:|---:|---:|---:|---:|")
for n in nx:
    v = json.load(open(f"{work}/v{n}.json"))["run"]
    rows = [r for r in py if r["nx"] == n]
    ref = next((r["updates_per_s"] for r in rows if r["threads"] == 2), None)
    for r in sorted(rows, key=lambda r: r["threads"]):
        ratio = r["updates_per_s"] / ref if ref else float("nan")
        print(f"| {n} | {r['n_fluid']} | PySPH TVF | {r['threads']} | {r['steps']} | {r['wall_s']:.3f} | {r['updates_per_s']:.3e} | {ratio:.2f} | {r['l2_rel_error']:.4f} |")
    ratio = v["particle_updates_per_s"] / ref if ref else float("nan")
    print(f"| {n} | {v['fluid_particles']} | vestib WCSPH | 2 | {v['steps']} | {v['wall_s']:.3f} | {v['particle_updates_per_s']:.3e} | {ratio:.2f} | {v['error']:.4f} |")
PY
