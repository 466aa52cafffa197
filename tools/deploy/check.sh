#!/usr/bin/env bash
# Checks the container deployment end to end on one Debian 12 machine, as root, with podman:
# installs what is missing (podman runc catatonit debootstrap docker-compose), configures podman
# (../shared/design/CONTAINERS.md), makes the base image localhost/debian:bookworm by debootstrap,
# builds vsearch:latest (deploy/docker/Dockerfile), checks that every executable in it starts, then
# runs the exploration mission with deploy/docker/docker-compose.yml and again with
# docker-compose.discovery-server.yml (docker-compose over podman's API socket), each with 3 rating
# workers, one of which is killed (podman kill) mid-mission. Checks each report (metrics.json),
# prints a summary and writes it as JSON. Safe to re-run: it reuses the base image, and takes each
# deployment down before and after its mission.
#
#   tools/deploy/check.sh [--no-build | --reuse-image] [--summary FILE] [--out DIR] [--work DIR]
#                         [--views N] [--workers N] [--kill-at VIEW] [--only multicast|discovery]
#
#   --no-build     do not build when vsearch:latest exists and is newer than every file of the tree
#                  that goes into the build (else it builds, saying why)
#   --reuse-image  do not build when vsearch:latest exists, however old
#   --summary FILE the JSON summary (default /work/deploy_scratch/summary.json)
#   --out DIR      the missions' outputs, one folder per mission (each the mission's VSEARCH_OUT:
#                  explore/metrics.json, explore/mission.mcap, ...) and their logs
#                  (default /work/deploy_scratch/missions)
#   --work DIR     the base image's rootfs, podman's API socket, logs (default /work/deploy_scratch)
#   --views N      each mission's view budget (default 30: long enough to kill a worker mid-mission)
#   --workers N    rating workers (--scale rating_worker=N, VSEARCH_WORKERS=N; default 3)
#   --kill-at V    kill one worker's container once view V is reported (default 5)
#   --only NAME    run one mission only: multicast (docker-compose.yml) or discovery
# Exit status: 0 when every check passed; 1 when one failed (the summary says which).
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
WORK=/work/deploy_scratch
SUMMARY=""
OUT=""
VIEWS=30
WORKERS=3
KILL_AT=5
BUILD=always
ONLY=""
IMAGE=localhost/vsearch:latest
BASE=localhost/debian:bookworm
REFERENCE=localhost/vsearch:single-stage   # the old single-stage image, if kept: its size is reported
PROJECT=vsearchcheck                       # docker-compose -p: apart from a deployment run by hand
MISSION_TIMEOUT=900

while (($#)); do
  case $1 in
    --no-build) BUILD=if-older ;;
    --reuse-image) BUILD=never ;;
    --summary) SUMMARY=$2; shift ;;
    --out) OUT=$2; shift ;;
    --work) WORK=$2; shift ;;
    --views) VIEWS=$2; shift ;;
    --workers) WORKERS=$2; shift ;;
    --kill-at) KILL_AT=$2; shift ;;
    --only) ONLY=$2; shift ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "check: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
SUMMARY=${SUMMARY:-$WORK/summary.json}
OUT=${OUT:-$WORK/missions}
case $ONLY in "" | multicast | discovery) ;; *) echo "check: --only multicast|discovery" >&2; exit 2 ;; esac
((KILL_AT < VIEWS)) || { echo "check: --kill-at must be below --views" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "check: run it as root (podman as root, apt-get)" >&2; exit 2; }

LOGS=$WORK/logs
mkdir -p "$WORK" "$LOGS" "$OUT" "$(dirname "$SUMMARY")"
RESULTS=$WORK/results   # one JSON file per step, put together into the summary at the end
rm -rf "$RESULTS" && mkdir -p "$RESULTS"
log() { echo "check: $*"; }
die() { echo "check: FAIL: $*" >&2; exit 1; }
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.1f", b - a}'; }

