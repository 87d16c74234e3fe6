#!/usr/bin/env python3
"""Peer-reference fixtures: ActiGraph counts from `agcounts` (Neishabouri et al. 2022).

What it does
------------
For each supported sample rate (30, 40, 50, 60, 70, 80, 90, 100 Hz and the separate
power-of-two path 32, 64, 128, 256 Hz) it builds a deterministic synthetic three-axis
raw signal of 150 s plus 7 samples (so the last 1/5/10/60 s epochs are incomplete),
stores it as `tests/fixtures/agcounts/raw_<rate>hz.csv` and runs
`agcounts.extract.get_counts(raw, freq=rate, epoch=e)` for e = 1, 5, 10, 60 s, and
once more with 1 s epochs on the first exactly 150 s of it (`exact_length_*`: at
32-256 Hz the last 30 Hz sample, which agcounts sets to 0, then lies inside the last
complete epoch). The counts of all rates and epochs go into
`tests/fixtures/agcounts/counts.json`.

The raw CSV holds integers in units of 0.1 mg (1e-4 g), one `x,y,z` row per sample,
no header. agcounts is fed exactly `int / 10000.0` as float64, which is also what
the Rust test (`tests/counts_vs_agcounts.rs`) computes, so both sides see the same
doubles (IEEE division is correctly rounded in both languages).

The signal per axis: a gravity offset, sums of sinusoids at 0.3-5 Hz with amplitudes
up to ~2 g, a burst with 8-14 Hz content (to exercise the resamplers' aliasing), two
still periods (constant value), one single-sample spike of ~4 g, and a little
seeded Gaussian noise; axes differ in frequencies, phases and offsets. Values are
clipped to +-8 g.

`pow2_end_step` in counts.json: at 32, 64, 128, 256 Hz, 10 s + 1 sample of 0 g whose
last 1/16 s steps to (40, -40, 0) g, with agcounts' 1 s counts. Only such a step makes
the end of the power-of-two path (the FIR's zero padding past the end, the last 30 Hz
sample that agcounts sets to 0) show in a complete epoch.

If `pygt3x` can read `/work/shared/data/actigraph/example.gt3x` (100 Hz), its 5-s
counts (input converted to float64; pygt3x returns float32, whose values k/256 are
exact in float64) go into `tests/fixtures/agcounts/example_gt3x_5s.json`, together
with ActiLife's counts from `example5sec.agd` and whether they agree. The same samples
printed with 3 decimals, as ActiLife's RAW CSV export prints them, and read back give
`tests/fixtures/agcounts/example_rawcsv_3dp_5s.json` (agcounts on a RAW CSV export; the
Rust test writes that CSV from vestib's own GT3X reader). The gt3x itself is not copied
into the repo.

Versions used
-------------
agcounts 0.2.6, numpy 2.4.6, scipy 1.17.1, pandas 3.1.2, pygt3x 0.7.1 (Python 3).

How to rerun
------------
    python3 -m venv /tmp/agvenv
    /tmp/agvenv/bin/pip install agcounts==0.2.6 pygt3x==0.7.1
    /tmp/agvenv/bin/python tests/peer/agcounts_fixtures.py   # from the repo root
    /tmp/agvenv/bin/python tests/peer/agcounts_fixtures.py --rawcsv-only   # only example_rawcsv_3dp_5s.json
"""

import json
import os
import sqlite3
import sys

import numpy as np
from agcounts.extract import get_counts

RATES = [30, 40, 50, 60, 70, 80, 90, 100, 32, 64, 128, 256]
EPOCHS_S = [1, 5, 10, 60]
DURATION_S = 150
EXTRA_SAMPLES = 7
SCALE = 10000.0  # CSV integers are in 1e-4 g

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "fixtures", "agcounts")
GT3X = "/work/shared/data/actigraph/example.gt3x"
AGD = "/work/shared/data/actigraph/example5sec.agd"
# `--rawcsv-only`: write only the RAW CSV fixture made from the real gt3x
# (example_rawcsv_3dp_5s.json), leaving the synthetic ones and example_gt3x_5s.json as
# they are.
RAWCSV_ONLY = "--rawcsv-only" in sys.argv


