#!/usr/bin/env bash
# The 3D cupula at M4 (2128 nodes, 9828 tetrahedra), lowest 10 modes: vestib's FEM,
# RPIM and NNRPIM v1/v2 (`vestib simulate`, release) against scikit-fem + SciPy's shift-invert `eigsh` on
# the same mesh in the same run. See BENCHMARKS.md, "Cupula free vibration".
#
#   bench/modal_vs_skfem.sh
#
# Environment: SKFEM_VENV (default ${XDG_CACHE_HOME:-~/.cache}/vestib/skfem-venv, created
# with scikit-fem, scipy, numpy if missing), RUNS (default 3), CARGO_TARGET_DIR.
#
# vestib's times are its own per-run wall times (assembly + sparse Cholesky + Lanczos,
# from --json), median over RUNS invocations. scikit-fem's: assembly (K and M with
# ElementTetP1, ElementVector) plus `eigsh(K, 10, M, sigma=0)` on the free DOFs, median of
# RUNS. The mesh and its clamped nodes come from the .vtu vestib writes. The script
# fails unless the FEM frequencies agree to 1e-8 relative.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SKFEM_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/vestib/skfem-venv}"
RUNS="${RUNS:-3}"
if ! "$VENV/bin/python" -c 'import skfem, scipy' 2>/dev/null; then
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet scikit-fem scipy numpy
fi
WORK="$(mktemp -d "${TMPDIR:-/tmp}/modal-bench.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
(cd "$ROOT" && cargo build --quiet --release -p vestib)
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/vestib"
cat >"$WORK/scene.toml" <<'TOML'
[scene]
name = "cupula-3d-m4"
description = "3D cupula, M4, lowest 10 modes"
[modal]
geometry = "cupula-3d"
methods = ["fem", "fem-anp", "rpim", "nnrpim-v1", "nnrpim-v2"]
levels = [4]
modes = 10
target_mode = 2
TOML
for i in $(seq "$RUNS"); do
    "$BIN" simulate "$WORK/scene.toml" --out "$WORK/out" --json >"$WORK/run$i.json" 2>/dev/null
done
"$VENV/bin/python" - "$WORK" "$RUNS" <<'PY'
import json, re, sys, time
import numpy as np, scipy, scipy.sparse.linalg as sla, skfem
from skfem import Basis, BilinearForm, ElementTetP1, ElementVector, MeshTet, asm
from skfem.helpers import dot
from skfem.models.elasticity import lame_parameters, linear_elasticity
work, runs = sys.argv[1], int(sys.argv[2])
vtu = open(f"{work}/out/modes-fem-q4-plane-strain-tet4.vtu").read()
def array(name):
    m = re.search(rf'Name="{name}"[^>]*>\n(.*?)</DataArray>', vtu, re.S)
    return np.array(m.group(1).split(), dtype=float)
pts = array("Points").reshape(-1, 3)
tets = array("connectivity").astype(int).reshape(-1, 4)
clamped = array("clamped").astype(bool)
E, NU, RHO = 5.0, 0.49, 1000.0
lam, mu = lame_parameters(E, NU)
@BilinearForm
def mass(u, v, w):
    return RHO * dot(u, v)
walls, freqs = [], None
for _ in range(runs):
    t0 = time.perf_counter()
    mesh = MeshTet(pts.T.copy(), tets.T.copy())
    basis = Basis(mesh, ElementVector(ElementTetP1()))
    K = asm(linear_elasticity(lam, mu), basis)
    M = asm(mass, basis)
    # ElementVector(P1) DOFs: node-major interleaved? use nodal_dofs to map.
    fixed = basis.nodal_dofs[:, clamped].ravel()
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    Kf, Mf = K[free][:, free], M[free][:, free]
    w2 = np.sort(sla.eigsh(Kf, 10, Mf, sigma=0, which="LM")[0])
    walls.append(time.perf_counter() - t0)
    freqs = np.sqrt(w2) / (2 * np.pi)
rs = [json.load(open(f"{work}/run{i + 1}.json"))["runs"] for i in range(runs)]
def med(method):
    return float(np.median([next(r["wall_s"] for r in run if r["method"].startswith(method + " ") or r["method"] == method) for run in rs]))
fem = np.array(next(r["frequencies_hz"] for r in rs[0] if r["method"].startswith("FEM (")))
def freqs_of(method):
    return np.array(next(r["frequencies_hz"] for r in rs[0] if r["method"].startswith(method)))
rpim = freqs_of("RPIM")
d = np.max(np.abs(fem - freqs) / freqs)
if d > 1e-8:
    sys.exit(f"MISMATCH: vestib FEM vs scikit-fem max relative difference {d:.2e}\n{fem}\n{freqs}")
sk = float(np.median(walls))
print(f"3D cupula M4: {len(pts)} nodes, {len(tets)} tets, {int((~clamped).sum()) * 3} free DOFs, 10 modes; "
      f"FEM equals scikit-fem {skfem.__version__} to {d:.1e}; scipy {scipy.__version__}")
print()
print("| solver | median wall (s) | ratio to scikit-fem | f1 (Hz) | f2 (Hz) | f10 (Hz) |")
print("|---|---:|---:|---:|---:|---:|")
print(f"| scikit-fem assembly + SciPy eigsh (sigma = 0) | {sk:.3f} | 1.00 | {freqs[0]:.3f} | {freqs[1]:.3f} | {freqs[9]:.3f} |")
print(f"| vestib FEM (Tet4, sparse Cholesky + Lanczos) | {med('FEM'):.3f} | {med('FEM') / sk:.2f} | {fem[0]:.3f} | {fem[1]:.3f} | {fem[9]:.3f} |")
anp = freqs_of("FEM-ANP")
print(f"| vestib FEM-ANP (average nodal pressure Tet4) | {med('FEM-ANP'):.3f} | {med('FEM-ANP') / sk:.2f} | {anp[0]:.3f} | {anp[1]:.3f} | {anp[9]:.3f} |")
print(f"| vestib RPIM 1 (27-node supports) | {med('RPIM'):.3f} | {med('RPIM') / sk:.2f} | {rpim[0]:.3f} | {rpim[1]:.3f} | {rpim[9]:.3f} |")
for name, label in [("NNRPIM v1", "first-degree natural neighbours"), ("NNRPIM v2", "second-degree")]:
    f = freqs_of(name)
    print(f"| vestib {name} ({label}, Voronoi sub-cells) | {med(name):.3f} | {med(name) / sk:.2f} | {f[0]:.3f} | {f[1]:.3f} | {f[9]:.3f} |")
PY
