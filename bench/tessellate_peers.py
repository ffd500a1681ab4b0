#!/usr/bin/env python3
"""Peer timings for bench/tessellate.sh: CGAL and TetGen on the same .node point set.

usage: tessellate_peers.py FILE.node REPS
Prints one JSON line: {"cgal_s": median, "cgal_tets": n, "tetgen_s": median, "tetgen_tets": n,
"tetgen_timer": "internal"|"wall", "cgal_version": ...}. A peer that is missing gives null.
"""
import json
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def read_node(path):
    with open(path) as f:
        n = int(f.readline().split()[0])
        pts = []
        for _ in range(n):
            _, x, y, z = f.readline().split()[:4]
            pts.append((float(x), float(y), float(z)))
    return pts


def cgal(pts, reps):
    try:
        from CGAL.CGAL_Kernel import Point_3
        from CGAL.CGAL_Triangulation_3 import Delaunay_triangulation_3
        import CGAL
    except ImportError:
        return None, None, None
    points = [Point_3(x, y, z) for (x, y, z) in pts]
    times, tets = [], None
    for _ in range(reps):
        t = Delaunay_triangulation_3()
        t0 = time.perf_counter()
        t.insert(points)  # range insertion: CGAL spatially sorts the points itself
        times.append(time.perf_counter() - t0)
        tets = t.number_of_finite_cells()
    return statistics.median(times), tets, getattr(CGAL, "__version__", "unknown")


def tetgen(path, reps):
    exe = shutil.which("tetgen")
    if exe is None:
        return None, None, None
    times, tets, timer = [], None, "wall"
    with tempfile.TemporaryDirectory() as d:
        src = f"{d}/pts.node"
        shutil.copy(path, src)
        for _ in range(reps):
            t0 = time.perf_counter()
            # -V: statistics and timings; -N -F: do not write .node/.face; -E kept off so the
            # tet count can be read from the .ele header
            out = subprocess.run([exe, "-VNF", src], capture_output=True, text=True, check=True)
            wall = time.perf_counter() - t0
            m = re.search(r"Delaunay seconds:\s*([0-9.eE+-]+)", out.stdout)
            if m:
                times.append(float(m.group(1)))
                timer = "internal"
            else:
                times.append(wall)
            with open(f"{d}/pts.1.ele") as f:
                tets = int(f.readline().split()[0])
    return statistics.median(times), tets, timer


def main():
    path, reps = sys.argv[1], int(sys.argv[2])
    pts = read_node(path)
    c_s, c_t, c_v = cgal(pts, reps)
    t_s, t_t, t_timer = tetgen(path, reps)
    print(json.dumps({"cgal_s": c_s, "cgal_tets": c_t, "cgal_version": c_v,
                      "tetgen_s": t_s, "tetgen_tets": t_t, "tetgen_timer": t_timer}))


if __name__ == "__main__":
    main()
