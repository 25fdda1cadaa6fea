#!/usr/bin/env bash
# test/lib/netns.sh — run a command in a private network namespace, for integration tests.
#
#   test/lib/netns.sh [-n TAG] [--] COMMAND [ARGS...]
#
# Creates namespace he_<TAG>_<pid> with only a loopback that is up, multicast-enabled and routes
# 224.0.0.0/4 (what LCM udpm needs with no default route; see FIELD-NOTES), runs COMMAND inside
# (as the same user, with the same environment and working directory), then kills whatever is
# still running in the namespace and deletes it, also on SIGINT/SIGTERM. Exits with COMMAND's
# status, or 97 with a message on stderr when the namespace cannot be made (not root, no
# 'ip netns', kernel refuses): a test using it then FAILS, it never skips.
# Inside, any udpm URL (ttl=0) forms a bus of its own: nothing from the host or other tests
# arrives, nothing leaves.
set -uo pipefail
tag=t
if [ "${1:-}" = "-n" ]; then tag=$2; shift 2; fi
[ "${1:-}" = "--" ] && shift
if [ $# -eq 0 ]; then
  echo "usage: test/lib/netns.sh [-n TAG] [--] COMMAND [ARGS...]" >&2
  exit 2
fi
die() { echo "netns: error: $*" >&2; exit 97; }
[ "$(id -u)" -eq 0 ] || die "creating a network namespace needs root (running as uid $(id -u))"
command -v ip >/dev/null 2>&1 || die "'ip' not found (Debian package iproute2; tools/deps installs it)"
ns="he_${tag}_$$"
cleanup() {
  local pids
  pids=$(ip netns pids "$ns" 2>/dev/null) || true
  if [ -n "$pids" ]; then
    kill -TERM $pids 2>/dev/null || true
    sleep 0.2
    pids=$(ip netns pids "$ns" 2>/dev/null) || true
    [ -n "$pids" ] && kill -KILL $pids 2>/dev/null || true
  fi
  ip netns del "$ns" 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
err=$(ip netns add "$ns" 2>&1) || die "'ip netns add $ns' failed: $err"
for step in "link set lo up" "link set lo multicast on" "route add 224.0.0.0/4 dev lo"; do
  # shellcheck disable=SC2086
  err=$(ip -n "$ns" $step 2>&1) || die "'ip -n $ns $step' failed: $err"
done
ip netns exec "$ns" "$@"
