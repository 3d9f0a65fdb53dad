#!/usr/bin/env bash
# The types jar decodes real traffic: lcm-samples publishes every type over UDP multicast
# (a private port), and SpyDecodeCheck decodes it with lcm-spy's own type lookup. Each
# decoded utime must be the one published.
set -u
top=$PWD; jar=$top/build/java/hyq_types.jar
port=$((20000 + RANDOM % 20000)); url="udpm://239.255.76.67:$port?ttl=0"
cp="$jar:/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$top/build/java/check"
out=$(mktemp -d); trap 'rm -rf "$out"; kill $jpid 2>/dev/null' EXIT
chans="HYQ_STATE HYQ_CMD HYQ_STATUS HYQ_EVENT HYQ_GAIT_CMD HYQ_BUS_STATS HYQ_SIM_TRUTH"
java -Djava.net.preferIPv4Stack=true -cp "$cp" SpyDecodeCheck "$url" 20 $chans > "$out/java" 2>&1 &
jpid=$!
for _ in $(seq 100); do grep -q READY "$out/java" && break; sleep 0.1; done
"${HELPERS:-$O/tests/helpers}/lcm-samples" "$url" 7 40 > "$out/pub" || { echo "lcm-samples failed"; exit 1; }
wait $jpid; rc=$?
cat "$out/java"
[ $rc -eq 0 ] || { echo "decode check exited $rc"; exit 1; }
fail=0
while read -r ch ut; do
  want=${ut#utime=}
  line=$(grep "^$ch " "$out/java") || { echo "no decode for $ch"; fail=1; continue; }
  echo "$line" | grep -q " utime=$want " || { echo "$ch: utime differs (want $want): $line"; fail=1; }
done < "$out/pub"
[ "$(wc -l < "$out/pub")" -eq 7 ] || { echo "publisher printed $(wc -l < "$out/pub") types, not 7"; fail=1; }
exit $fail
