#!/usr/bin/env bash
# make deb: the hyqctl packages of the native (amd64) and aarch64 (arm64) trees. Run after both
# trees are built (tools/test-all.sh does, after the aarch64 build). Checks:
#   dpkg-deb --info: package, version and architecture; Depends with libc6 and libglib2.0-0,
#     no liblcm (linked in statically), the same for both architectures (arm64's computed from
#     the sysroot, amd64's by dpkg-shlibdeps); both /etc files conffiles;
#   dpkg-deb --contents: the same files in both; the programs, the unit, the config; the ELF
#     programs stripped and of the package's architecture;
#   lintian: no error (warnings printed);
#   the unit: systemd-analyze verify without a complaint, security exposure <= 3.0, Type=notify
#   with WatchdogSec, no capabilities; LimitRTPRIO at least hyqctl's
#     SCHED_FIFO priority (firmware/app/hyqctl.c), unlimited locked memory, SIGTERM, no restart;
#     where this machine lets root raise RLIMIT_RTPRIO, the packaged hyqctl run as an
#     unprivileged user with exactly the unit's limits gets its real-time loop;
#   arm64 unpacked: its hyqctl under qemu (the sysroot's libraries): --version, --print-config
#     = the packaged /etc/hyqctl.conf, a short run on memq:// ending in the safe state;
#   amd64 unpacked (dpkg -x): the same natively, SIGTERM -> safe state, exit 0; hyq-log from the
#     package's own Python files reads a trial's log and draws its 3D replay (hyq-log view).
# About 15 s (lintian most of it).
. "$(dirname "$0")/../../tests/lib/check.sh"
top=$PWD
sysroot=$top/build/sysroot-aarch64
need_cmd "tools/deps.sh test" dpkg-deb lintian qemu-aarch64 systemd-analyze
[[ -x build/aarch64/bin/hyqctl ]] || skip "the aarch64 tree is not built (make cross)"
[[ -d $sysroot/usr/lib/aarch64-linux-gnu ]] || skip "no aarch64 sysroot (tools/deps.sh cross)"

# with the built version: a commit since the build must not rebuild programs mid-check
version=$(cat build/version.txt) || fail "build/version.txt missing"
make --no-print-directory -s HYQ_VERSION="$version" deb >"$tmp/make.log" 2>&1 ||
  { cat "$tmp/make.log"; fail "make deb"; }
[[ $(cat build/aarch64/version.txt) == "$version" ]] || bad "the two trees have different versions"
amd=$(ls build/deb/hyqctl_*_amd64.deb 2>/dev/null) arm=$(ls build/deb/hyqctl_*_arm64.deb 2>/dev/null)
[[ -f $amd && -f $arm ]] || fail "make deb made no packages in build/deb: $(ls build/deb)"
echo "packages: $(basename "$amd") $(basename "$arm")"

field() { dpkg-deb -f "$1" "$2"; } # a control field of a package
for deb in "$amd" "$arm"; do
  a=$(field "$deb" Architecture)
  [[ $(field "$deb" Package) == hyqctl && $deb == *_"$a".deb ]] || bad "$deb: package $(field "$deb" Package), arch $a"
  dep=$(field "$deb" Depends)
  [[ $dep == *"libc6 (>= "* && $dep == *"libglib2.0-0 (>= "* && $dep != *lcm* ]] &&
    ok "$a Depends: $dep" || bad "$a Depends: '$dep' (want libc6, libglib2.0-0, no liblcm)"
  dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles >"$tmp/conffiles.$a" 2>/dev/null
  [[ $(sort "$tmp/conffiles.$a" | tr '\n' ' ') == "/etc/default/hyqctl /etc/hyqctl.conf " ]] &&
    ok "$a conffiles: /etc/hyqctl.conf /etc/default/hyqctl" || bad "$a conffiles: $(cat "$tmp/conffiles.$a")"
  dpkg-deb --contents "$deb" | awk '{print $1, $NF}' | sed 's|^\([^ ]*\) \./|\1 |' | sort -k2 >"$tmp/list.$a"
done
names() { tr ',' '\n' <<<"$1" | sed 's/ *(.*//; s/^ *//' | sort | tr '\n' ' '; }
[[ $(names "$(field "$amd" Depends)") == $(names "$(field "$arm" Depends)") ]] &&
  ok "the same dependencies for both architectures" ||
  bad "Depends differ: amd64 '$(field "$amd" Depends)', arm64 '$(field "$arm" Depends)'"
[[ $(field "$amd" Version) == "$(field "$arm" Version)" ]] || bad "versions differ"
cmp -s "$tmp/list.amd64" "$tmp/list.arm64" && ok "the same $(wc -l <"$tmp/list.amd64") entries in both packages" ||
  { bad "the packages hold different files:"; diff "$tmp/list.amd64" "$tmp/list.arm64" | head; }
