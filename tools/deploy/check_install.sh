#!/usr/bin/env bash
# make install, native: with DESTDIR the files land under it (programs, the config as hyqctl
# --print-config writes it, the pkg-config file naming the final PREFIX, man pages); installed
# into a PREFIX of its own the programs run from there (--version, hyq-log stats of a trial's
# log with the installed Python copy, not the tree's; hyq-log view from the installed page,
# bundle and dimensions, the same page as the tree's); a user's C program built only with
# `pkg-config hyq-lcm` publishes and receives an event over memq:// and links no liblcm.so; a
# second install keeps an edited config and writes hyqctl.conf.new. About 3 s.
. "$(dirname "$0")/../../tests/lib/check.sh"
version=$(cat "$O/version.txt") || fail "$O/version.txt missing"
# make with the built version: a commit since the build must not rebuild programs mid-check

make --no-print-directory -s O="$O" HYQ_VERSION="$version" install PREFIX=/opt/hyq DESTDIR="$tmp/dest" >"$tmp/make.log" 2>&1 ||
  { cat "$tmp/make.log"; fail "make install DESTDIR=... failed"; }
d=$tmp/dest/opt/hyq
for p in hyqctl hyq-gait hyq-log hyq-grade hyq-canmon hyq-canrec can-up; do
  [[ -x $d/bin/$p ]] || bad "$p not installed in $d/bin"
done
[[ -f $d/etc/hyqctl.conf ]] && cmp -s "$d/etc/hyqctl.conf" <("$BIN/hyqctl" --print-config) &&
  ok "PREFIX/etc/hyqctl.conf is hyqctl --print-config" || bad "PREFIX/etc/hyqctl.conf missing or not hyqctl --print-config"
grep -q '^prefix=/opt/hyq$' "$d/lib/pkgconfig/hyq-lcm.pc" && ok "hyq-lcm.pc names PREFIX, not DESTDIR" ||
  bad "hyq-lcm.pc: $(head -3 "$d/lib/pkgconfig/hyq-lcm.pc" 2>&1)"
n_man=$(ls "$d/share/man/man1" 2>/dev/null | wc -l)
(( n_man == 7 )) && ok "7 man pages" || bad "$n_man man pages, want 7"
[[ -z $(find "$tmp/dest" -path "$tmp/dest/opt" -prune -o -print | grep -v "^$tmp/dest$") ]] &&
  ok "nothing outside DESTDIR/PREFIX" || bad "files outside PREFIX: $(find "$tmp/dest" -maxdepth 2)"

# Into a prefix of its own, and run from there.
p=$tmp/prefix
make --no-print-directory -s O="$O" HYQ_VERSION="$version" install PREFIX="$p" >"$tmp/make2.log" 2>&1 ||
  { cat "$tmp/make2.log"; fail "make install PREFIX=$p failed"; }
for prog in hyqctl hyq-gait hyq-log hyq-grade hyq-canmon can-up; do
  out=$("$p/bin/$prog" --version 2>&1)
  [[ $out == "$prog $version" ]] || bad "installed $prog --version: '$out'"
done
ok "the installed programs run (--version $version)"
"$BIN/hyq-trial" --duration 2.5 --obstacle-height 0 --log "$tmp/trial.lcmlog" --quiet >/dev/null ||
  bad "hyq-trial --log failed"
# the tree's Python must not be reachable: a clean environment and another working directory
(cd "$tmp" && env -i PATH=/usr/bin:/bin "$p/bin/hyq-log" stats --json trial.lcmlog >"$tmp/stats.out" 2>&1) &&
  [[ $(json_get "$(tr -d '\n' <"$tmp/stats.out")" '[c["messages"] > 0 for c in d["channels"] if c["channel"] == "HYQ_STATE"]') == "[true]" ]] &&
  ok "installed hyq-log stats reads a trial's log" ||
  { bad "installed hyq-log stats"; cat "$tmp/stats.out"; }
