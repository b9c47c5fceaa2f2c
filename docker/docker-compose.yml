# The demo network: one server and three clients on a bridge network with multicast;
# client-lossy drops 30% of its input with nftables (docker/loss.nft). Each client's
# snapshots, status and metrics land on its own named volume.
#   docker-compose -f docker/docker-compose.yml up --build
#   docker run --rm -v docker_snapshots-lossy:/data debian:bookworm ls -l /data/snapshots
version: "3.8"

x-client: &client
  image: meshcast:latest
  environment:
    # As meshcast-client@.service: the rebuild engine's arrays on transparent huge pages.
    GLIBC_TUNABLES: glibc.malloc.hugetlb=1
  depends_on:
    - server
  networks:
    - meshnet
  restart: on-failure

services:
  server:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: meshcast:latest
    command:
      - meshcast-server
      - --model=/opt/meshcast/share/meshcast/models/elephant.off
      - --group=239.255.77.1:5077
      - --rate=4M
      - --j=4
      - --ttl=4
      - --log-level=info
    networks:
      - meshnet
    restart: on-failure

  client-a:
    <<: *client
    command: &client-command
      - meshcast-client
      - --group=239.255.77.1:5077
      - --out=/var/lib/meshcast/snapshots
      - --status=/var/lib/meshcast/status.json
      - --metrics=/var/lib/meshcast/meshcast.prom
      - --snapshot-every=5s
      - --log-level=info
    volumes:
      - snapshots-a:/var/lib/meshcast

  client-b:
    <<: *client
    command: *client-command
    volumes:
      - snapshots-b:/var/lib/meshcast

  client-lossy:
    <<: *client
    # nft needs root and NET_ADMIN; the client itself runs as the meshcast user.
    user: root
    cap_add:
      - NET_ADMIN
    entrypoint:
      - /bin/sh
      - -c
      - >-
        nft -f /opt/meshcast/share/meshcast/loss.nft &&
        exec setpriv --reuid=meshcast --regid=meshcast --init-groups --inh-caps=-all "$$@"
      - client-lossy
    command: *client-command
    volumes:
      - snapshots-lossy:/var/lib/meshcast

networks:
  meshnet:
    driver: bridge

volumes:
  snapshots-a:
  snapshots-b:
  snapshots-lossy:
