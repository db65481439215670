#!/usr/bin/env bash
# End-to-end test of the Apsis container image with podman + runc (no Docker engine needed).
#
#   deploy/container-test.sh [HOST_BUILD_DIR]
#
# 1. builds the debian:bookworm-slim base image with debootstrap when it is missing
#    (deploy/base-image.sh), then the image from deploy/Dockerfile (its build stage compiles the
#    project and runs the tests);
# 2. starts the server container (read-only root filesystem, published on a free loopback port)
#    and waits, bounded, for the image's HEALTHCHECK (`apsis health`) to pass;
# 3. runs `apsis sweep` against it with the host's client build;
# 4. checks that the server process inside runs as a non-root user;
# 5. starts two more servers and checks that one sweep over the three (round-robin channel)
#    is computed by all of them;
# 6. runs the Kubernetes sweep Job's slicing script (k8s/sweep/job.yaml) for each index
#    against the three servers, and checks that the slices cover every level exactly once;
# 7. starts a sweep, sends SIGTERM while it is in flight, and checks that the call still
#    completes with every level and that the container exits 0;
# 8. prints the image size and the time of each step.
# Every wait is bounded; the containers are removed on any exit.
#
# Environment:
#   APSIS_CLIENT       host `apsis` client (default: HOST_BUILD_DIR/client/apsis, else found
#                      in the usual build dirs)
#   APSIS_IMAGE        tag to build (default localhost/apsis:test)
#   APSIS_CONTEXT      build context (default: the repository root)
#   APSIS_IMAGE_CTEST_ARGS  extra ctest arguments for the image build stage (default: all tests)
#   APSIS_IMAGE_TESTS  OFF: the image build stage builds the programs only, without the tests
#                      (default ON)
#   APSIS_SKIP_BUILD=1 reuse an existing APSIS_IMAGE
#   APSIS_BUILD_TIMEOUT_S (default 3000), APSIS_HEALTH_TIMEOUT_S (default 60)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/.." && pwd)"
image="${APSIS_IMAGE:-localhost/apsis:test}"
context="${APSIS_CONTEXT:-$repo}"
build_timeout_s="${APSIS_BUILD_TIMEOUT_S:-3000}"
health_timeout_s="${APSIS_HEALTH_TIMEOUT_S:-60}"
call_timeout_s=300
ulimits=(--ulimit nofile=1024:1024 --ulimit nproc=1000:1000)
pod() { podman --runtime runc "$@"; }

t0=$SECONDS
declare -a timings=()
step_start=$SECONDS
step() { # step NAME: closes the previous step's timer
  if [[ -n "${step_name:-}" ]]; then timings+=("$step_name $((SECONDS - step_start)) s"); fi
  step_name="$1"
  step_start=$SECONDS
  echo "== container-test: $1"
}
fail() {
  echo "container-test: FAIL: $*" >&2
  exit 1
}

# ---- the host client ---------------------------------------------------------------------------
client="${APSIS_CLIENT:-}"
if [[ -z "$client" ]]; then
  for dir in ${1:+"$1"} "$repo"/build "$repo"/build-*; do
    if [[ -x "$dir/client/apsis" && -f "$dir/client/apsis" ]]; then
      client="$dir/client/apsis"
      break
    fi
  done
fi
[[ -n "$client" && -x "$client" ]] ||
  fail "no host build of the client: pass the build dir or set APSIS_CLIENT"
client="$(readlink -f "$client")"
echo "container-test: host client $client"

