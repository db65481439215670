#!/usr/bin/env bash
# What CI runs for deploy/ (.ci/run calls it when it exists):
#
#   deploy/ci.sh [HOST_BUILD_DIR]
#
# 1. installs what it needs from Debian when missing (podman, runc, debootstrap, yamllint,
#    nodejs/npm);
# 2. offline validation of the manifests: yamllint, then deploy/validate (kubernetes-models'
#    schemas, unknown fields, Apsis's deployment rules) and its own tests;
# 3. deploy/container-test.sh: image build (compiles and runs the tests inside), container start,
#    health check, sweep, non-root, SIGTERM drain. HOST_BUILD_DIR holds the host build of the
#    `apsis` client (or set APSIS_CLIENT).
#
# Environment: APSIS_DEPLOY_SKIP_CONTAINER=1 runs only the validation (for machines without
# container support); everything else is passed on to container-test.sh.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/.." && pwd)"
t0=$SECONDS

# ---- 1. packages -----------------------------------------------------------------------------------
missing=()
for pkg in podman runc debootstrap yamllint; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
done
# Debian 12's nodejs (18) is enough; a newer node already on the machine is used as it is.
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)
if ((${#missing[@]} > 0)); then
  echo "deploy/ci: apt-get install ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---- 2. offline validation --------------------------------------------------------------------------
echo "deploy/ci: yamllint"
yamllint --strict -c "$here/yamllint.yaml" "$here"

echo "deploy/ci: kubernetes-models validation"
(
  cd "$here/validate"
  timeout 600 npm ci --no-audit --no-fund --loglevel=error
  node --test 2>&1 | tail -n 9
  node validate.mjs ../k8s ../k8s/sweep
)
echo "deploy/ci: validation done in $((SECONDS - t0)) s"

# ---- 3. the container, for real -------------------------------------------------------------------
if [[ "${APSIS_DEPLOY_SKIP_CONTAINER:-0}" == "1" ]]; then
  echo "deploy/ci: APSIS_DEPLOY_SKIP_CONTAINER=1: container test skipped"
  exit 0
fi
bash "$here/container-test.sh" "${1:-$repo/build}"
echo "deploy/ci: done in $((SECONDS - t0)) s"