def synthetic(rate: int) -> np.ndarray:
    """Integer raw signal (n, 3) in 1e-4 g for one sample rate."""
    rng = np.random.RandomState(1000 + rate)
    n = DURATION_S * rate + EXTRA_SAMPLES
    t = np.arange(n) / rate
    axes = []
    specs = [
        # offset g, [(freq Hz, amp g, phase rad)], burst (f1, f2) Hz, still windows s
        (0.05, [(0.3, 0.4, 0.1), (1.7, 0.9, 1.0), (4.1, 0.5, 2.0)], (8.0, 11.0), [(20, 35), (100, 110)]),
        (-0.98, [(0.7, 1.2, 0.5), (2.3, 0.6, 0.3), (5.0, 0.3, 1.5)], (9.5, 13.0), [(0, 10), (60, 80)]),
        (0.12, [(0.45, 2.0, 2.5), (3.2, 0.8, 0.7), (1.1, 0.4, 0.2)], (12.0, 14.0), [(40, 50), (130, 150)]),
    ]
    for k, (offset, sines, (f1, f2), stills) in enumerate(specs):
        x = np.full(n, offset)
        # slowly varying amplitude envelope so intensity changes over time
        env = 0.55 + 0.45 * np.sin(2 * np.pi * t / (37.0 + 11 * k))
        for f, a, ph in sines:
            x += env * a * np.sin(2 * np.pi * f * t + ph)
        burst = (t >= 85 + 5 * k) & (t < 95 + 5 * k)
        x[burst] += 0.3 * np.sin(2 * np.pi * f1 * t[burst]) + 0.2 * np.sin(2 * np.pi * f2 * t[burst])
        x += 0.01 * rng.randn(n)
        for a, b in stills:
            w = (t >= a) & (t < b)
            x[w] = offset
        spike = int((55.3 + 13 * k) * rate)
        x[spike] += 4.0 if k != 1 else -4.0
        axes.append(np.clip(x, -8.0, 8.0))
    return np.round(np.column_stack(axes) * SCALE).astype(np.int64)


def main() -> int:
    os.makedirs(OUT, exist_ok=True)
    if not RAWCSV_ONLY:
        synthetic_fixtures()
    gt3x_fixtures()
    return 0


