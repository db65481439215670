#!/usr/bin/env bash
# Installs what is missing (Debian 12), builds everything and runs every test:
#   scripts/test.sh
# Environment: APSIS_BUILD_DIR (default build/), APSIS_JOBS (default 2),
# APSIS_CMAKE_ARGS (e.g. "-DAPSIS_SANITIZE=ON"), APSIS_CTEST_ARGS (e.g. "-R server").
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

build_dir="${APSIS_BUILD_DIR:-$APSIS_REPO/build}"
apsis_install_packages
apsis_build "$build_dir"
ctest --test-dir "$build_dir" --output-on-failure -j "$APSIS_JOBS" ${APSIS_CTEST_ARGS:-}
