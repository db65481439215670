# Apsis container image: the gRPC server `apsis-server` plus the `apsis` client (for HEALTHCHECK,
# the Kubernetes sweep Job and ad-hoc calls). Build from the repository root:
#   podman build --format docker -f deploy/Dockerfile -t apsis:0.1.0 .
# (docker build -f deploy/Dockerfile -t apsis:0.1.0 . works the same; --format docker keeps the
# HEALTHCHECK, which the OCI image format has no field for.) See deploy/README.md.

ARG DEBIAN_IMAGE=docker.io/library/debian:bookworm-slim

# ---- build: compile with Debian 12's packages and run the tests -------------------------------
FROM ${DEBIAN_IMAGE} AS build

# Parallel jobs for the compiler and for CTest (CI machines have 2 cores).
ARG APSIS_JOBS=2
# Extra arguments for ctest, e.g. "-LE slow" to run the fast subset (deploy/ci.sh decides).
ARG APSIS_CTEST_ARGS=""
# OFF builds the programs only, without the test suite (for CI, whose host build of the same
# sources at the same -O2 has just run it; see .ci/run).
ARG APSIS_IMAGE_TESTS=ON

RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      ca-certificates cmake ninja-build g++ ccache pkg-config file \
      libgrpc++-dev protobuf-compiler protobuf-compiler-grpc libprotobuf-dev grpc-proto \
      libgoogle-common-protos-java \
      libspdlog-dev libfmt-dev libcli11-dev libeigen3-dev libboost-dev libgtest-dev libgmock-dev \
      libnlopt-cxx-dev prometheus-cpp-dev \
      python3 python3-grpcio python3-protobuf \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /src
COPY CMakeLists.txt .clang-format ./
COPY cmake/ cmake/
COPY core/ core/
COPY proto/ proto/
COPY server/ server/
COPY client/ client/
COPY tests/ tests/

# -O2 as in the project's default RelWithDebInfo (the programs are stripped, so no -g; GCC 12's
# -O3 raises false -Wrestrict errors). ccache keeps object files between image builds on the
# same machine (a BuildKit/buildah cache mount, never part of an image layer).
ENV CCACHE_DIR=/ccache CCACHE_MAXSIZE=2G CCACHE_COMPILERCHECK=content
RUN --mount=type=cache,target=/ccache,id=apsis-ccache \
    cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
      -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DAPSIS_BUILD_BENCH=OFF -DAPSIS_BUILD_TESTS="${APSIS_IMAGE_TESTS}" \
 && cmake --build /build -j "${APSIS_JOBS}" \
 && { ccache --show-stats || true; }
RUN if [ "${APSIS_IMAGE_TESTS}" = ON ]; then \
      cd /build && ctest --output-on-failure --no-tests=error -j "${APSIS_JOBS}" ${APSIS_CTEST_ARGS}; \
    else echo "APSIS_IMAGE_TESTS=${APSIS_IMAGE_TESTS}: the test suite is not built in this image"; fi

# The two programs, stripped, and the Debian packages that provide the shared libraries they
# load: the runtime stage installs exactly these (nothing from the toolchain).
RUN set -eu; mkdir -p /out/bin; \
    for prog in apsis-server apsis; do \
      path="$(find /build -type f -name "$prog" -perm -u+x | head -n1)"; \
      test -n "$path" || { echo "missing program $prog" >&2; exit 1; }; \
      install -s -m 0755 "$path" "/out/bin/$prog"; \
    done; \
    ldd /out/bin/* | awk '/=> \//{print $3}' | sort -u | while read -r lib; do \
      dpkg -S "$lib" 2>/dev/null || dpkg -S "$(readlink -f "$lib")" 2>/dev/null \
        || dpkg -S "*/$(basename "$lib")"; \
    done | cut -d: -f1 | sort -u >/out/runtime-packages.txt; \
    echo "runtime packages:"; cat /out/runtime-packages.txt

# ---- runtime: bookworm-slim, the runtime libraries, a non-root user ---------------------------
FROM ${DEBIAN_IMAGE} AS runtime

COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive xargs -a /tmp/runtime-packages.txt \
      apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log /tmp/runtime-packages.txt \
 && groupadd --system --gid 10001 apsis \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin apsis

COPY --from=build /out/bin/ /usr/local/bin/
# Every shared library the programs need resolves (fails the build otherwise).
RUN ! ldd /usr/local/bin/apsis-server /usr/local/bin/apsis | grep 'not found'

# Numeric, so Kubernetes' runAsNonRoot can verify it without reading /etc/passwd.
USER 10001:10001
WORKDIR /
EXPOSE 50051
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD ["apsis", "--server", "127.0.0.1:50051", "--timeout", "3", "health"]
ENTRYPOINT ["apsis-server"]
# The server drains in-flight calls for up to --shutdown-grace-s after SIGTERM, then exits 0.
CMD ["--listen", "0.0.0.0:50051", "--log-format", "json", "--shutdown-grace-s", "20"]

LABEL org.opencontainers.image.title="apsis" \
      org.opencontainers.image.description="Apsis continuous-thrust LEO-GEO transfer planner (gRPC)"