for f in usr/bin/hyqctl usr/bin/hyq-gait usr/bin/hyq-log usr/bin/hyq-canmon usr/bin/can-up \
         lib/systemd/system/hyqctl.service etc/hyqctl.conf etc/default/hyqctl \
         usr/share/doc/hyqctl/copyright usr/share/man/man1/hyqctl.1.gz; do
  grep -q " $f$" "$tmp/list.amd64" || bad "no $f in the package"
done
awk '{print $1}' "$tmp/list.amd64" | grep -qv '^[-dl]r[-w][-x]r-[-x]r-[-x]$' &&
  bad "odd permissions: $(awk '$1 !~ /^[-dl]r[-w][-x]r-[-x]r-[-x]$/' "$tmp/list.amd64" | head -3)"
grep -q " usr/bin/hyq-canrec$\| usr/tests\| helpers" "$tmp/list.amd64" && bad "test tools or hyq-canrec in the package"

# lintian: no errors.
lintian --display-info "$amd" "$arm" >"$tmp/lintian" 2>&1
grep -v "running with root privileges" "$tmp/lintian" | sed 's/^/  lintian: /'
if grep -q "^E: " "$tmp/lintian"; then bad "lintian reports errors"
else ok "lintian: no errors ($(grep -c '^W: ' "$tmp/lintian") warnings, $(grep -c '^I: ' "$tmp/lintian") info)"; fi

# Unpacked.
x=$tmp/amd64 y=$tmp/arm64
dpkg -x "$amd" "$x" && dpkg -x "$arm" "$y" || fail "dpkg -x"
for p in hyqctl hyq-gait hyq-canmon; do
  readelf -h "$x/usr/bin/$p" | grep -q "Machine:.*X86-64" || bad "amd64 $p is not x86-64"
  readelf -h "$y/usr/bin/$p" | grep -q "Machine:.*AArch64" || bad "arm64 $p is not AArch64"
  readelf -S "$y/usr/bin/$p" | grep -q "\.debug_\|\.symtab" && bad "arm64 $p is not stripped"
done

# The unit.
unit=$x/lib/systemd/system/hyqctl.service
prio=$(sed -n 's/.*RT_PRIORITY = \([0-9]*\),.*/\1/p' firmware/app/hyqctl.c)
rtprio=$(sed -n 's/^LimitRTPRIO=//p' "$unit") memlock=$(sed -n 's/^LimitMEMLOCK=//p' "$unit")
[[ -n $prio && $rtprio =~ ^[0-9]+$ ]] && (( rtprio >= prio )) &&
  ok "LimitRTPRIO=$rtprio covers hyqctl's SCHED_FIFO $prio" || bad "LimitRTPRIO '$rtprio', hyqctl wants $prio"
[[ $memlock == infinity ]] && ok "LimitMEMLOCK=infinity (mlockall)" || bad "LimitMEMLOCK '$memlock'"
grep -q '^KillSignal=SIGTERM$' "$unit" && grep -q '^Restart=no$' "$unit" &&
  ok "KillSignal=SIGTERM, Restart=no" || bad "KillSignal/Restart not as documented"
grep -q '^ExecStart=/usr/bin/hyqctl .*--config /etc/hyqctl.conf' "$unit" || bad "ExecStart: $(grep ExecStart= "$unit")"
sed "s|/usr/bin/|$x/usr/bin/|g; s|^EnvironmentFile=/etc|EnvironmentFile=$x/etc|" "$unit" >"$tmp/hyqctl.service"
systemd-analyze verify --man=no "$tmp/hyqctl.service" >"$tmp/verify" 2>&1
grep -v "sysinit.target\|^$" "$tmp/verify" | grep . && bad "systemd-analyze verify complains" ||
  ok "systemd-analyze verify: the unit is clean"
# hardened (issue 27: 8.4 EXPOSED before), notify with the loop's watchdog
systemd-analyze security --offline=yes "$tmp/hyqctl.service" >"$tmp/security" 2>&1
score=$(sed -n 's/.*Overall exposure level for hyqctl.service: \([0-9.]*\).*/\1/p' "$tmp/security")
awk -v s="$score" 'BEGIN {exit !(s != "" && s <= 3.0)}' &&
  ok "systemd-analyze security: exposure $score (<= 3.0)" || bad "systemd-analyze security: '$score' ($(tail -n 1 "$tmp/security"))"
grep -q '^Type=notify$' "$unit" && grep -q '^WatchdogSec=' "$unit" && grep -q '^CapabilityBoundingSet=$' "$unit" &&
  ok "Type=notify, $(grep '^WatchdogSec=' "$unit"), no capabilities" || bad "no notify watchdog or capabilities left in the unit"
