#!/usr/bin/env python3
"""Which mask shows a fine mesh (README, "Mesh pitch", small pitches): for frames of a
synthetic clip, the Dice of a mask against itself shifted by each lag along rows and columns
(every row and column, not the product's sampled rows), for LSPD_k as METHOD.md pins it
(steps 1-3: V and S, the 3x3 Gaussian, S = I - G*I, DDT at 6, the 3x3 majority, ORed over
R, G, B, S, V) and for the sign of the V plane's high-pass, S_V <= -2 (the dark side of each
thread). Prints the true pitch from meta.json with each curve.

    nettear synth CLIP --scene recede --seed 1
    scripts/pitch_signal.py CLIP 99 119
"""
import json
import os
import sys

import numpy as np
from PIL import Image

WEIGHTS = np.array([[110, 116, 110], [116, 120, 116], [110, 116, 110]])
LAGS = 40


def gauss(a):
    h, w = a.shape
    p = np.pad(a, 1, mode="edge").astype(np.int64)
    out = sum(WEIGHTS[dy, dx] * p[dy:dy + h, dx:dx + w] for dy in range(3) for dx in range(3))
    return (out + 512) >> 10


def majority(m):
    h, w = m.shape
    p = np.pad(m, 1).astype(int)
    return sum(p[dy:dy + h, dx:dx + w] for dy in range(3) for dx in range(3)) >= 5


def planes(rgb):
    v = rgb.max(2)
    lo = rgb.min(2)
    s = np.where(v == 0, 0, (255 * (v - lo) + v // 2) // np.maximum(v, 1))
    return [rgb[..., 0], rgb[..., 1], rgb[..., 2], s, v]


def high_pass(plane):
    filtered = gauss(plane)
    return filtered - gauss(filtered)


def dice(m, axis, lag):
    a, b = (m[:, :-lag], m[:, lag:]) if axis == 1 else (m[:-lag, :], m[lag:, :])
    return 2 * (a & b).sum() / max(a.sum() + b.sum(), 1)


def main():
    clip, frames = sys.argv[1], [int(f) for f in sys.argv[2:]]
    meta = json.load(open(os.path.join(clip, "meta.json")))
    names = sorted(os.listdir(os.path.join(clip, "frames")))
    for f in frames:
        rgb = np.asarray(Image.open(os.path.join(clip, "frames", names[f])).convert("RGB")).astype(int)
        ps = planes(rgb)
        lspd = np.zeros(rgb.shape[:2], bool)
        for p in ps:
            lspd |= majority(np.abs(high_pass(p)) >= 6)
        sign = high_pass(ps[4]) <= -2
        print(f"frame {f}: true pitch {meta['mesh_pitch_px'][f]:.2f} px ({meta['mesh']})")
        for name, m in (("LSPD_k", lspd), ("S_V <= -2", sign)):
            for axis, along in ((1, "rows"), (0, "columns")):
                curve = " ".join(f"{dice(m, axis, lag):.2f}" for lag in range(1, LAGS + 1))
                print(f"  {name:9s} {m.mean():5.1%} set, along {along:7s} lags 1-{LAGS}: {curve}")


if __name__ == "__main__":
    main()
