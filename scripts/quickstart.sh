#!/usr/bin/env bash
# Installs what is missing (Debian 12), builds the server and the client, starts the server on
# a free port, runs the client's sweep of the paper's eight thrust levels and prints Table 1
# next to the paper's numbers, then stops the server:
#   scripts/quickstart.sh [extra `apsis sweep` arguments, e.g. --thrust-levels 100000,10,1]
# Environment: APSIS_BUILD_DIR (default build/), APSIS_JOBS (default 2).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

build_dir="${APSIS_BUILD_DIR:-$APSIS_REPO/build}"
apsis_install_packages
apsis_build "$build_dir" apsis-server apsis

work="$(mktemp -d)"
server_pid=""
cleanup() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid"
    wait "$server_pid" || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

"$build_dir/server/apsis-server" --listen 127.0.0.1:0 --port-file "$work/port" \
  --log-level warn &
server_pid=$!
# The server writes the port file once it is serving.
for _ in $(seq 1 300); do
  [[ -s "$work/port" ]] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "apsis-server exited early" >&2; exit 1; }
  sleep 0.1
done
[[ -s "$work/port" ]] || { echo "apsis-server did not start" >&2; exit 1; }
port="$(cat "$work/port")"

echo "apsis-server is serving on 127.0.0.1:$port; sweeping (the low-thrust rows take longest)"
"$build_dir/client/apsis" --server "127.0.0.1:$port" sweep --compare-paper "$@"