def synthetic_fixtures() -> None:
    counts = {"agcounts_version": "0.2.6", "scale_g_per_unit": 1.0 / SCALE, "rates": {}}
    for rate in RATES:
        ints = synthetic(rate)
        path = os.path.join(OUT, f"raw_{rate}hz.csv")
        with open(path, "w") as f:
            for row in ints:
                f.write(f"{row[0]},{row[1]},{row[2]}\n")
        raw = ints.astype(np.float64) / SCALE
        per_epoch = {}
        for e in EPOCHS_S:
            c = get_counts(raw.copy(), freq=rate, epoch=e)
            per_epoch[str(e)] = c.astype(int).tolist()
        # The same signal cut to exactly DURATION_S: at 32-256 Hz the 30 Hz sample that
        # agcounts sets to 0 (the last one) then falls inside the last complete epoch.
        n_exact = DURATION_S * rate
        exact = get_counts(raw[:n_exact].copy(), freq=rate, epoch=1).astype(int).tolist()
        counts["rates"][str(rate)] = {
            "samples": int(ints.shape[0]),
            "epochs": per_epoch,
            "exact_length_samples": n_exact,
            "exact_length_epochs_1s": exact,
        }
        print(f"{rate} Hz: {ints.shape[0]} samples, 60 s epochs {per_epoch['60']}")
    # Edge case of the 32-256 Hz path: 10 s + 1 sample of 0 g whose last 1/16 s steps
    # to 40 g on x (-40 g on y). With this length the last 30 Hz sample is computable
    # but agcounts sets it to 0, inside the last complete 1 s epoch; the step makes that
    # (and the FIR's zero padding past the end) change the counts: without the zeroing
    # they would be 7/13/16/16 instead of 5/11/14/13 on x. The Rust test regenerates
    # this signal from the numbers stored with it.
    counts["pow2_end_step"] = []
    for rate in [32, 64, 128, 256]:
        n = 10 * rate + 1  # 256 Hz length not a multiple of 128: the last 30 Hz sample is computable, and agcounts zeroes it
        raw = np.zeros((n, 3))
        raw[n - rate // 16 :, 0] = 40.0
        raw[n - rate // 16 :, 1] = -40.0
        c = get_counts(raw, freq=rate, epoch=1).astype(int).tolist()
        counts["pow2_end_step"].append({"rate": rate, "samples": n, "step_at": n - rate // 16, "step_g": [40.0, -40.0, 0.0], "epochs_1s": c})
        print(f"end step {rate} Hz: {c[-2:]}")
    with open(os.path.join(OUT, "counts.json"), "w") as f:
        json.dump(counts, f, separators=(",", ":"))
        f.write("\n")


def gt3x_fixtures() -> None:
    try:
        from pygt3x.reader import FileReader

        with FileReader(GT3X) as r:
            df = r.to_pandas()
        raw = df[["X", "Y", "Z"]].to_numpy().astype(np.float64)
        c = get_counts(raw, freq=100, epoch=5).astype(int).tolist()
        con = sqlite3.connect(AGD)
        agd = [[int(a), int(b), int(z)] for a, b, z in con.execute("select axis1, axis2, axis3 from data order by dataTimestamp")]
        # ActiLife's Axis1 = Y, Axis2 = X, Axis3 = Z of the raw X,Y,Z columns.
        agd_xyz = [[b, a, z] for a, b, z in agd]
        out = {
            "source": "example.gt3x via pygt3x 0.7.1 FileReader.to_pandas(), X,Y,Z as float64, 100 Hz",
            "epoch_s": 5,
            "samples": int(raw.shape[0]),
            "agcounts_xyz": c,
            "actilife_agd_axis123": agd,
            "agcounts_equals_actilife": c == agd_xyz,
        }
        if not RAWCSV_ONLY:
            with open(os.path.join(OUT, "example_gt3x_5s.json"), "w") as f:
                json.dump(out, f, separators=(",", ":"))
                f.write("\n")
        print(f"gt3x: {len(c)} epochs, agcounts == ActiLife: {c == agd_xyz}")
        # The same samples as ActiLife's RAW CSV export prints them (3 decimals, '%.3f':
        # correctly rounded, as Rust's `{:.3}`), read back as float64.
        raw3 = np.array([[float("%.3f" % v) for v in row] for row in raw])
        c3 = get_counts(raw3, freq=100, epoch=5).astype(int).tolist()
        out3 = {
            "source": "example.gt3x via pygt3x 0.7.1, X,Y,Z printed '%.3f' and read back as float64 (ActiLife RAW CSV precision), 100 Hz",
            "epoch_s": 5,
            "samples": int(raw3.shape[0]),
            "agcounts_xyz": c3,
            "epochs_differing_from_full_precision": sum(a != b for a, b in zip(c3, c)),
        }
        with open(os.path.join(OUT, "example_rawcsv_3dp_5s.json"), "w") as f:
            json.dump(out3, f, separators=(",", ":"))
            f.write("\n")
        print(f"RAW CSV (3 decimals): {out3['epochs_differing_from_full_precision']} epochs differ from full precision")
    except Exception as err:  # noqa: BLE001 - optional fixture
        print(f"gt3x fixture skipped: {err}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
