#!/usr/bin/env python3
"""Compares `curvkit detect` with ViennaLS's DetectFeatures on the exported trenches.

The command-line twin of ``crates/curvkit/tests/viennals_trench.rs``. Requirements:

    pip install numpy vtk

and a ``curvkit`` binary with the ``detect`` command (``--curvkit PATH``, default ``curvkit``
on PATH). For every case in the data folder (``NAME.npy`` + ``NAME.json`` +
``NAME_features.npy``, written by ``make_trenches.py``) it runs

    curvkit detect NAME.npy --npy-spacing DX --npy-origin X,Y,Z --threshold 1 \\
        --no-offset-correction --sampling viennals -o OUT/NAME.vtp --regions OUT/NAME.json

reads the ``FeatureMarkers`` and ``SamplePosition`` point data of the ``.vtp``, maps each
sample's grid position to its index in the dense array, and prints, over ViennaLS's active
points, the sample-set agreement and the Jaccard index of the two flagged sets. It exits
non-zero when a Jaccard index is below ``--min-jaccard`` (default 0.95) or the sample sets
differ.

Measured with ``curvkit detect``: the same sample set and Jaccard 1.0000 on all five cases.

Usage, from the repository root:

    python scripts/viennals/compare.py [--data crates/curvkit/tests/data/viennals] \\
        [--out /tmp/curvkit-viennals] [--curvkit target/release/curvkit] [--threshold 1]
"""

import argparse
import glob
import json
import os
import subprocess
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

PAD = 2  # mirrored points the exporter adds beyond each reflective x, y boundary


def point_array(poly, name):
    array = poly.GetPointData().GetArray(name)
    if array is None:
        names = [
            poly.GetPointData().GetArrayName(i)
            for i in range(poly.GetPointData().GetNumberOfArrays())
        ]
        sys.exit(f"no point data {name!r} in the .vtp (it has {names})")
    return vtk_to_numpy(array)


def run_curvkit(curvkit, case, meta, out, threshold):
    vtp = os.path.join(out, os.path.basename(case) + ".vtp")
    regions = os.path.join(out, os.path.basename(case) + ".regions.json")
    command = [
        curvkit,
        "detect",
        case + ".npy",
        "--npy-spacing",
        repr(meta["spacing"]),
        "--npy-origin",
        ",".join(repr(c) for c in meta["origin"]),
        "--threshold",
        repr(threshold),
        "--no-offset-correction",
        "--sampling",
        "viennals",
        "-o",
        vtp,
        "--regions",
        regions,
    ]
    subprocess.run(command, check=True)
    return vtp


def compare(case, vtp, meta):
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(vtp)
    reader.Update()
    poly = reader.GetOutput()
    markers = point_array(poly, "FeatureMarkers").astype(np.int64)
    positions = point_array(poly, "SamplePosition").reshape(-1, 3)
    spacing, origin = meta["spacing"], np.asarray(meta["origin"])
    index_f = (positions - origin) / spacing
    index = np.rint(index_f).astype(np.int64)
    assert np.abs(index_f - index).max() < 1e-6, "a sample position off the grid"
    shape = meta["shape"]
    in_domain = (
        (index[:, 0] >= PAD)
        & (index[:, 0] < shape[0] - PAD)
        & (index[:, 1] >= PAD)
        & (index[:, 1] < shape[1] - PAD)
    )
    curvkit = {tuple(p): int(m) for p, m in zip(index[in_domain], markers[in_domain])}

    features = np.load(case + "_features.npy")
    viennals = {tuple(int(c) for c in row[:3]): int(row[3]) for row in features}

    only_viennals = sum(1 for p in viennals if p not in curvkit)
    only_curvkit = sum(1 for p in curvkit if p not in viennals)
    v_flagged = {p for p, m in viennals.items() if m == 1}
    c_flagged = {p for p in viennals if curvkit.get(p, 0) == 1}
    union = v_flagged | c_flagged
    jaccard = len(v_flagged & c_flagged) / len(union) if union else 1.0
    print(
        f"{os.path.basename(case):>30}: active {len(viennals)} (curvkit {len(curvkit)}, "
        f"only ViennaLS {only_viennals}, only curvkit {only_curvkit}), flagged ViennaLS "
        f"{len(v_flagged)} curvkit {len(c_flagged)} both {len(v_flagged & c_flagged)}, "
        f"Jaccard {jaccard:.4f}"
    )
    return jaccard, only_viennals + only_curvkit


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", default="crates/curvkit/tests/data/viennals")
    parser.add_argument("--out", default="/tmp/curvkit-viennals")
    parser.add_argument("--curvkit", default="curvkit")
    parser.add_argument("--threshold", type=float, default=1.0)
    parser.add_argument("--min-jaccard", type=float, default=0.95)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)

    cases = sorted(p[: -len("_features.npy")] for p in glob.glob(f"{args.data}/*_features.npy"))
    if not cases:
        sys.exit(f"no cases in {args.data}")
    ok = True
    for case in cases:
        with open(case + ".json") as f:
            meta = json.load(f)
        vtp = run_curvkit(args.curvkit, case, meta, args.out, args.threshold)
        jaccard, mismatched = compare(case, vtp, meta)
        ok &= jaccard >= args.min_jaccard and mismatched == 0
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
