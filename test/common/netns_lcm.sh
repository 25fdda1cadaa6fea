#!/usr/bin/env bash
# netns_lcm: two processes inside one private network namespace (test/lib/netns.sh) exchange
# LCM udpm messages (ttl=0): a Python publisher sends one valid message of every type (from
# test/lib/he_samples.py) and the C receiver recv_validate decodes and validates each with
# he_decode_<type>; meanwhile a publisher on the host sends on the same URL on a channel the
# receiver does not expect, which must NOT arrive inside (isolation: the receiver listens for
# at least 1.5 s while the host publisher, already seen on the host, sends every 20 ms).
# Bounded to ~20 s.
set -euo pipefail
root=${HANDEYE_ROOT:?}
build=${HANDEYE_BUILD:?}
url="udpm://239.255.76.67:7702?ttl=0"
py="$root/.venv/bin/python"
recv="$build/test/recv_validate"
[ -x "$recv" ] || { echo "netns_lcm: FAIL: $recv not built"; exit 1; }
export PYTHONPATH="$root/test/lib:$build/lcmtypes/python"

pub='
import sys, time, lcm, he_samples
lc = lcm.LCM(sys.argv[1]); msgs = he_samples.samples(); end = time.time() + float(sys.argv[2])
while time.time() < end:
    for ch, m in msgs: lc.publish(ch, m.encode())
    time.sleep(0.1)
'
leak='
import sys, time, lcm
lc = lcm.LCM(sys.argv[1]); end = time.time() + float(sys.argv[2]); seen = []
lc.subscribe("HOST_LEAK", lambda c, d: seen.append(d))
while time.time() < end:
    lc.publish("HOST_LEAK", b"not for the namespace")
    if lc.handle_timeout(20) > 0 and len(seen) == 1: print("leak-visible", flush=True)
'
# the host-side publisher on the same group and port; wait until its traffic is seen on the host
leak_out=$(mktemp)
"$py" -c "$leak" "$url" 15 >"$leak_out" &
leak_pid=$!
trap 'kill $leak_pid 2>/dev/null || true; rm -f "$leak_out"' EXIT
for _ in $(seq 100); do grep -q leak-visible "$leak_out" && break; sleep 0.05; done
grep -q leak-visible "$leak_out" || { echo "netns_lcm: FAIL: the host publisher is not seen on the host"; exit 1; }

inside='
"$1" -c "$3" "$4" 10 &
pub=$!
"$2" "$4" 10 1.5
rc=$?
kill $pub 2>/dev/null
wait $pub 2>/dev/null
exit $rc
'
set +e
out=$("$root/test/lib/netns.sh" -n lcm -- bash -c "$inside" inside "$py" "$recv" "$pub" "$url" 2>&1)
rc=$?
set -e
echo "$out"
[ $rc -ne 97 ] || { echo "netns_lcm: FAIL: no private network namespace (see the error above)"; exit 1; }
grep -q '^RECV HOST_LEAK' <<<"$out" && { echo "netns_lcm: FAIL: a host message reached the namespace"; exit 1; }
[ $rc -eq 0 ] || { echo "netns_lcm: FAIL: receiver exited $rc"; exit 1; }
# every channel of the list (lcmtypes/channels.txt, he/channels.h is generated from it)
want=$(grep -c '^[A-Z]' "$root/lcmtypes/channels.txt")
n=$(grep -c '^RECV HANDEYE_[A-Z_]* ok$' <<<"$out" || true)
[ "$n" -eq "$want" ] || { echo "netns_lcm: FAIL: $n of $want channels validated"; exit 1; }
# and on the host, the leak publisher really was sending (so the isolation check meant something)
kill -0 $leak_pid 2>/dev/null || { echo "netns_lcm: FAIL: the host publisher died early"; exit 1; }
echo "netns_lcm: OK: $want channels exchanged and validated inside the namespace; host traffic stayed out"
