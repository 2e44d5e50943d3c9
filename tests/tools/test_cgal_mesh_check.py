#!/usr/bin/python3
"""cgal-mesh-check on small meshes whose answers are known by construction (a check of the
checker the real-scan bench relies on). Usage: test_cgal_mesh_check.py CGAL_MESH_CHECK SCRATCH"""
import json
import math
import os
import subprocess
import sys

tool, scratch = sys.argv[1], sys.argv[2]
os.makedirs(scratch, exist_ok=True)

TETRA_P = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TETRA_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def torus(n=12, m=8, big=3.0, small=1.0):
    pts = [((big + small * math.cos(2 * math.pi * j / m)) * math.cos(2 * math.pi * i / n),
            (big + small * math.cos(2 * math.pi * j / m)) * math.sin(2 * math.pi * i / n),
            small * math.sin(2 * math.pi * j / m)) for i in range(n) for j in range(m)]
    idx = lambda i, j: (i % n) * m + (j % m)
    faces = []
    for i in range(n):
        for j in range(m):
            faces += [(idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)),
                      (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1))]
    return pts, faces


def shifted(pts, d):
    return [(x + d[0], y + d[1], z + d[2]) for x, y, z in pts]


tp, tf = torus()
CASES = {
    "tetra": (TETRA_P, TETRA_F, {"polygon_mesh": True, "closed": True, "manifold": True,
                                 "components": 1, "genus": 0, "self_intersections": 0,
                                 "boundary_edges": 0, "inconsistent_edges": 0}),
    "torus": (tp, tf, {"polygon_mesh": True, "closed": True, "genus": 1, "components": 1,
                       "self_intersections": 0, "euler": 0}),
    # One face flipped: its three edges run the same way as their neighbours'.
    "flipped": (TETRA_P, TETRA_F[:3] + [(1, 3, 2)], {"polygon_mesh": False, "inconsistent_edges": 3,
                                                      "non_manifold_edges": 0}),
    # Two triangles meeting at one vertex only: a bow tie.
    "bowtie": ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0)], [(0, 1, 2), (0, 3, 4)],
               {"polygon_mesh": False, "non_manifold_vertices": 1, "boundary_edges": 6,
                "components": 1, "self_intersections": 0}),
    # Three triangles on one edge.
    "fin": ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)],
            [(0, 1, 2), (1, 0, 3), (0, 1, 4)], {"polygon_mesh": False, "non_manifold_edges": 1}),
    # Two tetrahedra overlapping: 2 components, their faces cross.
    "overlap": (TETRA_P + shifted(TETRA_P, (0.25, 0.25, 0.25)),
                TETRA_F + [tuple(v + 4 for v in f) for f in TETRA_F],
                {"polygon_mesh": True, "components": 2, "genus": 0}),
    # Two tetrahedra apart, the second written with its own copy of a shared corner position.
    "apart": (TETRA_P + shifted(TETRA_P, (5, 0, 0)),
              TETRA_F + [tuple(v + 4 for v in f) for f in TETRA_F],
              {"components": 2, "self_intersections": 0, "duplicate_points": 0}),
    # A zero-area triangle (collinear corners) beside a clean one.
    "degenerate": ([(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0)], [(0, 1, 2), (0, 1, 3)],
                   {"degenerate_triangles": 1, "self_intersections": 1}),
}

failures = 0
for name, (pts, faces, want) in CASES.items():
    path = os.path.join(scratch, name + ".off")
    with open(path, "w") as f:
        f.write(f"OFF\n{len(pts)} {len(faces)} 0\n")
        f.writelines(f"{x!r} {y!r} {z!r}\n" for x, y, z in pts)
        f.writelines("3 %d %d %d\n" % tuple(t) for t in faces)
    r = subprocess.run([tool, path], capture_output=True, text=True)
    got = json.loads(r.stdout) if r.returncode == 0 else {}
    bad = {k: (v, got.get(k)) for k, v in want.items() if got.get(k) != v}
    if name == "overlap" and not got.get("self_intersections", 0) > 0:
        bad["self_intersections"] = ("> 0", got.get("self_intersections"))
    if got and got["soup_self_intersections"] != got["self_intersections"]:
        bad["soup_self_intersections"] = (got["self_intersections"],
                                          got["soup_self_intersections"])
    if r.returncode != 0 or bad:
        failures += 1
        print(f"FAIL {name}: exit {r.returncode}, (wanted, got) {bad} {r.stderr.strip()}")
    else:
        print(f"ok {name}: {r.stdout.strip()}")
print(f"cgal-mesh-check: {len(CASES) - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
