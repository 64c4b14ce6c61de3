# neurosym in containers: a zenohd router, two neurosym-server replicas behind it (client mode),
# a shared models volume, and on demand a trainer that writes a model into that volume and a load
# tester. The images come from deploy/docker/build.sh (no registry is involved).
#
#   deploy/docker/build.sh
#   docker-compose -f deploy/compose.yaml up -d                      # router + 2 replicas
#   neurosym health -c deploy/zenoh-client.json5 -e tcp/127.0.0.1:7447
#   docker-compose -f deploy/compose.yaml --profile train run --rm trainer
#   docker-compose -f deploy/compose.yaml --profile load run --rm load
#   docker-compose -f deploy/compose.yaml down -v
#
# Settings: NEUROSYM_* variables (below, or an env file), or a TOML mounted over
# /etc/neurosym/server.toml. The TLS variant: deploy/compose.tls.yaml on top of this file.
# Variables: NEUROSYM_TAG (image tag, latest), NEUROSYM_SUBNET (10.88.0.0/24),
# NEUROSYM_ROUTER_IP (10.88.0.2), NEUROSYM_ROUTER_PUBLISH (127.0.0.1:7447).
version: "2.4"

x-server: &server
  image: neurosym-server:${NEUROSYM_TAG:-latest}
  # -e: the router by its service name; the rest of zenoh's settings are the image's
  # /etc/neurosym/zenoh-server.json5 (client mode, waits for the router, lease 3 s).
  command: ["-e", "tcp/zenohd:7447"]
  environment:
    NEUROSYM_WORKERS: "1"
    # One worker: a queue of 64 bounds both the wait of a queued query and the drain on SIGTERM
    # (the default 256 of heavy queries took longer than the 10 s grace on a busy host).
    NEUROSYM_QUEUE_CAPACITY: "64"
    NEUROSYM_POLL_INTERVAL_MS: "500"
    RUST_LOG: "info,zenoh=warn"
  volumes:
    - models:/models:ro
  read_only: true
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]
  cpus: 1
  # SIGTERM drains (token withdrawn, queued queries answered) well within this.
  stop_grace_period: 10s
  healthcheck:
    # This replica only, over loopback: exits non-zero unless it is `ok`.
    test: ["CMD", "/usr/local/bin/neurosym-server", "probe"]
    interval: 2s
    timeout: 3s
    retries: 2
    start_period: 10s
  depends_on: [zenohd]
  restart: unless-stopped
  networks: [neurosym]

services:
  zenohd:
    image: zenohd:${NEUROSYM_TAG:-latest}
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    ports:
      - "${NEUROSYM_ROUTER_PUBLISH:-127.0.0.1:7447}:7447"
    restart: unless-stopped
    networks:
      neurosym:
        ipv4_address: ${NEUROSYM_ROUTER_IP:-10.88.0.2}

  server-1: *server
  server-2: *server

  # Trains a small NeuroSyM-SGAN on zara1 and writes it into the volume as
  # trained.safetensors (a .tmp file, then a rename): both replicas serve it within a poll.
  trainer:
    image: neurosym-train:${NEUROSYM_TAG:-latest}
    profiles: [train]
    command: ["train", "sgan", "--arch", "neurosym-sgan", "--dataset", "zara1",
              "--pred-len", "12", "--iterations", "${NEUROSYM_TRAIN_ITERATIONS:-20}",
              "--out", "/models/trained.safetensors"]
    volumes:
      - models:/models
      - ../data:/data:ro
    read_only: true
    tmpfs: [/tmp]
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    cpus: 1
    networks: [neurosym]

  # Open-loop load through the router, one retry (the report is JSON on stdout).
  load:
    image: neurosym-server:${NEUROSYM_TAG:-latest}
    profiles: [load]
    entrypoint: ["/usr/local/bin/neurosym"]
    command: ["load", "-c", "/etc/neurosym/zenoh-client.json5", "-e", "tcp/zenohd:7447",
              "--rate", "100", "--duration", "10", "--retries", "1", "--format", "json"]
    read_only: true
    cap_drop: [ALL]
    cpus: 1
    networks: [neurosym]

volumes:
  models: {}

networks:
  neurosym:
    ipam:
      config:
        - subnet: ${NEUROSYM_SUBNET:-10.88.0.0/24}
