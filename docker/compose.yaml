# docker compose -f docker/compose.yaml up --build
# Serves the demo level plus any level files put in ./assets (load them with
# `footfall-cli load ID PATH`, or add `--level ID=PATH` to `command`), its metrics to a Debian
# Prometheus (http://127.0.0.1:9090) and the live viewer (http://127.0.0.1:8080).
# `docker compose -f docker/compose.yaml --profile grafana up` adds Grafana (http://127.0.0.1:3000)
# with the footfall dashboard (docker/grafana/footfall-dashboard.json) provisioned.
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
      - "127.0.0.1:8080:8080"  # the viewer
    volumes:
      - ../assets:/assets:ro
    # Inside the container both listen on all interfaces; who reaches them is decided by the
    # published ports above (loopback) and the compose network (Prometheus).
    command: ["--metrics", "0.0.0.0:9464", "--viewer", "0.0.0.0:8080"]
    stop_signal: SIGTERM
    stop_grace_period: 10s
    restart: unless-stopped
  prometheus:
    build:
      context: ..
      dockerfile: docker/prometheus.Dockerfile
    ports:
      - "127.0.0.1:9090:9090"
    depends_on: [footfall]
    restart: unless-stopped
  grafana:
    profiles: [grafana]
    image: grafana/grafana-oss:10.4.2
    ports:
      - "127.0.0.1:3000:3000"
    environment:
      GF_AUTH_ANONYMOUS_ENABLED: "true"
      GF_AUTH_ANONYMOUS_ORG_ROLE: Viewer
    volumes:
      - ./grafana/provisioning:/etc/grafana/provisioning:ro
      - ./grafana/footfall-dashboard.json:/var/lib/grafana/dashboards/footfall.json:ro
    depends_on: [prometheus]
