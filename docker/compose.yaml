# docker compose -f docker/compose.yaml up --build
# Serves the demo level plus any level files put in ./assets (load them with
# `footfall-cli load ID PATH`, or add `--level ID=PATH` to `command`).
services:
  footfall:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: footfall:latest
    ports:
      # Plaintext (the image runs with --insecure): published on the host's loopback only. To
      # publish it on the network, serve TLS (--tls-cert/--tls-key in `command`, README Security).
      - "127.0.0.1:50051:50051"
    volumes:
      - ../assets:/assets:ro
    command: []
    stop_signal: SIGTERM
    stop_grace_period: 10s
    restart: unless-stopped
