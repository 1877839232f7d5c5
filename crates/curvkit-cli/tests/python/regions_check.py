"""Independent check of curvkit's refinement-region files with Python's jsonschema and VTK.

Called by tests/python_regions.rs with one or more commands separated by `+`:
  check-json FILE SCHEMA   the JSON validates against the schema (draft 2020-12) and is consistent
  check-vtu FILE JSON      VTK reads the .vtu: one hexahedron (quad in 2D) per box, at the box's
                           world corners, with the cell arrays equal to the JSON's values
Prints one line per check; exits non-zero with a reason on the first failure.
"""
import json
import sys

import commands  # the scripts' shared command line, beside them

import numpy as np
from jsonschema import Draft202012Validator
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

VTK_QUAD, VTK_HEXAHEDRON = 9, 12


def expect(ok, message):
    if not ok:
        sys.exit("FAILED: " + message)
    print("ok:", message)


def check_json(path, schema_path):
    with open(schema_path) as f:
        schema = json.load(f)
    Draft202012Validator.check_schema(schema)
    with open(path) as f:
        doc = json.load(f)
    errors = sorted(Draft202012Validator(schema).iter_errors(doc), key=lambda e: list(e.path))
    expect(not errors, f"{path} validates against the schema"
           + "".join(f"\n  {list(e.path)}: {e.message}" for e in errors[:5]))
    summary = doc["summary"]
    expect(summary["region_count"] == len(doc["regions"]), "region_count counts the regions")
    expect(summary["box_count"] == len(doc["boxes"]), "box_count counts the boxes")
    expect([r["id"] for r in doc["regions"]] == list(range(1, len(doc["regions"]) + 1)),
           "regions are numbered 1, 2, ...")
    firsts = [r["first_sample"] for r in doc["regions"]]
    expect(firsts == sorted(firsts), "regions are in the order of their smallest sample")
    base, dim = doc["base"], doc["dimension"]
    bf = base["blocking_factor"]
    h = base["refined_spacing"]
    for b in doc["boxes"]:
        for a in range(dim):
            if b["lower"][a] % bf or (b["upper"][a] + 1) % bf:
                expect(False, f"box {b['id']} is aligned to the blocking factor")
            if b["upper"][a] - b["lower"][a] + 1 > base["max_box_size"]:
                expect(False, f"box {b['id']} is within the maximum size")
            lo = base["origin"][a] + b["lower"][a] * h
            hi = base["origin"][a] + (b["upper"][a] + 1) * h
            if abs(b["world_lower"][a] - lo) > 1e-9 or abs(b["world_upper"][a] - hi) > 1e-9:
                expect(False, f"box {b['id']}: world corners follow the indices")
        if b["cluster_efficiency"] < doc["parameters"]["efficiency"] - 1e-9:
            expect(False, f"box {b['id']} is efficient")
    expect(True, f"{len(doc['boxes'])} boxes aligned, small enough, efficient, world corners right")
    lows = np.array([b["lower"] for b in doc["boxes"]])
    highs = np.array([b["upper"] for b in doc["boxes"]])
    overlap = 0
    for i in range(len(lows)):
        overlap += np.all((lows[i] <= highs[i + 1:]) & (lows[i + 1:] <= highs[i]), axis=1).sum()
    expect(overlap == 0, "boxes do not overlap")
    tagged = sum(b["tagged_cells"] for b in doc["boxes"])
    expect(tagged == summary["tagged_cells"], "the boxes hold every tagged cell")
    tiles = [tuple(t["tile"]) for t in doc["tiles"]["entries"]]
    expect(tiles == sorted(tiles) and len(set(tiles)) == len(tiles), "tiles sorted and distinct")


def check_vtu(path, json_path):
    with open(json_path) as f:
        doc = json.load(f)
    boxes = doc["boxes"]
    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(path)
    reader.Update()
    expect(reader.GetErrorCode() == 0, f"VTK reads {path} without error")
    grid = reader.GetOutput()
    n = grid.GetNumberOfCells()
    expect(n == len(boxes), f"{n} cells, one per box")
    kind = VTK_QUAD if doc["dimension"] == 2 else VTK_HEXAHEDRON
    expect(all(grid.GetCellType(i) == kind for i in range(n)), f"every cell has VTK type {kind}")
    for i, b in enumerate(boxes):
        bounds = grid.GetCell(i).GetBounds()
        lo = [bounds[0], bounds[2], bounds[4]]
        hi = [bounds[1], bounds[3], bounds[5]]
        if doc["dimension"] == 2:
            expected_hi = b["world_upper"][:2] + [b["world_lower"][2]]
        else:
            expected_hi = b["world_upper"]
        if not (np.allclose(lo, b["world_lower"]) and np.allclose(hi, expected_hi)):
            expect(False, f"cell {i} spans box {b['id']}'s world corners ({lo}, {hi})")
    expect(True, "every cell spans its box's world corners")
    cd = grid.GetCellData()
    arrays = {cd.GetArrayName(i): vtk_to_numpy(cd.GetArray(i)) for i in range(cd.GetNumberOfArrays())}
    for name in ["BoxId", "Level", "Efficiency", "TaggedCells", "ClusterEfficiency", "RegionCount"]:
        expect(name in arrays and len(arrays[name]) == n, f"cell data `{name}` with one value per cell")
    expect(list(arrays["BoxId"]) == [b["id"] for b in boxes], "BoxId is the box's id")
    expect(list(arrays["Level"]) == [b["level"] for b in boxes], "Level is the box's level")
    expect(list(arrays["TaggedCells"]) == [b["tagged_cells"] for b in boxes], "TaggedCells")
    expect(np.allclose(arrays["Efficiency"], [b["efficiency"] for b in boxes]), "Efficiency")
    expect(list(arrays["RegionCount"]) == [len(b["regions"]) for b in boxes], "RegionCount")
    if n and kind == VTK_HEXAHEDRON:
        from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter
        sizes = vtkCellSizeFilter()
        sizes.SetInputData(grid)
        sizes.Update()
        volume = vtk_to_numpy(sizes.GetOutput().GetCellData().GetArray("Volume"))
        expected = [np.prod(np.subtract(b["world_upper"], b["world_lower"])) for b in boxes]
        expect(np.allclose(volume, expected), "hexahedra have the boxes' volumes (corner order)")


COMMANDS = {"check-json": check_json, "check-vtu": check_vtu}

if __name__ == "__main__":
    commands.run(COMMANDS)
