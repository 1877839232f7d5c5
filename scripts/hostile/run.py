#!/usr/bin/env python3
"""Regenerates every hostile input of issue 16 and runs it through the release `curvkit`.

Each `cases_*.py` beside this file defines `cases()`, yielding `(name, make)` where
`make(tmp: pathlib.Path) -> list[str]` writes the input file(s) into `tmp` and returns the
curvkit arguments. Every case must end, within the time and memory bounds, either with exit 0
and output files free of NaN and inf, or with exit 1 or 2 and exactly one line on stderr that
starts with `curvkit:`. Time and peak memory come from `/usr/bin/time -v`.

    python3 scripts/hostile/run.py                 # builds the release binary first
    python3 scripts/hostile/run.py --bin PATH -k fan   # only the cases whose name holds "fan"

Prints one row per case and exits non-zero if any case breaks a rule.
"""

import argparse
import importlib.util
import math
import pathlib
import re
import struct
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
TIME_LIMIT_S = 2.0
MEMORY_LIMIT_KB = 1024 * 1024
NON_FINITE_TEXT = re.compile(rb"(?i)(?<![a-z])(nan|inf|infinity)(?![a-z])")


def load_cases():
    for path in sorted(HERE.glob("cases_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        for name, make in module.cases():
            yield f"{path.stem[len('cases_'):]}/{name}", make


def measured_run(binary, args, cwd):
    """Runs curvkit under /usr/bin/time -v; returns (exit code, stderr lines, seconds, peak KB)."""
    report = cwd / "time.txt"
    process = subprocess.run(
        ["/usr/bin/time", "-v", "-o", str(report), str(binary), "--quiet", *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        timeout=120,
    )
    text = report.read_text()
    seconds = parse_elapsed(re.search(r"Elapsed \(wall clock\) time.*: (\S+)", text).group(1))
    peak_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1))
    stderr = process.stderr.decode("utf-8", "replace").splitlines()
    return process.returncode, stderr, seconds, peak_kb


def parse_elapsed(clock):
    seconds = 0.0
    for part in clock.split(":"):
        seconds = seconds * 60 + float(part)
    return seconds


def non_finite_in(path):
    """A description of the first NaN or inf in an output file, or None. Text formats are
    scanned for the words; binary VTK and PLY are decoded where the tools to do so are here."""
    data = path.read_bytes()
    suffix = path.suffix.lower()
    if suffix in (".vtp", ".vti", ".vtu", ".vtk"):
        return non_finite_in_vtk(path)
    if suffix == ".ply" and b"format binary" in data[:4096]:
        return non_finite_in_binary_ply(data)
    match = NON_FINITE_TEXT.search(data)
    return None if match is None else f"`{match.group(0).decode()}` at byte {match.start()}"


def non_finite_in_vtk(path):
    try:
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkIOXML import vtkXMLGenericDataObjectReader
    except ImportError:
        return None  # checked by the tests (python_vtk.rs) where VTK's Python package is present
    import numpy

    reader = vtkXMLGenericDataObjectReader()
    reader.SetFileName(str(path))
    reader.Update()
    data = reader.GetOutput()
    arrays = []
    for attributes in (data.GetPointData(), data.GetCellData(), data.GetFieldData()):
        for i in range(attributes.GetNumberOfArrays()):
            array = attributes.GetArray(i)
            if array is not None:
                arrays.append((array.GetName(), vtk_to_numpy(array)))
    if hasattr(data, "GetPoints") and data.GetPoints() is not None:
        arrays.append(("Points", vtk_to_numpy(data.GetPoints().GetData())))
    for name, values in arrays:
        if values.dtype.kind == "f" and not numpy.isfinite(values).all():
            return f"non-finite values in {name}"
    return None


PLY_TYPES = {
    "char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h", "int16": "h",
    "ushort": "H", "uint16": "H", "int": "i", "int32": "i", "uint": "I", "uint32": "I",
    "float": "f", "float32": "f", "double": "d", "float64": "d",
}


def non_finite_in_binary_ply(data):
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii", "replace").splitlines()
    order = "<" if "binary_little_endian" in header[1] else ">"
    offset = end
    elements = []
    for line in header:
        words = line.split()
        if words[:1] == ["element"]:
            elements.append((words[1], int(words[2]), []))
        elif words[:1] == ["property"]:
            elements[-1][2].append(words[1:])
    for name, count, properties in elements:
        for _ in range(count):
            for prop in properties:
                if prop[0] == "list":
                    (length,) = struct.unpack_from(order + PLY_TYPES[prop[1]], data, offset)
                    offset += struct.calcsize(PLY_TYPES[prop[1]])
                    code = PLY_TYPES[prop[2]]
                    values = struct.unpack_from(order + code * length, data, offset)
                    offset += struct.calcsize(code) * length
                else:
                    code = PLY_TYPES[prop[0]]
                    values = struct.unpack_from(order + code, data, offset)
                    offset += struct.calcsize(code)
                if code in "fd" and not all(math.isfinite(v) for v in values):
                    return f"non-finite {name}.{prop[-1]}"
    return None


def judge(args, code, stderr, seconds, peak_kb, outputs):
    problems = []
    if code not in (0, 1, 2):
        problems.append(f"exit {code}")
    # A batch lists each failed input on its own line; a single run has exactly one.
    batch = "-O" in args
    if (code != 0 and not stderr) or any(not line.startswith("curvkit:") for line in stderr):
        problems.append("stderr not `curvkit:` lines")
    if code != 0 and not batch and len(stderr) != 1:
        problems.append(f"{len(stderr)} stderr lines")
    if seconds > TIME_LIMIT_S:
        problems.append(f"{seconds:.2f} s")
    if peak_kb > MEMORY_LIMIT_KB:
        problems.append(f"{peak_kb / 1024:.0f} MB")
    # A failed run leaves no temporary file, and a failed single run no output at all.
    left = [p for p in outputs if p.name.endswith(".tmp") or (code != 0 and not batch)]
    if left:
        problems.append("left " + ", ".join(p.name for p in left))
    for path in outputs:
        found = non_finite_in(path)
        if found:
            problems.append(f"{path.name}: {found}")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", type=pathlib.Path, help="curvkit binary (default: build release)")
    parser.add_argument("-k", "--filter", default="", help="run only cases whose name holds this")
    options = parser.parse_args()
    binary = options.bin
    if binary is None:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "curvkit-cli"], cwd=ROOT, check=True)
        binary = ROOT / "target" / "release" / "curvkit"
    binary = binary.resolve()
    failures = 0
    print(f"{'case':44} {'exit':>4} {'time s':>7} {'peak MB':>8}  result")
    for name, make in load_cases():
        if options.filter not in name:
            continue
        with tempfile.TemporaryDirectory(prefix="curvkit-hostile-") as tmp:
            tmp = pathlib.Path(tmp)
            args = make(tmp)
            inputs = set(tmp.rglob("*"))
            code, stderr, seconds, peak_kb = measured_run(binary, args, tmp)
            outputs = [
                p for p in tmp.rglob("*")
                if p.is_file() and p not in inputs and p.name != "time.txt"
            ]
            problems = judge(args, code, stderr, seconds, peak_kb, outputs)
        failures += bool(problems)
        message = stderr[0][:90] if stderr else "ok"
        verdict = "FAIL " + "; ".join(problems) if problems else message
        print(f"{name:44} {code:>4} {seconds:>7.2f} {peak_kb / 1024:>8.0f}  {verdict}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
