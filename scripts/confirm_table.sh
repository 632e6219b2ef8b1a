#!/usr/bin/env bash
# The confirmation table of the README ("Confirmed damage and sites") with the *measured* net
# motion: generates the 34 synthetic clips (SUITE=adapt: the 16 clips of the scenes of
# "Beyond the thesis, 2" and the assessable area instead; SUITE=roll: the rolling scene,
# seeds 1-3), runs `nettear detect` on each (thesis damage,
# confirmed damage and sites as the product computes them), scores them with `nettear eval`
# (pixel scores after a 20-frame warm-up; site scores over the whole clip) and prints one
# line per clip and the totals.
#
#   scripts/confirm_table.sh [NETTEAR] [WORKDIR] [-- detect options, e.g. --preset adaptive]
#
# Each clip's results go to WORKDIR/CLIP/$OUT (default `out`), so runs with different options
# can share the clips.
set -euo pipefail
bin=${1:-target/release/nettear}
work=${2:-/tmp/confirm_table}
shift $(( $# < 2 ? $# : 2 ))
[ "${1:-}" = "--" ] && shift
extra=("$@")
out=${OUT:-out}
mkdir -p "$work"
clips=()
add() { # name, synth options...
    local name=$1; shift
    [ -f "$work/$name/meta.json" ] || "$bin" synth "$work/$name" "$@" >/dev/null
    clips+=("$name")
}
if [ "${SUITE:-confirm}" = roll ]; then
    # The ROV rocking at up to 1 degree a frame (net motion's roll tolerance), three seeds.
    for s in 1 2 3; do
        add "rolling-s$s" --scene rolling --seed $s
    done
elif [ "${SUITE:-confirm}" = adapt ]; then
    # The scenes of "Beyond the thesis, 2" and of the assessable area, two seeds each.
    for s in 1 2; do
        for scene in attached attached-intact dense-pan approach recede oblique net-edge defocus; do
            add "$scene-s$s" --scene $scene --seed $s
        done
    done
else
    for s in 1 2 3 4 5 6; do
        add "hover-s$s" --seed $s --net sparse --hover
        add "dense-s$s" --seed $s
        add "hover-notear-s$s" --seed $s --net sparse --hover --tears 0
        add "dense3-s$s" --seed $s --tears 3 --frames 160
    done
    for scene in smooth-fish fish-against fish-across fish-with fish-over-tear flicker fast-pan many-fish; do
        add "$scene-s1" --scene $scene --seed 1
    done
    add many-fish-s2 --scene many-fish --seed 2
    add fish-against-s2 --scene fish-against --seed 2
fi
for c in "${clips[@]}"; do
    d="$work/$c"
    o="$d/$out"
    rm -rf "$o"
    "$bin" detect "$d/frames" -o "$o" --save damage,confirmed "${extra[@]}" >/dev/null 2>"$o.log"
    "$bin" eval --gt "$d/gt" --pred "$o/damage" --skip 20 --json > "$o/thesis.json"
    "$bin" eval --gt "$d/gt" --pred "$o/confirmed" --skip 20 --json > "$o/confirmed_px.json"
    "$bin" eval --gt "$d/gt" --pred "$o/confirmed" --sites "$o/sites.json" --json > "$o/confirmed.json"
done
python3 - "$work" "$out" "${clips[@]}" <<'PY'
import json, sys
work, out, clips = sys.argv[1], sys.argv[2], sys.argv[3:]
T = dict(frames=0, tf=0, cf=0, after=0, covered=0, tears=0, found=0, dup=0, merged=0, fs=0)
lags = []
for c in clips:
    t = json.load(open(f"{work}/{c}/{out}/thesis.json"))
    k = json.load(open(f"{work}/{c}/{out}/confirmed_px.json"))
    s = json.load(open(f"{work}/{c}/{out}/confirmed.json"))["sites"]
    print(c, "false damage/", t["false_regions"], "confirmed", k["false_regions"], "frames", t["frames"],
          "| tears", s["tears"], "found", s["found"], "dup", s["duplicate_sites"], "merged", s["merged_sites"], "false sites", s["false_sites"],
          "recall after", s.get("recall_after_confirmation"), "lag", s["latency"])
    T["frames"] += t["frames"]; T["tf"] += t["false_regions"]; T["cf"] += k["false_regions"]
    T["after"] += s["frames_after_confirmation"]; T["covered"] += s["covered_after_confirmation"]
    T["tears"] += s["tears"]; T["found"] += s["found"]; T["dup"] += s["duplicate_sites"]; T["merged"] += s["merged_sites"]; T["fs"] += s["false_sites"]
    lags += s["latency"]
f = T["frames"]
print(f"TOTAL {len(clips)} clips, {f} frames scored (after each warm-up): false regions/100 damage/ {100*T['tf']/f:.2f} confirmed {100*T['cf']/f:.2f} "
      f"(x{T['tf']/max(T['cf'],1):.1f} fewer); recall after conf {T['covered']/max(T['after'],1):.3f}; "
      f"tears {T['tears']} one site {T['found']} dup {T['dup']} merged sites {T['merged']}; false sites {T['fs']}; "
      f"lag<=4 {sum(1 for l in lags if l is not None and l <= 4)}/{len(lags)} lags {lags}")
PY
