# vsearch as containers on a network without multicast: a Fast DDS discovery server at a fixed
# address, every service a discovery CLIENT of it (deploy/qos/vsearch_discovery_client.xml, profile
# vsearch_discovery_client_compose: server 172.29.56.2:11811). Standalone, not an override; the
# same services, settings and report as docker-compose.yml (see deploy/README.md). From this folder:
#   docker-compose -f docker-compose.discovery-server.yml build
#   VSEARCH_WORKERS=3 docker-compose -f docker-compose.discovery-server.yml up -d --scale rating_worker=3 \
#       discovery sim_plant map_server visibility_map planner hrp2_gateway rating_worker
#   VSEARCH_WORKERS=3 docker-compose -f docker-compose.discovery-server.yml run --rm mission
#   docker-compose -f docker-compose.discovery-server.yml down
# The subnet and the server's address are fixed because the client profile holds the address
# (Fast DDS 2.9 XML has no variables): change both here and in the profile together.
version: "3.8"

x-image: &image
  build:
    context: ../..
    dockerfile: deploy/docker/Dockerfile
  image: vsearch:latest
  init: true

x-vsearch: &vsearch
  <<: *image
  networks: [vsearch_ds]
  volumes:
    - "${VSEARCH_OUT:-vsearch-out}:/out"
  environment:
    VSEARCH_QOS_PROFILES: /opt/vsearch/deploy/qos/vsearch_profiles.xml:/opt/vsearch/deploy/qos/vsearch_discovery_client.xml
    VSEARCH_PARTICIPANT_PROFILE: vsearch_discovery_client_compose
  depends_on: [discovery]

services:
  # Server id 0 (GUID prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41, as in the client profile).
  discovery:
    <<: *image
    command: ["fast-discovery-server", "-i", "0", "-l", "172.29.56.2", "-p", "11811"]
    networks:
      vsearch_ds:
        ipv4_address: 172.29.56.2

  sim_plant:
    <<: *vsearch
    restart: on-failure
    command: ["sim_plant",
              "--state-dir", "/var/lib/vsearch/sim_plant",
              "--scene", "${VSEARCH_SCENE:-/opt/vsearch/deploy/scenes/lab.json}",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--domain", "${VSEARCH_DOMAIN:-7}"]

  map_server:
    <<: *vsearch
    restart: on-failure
    command: ["map_server",
              "--state-dir", "/var/lib/vsearch/map_server",
              "--export-dir", "/out",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--bounds", "${VSEARCH_BOUNDS:-0,0,0,12,6,3}",
              "--domain", "${VSEARCH_DOMAIN:-7}"]

  visibility_map:
    <<: *vsearch
    restart: on-failure
    command: ["visibility_map",
              "--export-dir", "/out",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--domain", "${VSEARCH_DOMAIN:-7}"]

  planner:
    <<: *vsearch
    restart: on-failure
    command: ["planner",
              "--state-dir", "/var/lib/vsearch/planner",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--domain", "${VSEARCH_DOMAIN:-7}"]

  hrp2_gateway:
    <<: *vsearch
    restart: on-failure
    command: ["hrp2_gateway",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--domain", "${VSEARCH_DOMAIN:-7}"]

  rating_worker:
    <<: *vsearch
    restart: on-failure
    command: ["sh", "-c",
              "exec rating_worker --id \"$$(hostname)\" --robot /opt/vsearch/deploy/robots/hrp2.json --domain ${VSEARCH_DOMAIN:-7}"]

  # The live view for Foxglove (vsearch live, README "The live view"): ws://HOST:VSEARCH_LIVE_PORT
  # (8765). Not needed by the mission: `up -d live` beside the services to watch one. A
  # SUPER_CLIENT, as the mission (below), to be told of every topic.
  live:
    <<: *vsearch
    restart: on-failure
    environment:
      VSEARCH_QOS_PROFILES: /opt/vsearch/deploy/qos/vsearch_profiles.xml:/opt/vsearch/deploy/docker/vsearch_discovery_superclient.xml
      VSEARCH_PARTICIPANT_PROFILE: vsearch_discovery_superclient_compose
    depends_on: [discovery]
    ports: ["${VSEARCH_LIVE_PORT:-8765}:8765"]
    command: ["vsearch", "live", "--port", "8765", "--domain", "${VSEARCH_DOMAIN:-7}"]

  # A SUPER_CLIENT (vsearch_discovery_superclient.xml, here in deploy/docker/): its recorder finds
  # the topics by discovering their writers, and a CLIENT is told only of the endpoints matching its
  # own (it recorded nothing).
  mission:
    <<: *vsearch
    environment:
      VSEARCH_QOS_PROFILES: /opt/vsearch/deploy/qos/vsearch_profiles.xml:/opt/vsearch/deploy/docker/vsearch_discovery_superclient.xml
      VSEARCH_PARTICIPANT_PROFILE: vsearch_discovery_superclient_compose
    depends_on: [discovery, sim_plant, map_server, visibility_map, planner, hrp2_gateway, rating_worker]
    command: ["vsearch", "explore", "--attach",
              "--domain", "${VSEARCH_DOMAIN:-7}",
              "--workers", "${VSEARCH_WORKERS:-2}",
              "--views", "${VSEARCH_VIEWS:-100}",
              "--scene", "${VSEARCH_SCENE:-/opt/vsearch/deploy/scenes/lab.json}",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--out", "/out/explore"]

networks:
  vsearch_ds:
    driver: bridge
    ipam:
      config:
        - subnet: 172.29.56.0/24

volumes:
  vsearch-out:
