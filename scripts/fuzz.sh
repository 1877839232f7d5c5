#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ and runs each in turn for SECONDS_PER_TARGET (default 60),
# growing and then minimizing its committed corpus fuzz/corpus/<target>/, and prints per target
# the executions, libFuzzer's coverage (cov: edges, ft: features), the corpus and what it found.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]      (docs/fuzzing.md)
#
# The reader targets take the format's keywords from fuzz/dicts/<target>.dict.
# Needs cargo-fuzz (`cargo install cargo-fuzz --locked`); the stable toolchain is enough, through
# RUSTC_BOOTSTRAP=1. One fuzzer runs at a time, in one process (-fork=1) on one thread
# (RAYON_NUM_THREADS=1), so that it shares a small machine. A crash, hang (-timeout) or
# allocation past 1 GB (-rss_limit_mb, -malloc_limit_mb) is counted, its input left in
# fuzz/artifacts/<target>/, and fuzzing goes on; copy the input to fuzz/regressions/<target>/
# once fixed, where tests/fuzz_corpus.rs replays it.
set -euo pipefail

seconds=${1:-60}
shift $(($# > 0 ? 1 : 0))
cd "$(dirname "$0")/../fuzz"
export RUSTC_BOOTSTRAP=1 RAYON_NUM_THREADS=1
fuzz=(cargo fuzz)
build=(--sanitizer none)
# what libFuzzer enforces on every input
limits=(-timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=1024)
keep_going=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)

"${fuzz[@]}" build "${build[@]}"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <("${fuzz[@]}" list)
fi
seeds=target/seeds
rm -rf "$seeds"
python3 seeds.py "$seeds"
mkdir -p target/logs

rows=()
for target in "${targets[@]}"; do
    mkdir -p "corpus/$target" "artifacts/$target"
    log="target/logs/$target.log"
    echo "== $target: ${seconds} s" >&2
    dict=()
    if [ -f "dicts/$target.dict" ]; then dict=(-dict="dicts/$target.dict"); fi
    before=$(find "artifacts/$target" -type f | wc -l)
    # seeds.py writes seeds for the formats it can make; the others start from their corpus
    inputs=("corpus/$target")
    if [ -d "$seeds/$target" ]; then inputs+=("$seeds/$target"); fi
    "${fuzz[@]}" run "${build[@]}" "$target" "${inputs[@]}" -- \
        -max_total_time="$seconds" "${limits[@]}" "${keep_going[@]}" "${dict[@]}" >"$log" 2>&1 ||
        echo "$target: libFuzzer failed, see fuzz/$log" >&2
    found=$(($(find "artifacts/$target" -type f | wc -l) - before))
    last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
    execs=$(grep -oE '^#[0-9]+' <<<"$last" | tr -d '#' || echo "?")
    cov=$(grep -oE 'cov: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo "?")
    ft=$(grep -oE 'ft: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo "?")
    "${fuzz[@]}" cmin "${build[@]}" "$target" "corpus/$target" -- "${limits[@]}" \
        >"target/logs/$target.cmin.log" 2>&1 || echo "cmin of $target failed" >&2
    files=$(find "corpus/$target" -type f | wc -l)
    kb=$(du -sk "corpus/$target" | cut -f1)
    rows+=("$(printf '| %s | %s | %s | %s | %s files, %s KB | %s |' \
        "$target" "$execs" "$cov" "$ft" "$files" "$kb" "$found")")
    echo "${rows[-1]}" >&2
done

echo "| target | executions | cov | ft | corpus (minimized) | new crash/hang/OOM inputs |"
echo "| --- | --- | --- | --- | --- | --- |"
printf '%s\n' "${rows[@]}"
