#!/usr/bin/env bash
# `make demo`: the severe storm through the live nodes, accelerated, and what they decided.
#
# Starts `bringup` (wind_stats + wind_warning, use_sim_time) with the shipped site and surfaces,
# a recorder of the warnings, and `replay` of DEMO_BAG (default data/severe_storm, where every
# road class rises; data/demo_storm is the milder shipped storm) at DEMO_RATE (default 100: the
# three-hour storm in 108 s); then prints the timeline of level changes per vehicle class and
# the path of the plot.  Everything it writes goes to DEMO_OUT (default out/demo).
#
# DEMO_SERVE=1 also starts `operator_page` on DEMO_HOST:DEMO_PORT (default 127.0.0.1:8080),
# prints its address before the replay starts, and after the timeline keeps the page (and the
# nodes behind it) serving until interrupted (Ctrl-C); the page then says that the data stopped.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
OUT=${DEMO_OUT:-out/demo}
RATE=${DEMO_RATE:-100}
BAG=${DEMO_BAG:-data/severe_storm}
BIN=install/cw_ros/lib/cw_ros          # where `ros2 run cw_ros <exe>` looks
SERVE=${DEMO_SERVE:-0}
HOST=${DEMO_HOST:-127.0.0.1}
PORT=${DEMO_PORT:-8080}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$((RANDOM % 100 + 1))}
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST

rm -rf "$OUT" && mkdir -p "$OUT"
pids=()
cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

echo "demo: storm $BAG at rate $RATE on ROS_DOMAIN_ID=$ROS_DOMAIN_ID; logs in $OUT"
# --exit-on-error: a bad file ends bringup (checked below) instead of leaving a node unconfigured
"$BIN/bringup" config/bringup.yaml --exit-on-error --ros-args -p use_sim_time:=true \
    -p "wind_warning:audit_log_dir:=$OUT/audit" >"$OUT/bringup.log" 2>&1 &
pids+=($!); bringup=$!
"$BIN/record" "$OUT/warnings" --topics /wind_warning /wind_statistics \
    --ros-args -p use_sim_time:=true >"$OUT/record.log" 2>&1 &
pids+=($!); record=$!
if [ "$SERVE" = 1 ]; then
    "$BIN/operator_page" --ros-args -p "host:=$HOST" -p "port:=$PORT" >"$OUT/page.log" 2>&1 &
    pids+=($!); page=$!
    for _ in $(seq 100); do              # its address once it serves (or why it could not)
        grep -q "operator page: http" "$OUT/page.log" 2>/dev/null && break
        kill -0 "$page" 2>/dev/null || break
        sleep 0.2
    done
    if ! url=$(grep -o "http://[^ ]*" "$OUT/page.log"); then
        echo "demo: operator_page did not start:" >&2; cat "$OUT/page.log" >&2; exit 1
    fi
    echo "demo: operator page: $url (open it in a browser; DEMO_PORT changes the port)"
fi
sleep 2
if ! kill -0 "$bringup" 2>/dev/null; then
    echo "demo: bringup did not start:" >&2; cat "$OUT/bringup.log" >&2; exit 1
fi
"$BIN/replay" "$BAG" --rate "$RATE" --wait-for-subscribers 30 --lockstep /wind_statistics 2>&1 | tee "$OUT/replay.log" |
    grep -v '^\[INFO\]' || true
sleep 2                                   # let the last statistics and warnings arrive
kill -INT "$record"; wait "$record" || true
if [ "$SERVE" = 1 ]; then
    python -m cw_ros.commands bags timeline "$OUT/warnings" --plot "$OUT/levels.png"
    echo "demo: the replay ended; the operator page is still served at $url"
    echo "demo: press Ctrl-C to stop"
    trap 'echo; echo "demo: stopping"; exit 0' INT TERM
    wait "$page" || true                 # until interrupted (or the page node stops)
    exit 0
fi
kill -INT "$bringup"; wait "$bringup" || true
pids=()
python -m cw_ros.commands bags timeline "$OUT/warnings" --plot "$OUT/levels.png"
echo "audit log: $(ls "$OUT"/audit/*.mcap 2>/dev/null | tr '\n' ' ')"
