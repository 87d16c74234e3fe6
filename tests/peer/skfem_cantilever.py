#!/usr/bin/env python3
"""Peer check of vestib-sim's modal FEM: plane-strain Q4 cantilever in scikit-fem.

Cantilever [0, L] x [0, H], L = 1 m, H = 0.1 m, E = 1000 Pa, nu = 0.3, rho = 1 kg/m^3,
x = 0 edge clamped, structured nx x ny bilinear quads (ElementQuad1, default 2x2
Gauss), plane strain (3D Lame parameters), consistent mass. Lowest 4 frequencies by
scipy.sparse.linalg.eigsh(K, k, M, sigma=0). Writes
tests/fixtures/modal/skfem_cantilever.json.

Run: ~/.cache/vestib/skfem-venv/bin/python tests/peer/skfem_cantilever.py
"""
import json
import os

import numpy as np
import scipy
import scipy.sparse.linalg as sla
import skfem
from skfem import Basis, BilinearForm, ElementQuad1, ElementVector, MeshQuad, asm, condense
from skfem.helpers import dot
from skfem.models.elasticity import lame_parameters, linear_elasticity

L, H, E, NU, RHO = 1.0, 0.1, 1000.0, 0.3, 1.0
MESHES = [(20, 2), (40, 4), (80, 8)]
N_MODES = 4


@BilinearForm
def mass(u, v, w):
    return RHO * dot(u, v)


def frequencies(nx, ny):
    m = MeshQuad.init_tensor(np.linspace(0, L, nx + 1), np.linspace(0, H, ny + 1))
    basis = Basis(m, ElementVector(ElementQuad1()))
    lam, mu = lame_parameters(E, NU)
    K = asm(linear_elasticity(lam, mu), basis)
    M = asm(mass, basis)
    fixed = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    free = np.setdiff1d(np.arange(basis.N), fixed)
    Kf = K[free][:, free]
    Mf = M[free][:, free]
    w2, _ = sla.eigsh(Kf, k=N_MODES, M=Mf, sigma=0.0, which="LM", tol=1e-14)
    w2 = np.sort(w2)
    return [float(np.sqrt(x) / (2 * np.pi)) for x in w2]


def main():
    out = {
        "description": "plane-strain Q4 cantilever, x=0 clamped, lowest 4 frequencies (Hz)",
        "length_m": L,
        "height_m": H,
        "youngs_pa": E,
        "poisson": NU,
        "density_kg_m3": RHO,
        "versions": {"scikit-fem": skfem.__version__, "scipy": scipy.__version__, "numpy": np.__version__},
        "cases": [{"nx": nx, "ny": ny, "freqs_hz": frequencies(nx, ny)} for nx, ny in MESHES],
    }
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, "..", "fixtures", "modal", "skfem_cantilever.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=2)
        f.write("\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
