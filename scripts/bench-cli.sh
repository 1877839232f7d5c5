#!/usr/bin/env bash
# End-to-end timings of `curvkit curvature` on the four inputs of issue 17, before and after:
#   1. a 1M-vertex Fibonacci sphere mesh (binary PLY) → .vtp
#   2. the same vertices as a point cloud, k = 20 → .vtp
#   3. the sphere R = 50, Δx = 0.25 as a dense zlib .vti written by `curvkit shape`
#   4. the same sphere as a full signed distance written by VTK (433³ Float64, zlib)
# plus VTK's own read time of input 4 (the target is at most half of it).
#
# Usage: scripts/bench-cli.sh NEW_BINARY [BASE_BINARY] [-- extra hyperfine options]
#   INPUTS=DIR   where the inputs are made once and kept (default /tmp/curvkit-bench-cli)
#   RUNS=N       timed runs of each command (default 5); WARMUP=N untimed runs first (default 1)
#   EXTRA="…"    options added to every curvkit command of the NEW binary (e.g. --compress lz4)
# Both binaries run in the same hyperfine call, so the before/after numbers share the machine's
# state (the development machine is shared; absolute times vary by up to a quarter).
set -euo pipefail
cd "$(dirname "$0")/.."
new=$(realpath "$1")
base=${2:+$(realpath "$2")}
shift $(($# < 2 ? $# : 2))
[[ ${1:-} == -- ]] && shift
inputs=${INPUTS:-/tmp/curvkit-bench-cli}
runs=${RUNS:-5}
warmup=${WARMUP:-1}
extra=${EXTRA:-}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

mkdir -p "$inputs"
python3 scripts/bench_cli_inputs.py "$inputs"
if [[ ! -f $inputs/sphere-50.vti ]]; then
    "$new" shape sphere --radius 50 --spacing 0.25 -o "$inputs/sphere-50.vti" >/dev/null
fi

commands=(
    "mesh|curvature $inputs/fibonacci-1m.ply -o $out/mesh.vtp"
    "cloud|curvature $inputs/fibonacci-1m.ply --points -k 20 -o $out/cloud.vtp"
    "level-set|curvature $inputs/sphere-50.vti -o $out/ls.vtp"
    "vtk-level-set|curvature $inputs/sphere-vtk-433.vti -o $out/vtk.vtp"
)
for entry in "${commands[@]}"; do
    name=${entry%%|*}
    args=${entry#*|}
    echo "== $name: curvkit $args"
    set -- -N --warmup "$warmup" --runs "$runs" --export-markdown "$out/$name.md" \
        -n "after" "$new $args $extra --quiet" "$@"
    if [[ -n $base ]]; then
        set -- "$@" -n "before" "$base $args --quiet"
    fi
    hyperfine "$@" | grep -v '^ *$'
    set --
done

if [[ -n $base ]]; then
    echo "== same decoded arrays before and after (VTK's Python package reads both)"
    for entry in "${commands[@]}"; do
        name=${entry%%|*}
        args=${entry#*|}
        $base $args --quiet
        mv "${args##*-o }" "$out/before.vtp"
        $new $args $extra --quiet
        # a dense level set is estimated on its tiles near the surface since issue 17: the
        # same samples in tile order, values rounded as f32 storage rounds them
        check=same-arrays
        [[ $name == *level-set ]] && check=same-samples
        python3 crates/curvkit-cli/tests/python/vtk_check.py \
            $check "$out/before.vtp" "${args##*-o }" | tail -1 | sed "s/^/$name: /"
    done
fi

echo "== VTK's own read of $inputs/sphere-vtk-433.vti (vtkXMLImageDataReader)"
python3 - "$inputs/sphere-vtk-433.vti" <<'PY'
import sys, time
import vtk
times = []
for _ in range(3):
    reader = vtk.vtkXMLImageDataReader()
    reader.SetFileName(sys.argv[1])
    start = time.perf_counter()
    reader.Update()
    times.append(time.perf_counter() - start)
print(f"VTK read: min {min(times):.3f} s, runs {', '.join(f'{t:.3f}' for t in times)}")
PY