if prlimit --rtprio="$rtprio" true 2>/dev/null && id nobody >/dev/null 2>&1; then
  lim=(prlimit --rtprio="$rtprio" --memlock=unlimited setpriv --reuid=nobody --regid=nogroup --clear-groups)
  "${lim[@]}" "$x/usr/bin/hyqctl" --hal sim://memq:// --duration 0.2 >/dev/null 2>"$tmp/rt.err"
  [[ $(kv "$tmp/rt.err" sched_fifo "hyqctl: result") == "$prio" && $(kv "$tmp/rt.err" mem_locked "hyqctl: result") == 1 ]] &&
    ok "as nobody with the unit's limits: $(head -n1 "$tmp/rt.err" | cut -d';' -f1)" ||
    bad "as nobody with the unit's limits: $(head -n1 "$tmp/rt.err")"
else
  echo "note: root cannot raise RLIMIT_RTPRIO here (no CAP_SYS_RESOURCE): the limits are not run as a user"
fi

# arm64 under qemu with the sysroot's libraries.
q=(qemu-aarch64 -L /usr/aarch64-linux-gnu -E LD_LIBRARY_PATH="$sysroot/usr/lib/aarch64-linux-gnu")
out=$("${q[@]}" "$y/usr/bin/hyqctl" --version 2>&1)
[[ $out == "hyqctl $version" ]] && ok "arm64 hyqctl --version under qemu: $out" || bad "arm64 hyqctl --version: '$out'"
"${q[@]}" "$y/usr/bin/hyqctl" --print-config >"$tmp/arm.conf" 2>&1 && cmp -s "$tmp/arm.conf" "$y/etc/hyqctl.conf" &&
  ok "arm64 hyqctl --print-config under qemu = the packaged /etc/hyqctl.conf ($(grep -c ' = ' "$tmp/arm.conf") keys)" ||
  bad "arm64 hyqctl --print-config differs from /etc/hyqctl.conf"
"${q[@]}" "$y/usr/bin/hyqctl" --hal sim://memq:// --no-rt --duration 0.3 >/dev/null 2>"$tmp/arm.err" &&
  [[ $(kv "$tmp/arm.err" stop "hyqctl: result") == duration && $(kv "$tmp/arm.err" safe "hyqctl: result") == 1 ]] && ok "arm64 hyqctl runs under qemu (memq://, 0.3 s, safe state)" ||
  bad "arm64 hyqctl run: $(tail -n2 "$tmp/arm.err")"
"${q[@]}" "$y/usr/bin/hyq-gait" --version >/dev/null && "${q[@]}" "$y/usr/bin/hyq-canmon" --help >/dev/null ||
  bad "arm64 hyq-gait/hyq-canmon do not run under qemu"

# amd64 natively, and hyq-log from the package's own Python files.
out=$("$x/usr/bin/hyqctl" --version 2>&1)
[[ $out == "hyqctl $version" ]] && ok "amd64 hyqctl --version: $out" || bad "amd64 hyqctl --version: '$out'"
"$x/usr/bin/hyqctl" --print-config | cmp -s - "$x/etc/hyqctl.conf" ||
  bad "amd64 hyqctl --print-config differs from /etc/hyqctl.conf"
"$x/usr/bin/hyqctl" --hal sim://memq:// --no-rt >/dev/null 2>"$tmp/amd.err" &
pid=$!
sleep 0.5; kill -TERM "$pid"; rc=0; wait "$pid" || rc=$?
[[ $rc == 0 && $(kv "$tmp/amd.err" stop "hyqctl: result") == SIGTERM && $(kv "$tmp/amd.err" safe "hyqctl: result") == 1 ]] &&
  ok "amd64 hyqctl: SIGTERM -> safe state, exit 0" || bad "amd64 hyqctl on SIGTERM: exit $rc, $(tail -n2 "$tmp/amd.err")"
"$BIN/hyq-trial" --duration 2.5 --obstacle-height 0 --log "$tmp/t.lcmlog" --quiet >/dev/null
(cd "$tmp" && env -i PATH=/usr/bin:/bin PYTHONPATH="$x/usr/share/hyqctl/python" \
   python3 -m hyqlog stats --json t.lcmlog >"$tmp/stats" 2>&1) &&
  [[ $(json_get "$(tr -d '\n' <"$tmp/stats")" '[c["messages"] > 0 for c in d["channels"] if c["channel"] == "HYQ_STATUS"]') == "[true]" ]] &&
  ok "the package's hyq-log reads a trial's log" || { bad "the package's hyq-log"; cat "$tmp/stats"; }
# its view from the package's own files (the page, the bundle, the robot's dimensions)
(cd "$tmp" && env -i PATH=/usr/bin:/bin PYTHONPATH="$x/usr/share/hyqctl/python" \
   python3 -m hyqlog view t.lcmlog --out view >"$tmp/view.out" 2>&1) &&
  grep -q "frames at 100 Hz" "$tmp/view.out" && [[ -s $tmp/view/index.html ]] &&
  ok "the package's hyq-log view: $(head -c 120 "$tmp/view.out")" || { bad "the package's hyq-log view"; cat "$tmp/view.out"; }
grep -q "/usr/share/hyqctl/python" "$x/usr/bin/hyq-log" || bad "hyq-log's launcher does not point at /usr/share/hyqctl/python"
check_done