# ---- 1. packages ----
PACKAGES=(podman runc catatonit debootstrap docker-compose uidmap iptables python3)
. "$ROOT/tools/lib/packages.sh"
ensure_packages check "${PACKAGES[@]}"

# ---- 2. podman's settings: runc, and rlimits it may set (CONTAINERS.md) ----
CONF=/etc/containers/containers.conf
mkdir -p /etc/containers
touch "$CONF"
# Adds KEY = VALUE to [SECTION] unless the section has KEY already (then it is left as it is).
conf_key() {
  python3 - "$CONF" "$1" "$2" "$3" <<'EOF'
import re, sys
path, section, key, value = sys.argv[1:]
lines = open(path).read().splitlines()
start = next((i for i, l in enumerate(lines) if l.strip() == "[" + section + "]"), None)
if start is None:
    lines += ["[" + section + "]", key + " = " + value]
else:
    end = next((i for i in range(start + 1, len(lines)) if re.match(r"\s*\[", lines[i])), len(lines))
    if any(re.match(r"\s*" + re.escape(key) + r"\s*=", l) for l in lines[start + 1:end]):
        sys.exit(0)
    lines.insert(start + 1, key + " = " + value)
open(path, "w").write("\n".join(lines) + "\n")
print("check: " + path + ": [" + section + "] " + key + " = " + value)
EOF
}
conf_key containers default_ulimits '["nofile=1024:1024", "nproc=4096:4096"]'
conf_key engine runtime '"runc"'

# ---- 3. the base image: FROM debian:bookworm, made from Debian's packages ----
if podman image exists "$BASE"; then
  log "base image $BASE exists: reused"
  echo '{"name": "'"$BASE"'", "made": false}' > "$RESULTS/base.json"
else
  # The mirror apt uses (deb822 URIs:, else a sources.list deb line).
  MIRROR=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  [ -n "$MIRROR" ] || MIRROR=$(awk '$1 == "deb" {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
  MIRROR=${MIRROR:-http://deb.debian.org/debian}
  log "making $BASE by debootstrap from $MIRROR (about 5 minutes; log $LOGS/debootstrap.log)"
  t=$(now)
  rm -rf "$WORK/rootfs"
  debootstrap --variant=minbase bookworm "$WORK/rootfs" "$MIRROR" > "$LOGS/debootstrap.log" 2>&1 ||
    die "debootstrap failed: see $LOGS/debootstrap.log"
  tar -C "$WORK/rootfs" -c . | podman import - "$BASE" > /dev/null
  rm -rf "$WORK/rootfs"
  base_s=$(since "$t")
  log "base image made in $base_s s"
  echo '{"name": "'"$BASE"'", "made": true, "seconds": '"$base_s"', "mirror": "'"$MIRROR"'"}' > "$RESULTS/base.json"
fi

# ---- 4. the image ----
image_json() {  # NAME: its id, creation time and size, or null
  podman image exists "$1" || { echo null; return; }
  podman image inspect "$1" --format '{"name": "'"$1"'", "id": "{{.Id}}", "created_unix": {{.Created.Unix}}, "size_bytes": {{.Size}}}'
}
image_json "$REFERENCE" > "$RESULTS/reference_image.json"
image_json "$IMAGE" > "$RESULTS/previous_image.json"
need_build=yes
if podman image exists "$IMAGE"; then
  case $BUILD in
    never) need_build=no; log "$IMAGE exists: not built (--reuse-image)" ;;
    if-older)
      created=$(podman image inspect "$IMAGE" --format '{{.Created.Unix}}')
      # The newest file that goes into the build context (.dockerignore: build*, out, .git, deploy/pki).
      newest=$(find "$ROOT" \( -path "$ROOT/build*" -o -path "$ROOT/out" -o -path "$ROOT/.git" -o -path "$ROOT/deploy/pki" \
        -o -name node_modules -o -name '*.swp' \) -prune -o -type f -printf '%T@ %p\n' | sort -n | tail -1)
      if awk -v c="$created" -v n="${newest%% *}" 'BEGIN {exit !(n < c)}'; then
        need_build=no; log "$IMAGE is newer than the tree: not built (--no-build)"
      else
        log "$IMAGE is older than ${newest#* }: building it (--no-build skips only a newer image)"
      fi ;;
  esac
