# Hosts on one machine: Linux network namespaces joined by a bridge, DDS multicast discovery as on
# a LAN (needs CAP_NET_ADMIN). Sourced by tests/integration/multihost_test.sh and
# tools/experiments/decision_scaling.sh.
#   netns_hosts_make TAG N   namespaces ${TAG}a (the bridge br0, 10.77.0.1) and ${TAG}b, ${TAG}c, ...
#                            (N in all, 10.77.0.2, .3, ...), each joined to it by a veth pair whose
#                            end in ${TAG}a is ${TAG}b, ${TAG}c, ...; prints nothing, fails loudly
#   netns_hosts_remove TAG N kills what runs in them and removes them (errors ignored)
netns_hosts_letters=(a b c d e f g h i j)

netns_hosts_make() {
  local tag=$1 n=$2 a=${1}a i ns end
  ip netns add "$a" || return 1
  ip -n "$a" link set lo up
  ip -n "$a" link add br0 type bridge mcast_snooping 0
  ip -n "$a" addr add 10.77.0.1/24 dev br0
  ip -n "$a" link set br0 up
  ip -n "$a" route add 224.0.0.0/4 dev br0
  for ((i = 1; i < n; i++)); do
    end=${netns_hosts_letters[$i]}
    ns=${tag}${end}
    ip netns add "$ns"
    ip link add "${tag}${end}" type veth peer name "${tag}${end}p"
    ip link set "${tag}${end}" netns "$a"
    ip link set "${tag}${end}p" netns "$ns"
    ip -n "$a" link set "${tag}${end}" master br0
    ip -n "$a" link set "${tag}${end}" up
    ip -n "$ns" link set "${tag}${end}p" name eth0
    ip -n "$ns" addr add "10.77.0.$((i + 1))/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip -n "$ns" link set lo up
    ip -n "$ns" route add 224.0.0.0/4 dev eth0
  done
}

netns_hosts_remove() {
  local tag=$1 n=$2 i ns
  for ((i = 0; i < n; i++)); do
    ns=${tag}${netns_hosts_letters[$i]}
    ip netns pids "$ns" 2> /dev/null | xargs -r kill -KILL 2> /dev/null || true
  done
  for ((i = 0; i < n; i++)); do ip netns del "${tag}${netns_hosts_letters[$i]}" 2> /dev/null || true; done
}
