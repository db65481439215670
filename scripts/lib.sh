# Shared by scripts/*.sh and .ci/run (source it; bash only).
#   apsis_install_packages [extra packages...]  installs whatever Debian 12 packages are missing
#   apsis_build BUILD_DIR [targets...]          configures (Ninja) and builds
#   apsis_install_buf                           puts buf (npm @bufbuild/buf) in $APSIS_BUF_PREFIX

APSIS_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
APSIS_JOBS="${APSIS_JOBS:-2}"
APSIS_BUF_PREFIX="${APSIS_BUF_PREFIX:-/opt/buf}"
APSIS_BUF_VERSION="${APSIS_BUF_VERSION:-1.76.0}"

# Everything the build, the tests and the Python example need, all from Debian 12.
APSIS_PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates openssl
  libgrpc++-dev protobuf-compiler protobuf-compiler-grpc libprotobuf-dev
  grpc-proto libgoogle-common-protos-java
  libspdlog-dev libfmt-dev libcli11-dev libeigen3-dev libboost-dev
  libgtest-dev libgmock-dev libbenchmark-dev libnlopt-cxx-dev prometheus-cpp-dev
  python3 python3-grpcio python3-protobuf
)

_apsis_as_root() {
  if [[ $(id -u) -eq 0 ]]; then
    "$@"
  elif command -v sudo >/dev/null; then
    sudo "$@"
  else
    echo "need root (or sudo) to run: $*" >&2
    return 1
  fi
}

apsis_install_packages() {
  local missing=() pkg
  for pkg in "${APSIS_PACKAGES[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' ||
      missing+=("$pkg")
  done
  if ((${#missing[@]} == 0)); then
    return 0
  fi
  echo "apsis: installing ${missing[*]}"
  _apsis_as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  _apsis_as_root env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

apsis_build() {
  local build_dir="$1"
  shift
  cmake -S "$APSIS_REPO" -B "$build_dir" -G Ninja ${APSIS_CMAKE_ARGS:-}
  cmake --build "$build_dir" -j "$APSIS_JOBS" ${1:+--target "$@"}
}

apsis_install_buf() {
  if [[ -x "$APSIS_BUF_PREFIX/node_modules/.bin/buf" ]]; then
    return 0
  fi
  # Debian 12's nodejs/npm, unless a node with npm is already there.
  local need=()
  command -v node >/dev/null || need+=(nodejs)
  command -v npm >/dev/null || need+=(npm)
  if ((${#need[@]} > 0)); then
    apsis_install_packages "${need[@]}"
  fi
  _apsis_as_root npm install --no-fund --no-audit --prefix "$APSIS_BUF_PREFIX" \
    "@bufbuild/buf@$APSIS_BUF_VERSION" >/dev/null
}

apsis_buf() { "$APSIS_BUF_PREFIX/node_modules/.bin/buf" "$@"; }
