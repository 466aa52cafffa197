#!/usr/bin/env bash
# The compose deployment with faults (issue 14): the services of deploy/docker/docker-compose.yml
# up (3 rating workers, restart: on-failure), the mission run alone in the foreground (`run --rm
# mission`, a 30-view exploration), one rating worker's process kill -9'd at view 10 and the
# planner's at view 14 (from the host: a process that dies, which the engine restarts; `docker
# kill` would count as a stop by hand). Prints the mission's end, its views, and each container's
# restart count, then takes the deployment down.
# Needs the image vsearch:latest and an engine behind $DOCKER_HOST (here: podman's API socket, as
# ../shared/design/CONTAINERS.md sets it up: podman system service --time=0 unix:///tmp/podman.sock &).
#   DOCKER_HOST=unix:///tmp/podman.sock tools/experiments/compose_faults.sh [OUT_DIR]
set -u
cd "$(dirname "$0")/../../deploy/docker"
out=${1:-/tmp/compose_faults}
export VSEARCH_WORKERS=3 VSEARCH_VIEWS=${VSEARCH_VIEWS:-30} VSEARCH_OUT=$out
rm -rf "$out" && mkdir -p "$out"
docker-compose down -v > /dev/null 2>&1
docker-compose up -d --no-build --force-recreate --scale rating_worker=3 \
  sim_plant map_server visibility_map planner hrp2_gateway rating_worker > "$out/up.log" 2>&1
docker-compose run --rm mission > "$out/mission.log" 2>&1 &
mission=$!
at() { while ! grep -qE "^view +$1/" "$out/mission.log"; do sleep 0.2; kill -0 "$mission" 2> /dev/null || return 1; done; }
at 10 && { w=$(pgrep -f "^rating_worker --id" | head -1); echo "view 10: kill -9 rating_worker (pid $w)"; kill -9 "$w"; }
at 14 && { p=$(pgrep -f "^planner --state-dir" | head -1); echo "view 14: kill -9 planner (pid $p)"; kill -9 "$p"; }
wait "$mission"; rc=$?
echo "mission exit code $rc: $(grep -E '^(done|failed|interrupted) after' "$out/mission.log")"
echo "views reported: $(grep -cE '^view +[0-9]+/' "$out/mission.log") (distinct: $(grep -E '^view +[0-9]+/' "$out/mission.log" | awk '{print $2}' | sort -u | wc -l))"
for c in $(docker-compose ps -q); do
  echo "$(docker inspect --format '{{.Name}} restarts={{.RestartCount}}' "$c")"
done
docker-compose logs planner 2> /dev/null | grep -E "restored the mission" | cut -c1-200
docker-compose down -v > /dev/null 2>&1
exit $rc
