# vsearch as containers: one service per container on one user-defined bridge network (Fast DDS
# multicast discovery), the exploration mission (`vsearch explore --attach`) started last.
# See deploy/README.md. From this folder:
#   docker-compose build
#   VSEARCH_WORKERS=3 docker-compose up -d --scale rating_worker=3 sim_plant map_server \
#       visibility_map planner hrp2_gateway rating_worker     # the services, restarted on failure
#   VSEARCH_WORKERS=3 docker-compose run --rm mission          # the mission; exits with its status
#   docker-compose down            # a next mission needs fresh containers (the services' state)
# (`up --exit-code-from mission` implies --abort-on-container-exit: any service's death, even a
# worker's, would tear the whole deployment down.)
# Settings (environment or an .env file here): VSEARCH_DOMAIN (7), VSEARCH_WORKERS (2: how many
# rating workers the mission waits for; match --scale), VSEARCH_VIEWS (100), VSEARCH_SCENE and
# VSEARCH_BOUNDS (together: the map server's box is the scene's), VSEARCH_OUT (where /out lives:
# the named volume vsearch-out, or an absolute host path).
# Without multicast on the network: docker-compose.discovery-server.yml.
version: "3.8"

x-vsearch: &vsearch
  build:
    context: ../..
    dockerfile: deploy/docker/Dockerfile
  image: vsearch:latest
  init: true
  networks: [vsearch]
  # The report: the mission, the map server (final_map.bt) and the visibility map (pictures/)
  # write into the same /out/explore, each from its own container.
  volumes:
    - "${VSEARCH_OUT:-vsearch-out}:/out"

services:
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
    # It persists its map in its own state dir (not under /out/explore: the mission clears
    # /out/explore/state when it starts) and restores it when restarted after a crash.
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
    # Its default config: the paper's exploration weights (lambda NI 1000, lambda MC 0.1).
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

  # Scalable: docker-compose up --scale rating_worker=N (no container_name, no ports). Each
  # container's id is its hostname (the container id), so every worker has its own job topic.
  rating_worker:
    <<: *vsearch
    restart: on-failure
    command: ["sh", "-c",
              "exec rating_worker --id \"$$(hostname)\" --robot /opt/vsearch/deploy/robots/hrp2.json --domain ${VSEARCH_DOMAIN:-7}"]

  # The live view for Foxglove (vsearch live, README "The live view"): ws://HOST:VSEARCH_LIVE_PORT
  # (8765). Not needed by the mission: `up -d live` beside the services to watch one.
  live:
    <<: *vsearch
    restart: on-failure
    ports: ["${VSEARCH_LIVE_PORT:-8765}:8765"]
    command: ["vsearch", "live", "--port", "8765", "--domain", "${VSEARCH_DOMAIN:-7}"]

  # Starts none of the services: waits for them (and for VSEARCH_WORKERS rating workers) on the
  # domain, runs the exploration, writes the report in /out/explore, records the mission there.
  mission:
    <<: *vsearch
    depends_on: [sim_plant, map_server, visibility_map, planner, hrp2_gateway, rating_worker]
    command: ["vsearch", "explore", "--attach",
              "--domain", "${VSEARCH_DOMAIN:-7}",
              "--workers", "${VSEARCH_WORKERS:-2}",
              "--views", "${VSEARCH_VIEWS:-100}",
              "--scene", "${VSEARCH_SCENE:-/opt/vsearch/deploy/scenes/lab.json}",
              "--robot", "/opt/vsearch/deploy/robots/hrp2.json",
              "--out", "/out/explore"]

networks:
  vsearch:
    driver: bridge

volumes:
  vsearch-out:
