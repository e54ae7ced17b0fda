#!/usr/bin/env bash
# The cost of `imp run --live` with one client connected, for docs/measurements.md: the run's
# wall_time_s (its tick loop, from summary.json) with `--live 0` and tests/peers/foxglove_client.py
# subscribed to every channel, against the same run without it, alternated, RUNS pairs.
# Usage: scripts/bench-live.sh [IMP] [RUNS] [SCRIPT] [TOPICS]
# TOPICS: the client's subscriptions, comma-separated (default: every channel); `none` runs
# `--live` with no client connected. DECODE=0 in the environment: the client counts the messages
# it receives without decoding them (the server's cost, not a Python decoder's). ARGS in the
# environment: more `imp run` options for both runs (ARGS="--decimate 1": every tick).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh >/dev/null
imp=${1:-target/release/imp}
runs=${2:-5}
script=${3:-scripts/bench/ur5_live.imp}
topics=${4:-}
py=.venv/bin/python
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
wall() { python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); l = s.get("live", {}); print(s["wall_time_s"], l.get("client_dropped", "-"), l.get("dropped", "-"), s["ticks"])' "$1/summary.json"; }
for i in $(seq "$runs"); do
    # shellcheck disable=SC2086
    "$imp" run "$script" --quiet --report "$out/off$i" ${ARGS:-} 2>/dev/null
    # shellcheck disable=SC2086
    "$imp" run "$script" --quiet --report "$out/on$i" ${ARGS:-} --live 0 2>"$out/err$i" &
    pid=$!
    url=""
    for _ in $(seq 200); do
        url=$(grep -o 'ws://[0-9.:]*' "$out/err$i" || true)
        [ -n "$url" ] && break
        sleep 0.02
    done
    if [ "$topics" = none ]; then
        echo '{"counts": {}}' > "$out/client$i.json"
        cpid=""
    else
        if [ -z "$topics" ]; then sub='"all": true'; else
            sub="\"topics\": [$(echo "$topics" | sed 's/[^,]*/"&"/g')]"; fi
        echo "{\"url\": \"$url\", \"mode\": \"subscribe\", $sub, \"decode\": $([ "${DECODE:-1}" = 0 ] && echo false || echo true), \"timeout\": 120}" \
            | "$py" tests/peers/foxglove_client.py > "$out/client$i.json" &
        cpid=$!
    fi
    wait "$pid"
    [ -n "$cpid" ] && wait "$cpid"
    read -r off _ _ ticks < <(wall "$out/off$i")
    read -r on cdrop drop _ < <(wall "$out/on$i")
    got=$(python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); print(sum(c["counts"].values()))' "$out/client$i.json")
    python3 -c "import sys; off, on = float(sys.argv[1]), float(sys.argv[2]); print(f'run {sys.argv[3]}: {sys.argv[4]} ticks, without {off:.3f} s, with --live and a client {on:.3f} s: x{on / off:.2f}; client got {sys.argv[5]} messages, dropped for it {sys.argv[6]}, at the queue {sys.argv[7]}')" \
        "$off" "$on" "$i" "$ticks" "$got" "$cdrop" "$drop"
done