grep -rq "$PWD" "$p/bin/hyq-log" && bad "installed hyq-log refers to the source tree"
# hyq-log view from the installed files only (issue 26: it read firmware/kin.h of the tree): the
# same page as the tree's hyq-log makes of the same log
if [[ -f $(dirname "$0")/../../build/viewer/viewer.js ]]; then
  (cd "$tmp" && env -i PATH=/usr/bin:/bin "$p/bin/hyq-log" view trial.lcmlog --out inst-view >"$tmp/view.out" 2>&1) &&
    (tree_log=$(readlink -f "$BIN/hyq-log") && cd "$tmp" &&
      "$tree_log" view trial.lcmlog --out tree-view >>"$tmp/view.out" 2>&1) &&
    cmp -s "$tmp/inst-view/index.html" "$tmp/tree-view/index.html" &&
    ok "installed hyq-log view: the same page as the tree's ($(stat -c %s "$tmp/inst-view/index.html") bytes)" ||
    { bad "installed hyq-log view"; cat "$tmp/view.out"; }
else
  echo "note: no viewer bundle (make viewer): the installed hyq-log view not checked"
fi

# A user's own program, built only with what pkg-config says.
cat >"$tmp/user.c" <<'EOF'
#include <stdio.h>
#include <string.h>
#include <lcm/lcm.h>
#include "hyq_event_t.h"
#include "lcm_types/hyq_channels.h"
#include "lcm_types/hyq_lcm_url.h"

static int got;
static void on_event(const lcm_recv_buf_t *rb, const char *ch, const hyq_event_t *m, void *u)
{
    (void)rb; (void)u;
    printf("%s kind=%d leg=%d text=%s\n", ch, m->kind, m->leg, (const char *)m->text);
    got++;
}

int main(void)
{
    char why[200];
    if (hyq_lcm_url("udpm://127.0.0.1:1", 0, why, sizeof why) != NULL) return 3; /* refused */
    lcm_t *lcm = lcm_create("memq://");
    if (!lcm) return 1;
    hyq_event_t_subscribe(lcm, HYQ_CH_EVENT, on_event, NULL);
    hyq_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.kind = HYQ_EVENT_T_KIND_REFLEX_START;
    ev.leg = 1;
    strcpy((char *)ev.text, "from a user program");
    hyq_event_t_publish(lcm, HYQ_CH_EVENT, &ev);
    lcm_handle_timeout(lcm, 100);
    lcm_destroy(lcm);
    return got == 1 ? 0 : 2;
}
EOF
export PKG_CONFIG_PATH=$p/lib/pkgconfig
flags=$(pkg-config --cflags --libs hyq-lcm 2>"$tmp/pc.err") || { bad "pkg-config hyq-lcm: $(cat "$tmp/pc.err")"; flags=; }
if [[ -n $flags ]] && cc -std=c11 -Wall -o "$tmp/user" "$tmp/user.c" $flags 2>"$tmp/cc.err"; then
  out=$("$tmp/user") && [[ $out == "HYQ_EVENT kind=$(grep -o 'KIND_REFLEX_START *= *[0-9]*' lcm_types/event_t.lcm | grep -o '[0-9]*$') leg=1 text=from a user program" ]] &&
    ok "a user's program built with pkg-config hyq-lcm: $out" || bad "user program: '$out' (exit $?)"
  ldd "$tmp/user" | grep -q liblcm && bad "the user's program links a shared liblcm: $(ldd "$tmp/user" | grep liblcm)" ||
    ok "it links the project's static liblcm (no liblcm.so)"
else
  bad "the user's program does not build with pkg-config hyq-lcm ($flags): $(head -5 "$tmp/cc.err")"
fi

# Reinstalling keeps an edited config.
echo "# edited" >>"$p/etc/hyqctl.conf"
make --no-print-directory -s O="$O" HYQ_VERSION="$version" install PREFIX="$p" >"$tmp/make3.log" 2>&1
tail -n1 "$p/etc/hyqctl.conf" | grep -q "^# edited" && [[ -f $p/etc/hyqctl.conf.new ]] &&
  ok "a second install keeps the edited hyqctl.conf, writes hyqctl.conf.new" ||
  bad "a second install did not keep the edited config"
check_done
