#!/usr/bin/env python3
"""Stand-in for `curvkit detect` until that command lands: lets compare.py run today.

    python scripts/viennals/compare.py --curvkit scripts/viennals/detect_standin.py

It takes `detect`'s arguments, runs `curvkit curvature` (binary from $CURVKIT, default
`curvkit`) with the same level-set options, and adds to the .vtp the `FeatureMarkers` that
ViennaLS's rule gives on its `MeanCurvature`/`GaussianCurvature` point data: |H| > T or
|K| > T² (invalid samples carry zeros and are never flagged). `--regions` is ignored. Needs
`pip install numpy vtk`. It checks compare.py's plumbing (reading the .vtp, mapping
positions to grid indices), not `detect` itself.
"""

import os
import subprocess
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLPolyDataWriter


def take(args, flag):
    i = args.index(flag)
    value = args[i + 1]
    del args[i : i + 2]
    return value


def main():
    args = sys.argv[1:]
    if not args or args[0] != "detect":
        sys.exit("usage: detect_standin.py detect INPUT [curvkit detect options]")
    args = args[1:]
    threshold = float(take(args, "--threshold"))
    take(args, "--regions")
    out = args[args.index("-o") + 1]
    curvkit = os.environ.get("CURVKIT", "curvkit")
    subprocess.run([curvkit, "curvature", *args], check=True)

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(out)
    reader.Update()
    poly = reader.GetOutput()
    data = poly.GetPointData()
    mean = vtk_to_numpy(data.GetArray("MeanCurvature"))
    gauss = vtk_to_numpy(data.GetArray("GaussianCurvature"))
    markers = (np.abs(mean) > threshold) | (np.abs(gauss) > threshold * threshold)
    array = numpy_to_vtk(markers.astype(np.uint32), deep=1)
    array.SetName("FeatureMarkers")
    data.AddArray(array)
    writer = vtkXMLPolyDataWriter()
    writer.SetFileName(out)
    writer.SetInputData(poly)
    writer.Write()


if __name__ == "__main__":
    main()
