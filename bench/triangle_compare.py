"""Meshes the outlines exported by `cargo run --release --example mesh_stats 25 DIR` with
Shewchuk's Triangle (PyPI package `triangle`), at the same minimum angle, and prints
vertex and triangle counts. Usage: python3 bench/triangle_compare.py DIR [angle]"""
import json, math, sys, time
import triangle

d = sys.argv[1]
angle = sys.argv[2] if len(sys.argv) > 2 else "25"
for name in ["cat", "crab", "dancer", "fencer", "flamingo", "horse", "lizard", "t-rex"]:
    pslg = json.load(open(f"{d}/{name}.json"))
    if not pslg["holes"]:
        del pslg["holes"]
    t = time.perf_counter()
    out = triangle.triangulate(pslg, f"pq{angle}Q")
    ms = (time.perf_counter() - t) * 1e3
    v, tris = out["vertices"], out["triangles"]
    worst = 180.0
    for a, b, c in tris:
        pts = [v[a], v[b], v[c]]
        for k in range(3):
            p, q, r = pts[k], pts[(k + 1) % 3], pts[(k + 2) % 3]
            u = (q[0] - p[0], q[1] - p[1]); w = (r[0] - p[0], r[1] - p[1])
            worst = min(worst, math.degrees(math.atan2(abs(u[0] * w[1] - u[1] * w[0]), u[0] * w[0] + u[1] * w[1])))
    print(f"| {name} | {len(pslg['vertices'])} | {len(v)} | {len(tris)} | {worst:.2f} | {ms:.1f} |")
