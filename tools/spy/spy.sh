#!/usr/bin/env bash
# make spy: lcm-spy with the project's types jar, so every HYQ_* channel is decoded by name.
# Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 17 refuses; start the class directly.
# Usage: tools/spy/spy.sh [LCM-URL]   (default: the project's host-local multicast URL)
set -eu
top=$(cd "$(dirname "$0")/../.." && pwd)
jar=$top/build/java/hyq_types.jar
url=${1:-udpm://239.255.76.67:7667?ttl=0}
[ -f "$jar" ] || { echo "spy: $jar missing: run make first" >&2; exit 1; }
exec java -Djava.net.preferIPv4Stack=true -Xmx256m \
  -cp "$jar:/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar" lcm.spy.Spy --lcm-url="$url"
