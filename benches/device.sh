#!/usr/bin/env bash
# The prepared GPU-machine check (issue 11): given a release binary, runs the GPU benchmarks
# at 1280x720, 1440x1080 and 1920x1080 with 300 frames x 5 runs and 1/2/4 streams on one
# device, then the detect job beside the engine alone (end to end, fewer frames: PNG
# encoding is CPU work), and writes everything into one JSON file. Meant to finish in under
# 5 minutes on a datacenter GPU; each bench call has its own time limit, and one that runs
# out is recorded as such instead of holding the rest.
#
#   benches/device.sh target/release/nettear [OUT.json]
#
# Environment overrides (to try it on lavapipe with tiny sizes):
#   NETTEAR_DEVICE_SIZES=1280x720,1440x1080,1920x1080  NETTEAR_DEVICE_FRAMES=300
#   NETTEAR_DEVICE_RUNS=5  NETTEAR_DEVICE_STREAMS=1,2,4  NETTEAR_DEVICE_E2E_FRAMES=100
#   NETTEAR_DEVICE_E2E_RUNS=2  NETTEAR_DEVICE_LIMIT=80 (seconds per bench call)
#   NETTEAR_DEVICE_ADAPTER=NAME (part of the adapter's name; the best one otherwise)
set -u

bin=${1:?usage: benches/device.sh path/to/release/nettear [OUT.json]}
out=${2:-device-bench.json}
sizes=${NETTEAR_DEVICE_SIZES:-1280x720,1440x1080,1920x1080}
frames=${NETTEAR_DEVICE_FRAMES:-300}
runs=${NETTEAR_DEVICE_RUNS:-5}
streams=${NETTEAR_DEVICE_STREAMS:-1,2,4}
e2e_frames=${NETTEAR_DEVICE_E2E_FRAMES:-100}
e2e_runs=${NETTEAR_DEVICE_E2E_RUNS:-2}
limit=${NETTEAR_DEVICE_LIMIT:-80}
adapter=()
if [ -n "${NETTEAR_DEVICE_ADAPTER:-}" ]; then
    adapter=(--adapter "$NETTEAR_DEVICE_ADAPTER")
fi

[ -x "$bin" ] || { echo "device.sh: $bin is not an executable" >&2; exit 2; }

# A JSON string from any text.
json_string() {
    printf '"%s"' "$(printf '%s' "$1" | sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' -e 's/\t/\\t/g' | tr '\n' ' ')"
}

# Runs one bench call under the time limit; prints its JSON or an error object.
bench() {
    local what=$1
    shift
    local tmp
    tmp=$(mktemp)
    local start=$SECONDS
    if timeout "$limit" "$bin" bench --backend gpu "${adapter[@]}" --json "$@" >"$tmp" 2>"$tmp.err"; then
        printf '{"what": %s, "seconds": %d, "report": ' "$(json_string "$what")" $((SECONDS - start))
        cat "$tmp"
        printf '}'
    else
        local rc=$?
        local why="exit $rc"
        [ "$rc" = 124 ] && why="timed out after ${limit} s"
        printf '{"what": %s, "seconds": %d, "error": %s, "stderr": %s}' \
            "$(json_string "$what")" $((SECONDS - start)) "$(json_string "$why")" \
            "$(json_string "$(tail -c 2000 "$tmp.err")")"
    fi
    rm -f "$tmp" "$tmp.err"
}

started=$SECONDS
{
    printf '{\n"date": %s,\n' "$(json_string "$(date -u +%Y-%m-%dT%H:%M:%SZ)")"
    printf '"binary": %s,\n' "$(json_string "$("$bin" --version 2>/dev/null)")"
    printf '"adapters": %s,\n' "$(json_string "$("$bin" adapters 2>/dev/null)")"
    printf '"settings": {"sizes": %s, "frames": %s, "runs": %s, "streams": %s, "e2e_frames": %s, "e2e_runs": %s},\n' \
        "$(json_string "$sizes")" "$frames" "$runs" "$(json_string "$streams")" "$e2e_frames" "$e2e_runs"
    printf '"benches": [\n'
    first=1
    IFS=, read -ra each <<<"$sizes"
    for size in "${each[@]}"; do
        [ $first = 1 ] || printf ',\n'
        first=0
        echo "device.sh: $size in memory, streams $streams" >&2
        bench "$size in memory, $frames frames x $runs runs, streams $streams" \
            --size "$size" --frames "$frames" --runs "$runs" --streams "$streams"
        printf ',\n'
        echo "device.sh: $size end to end" >&2
        bench "$size end to end, $e2e_frames frames x $e2e_runs runs" \
            --size "$size" --frames "$e2e_frames" --runs "$e2e_runs" --end-to-end
    done
    printf '\n],\n"seconds": %d\n}\n' $((SECONDS - started))
} >"$out"
echo "device.sh: wrote $out in $((SECONDS - started)) s" >&2
