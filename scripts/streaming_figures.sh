#!/usr/bin/env bash
# The figures of README's "Streaming" performance targets (issue 11), on whatever adapter
# the binary finds (lavapipe here): detect vs bench --input on a 1280x720 PNG folder, 1 vs 2
# streams, --realtime on a live-like stdin source, peak RSS of 1,000 vs 10,000 frames.
#
#   scripts/streaming_figures.sh target/release/nettear WORKDIR
#
# Environment: REALTIME_SECONDS (default 300), REALTIME_SIZE (320x180), REALTIME_FPS (60),
# E2E_FRAMES (20), STREAMS_FRAMES (40: the aggregate's clock runs from the first stream's start
# to the last one's end, and over 10 frames a stream that spread cost 2-5 %), RUNS (2).
set -eu
bin=$(realpath "$1")
work=$2
here=$(dirname "$(realpath "$0")")
mkdir -p "$work"
cd "$work"
rt_seconds=${REALTIME_SECONDS:-300}
rt_size=${REALTIME_SIZE:-320x180}
rt_fps=${REALTIME_FPS:-60}
e2e_frames=${E2E_FRAMES:-20}
runs=${RUNS:-2}
streams_frames=${STREAMS_FRAMES:-40}

clip() { # clip SIZE FRAMES: a PNG folder and its raw rgb24 frames
    [ -d "clip$1" ] || "$bin" synth "clip$1" --size "$1" --frames "$2" --net sparse --hover --seed 1 >/dev/null
    [ -f "clip$1.raw" ] || ffmpeg -loglevel error -y -i "clip$1/frames/%06d.png" -f rawvideo -pix_fmt rgb24 "clip$1.raw"
}

echo "== detect vs the engine alone, 1280x720 PNG folder ($((50 + e2e_frames)) frames)"
clip 1280x720 $((50 + e2e_frames))
"$bin" bench --backend gpu --input clip1280x720/frames --frames "$e2e_frames" --runs "$runs" --json >e2e.json 2>/dev/null
python3 - <<'EOF'
import json
r = json.load(open("e2e.json"))
for e in r["end_to_end"]:
    m = e["memory_fps"]
    print(f"in memory {m:.2f} fps, detect --save none {e['detect_none_fps']:.2f} fps ({e['detect_none_fps']/m:.2f}x), "
          f"--save damage,overlay {e['detect_images_fps']:.2f} fps ({e['detect_images_fps']/m:.2f}x), {e['frames']} frames")
EOF

echo "== 1 vs 2 streams, 1280x720 ($streams_frames frames a stream)"
"$bin" bench --backend gpu --size 1280x720 --frames "$streams_frames" --runs "$runs" --streams 1,2 --json >streams.json 2>/dev/null
python3 - <<'EOF'
import json
r = json.load(open("streams.json"))
s = {x["streams"]: x for x in r["streams"]}
for n, x in sorted(s.items()):
    print(f"{n} streams: {x['aggregate_fps']:.2f} fps aggregate ({x['aggregate_fps']/s[1]['aggregate_fps']:.2f}x one), "
          f"{x['per_stream_fps']:.2f} per stream, {x['device_bytes_per_stream']/2**20:.1f} MiB device memory per stream")
EOF

echo "== --realtime: $rt_size at $rt_fps fps for $rt_seconds s on stdin"
clip "$rt_size" 60
w=${rt_size%x*}
h=${rt_size#*x}
python3 "$here/feed_raw.py" "clip$rt_size.raw" "$w" "$h" $((rt_seconds * rt_fps)) "$rt_fps" |
    "$bin" detect - --size "$rt_size" --realtime --backend gpu --save damage -o realtime >/dev/null 2>&1
python3 - <<'EOF'
import json
s = json.load(open("realtime/summary.json"))
l = s["latency"]
print(f"{s['frames_read']} processed, {s['dropped']} dropped, latency mean {l['mean_ms']:.1f} ms, max {l['max_ms']:.1f} ms, "
      f"at most {l['max_in_flight']} frames held, peak RSS {s['timing']['peak_rss_mib']:.1f} MiB, finished {s['finished']}")
EOF

echo "== peak RSS: 1,000 vs 10,000 frames of 160x120 on stdin (back-pressure, nothing dropped)"
clip 160x120 60
for n in 1000 10000; do
    python3 "$here/feed_raw.py" clip160x120.raw 160 120 "$n" 0 |
        "$bin" detect - --size 160x120 --backend gpu --save damage -o "rss$n" >/dev/null 2>&1
    python3 -c "
import json; s = json.load(open('rss$n/summary.json'))
print(f\"$n frames: {s['frames_read']} read, peak RSS {s['timing']['peak_rss_mib']:.1f} MiB, {s['timing']['fps']:.1f} fps\")"
done
