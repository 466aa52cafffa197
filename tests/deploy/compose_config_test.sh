#!/usr/bin/env bash
# Test that the container deployment's compose files (deploy/docker/) parse with docker-compose
# (`config -q`, no Docker engine needed) and hold the expected services, a scalable rating worker,
# and a discovery server at the address the compose client profile names.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
DIR="$ROOT/deploy/docker"
fail() { echo "compose_config_test: FAIL: $*" >&2; exit 1; }

command -v docker-compose >/dev/null ||
  fail "docker-compose not found: run tools/setup.sh (it installs Debian's docker-compose package)"

SERVICES="sim_plant map_server visibility_map planner hrp2_gateway rating_worker mission"
check_file() {
  local file=$1 expected=$2
  [ -f "$DIR/$file" ] || fail "$DIR/$file missing"
  local err
  err=$(docker-compose -f "$DIR/$file" config -q 2>&1) || fail "$file does not parse: $err"
  local services
  services=$(docker-compose -f "$DIR/$file" config --services 2>/dev/null) || fail "$file: config --services failed"
  for s in $expected; do
    grep -qx "$s" <<<"$services" || fail "$file: no service '$s' (has: $(echo $services))"
  done
  # The resolved file: the worker scalable, the build the repository's Dockerfile, /out shared.
  docker-compose -f "$DIR/$file" config 2>/dev/null | python3 -c '
import sys, yaml
file, c = sys.argv[1], yaml.safe_load(sys.stdin)
errors = []
w = c["services"]["rating_worker"]
if "container_name" in w or "ports" in w:
    errors.append("rating_worker has a container_name or ports: it cannot be scaled")
for name, s in c["services"].items():
    b = s.get("build") or {}
    if b.get("dockerfile") != "deploy/docker/Dockerfile":
        errors.append(name + ": not built with deploy/docker/Dockerfile")
    if name != "discovery" and not any(str(v).endswith(":/out:rw") or str(v).endswith(":/out") for v in s.get("volumes", [])):
        errors.append(name + ": no volume at /out")
m = c["services"]["mission"]["command"]
if "--attach" not in m or "/out/explore" not in m:
    errors.append("mission: not vsearch explore --attach --out /out/explore")
if errors:
    sys.exit(file + ": " + "; ".join(errors))
' "$file" || fail "$file: see above"
  echo "$file: parses; services: $(echo $services)"
}

check_file docker-compose.yml "$SERVICES"
check_file docker-compose.discovery-server.yml "discovery $SERVICES"

# The discovery variant: the server's fixed address is the one in the clients' profile.
docker-compose -f "$DIR/docker-compose.discovery-server.yml" config 2>/dev/null | python3 -c '
import sys, yaml, xml.etree.ElementTree as ET
c = yaml.safe_load(sys.stdin)
ip = c["services"]["discovery"]["networks"]["vsearch_ds"]["ipv4_address"]
if ip not in " ".join(c["services"]["discovery"]["command"]):
    sys.exit("the discovery server does not listen on its fixed address " + ip)
ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
for name, s in c["services"].items():
    if name == "discovery":
        continue
    env = s.get("environment") or {}
    profile = env.get("VSEARCH_PARTICIPANT_PROFILE")
    files = env.get("VSEARCH_QOS_PROFILES", "").split(":")
    if not profile or len(files) < 2:
        sys.exit(name + ": not a discovery client (VSEARCH_QOS_PROFILES, VSEARCH_PARTICIPANT_PROFILE)")
    client = sys.argv[1] + files[-1].replace("/opt/vsearch", "")
    root = ET.parse(client).getroot()
    p = [e for e in root.iter("{%s}participant" % ns["d"]) if e.get("profile_name") == profile]
    if not p:
        sys.exit(name + ": no profile " + profile + " in " + client)
    addrs = [a.text for a in p[0].iter("{%s}address" % ns["d"])]
    if ip not in addrs:
        sys.exit(name + ": profile " + profile + " names the server at " + str(addrs) + ", the compose file at " + ip)
print("discovery server at " + ip + ": the clients profile names it")
' "$ROOT" || fail "docker-compose.discovery-server.yml and deploy/qos/vsearch_discovery_client.xml disagree"
echo "compose_config_test: PASS"
