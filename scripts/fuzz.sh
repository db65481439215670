#!/usr/bin/env bash
# Builds the libFuzzer target (clang-16, ASan + UBSan, coverage-instrumented core and service)
# and runs it on the committed corpus plus the text seeds:
#   scripts/fuzz.sh [SECONDS]        (default 600; CI runs a shorter bounded run)
# New inputs found go to the work corpus in the build dir; `scripts/fuzz.sh --merge` folds them
# into tests/fuzz/corpus/plan_request (minimised), for committing.
# Environment: APSIS_FUZZ_BUILD_DIR (default build-fuzz/), APSIS_JOBS.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

merge=0
if [[ "${1:-}" == "--merge" ]]; then
  merge=1
  shift
fi
seconds="${1:-600}"
build_dir="${APSIS_FUZZ_BUILD_DIR:-$APSIS_REPO/build-fuzz}"
committed="$APSIS_REPO/tests/fuzz/corpus/plan_request"
work="$build_dir/corpus/plan_request"

apsis_install_packages clang-16 libfuzzer-16-dev libclang-rt-16-dev
cmake -S "$APSIS_REPO" -B "$build_dir" -G Ninja -DCMAKE_CXX_COMPILER=clang++-16 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAPSIS_FUZZ=ON -DAPSIS_BUILD_TESTS=OFF \
  -DAPSIS_BUILD_BENCH=OFF ${APSIS_CMAKE_ARGS:-}
cmake --build "$build_dir" -j "$APSIS_JOBS" --target apsis_plan_request_fuzzer
fuzzer="$build_dir/tests/fuzz/apsis_plan_request_fuzzer"

# The text seeds, encoded with the proto, join the committed corpus.
mkdir -p "$work"
cp -f "$committed"/* "$work"/ 2>/dev/null || true
for seed in "$APSIS_REPO"/tests/fuzz/seeds/plan_request/*.txtpb; do
  protoc --encode=apsis.v1.PlanTransferRequest -I "$APSIS_REPO/proto" \
    apsis/v1/transfer_planner.proto <"$seed" >"$work/seed-$(basename "$seed" .txtpb)"
done

if ((merge)); then
  mkdir -p "$committed"
  "$fuzzer" -merge=1 "$committed" "$work"
  exit 0
fi

# -timeout: one input taking longer is a hang (the planner's own stop bounds each input far
# below it); -rss_limit_mb: a leak or a runaway allocation.
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "$fuzzer" -max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$build_dir/" "$work"
