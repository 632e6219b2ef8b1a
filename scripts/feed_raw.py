#!/usr/bin/env python3
"""Writes raw rgb24 frames to stdout for `nettear detect - --size WxH`: the frames of a raw
file (e.g. `ffmpeg -i clip/frames/%06d.png -f rawvideo -pix_fmt rgb24 clip.raw`) over and
over, N frames in all, at FPS frames per second (0: as fast as the pipe takes them). A live
camera's stand-in for the --realtime and memory measurements in README's Performance."""
import sys
import time

path, width, height, frames, fps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
size = 3 * width * height
data = open(path, "rb").read()
clip = [data[i:i + size] for i in range(0, len(data) - size + 1, size)]
out = sys.stdout.buffer
start = time.monotonic()
for i in range(frames):
    if fps > 0:
        wait = start + i / fps - time.monotonic()
        if wait > 0:
            time.sleep(wait)
    try:
        out.write(clip[i % len(clip)])
        out.flush()
    except BrokenPipeError:
        break
