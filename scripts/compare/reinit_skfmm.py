#!/usr/bin/env python3
"""Compare curvkit's reinitialization with scikit-fmm's fast marching on the same band.

curvkit has no `reinit` command yet, so its side is the example
`crates/curvkit/examples/reinit_timing.rs`, which times `convert::reinitialize` (second-order
fast marching, band half-width 3) on the implicit sphere |x|^2 - R^2 and writes `input.npy`,
`curvkit.npy` and `exact.npy` on one dense box. This script then runs `skfmm.distance` on
`input.npy` with `narrow=3*dx` (the same band) at orders 1 and 2, times it, and compares both
results with the exact signed distance on the points of the band.

Usage (scikit-fmm is a comparison tool only, never a dependency of the Rust build):

    pip install scikit-fmm
    cargo run --release -p curvkit --example reinit_timing -- /tmp/reinit 25 0.25 > /tmp/reinit/curvkit.json
    python3 scripts/compare/reinit_skfmm.py /tmp/reinit

Band points per second counts the points of the output band (|d| <= 3 dx) per second of wall
time; scikit-fmm is single-threaded, curvkit uses every rayon thread (the JSON line says how
many) but its march itself is serial.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
import skfmm


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/reinit")
    info = json.loads((out / "curvkit.json").read_text())
    h = info["spacing"]
    phi = np.load(out / "input.npy")
    exact = np.load(out / "exact.npy")
    ours = np.load(out / "curvkit.npy")
    band = np.abs(exact) <= 3 * h
    print(f"box {phi.shape}, {int(band.sum())} points with |d| <= 3 dx, "
          f"curvkit band {info['band_points']}")
    rows = []
    for order in (1, 2):
        times = []
        for _ in range(3):
            start = time.perf_counter()
            d = skfmm.distance(phi, dx=h, order=order, narrow=3 * h)
            times.append(time.perf_counter() - start)
        d = np.ma.filled(d.astype(float), np.nan)
        both = band & np.isfinite(d)
        err = np.abs(d[both] - exact[both]) / h
        seconds = sorted(times)[1]
        rows.append((f"scikit-fmm order {order}", seconds, err, both.sum()))
    both = band & np.isfinite(ours)
    rows.append(("curvkit FMM-2", info["seconds"], np.abs(ours[both] - exact[both]) / h,
                 both.sum()))
    points = info["band_points"]
    print(f"{'method':<22}{'seconds':>10}{'band pts/s':>14}{'max |d-d*|/dx':>16}"
          f"{'mean':>10}{'points':>10}")
    for name, seconds, err, n in rows:
        print(f"{name:<22}{seconds:>10.4f}{points / seconds:>14.3e}{err.max():>16.2e}"
              f"{err.mean():>10.2e}{n:>10}")
    zero = band & np.isfinite(ours)
    print("sign agreement curvkit vs input on the band:",
          bool(np.all(np.sign(ours[zero]) * np.sign(phi[zero]) >= 0)))


if __name__ == "__main__":
    main()
