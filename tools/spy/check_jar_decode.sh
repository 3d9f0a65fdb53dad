#!/usr/bin/env bash
# The types jar decodes real traffic: lcm-samples publishes every type over UDP multicast
# (a private port), and SpyDecodeCheck decodes it with lcm-spy's own type lookup. Each
# decoded utime must be the one published.
. "$(dirname "$0")/../../tests/lib/check.sh"
top=$PWD; jar=$top/build/java/hyq_types.jar
port=$((20000 + RANDOM % 20000)); url="udpm://239.255.76.67:$port?ttl=0"
cp="$jar:/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$top/build/java/check"
out=$tmp
chans="HYQ_STATE HYQ_CMD HYQ_STATUS HYQ_EVENT HYQ_GAIT_CMD HYQ_BUS_STATS HYQ_SIM_TRUTH"
java -Djava.net.preferIPv4Stack=true -cp "$cp" SpyDecodeCheck "$url" 20 $chans > "$out/java" 2>&1 &
jpid=$!; pids+=("$jpid")
for _ in $(seq 100); do grep -q READY "$out/java" && break; sleep 0.1; done
"$HELPERS/lcm-samples" "$url" 7 40 > "$out/pub" || fail "lcm-samples failed"
wait $jpid; rc=$?; pids=()
cat "$out/java"
[ $rc -eq 0 ] || fail "decode check exited $rc"
while read -r ch ut; do
  want=${ut#utime=}
  line=$(grep "^$ch " "$out/java") || { bad "no decode for $ch"; continue; }
  [[ $(kv_in "$line" utime) == "$want" ]] || bad "$ch: utime differs (want $want): $line"
done < "$out/pub"
[ "$(wc -l < "$out/pub")" -eq 7 ] || bad "publisher printed $(wc -l < "$out/pub") types, not 7"
check_done
