# One Apsis server plus a client run of the sweep (the paper's eight thrust levels, Table 1).
#   docker compose -f deploy/compose.yaml up --build --abort-on-container-exit --exit-code-from sweep
#   podman-compose -f deploy/compose.yaml up --build --abort-on-container-exit
# The sweep starts once the server's HEALTHCHECK (`apsis health`) reports healthy. The explicit
# ulimits are what podman + runc need on our machines (the defaults are refused there).
name: apsis

services:
  server:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: apsis:0.1.0
    command: ["--listen", "0.0.0.0:50051", "--log-format", "json", "--shutdown-grace-s", "20"]
    ports:
      - "127.0.0.1:50051:50051"
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    # SIGTERM, then the server's 20 s drain; kill only after that.
    stop_signal: SIGTERM
    stop_grace_period: 30s
    ulimits:
      nofile: {soft: 1024, hard: 1024}
      nproc: {soft: 1000, hard: 1000}
    healthcheck:
      test: ["CMD", "apsis", "--server", "127.0.0.1:50051", "--timeout", "3", "health"]
      interval: 5s
      timeout: 5s
      retries: 3
      start_period: 5s

  sweep:
    image: apsis:0.1.0
    depends_on:
      server:
        condition: service_healthy
    entrypoint: ["apsis"]
    command: ["--server", "server:50051", "--timeout", "600", "sweep"]
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    ulimits:
      nofile: {soft: 1024, hard: 1024}
      nproc: {soft: 1000, hard: 1000}
    restart: "no"
