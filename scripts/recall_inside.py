#!/usr/bin/env python3
"""Tear recall inside the assessable area (README, "Assessable area and coverage"): per frame
after a 20-frame warm-up, the ground-truth tear components (8-connected) with at least half
their pixels assessable; one is recalled when >= 20 % of it lies in the confirmed mask (and,
separately, in damage/). Reads 640x360 masks through ffmpeg.

    nettear detect CLIP/frames -o CLIP/OUT --preset adaptive --save damage,confirmed,assessable
    scripts/recall_inside.py OUT CLIP ...
"""
import subprocess, sys, os
W,H=640,360
def raw(p):
    return subprocess.run(["ffmpeg","-v","error","-i",p,"-f","rawvideo","-pix_fmt","gray","-"],capture_output=True).stdout
def comps(g):
    seen=bytearray(W*H); out=[]
    for s in range(W*H):
        if g[s] and not seen[s]:
            st=[s]; seen[s]=1; px=[]
            while st:
                q=st.pop(); px.append(q); x,y=q%W,q//W
                for dx in (-1,0,1):
                    for dy in (-1,0,1):
                        xx,yy=x+dx,y+dy
                        if 0<=xx<W and 0<=yy<H:
                            r=yy*W+xx
                            if g[r] and not seen[r]: seen[r]=1; st.append(r)
            out.append(px)
    return out
tot={'in':0,'conf':0,'dmg':0,'all':0}
out=sys.argv[1]
for clip in sys.argv[2:]:
    d=clip; o=f"{d}/{out}"
    n=i=c=dm=0
    for f in sorted(os.listdir(f"{d}/gt")):
        k=int(f[:6])
        if k<20: continue
        g=raw(f"{d}/gt/{f}")
        if max(g)==0: continue
        a=raw(f"{o}/assessable/{f}") if os.path.exists(f"{o}/assessable/{f}") else None
        cm=raw(f"{o}/confirmed/{f}") if os.path.exists(f"{o}/confirmed/{f}") else None
        dd=raw(f"{o}/damage/{f}") if os.path.exists(f"{o}/damage/{f}") else None
        for px in comps(g):
            n+=1
            if a is None or 2*sum(1 for q in px if a[q])<len(px): continue
            i+=1
            if cm is not None and 5*sum(1 for q in px if cm[q])>=len(px): c+=1
            if dd is not None and 5*sum(1 for q in px if dd[q])>=len(px): dm+=1
    print(clip, "components", n, "inside", i, "confirmed", c, "damage", dm, "recall inside: confirmed %.3f damage %.3f" % (c/max(i,1), dm/max(i,1)))
    tot['all']+=n; tot['in']+=i; tot['conf']+=c; tot['dmg']+=dm
print("TOTAL", tot, "confirmed %.3f damage %.3f" % (tot['conf']/max(tot['in'],1), tot['dmg']/max(tot['in'],1)))
