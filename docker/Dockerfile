# meshcast image: built by the project's own setup script (the README's command 1) from
# Debian packages only; the runtime stage holds the tools, the demo models and the
# runtime libraries, and runs as an unprivileged user.
# Build from the repository root:  docker build -f docker/Dockerfile -t meshcast .
# docker/check-build runs the build stage's RUN lines (as written here) in a debootstrap
# chroot, so keep that stage to WORKDIR, ENV, COPY . and RUN.

FROM debian:bookworm AS build
WORKDIR /src
COPY . /src
# The test-only Dockerfile linter (npm) is not needed to build the image.
ENV MESHCAST_SETUP_LINTER=no
RUN bash scripts/setup
RUN cmake --install build --prefix /opt/meshcast \
    && install -d /opt/meshcast/share/meshcast/models \
    && install -m 0644 build/test-data/elephant.off build/test-data/fandisk.off /opt/meshcast/share/meshcast/models/ \
    && install -m 0644 docker/loss.nft /opt/meshcast/share/meshcast/

FROM debian:bookworm AS runtime
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
       libopenmesh1 libspdlog1.10 libfmt9 libisal2 libsodium23 libsystemd0 nftables iproute2 \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/meshcast /opt/meshcast
ENV PATH=/opt/meshcast/bin:$PATH
RUN useradd --system --user-group --home-dir /var/lib/meshcast --create-home --shell /usr/sbin/nologin meshcast
USER meshcast
WORKDIR /var/lib/meshcast
# By default the image broadcasts fandisk; docker-compose.yml sets its own commands.
CMD ["meshcast-server", "--model", "/opt/meshcast/share/meshcast/models/fandisk.off", "--group", "239.255.77.1:5077", "--ttl", "4"]
