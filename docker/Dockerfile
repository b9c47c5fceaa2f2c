# meshcast image: built by the project's own setup script from Debian packages only.
# Build from the repository root:  docker build -f docker/Dockerfile -t meshcast .

FROM debian:bookworm AS build
WORKDIR /src
COPY . /src
RUN bash scripts/setup \
    && cmake --install build --prefix /opt/meshcast \
    && mkdir -p /opt/meshcast/share/meshcast/models \
    && cp build/test-data/elephant.off build/test-data/fandisk.off /opt/meshcast/share/meshcast/models/

FROM debian:bookworm AS runtime
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
       libopenmesh1 libspdlog1.10 libfmt9 libisal2 libsodium23 libsystemd0 nftables iproute2 \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/meshcast /opt/meshcast
ENV PATH=/opt/meshcast/bin:$PATH
RUN useradd --system --home-dir /var/lib/meshcast --create-home meshcast
USER meshcast
WORKDIR /var/lib/meshcast
CMD ["meshcast-server", "--help"]
