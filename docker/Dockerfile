# footfall-server image. Multi-stage: the build stage runs exactly what the README and CI run
# (scripts/install-deps.sh, CMake + Ninja, the test suite); the runtime stage holds only the
# binaries, their shared libraries and a non-root user.
#   docker build -f docker/Dockerfile -t footfall .
#   docker run --rm -p 50051:50051 footfall
FROM debian:12 AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN bash scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# The real data (../shared/data) is not in the build context: those tests skip with a notice.
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DFOOTFALL_DATA_DIR=/nonexistent \
 && cmake --build build -j2 \
 && ctest --test-dir build --output-on-failure -j2 --timeout 600

FROM debian:12-slim AS runtime
COPY --from=build /src/scripts/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh \
 && useradd --system --uid 10001 --create-home footfall \
 && mkdir -p /assets && chown footfall /assets
COPY --from=build /src/build/bin/footfall-server /src/build/bin/footfall-cli /usr/local/bin/
USER footfall
WORKDIR /home/footfall
VOLUME ["/assets"]
EXPOSE 50051
HEALTHCHECK --interval=10s --timeout=3s --start-period=20s --retries=3 \
  CMD ["footfall-cli", "--server", "127.0.0.1:50051", "--timeout-ms", "2000", "health"]
STOPSIGNAL SIGTERM
# Inside the container the server must listen on 0.0.0.0 to be reached through the published
# port, so plaintext there needs --insecure: who can reach it is decided by how the port is
# published (compose.yaml publishes it on the host's loopback only). For anything else add
# --tls-cert/--tls-key (and --auth-token-file) to the command; --insecure is then moot. A TLS
# server needs a HEALTHCHECK with footfall-cli --tls-ca (and --tls-cert/--tls-key for mutual TLS).
ENTRYPOINT ["footfall-server", "--listen", "0.0.0.0:50051", "--insecure", "--asset-root", "/assets"]