fi
if [ $need_build = yes ]; then
  log "building $IMAGE from $ROOT (about 20 minutes on 2 cores; log $LOGS/build.log)"
  t=$(now)
  (cd "$ROOT" && podman build -f deploy/docker/Dockerfile -t "$IMAGE" .) > "$LOGS/build.log" 2>&1 ||
    die "podman build failed: see $LOGS/build.log ($(tail -3 "$LOGS/build.log" | tr '\n' ' '))"
  build_s=$(since "$t")
  log "built in $build_s s"
  # Each build leaves the image it replaced and its builder stage (4.4 GB) untagged: remove the
  # replaced image and every untagged builder image but the newest (the next build's cache).
  prev=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["id"] if d else "")' "$RESULTS/previous_image.json")
  if [ -n "$prev" ] && [ "$prev" != "$(podman image inspect "$IMAGE" --format '{{.Id}}')" ] &&
    [ -z "$(podman image inspect "$prev" --format '{{join .RepoTags " "}}' 2> /dev/null)" ]; then
    podman rmi "$prev" > /dev/null 2>&1 && log "removed the replaced image ${prev:0:12}" || true
  fi
  podman images --no-trunc --filter dangling=true --filter label=vsearch.stage=builder --format '{{.ID}}' |
    xargs -r podman image inspect --format '{{.Created.Unix}} {{.Id}}' | sort -rn | tail -n +2 | while read -r _ id; do
    podman rmi "$id" > /dev/null 2>&1 && log "removed an older builder image ${id:0:12}" || true
  done
else
  build_s=null
fi
echo '{"built": '"$([ $need_build = yes ] && echo true || echo false)"', "build_s": '"$build_s"', "image": '"$(image_json "$IMAGE")"'}' \
  > "$RESULTS/image.json"
log "$IMAGE: $(podman image inspect "$IMAGE" --format '{{.Size}}') bytes"

