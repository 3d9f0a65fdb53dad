#!/usr/bin/env bash
# make bench, peer part: MuJoCo in a venv under build/ (created here on first use, pip
# `mujoco` pinned in tools/bench/requirements-mujoco.txt), then tools/bench/peer_bench.py.
# Without network or without a wheel for this machine it says why and prints our figures alone.
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
venv=$top/build/venv-mujoco
req=$here/requirements-mujoco.txt
note=""
mj_ok() { "$venv/bin/python" -c 'import mujoco, numpy' 2>/dev/null; }
if ! mj_ok || ! cmp -s "$req" "$venv/.requirements" 2>/dev/null; then
  echo "peer bench: installing $(tr '\n' ' ' <"$req")into $venv (once)"
  log=$top/build/venv-mujoco.log
  if /usr/bin/python3 -m venv "$venv" >"$log" 2>&1 &&
     timeout 600 "$venv/bin/pip" install --disable-pip-version-check --timeout 30 --retries 1 \
       -r "$req" >>"$log" 2>&1 && mj_ok; then
    cp "$req" "$venv/.requirements"
  else
    note="pip install of $(tr '\n' ' ' <"$req")failed, see $log"
  fi
fi
mj_python=""
mj_ok && [[ -z $note ]] && mj_python=$venv/bin/python
exec /usr/bin/python3 "$here/peer_bench.py" --bin "$BIN" --bench "$O/bench" --out "$O/bench/peer" \
  --mj-python "$mj_python" --mj-note "$note" --runs "${PEER_RUNS:-5}"