work="$(mktemp -d /tmp/apsis-container-test.XXXXXX)"
container="apsis-test-$$"
containers=()
client_pid=""
cleanup() {
  local rc=$?
  if [[ -n "$client_pid" ]]; then kill "$client_pid" 2>/dev/null || true; fi
  for c in "${containers[@]}"; do
    pod container exists "$c" 2>/dev/null || continue
    if [[ $rc -ne 0 ]]; then
      echo "---- $c log (last 20 lines)" >&2
      pod logs "$c" 2>&1 | tail -n 20 >&2 || true
    fi
    pod rm -f -t 0 "$c" >/dev/null 2>&1 || true
  done
  rm -rf "$work"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- 1. images -----------------------------------------------------------------------------------
step "base image"
bash "$here/base-image.sh"

step "image build"
if [[ "${APSIS_SKIP_BUILD:-0}" == "1" ]] && pod image exists "$image"; then
  echo "container-test: APSIS_SKIP_BUILD=1, reusing $image"
else
  build_log="$work/build.log"
  if ! timeout "$build_timeout_s" podman --runtime runc build --network host "${ulimits[@]}" \
    --format docker --layers --force-rm \
    --build-arg APSIS_JOBS=2 --build-arg "APSIS_CTEST_ARGS=${APSIS_IMAGE_CTEST_ARGS:-}" \
    --build-arg "APSIS_IMAGE_TESTS=${APSIS_IMAGE_TESTS:-ON}" \
    -f "$here/Dockerfile" -t "$image" "$context" >"$build_log" 2>&1; then
    tail -n 60 "$build_log" >&2
    fail "image build failed (or exceeded ${build_timeout_s} s)"
  fi
  grep -E 'tests passed|tests failed|Total Test time|^runtime packages:' -A0 "$build_log" || true
fi
size_bytes="$(pod image inspect --format '{{.Size}}' "$image")"
healthcheck="$(pod image inspect --format '{{.HealthCheck}}' "$image" 2>/dev/null || true)"
[[ "$healthcheck" == *health* ]] || fail "image has no HEALTHCHECK (built without --format docker?)"

# ---- 2. start and wait for the health check -------------------------------------------------------
step "start + health"
# start_server NAME: runs the image read-only, unprivileged, on a free loopback port; sets
# server_addr to its HOST:PORT. No systemd here to run the HEALTHCHECK on a timer
# (--health-interval disable): the test runs it itself with `podman healthcheck run`.
start_server() {
  # (podman still logs that it cannot reach systemd for the timer: kept out of the output.)
  pod run -d --name "$1" "${ulimits[@]}" --read-only --cap-drop ALL \
    --security-opt no-new-privileges --health-interval disable -p 127.0.0.1::50051 \
    "$image" >/dev/null 2>"$work/run-$1.err" || {
    cat "$work/run-$1.err" >&2
    fail "podman run $1 failed"
  }
  containers+=("$1")
  local port
  port="$(pod port "$1" 50051/tcp | sed -n 's/.*:\([0-9][0-9]*\)$/\1/p' | head -n1)"
  [[ -n "$port" ]] || fail "no published port for 50051 of $1"
  server_addr="127.0.0.1:$port"
}
start_server "$container"
addr="$server_addr"
echo "container-test: server published on $addr"
healthy=0
deadline=$((SECONDS + health_timeout_s))
while ((SECONDS < deadline)); do
  [[ "$(pod inspect --format '{{.State.Running}}' "$container")" == "true" ]] ||
    fail "container stopped before becoming healthy"
  # Runs the image's HEALTHCHECK (`apsis health` inside the container) once.
  if pod healthcheck run "$container" >/dev/null 2>&1; then
    healthy=1
    break
  fi
  sleep 0.5 # poll interval of a bounded wait, not a synchronisation
done
((healthy)) || fail "health check did not pass within ${health_timeout_s} s"
status="$(pod inspect --format '{{.State.Health.Status}}' "$container" 2>/dev/null || echo unknown)"
echo "container-test: HEALTHCHECK passed (status: $status)"
timeout 30 "$client" --server "$addr" health >/dev/null || fail "host 'apsis health' failed"

# ---- 3. a sweep from the host --------------------------------------------------------------------
step "sweep from host"
timeout "$call_timeout_s" "$client" --server "$addr" --timeout "$call_timeout_s" sweep \
  >"$work/sweep.txt" || fail "'apsis sweep' against the container failed"
cat "$work/sweep.txt"
grep -q '^3 Impulse Approx' "$work/sweep.txt" || fail "sweep table lacks the impulsive reference row"
[[ "$(grep -cE '^[0-9.e+-]+ +[0-9]' "$work/sweep.txt")" == 8 ]] || fail "sweep table lacks the paper's 8 levels"

# ---- 4. non-root -----------------------------------------------------------------------------------
step "non-root"
uids="$(pod exec "$container" sed -n 's/^Uid:[[:space:]]*//p' /proc/1/status)"
echo "container-test: server process (pid 1) uids: $uids"
for uid in $uids; do
  [[ "$uid" != 0 ]] || fail "the server runs as root"
done
comm="$(pod exec "$container" cat /proc/1/comm)"
[[ "$comm" == apsis-server* ]] || fail "pid 1 is '$comm', not apsis-server"

# ---- 5. scale-out: three servers, one sweep over the round-robin channel ---------------------------
step "scale-out (3 servers)"
addrs="$addr"
for i in 2 3; do
  start_server "$container-$i"
  addrs+=",$server_addr"
done
for a in ${addrs//,/ }; do
  deadline=$((SECONDS + health_timeout_s))
  until timeout 10 "$client" --server "$a" --timeout 2 health >/dev/null 2>&1; do
    ((SECONDS < deadline)) || fail "server $a not healthy within ${health_timeout_s} s"
    sleep 0.2 # poll interval of a bounded wait
  done
done
scale_levels="${APSIS_SCALE_LEVELS:-100000,30000,10000,3000,1000,300,100,30,10}"
timeout "$call_timeout_s" "$client" --server "$addrs" --timeout "$call_timeout_s" --format json \
  sweep --thrust-levels "$scale_levels" >"$work/scale.jsonl" ||
  fail "sweep over $addrs failed"
servers_used="$(grep -o '"served_by": *"[^"]*"' "$work/scale.jsonl" | sort -u | grep -c .)"
echo "container-test: $(grep -c . "$work/scale.jsonl") levels computed by $servers_used distinct servers"
((servers_used == 3)) || fail "the sweep reached $servers_used of 3 servers"

# ---- 6. the Kubernetes sweep Job's slicing script, run here against the three servers --------------
step "sweep Job slices"
job_script="$work/job-slice.sh"
python3 -c 'import sys, yaml
job = yaml.safe_load(open(sys.argv[1]))
sys.stdout.write(job["spec"]["template"]["spec"]["containers"][0]["args"][0])' \
  "$here/k8s/sweep/job.yaml" >"$job_script"
slices=3
for ((i = 0; i < slices; i++)); do
  PATH="$(dirname "$client"):$PATH" APSIS_SERVER="$addrs" APSIS_SWEEP_SLICES=$slices \
    APSIS_SWEEP_FAN_OUT=3 APSIS_SWEEP_THRUST_LEVELS="$scale_levels" JOB_COMPLETION_INDEX=$i \
    timeout "$call_timeout_s" sh "$job_script" >"$work/slice-$i.csv" 2>"$work/slice-$i.err" ||
    { cat "$work/slice-$i.err" >&2; fail "Job slice $i failed"; }
  sed -n 1p "$work/slice-$i.err"
done
# Every level exactly once over all slices (column 2 of the CSV rows; headers skipped).
got="$(cat "$work"/slice-*.csv | grep -v '^level_index' | cut -d, -f2 | sort -g | tr '\n' ',')"
want="$(tr ',' '\n' <<<"$scale_levels" | sort -g | tr '\n' ',')"
[[ "$got" == "$want" ]] || fail "Job slices covered levels [$got], expected [$want]"
echo "container-test: $slices Job slices covered all $(tr ',' '\n' <<<"$scale_levels" | grep -c .) levels once"
for c in "$container-2" "$container-3"; do pod rm -f -t 0 "$c" >/dev/null 2>&1; done

# ---- 7. SIGTERM with a call in flight -----------------------------------------------------------------
step "SIGTERM drain"
# The most expensive level, as many times as one sweep allows (64): SIGTERM is sent as soon as
# the first row arrives, while the rest are still being computed (about 1.5 s of work here).
inflight_levels="${APSIS_INFLIGHT_LEVELS:-$(printf '0.01,%.0s' {1..63})0.01}"
expected_rows="$(tr ',' '\n' <<<"$inflight_levels" | grep -c .)"
"$client" --server "$addr" --timeout "$call_timeout_s" --format json sweep \
  --thrust-levels "$inflight_levels" >"$work/inflight.jsonl" 2>"$work/inflight.err" &
client_pid=$!
deadline=$((SECONDS + call_timeout_s))
while [[ ! -s "$work/inflight.jsonl" ]]; do
  kill -0 "$client_pid" 2>/dev/null || break
  ((SECONDS < deadline)) || fail "no sweep row within ${call_timeout_s} s"
  sleep 0.02 # poll interval of a bounded wait
done
kill -0 "$client_pid" 2>/dev/null ||
  fail "the sweep finished before SIGTERM could be sent mid-call (use slower APSIS_INFLIGHT_LEVELS)"
rows_before="$(grep -c . "$work/inflight.jsonl")"
pod kill --signal TERM "$container" >/dev/null
echo "container-test: SIGTERM sent with $rows_before/$expected_rows rows received"
client_rc=0
wait "$client_pid" || client_rc=$?
client_pid=""
rows_after="$(grep -c . "$work/inflight.jsonl")"
((client_rc == 0)) || {
  cat "$work/inflight.err" >&2
  fail "the in-flight sweep failed after SIGTERM (exit $client_rc)"
}
((rows_after == expected_rows)) || fail "in-flight sweep returned $rows_after of $expected_rows rows"
exit_code="$(timeout 60 podman --runtime runc wait "$container" || echo timeout)"
[[ "$exit_code" == 0 ]] || fail "container exit code after SIGTERM: $exit_code (expected 0)"
# The server's own log: the sweep ended OK after the shutdown began.
pod logs "$container" >"$work/server.log" 2>&1
grep -E 'shutting down|SweepThrustLevels|stopped' "$work/server.log" | tail -n 4 | cut -c1-160
sed -n '/shutting down/,$p' "$work/server.log" | grep -q 'SweepThrustLevels' ||
  fail "the server log shows no sweep finishing after the shutdown began"
echo "container-test: in-flight sweep completed ($rows_after rows) and the container exited 0"

step "done"
echo "container-test: image $image size $size_bytes bytes ($((size_bytes / 1024 / 1024)) MiB)"
for t in "${timings[@]}"; do echo "container-test: time $t"; done
echo "container-test: PASS in $((SECONDS - t0)) s"