# ---- 5. every executable of the image starts (--help) and finds its libraries ----
mapfile -t EXES < <(podman run --rm "$IMAGE" sh -c 'ls /opt/vsearch/build/bin; command -v fast-discovery-server')
((${#EXES[@]} > 1)) || die "no executables in $IMAGE's /opt/vsearch/build/bin"
help_failed=()
{
  echo "{"
  sep=""
  for e in "${EXES[@]}"; do
    rc=0
    podman run --rm "$IMAGE" "$e" --help > "$LOGS/help_$(basename "$e").log" 2>&1 || rc=$?
    ((rc == 0)) || help_failed+=("$(basename "$e") (exit $rc)")
    printf '%s"%s": %d' "$sep" "$(basename "$e")" "$rc"
    sep=", "
  done
  echo "}"
} > "$RESULTS/help.json"
missing_libs=$(podman run --rm "$IMAGE" sh -c 'for f in /opt/vsearch/build/bin/* /usr/bin/fast-discovery-server; do ldd "$f" | grep "not found" | sed "s|^|$f: |"; done' || true)
[ -z "$missing_libs" ] || die "libraries missing in $IMAGE: $missing_libs"
((${#help_failed[@]} == 0)) || die "in $IMAGE, --help failed for: ${help_failed[*]} (logs $LOGS/help_*.log)"
log "every executable starts in $IMAGE: $(echo "${EXES[@]##*/}")"

# ---- 6. podman's Docker API for docker-compose ----
SOCK=$WORK/podman.sock
SERVICE_PID=""
MISSION_PID=""
COMPOSE_FILES=()
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  [ -z "$MISSION_PID" ] || kill "$MISSION_PID" 2> /dev/null || true
  for f in "${COMPOSE_FILES[@]}"; do
    (cd "$ROOT/deploy/docker" && docker-compose -p "$PROJECT" -f "$f" down -v --remove-orphans > /dev/null 2>&1) || true
  done
  if [ -n "$SERVICE_PID" ]; then
    kill "$SERVICE_PID" 2> /dev/null || true
    wait "$SERVICE_PID" 2> /dev/null || true
  fi
  rm -f "$SOCK"
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM
rm -f "$SOCK"
podman system service --time=0 "unix://$SOCK" > "$LOGS/podman_service.log" 2>&1 &
SERVICE_PID=$!
for _ in $(seq 100); do
  [ -S "$SOCK" ] && podman --url "unix://$SOCK" version > /dev/null 2>&1 && break
  kill -0 "$SERVICE_PID" 2> /dev/null || die "podman system service exited: see $LOGS/podman_service.log"
  sleep 0.2
done
[ -S "$SOCK" ] || die "podman's API socket $SOCK did not come"
export DOCKER_HOST=unix://$SOCK

# ---- 7. the missions ----
# mission NAME FILE HOW SERVICES...: the services up (N workers), the mission run, one worker's
# container killed at view KILL_AT, the report checked; writes RESULTS/NAME.json. HOW is how the
# mission starts:
#   run: `docker-compose run --rm mission` after `up -d` of the services (deploy/README.md's way);
#   up:  the mission in the same `up -d` as the services, then waited for (podman wait). For the
#        discovery-server file under podman 4.3: every docker-compose command after the first that
#        creates containers (run, up) fails with 'Network "..._vsearch_ds" needs to be recreated -
#        IPAM option "driver" has changed' (podman reports IPAM Options {"driver": "host-local"}
#        for a network with an ipam block; docker-compose 1.29 compares them with the file's none).
mission() {
  local name=$1 file=$2 how=$3
  shift 3
  local out=$OUT/$name dc=(docker-compose -p "$PROJECT" -f "$file")
  COMPOSE_FILES+=("$file")
  rm -rf "$out" && mkdir -p "$out"
  export VSEARCH_OUT=$out VSEARCH_WORKERS=$WORKERS VSEARCH_VIEWS=$VIEWS
  cd "$ROOT/deploy/docker"
  log "$name: $file, $WORKERS workers, $VIEWS views, mission started by '$how', out $out"
  "${dc[@]}" down -v --remove-orphans > /dev/null 2>&1 || true
  local t services=("$@")
  [ "$how" = run ] || services+=(mission)
  t=$(now)
  "${dc[@]}" up -d --no-build --force-recreate --scale rating_worker="$WORKERS" "${services[@]}" > "$out/up.log" 2>&1 ||
    { log "$name: up failed: $(tail -3 "$out/up.log")"; echo '{"name": "'"$name"'", "compose_file": "deploy/docker/'"$file"'", "mission_started_by": "'"$how"'", "out": "'"$out"'", "ok": false, "failures": ["up failed: see '"$out/up.log"'"]}' > "$RESULTS/$name.json"; return 1; }
  local logs_pid=""
  if [ "$how" = run ]; then
    # -T and stdin from /dev/null: no terminal for a command in the background.
    "${dc[@]}" run --rm -T mission < /dev/null > "$out/mission.log" 2>&1 &
    MISSION_PID=$!
  else
    local mid
    mid=$(podman ps -aq --filter "label=com.docker.compose.project=$PROJECT" --filter label=com.docker.compose.service=mission | head -1)
    [ -n "$mid" ] || { log "$name: no mission container after up"; echo '{"name": "'"$name"'", "ok": false, "failures": ["no mission container after up: see '"$out/up.log"'"]}' > "$RESULTS/$name.json"; return 1; }
    podman logs -f "$mid" > "$out/mission.log" 2>&1 &
    logs_pid=$!
    podman wait "$mid" > "$out/mission.rc" 2> /dev/null &
    MISSION_PID=$!
  fi
  # The worker to kill, chosen now (podman ps: docker-compose ps takes a second or two), killed
  # (podman kill: SIGKILL) as soon as view KILL_AT is reported.
  local victim victim_name kill_view="" kill_s="" killed="" deadline=$((SECONDS + MISSION_TIMEOUT))
  victim=$(podman ps -q --no-trunc --filter "label=com.docker.compose.project=$PROJECT" \
    --filter label=com.docker.compose.service=rating_worker | head -1)
  victim_name=$(podman inspect "$victim" --format '{{.Name}}' 2> /dev/null || true)
  while kill -0 "$MISSION_PID" 2> /dev/null && ((SECONDS < deadline)); do
    if [ -z "$killed" ] && [ -n "$victim" ] && grep -qE "^view +$KILL_AT/" "$out/mission.log"; then
      podman kill "$victim" > /dev/null
      killed=yes
      kill_s=$(since "$t")
      kill_view=$(grep -cE '^view +[0-9]+/' "$out/mission.log")
      log "$name: view $kill_view reported: podman kill $victim_name"
    fi
    sleep 0.1
  done
  local rc=0
  if kill -0 "$MISSION_PID" 2> /dev/null; then
    log "$name: the mission ran past $MISSION_TIMEOUT s: stopped"
    kill "$MISSION_PID" 2> /dev/null || true
    rc=124
  fi
  local wrc=0
  wait "$MISSION_PID" || wrc=$?
  MISSION_PID=""
  if [ "$how" = up ]; then
    wrc=$(head -1 "$out/mission.rc" 2> /dev/null || echo 1)
    [[ $wrc =~ ^[0-9]+$ ]] || wrc=1
    wait "$logs_pid" 2> /dev/null || true
  fi
  ((rc)) || rc=$wrc
  [ -n "$killed" ] || victim=""
  local wall_s
  wall_s=$(since "$t")
  sleep 3   # a restart by the engine, if any, has come by now
  local kstate='null'
  [ -z "$victim" ] || kstate=$(podman inspect "$victim" --format '{"status": "{{.State.Status}}", "exit_code": {{.State.ExitCode}}, "restart_count": {{.RestartCount}}, "restart_policy": "{{.HostConfig.RestartPolicy.Name}}", "started_at": "{{.State.StartedAt}}", "finished_at": "{{.State.FinishedAt}}"}' 2> /dev/null || echo null)
  "${dc[@]}" ps > "$out/ps.log" 2>&1 || true
  "${dc[@]}" logs --no-color > "$out/services.log" 2>&1 || true
  "${dc[@]}" logs --no-color planner > "$out/planner.log" 2>&1 || true
  "${dc[@]}" down -v --remove-orphans > "$out/down.log" 2>&1 || true
  cd "$ROOT"
  python3 - "$name" "$file" "$how" "$out" "$rc" "$wall_s" "$VIEWS" "$WORKERS" "$KILL_AT" "$victim" "$victim_name" \
    "${kill_view:-}" "${kill_s:-}" "$kstate" > "$RESULTS/$name.json" <<'EOF'
import json, os, re, sys
name, file, how, out, rc, wall_s, views, workers, kill_at, victim, victim_name, kill_view, kill_s, kstate = sys.argv[1:]
r = {"name": name, "compose_file": "deploy/docker/" + file, "mission_started_by": how, "out": out, "exit_code": int(rc), "wall_s": float(wall_s),
     "views_asked": int(views), "workers": int(workers), "failures": []}
fail = r["failures"].append
log = open(os.path.join(out, "mission.log"), errors="replace").read()
reported = [int(v) for v in re.findall(r"^view +(\d+)/", log, re.M)]
r["views_reported"] = len(reported)
r["views_reported_distinct"] = len(set(reported))
m = {}
path = os.path.join(out, "explore", "metrics.json")
if os.path.exists(path):
    m = json.load(open(path))
else:
    fail("no report: " + path)
if int(rc) != 0:
    ends = re.findall(r"^(?:done|failed|interrupted) after.*$", log, re.M)
    lines = log.strip().splitlines()
    errors = [l for l in lines if " ERROR " in l]
    fail("the mission exited with %s: %s" % (rc, ends[-1] if ends else errors[-1] if errors else lines[-1] if lines else "no output"))
if m:
    u = m.get("unknown_percent", [])
    r.update({"views": m.get("views"), "end_state": m.get("end_state"), "end_reason": m.get("end_reason"),
              "mission_wall_s": m.get("mission_wall_s"), "report_wall_s": m.get("wall_s"),
              "unknown_first": u[0] if u else None, "unknown_last": u[-1] if u else None,
              "distance_m": m.get("distance_m"), "collisions": m.get("collisions")})
    if m.get("views") != int(views):
        fail("views done %s, asked %s" % (m.get("views"), views))
    if m.get("end_state") != "done":
        fail("the mission ended %s (%s)" % (m.get("end_state"), m.get("end_reason")))
    if not (len(u) >= 2 and u[-1] < u[0]):
        fail("the unknown percent did not fall from the first view to the last: %s" % (u[:1] + u[-1:]))
    counters = (m.get("planner") or {}).get("counters", {})
    r["planner_counters"] = {k: v for k, v in sorted(counters.items()) if k.startswith(("workers.", "jobs.", "decisions."))}
mcap = os.path.join(out, "explore", "mission.mcap")
r["mcap"] = mcap if os.path.exists(mcap) else None
r["mcap_bytes"] = os.path.getsize(mcap) if os.path.exists(mcap) else None
if not r["mcap"]:
    fail("no recording " + mcap)
# The killed worker: restarted by the engine (restart: on-failure), or its jobs moved to the others
# (the planner counts it in workers.vanished and logs how many of its jobs went elsewhere).
k = {"container": victim_name or None, "id": victim[:12] or None, "killed_after_view": int(kill_view) if kill_view else None,
     "killed_at_s": float(kill_s) if kill_s else None, "signal": "SIGKILL (podman kill)", "state_after": json.loads(kstate)}
r["killed_worker"] = k
if not victim:
    fail("no worker was killed: the mission ended before it reported view %s" % kill_at)
else:
    planner_log = open(os.path.join(out, "planner.log"), errors="replace").read()
    vanished = re.findall(r"worker (\S+) vanished \(no heartbeat for ([\d.]+) ms\); (\d+) of its jobs go to others", planner_log)
    k["planner_saw_vanish"] = [{"worker": w, "silent_ms": float(ms), "jobs_moved": int(j), "is_the_killed_one": victim.startswith(w)}
                               for w, ms, j in vanished]
    k["planner_saw_return"] = len(re.findall(r"worker \S+ is back", planner_log))
    st = k["state_after"] or {}
    k["restarted_by_engine"] = bool(st.get("restart_count", 0))
    c = r.get("planner_counters", {})
    k["jobs_moved_to_others"] = sum(v["jobs_moved"] for v in k["planner_saw_vanish"])
    if k["restarted_by_engine"]:
        k["what_happened"] = "restarted by the engine (%d restart(s)); the planner saw it vanish %d time(s) and return %d time(s)" % (
            st["restart_count"], c.get("workers.vanished", 0), c.get("workers.returned", 0))
    elif any(v["is_the_killed_one"] for v in k["planner_saw_vanish"]) or (not planner_log.strip() and c.get("workers.vanished", 0) >= 1):
        k["what_happened"] = "not restarted (status %s, exit %s); the planner dropped it (workers.vanished %d) and moved %d of its jobs to the others" % (
            st.get("status"), st.get("exit_code"), c.get("workers.vanished", 0), k["jobs_moved_to_others"])
    else:
        k["what_happened"] = "not restarted (status %s) and the planner did not count it vanished" % st.get("status")
        fail("the killed worker was neither restarted nor dropped by the planner")
    if m and m.get("views") == int(views) and m.get("end_state") == "done":
        k["what_happened"] += "; the mission still did all %s views" % views
r["ok"] = not r["failures"]
json.dump(r, sys.stdout, indent=1)
EOF
  local ok
  ok=$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print("ok" if r["ok"] else "FAIL: " + "; ".join(r["failures"]))' "$RESULTS/$name.json")
  log "$name: $ok"
  [ "$ok" = ok ]
}

failed=0
SERVICES=(sim_plant map_server visibility_map planner hrp2_gateway rating_worker)
if [ -z "$ONLY" ] || [ "$ONLY" = multicast ]; then
  mission multicast docker-compose.yml run "${SERVICES[@]}" || failed=1
fi
if [ -z "$ONLY" ] || [ "$ONLY" = discovery ]; then
  mission discovery docker-compose.discovery-server.yml up discovery "${SERVICES[@]}" || failed=1
fi

# ---- 8. the summary ----
python3 - "$RESULTS" "$SUMMARY" "$failed" <<'EOF'
import json, os, subprocess, sys, time
results, summary, failed = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
def load(n):
    p = os.path.join(results, n + ".json")
    return json.load(open(p)) if os.path.exists(p) else None
def gb(image):
    return None if not image else round(image["size_bytes"] / 1e9, 3)
img = load("image")
ver = lambda *cmd: subprocess.run(cmd, capture_output=True, text=True).stdout.strip().splitlines()[:1]
s = {
    "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    "host": {"cores": os.cpu_count(), "podman": ver("podman", "--version"), "docker_compose": ver("docker-compose", "version", "--short")},
    "base_image": load("base"),
    "image": img["image"], "image_built": img["built"], "build_s": img["build_s"],
    "image_size_gb": gb(img["image"]),
    "previous_image": load("previous_image"), "previous_image_size_gb": gb(load("previous_image")),
    "reference_image": load("reference_image"), "reference_image_size_gb": gb(load("reference_image")),
    "help_exit_codes": load("help"),
    "missions": [m for m in (load("multicast"), load("discovery")) if m],
}
s["ok"] = not failed and all(m["ok"] for m in s["missions"])
json.dump(s, open(summary, "w"), indent=1)
print("==== summary (%s)" % summary)
if s["reference_image"]:
    print("old image %s: %.2f GB" % (s["reference_image"]["name"], s["reference_image_size_gb"]))
print("image %s: %.2f GB, %s" % (img["image"]["name"], s["image_size_gb"], "built in %.0f s" % img["build_s"] if img["built"] else "not rebuilt"))
b = s["base_image"]
print("base image %s: %s" % (b["name"], "made in %.0f s" % b["seconds"] if b["made"] else "reused"))
print("executables started (--help): %s" % ", ".join(k for k, v in s["help_exit_codes"].items() if v == 0))
for m in s["missions"]:
    print("mission %s (%s, started by '%s'): %s" % (m["name"], m.get("compose_file"), m.get("mission_started_by"),
                                                     "ok" if m["ok"] else "FAILED: " + "; ".join(m["failures"])))
    if m.get("views") is not None:
        print("  views %s of %s; %.1f s from up to the end (exploration %.1f s); unknown %.1f %% -> %.1f %%" % (
            m["views"], m["views_asked"], m["wall_s"], m.get("mission_wall_s") or 0, m["unknown_first"], m["unknown_last"]))
    k = m.get("killed_worker") or {}
    if k.get("container"):
        print("  killed %s after view %s: %s" % (k["container"], k["killed_after_view"], k.get("what_happened")))
    print("  output: %s (mission.mcap %s bytes)" % (m.get("out"), m.get("mcap_bytes")))
print("ALL CHECKS PASSED" if s["ok"] else "SOME CHECKS FAILED")
EOF
exit $failed
