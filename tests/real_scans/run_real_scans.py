#!/usr/bin/python3
"""The real-scan test bench (issue 11): builds the inputs (make_real_inputs.py), runs refine-mesh
on each case with --report, checks inputs and outputs with cgal-mesh-check (CGAL, independent
of refine-mesh's own counts) and prints a table.

  run_real_scans.py --refine-mesh BIN --cgal-mesh-check BIN --out DIR [--case NAME ...]
                    [--assert] [--inputs-only] [--reuse-inputs] [--timeout S] [--threads N]

With --assert it checks the "done when" targets of issue 11 and exits 1 with one line per
failure: exit code 0, a manifold consistently oriented output (CGAL), 0 self-intersecting
triangle pairs (CGAL), mean q_area >= the --quality asked, min angle >= --min-angle where asked,
<= 120 s per case, the skull's genus kept from its threshold surface, and the frame checks
(refine-mesh's surface of a block at a known voxel lies where these scripts put that voxel).
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
MAX_SECONDS = 120.0

# name: (volume key, mesh file or None, refine-mesh options, targets)
CASES = {
    # Issue 11 asks the decimated surface (open where ch2 ends, non-manifold spots split apart)
    # to come out closed: its last hole closes only on the refined mesh (holes_left.h), and the
    # min angle needs its thinnest handles cut (--cut-handles auto).
    "ch2_fe_q08": ("ch2", "ch2_flying_edges.ply", ["--quality", "0.8"],
                   {"q": 0.8, "closed": True}),
    "ch2_fe_remesh": ("ch2", "ch2_flying_edges.ply",
                      ["--remesh", "--quality", "0.9", "--min-angle", "20"],
                      {"q": 0.9, "min_angle": 20.0, "closed": True}),
    # The same head at another level and size (make_real_inputs.py): closed since its border
    # loop's needle is capped and its crossings are cut out place by place.
    "ch2_fe30_q08": ("ch2", "ch2_flying_edges_30.ply", ["--quality", "0.8"],
                     {"q": 0.8, "closed": True}),
    # Coarser: its decimation's slits closed by zipping their rims (hole_zipping.h).
    "ch2_fe2000_q08": ("ch2", "ch2_flying_edges_2000.ply", ["--quality", "0.8"],
                       {"q": 0.8, "closed": True}),
    # Level 50: closed since the neck's loop gets a lid over the island in it.
    "ch2_fe50_q08": ("ch2", "ch2_flying_edges_50.ply", ["--quality", "0.8"],
                     {"q": 0.8, "closed": True}),
    # A closing of 6 mm: the threshold's mask has genus 1609 in 916 surfaces (sulci, vessels,
    # the skull's gaps); closed and with its cavities filled it is one surface of genus 0.
    "ch2_threshold": ("ch2", None, ["--init-threshold", "40", "--init-close", "6", "--quality",
                                    "0.8"], {"q": 0.8, "genus_kept": True, "closed": True}),
    "ch2_threshold_remesh": ("ch2", None, ["--init-threshold", "40", "--init-close", "6",
                                           "--quality", "0.9", "--min-angle", "20"],
                             {"q": 0.9, "min_angle": 20.0, "genus_kept": True,
                              "closed": True}),
    # The same head as a clinical scan gives it: 2 x 2 x 3 mm, oblique (make_real_inputs.py).
    "ch2_oblique_threshold_remesh": ("ch2_oblique", None,
                                     ["--init-threshold", "40", "--init-close", "6", "--quality",
                                      "0.9", "--min-angle", "20"],
                                     {"q": 0.9, "min_angle": 20.0, "genus_kept": True,
                                      "closed": True}),
    # Its decimated flying-edges surface, made as (a).
    "ch2_oblique_fe_q08": ("ch2_oblique", "ch2_oblique_flying_edges.ply", ["--quality", "0.8"],
                           {"q": 0.8, "closed": True}),
    # A folded cortex (genus 15 after the repair) and a 0.5 mm brain at the scan's border, to
    # both targets: brains, where the heads above are mostly smooth skin.
    "ch2bet_fe_q08": ("ch2bet", "ch2bet_flying_edges.ply", ["--quality", "0.8"],
                      {"q": 0.8, "closed": True}),
    "inia19_fe_remesh": ("inia19", "inia19_flying_edges.ply",
                         ["--remesh", "--quality", "0.9", "--min-angle", "20"],
                         {"q": 0.9, "min_angle": 20.0, "closed": True}),
    "skull_threshold": ("skull", None, ["--init-threshold", "2.9", "--quality", "0.8"],
                        {"q": 0.8, "genus_kept": True, "closed": True}),
    # Both targets of the remeshing protocol on real CT: reached since the angle repair after ED.
    "skull_threshold_remesh": ("skull", None, ["--init-threshold", "2.9", "--quality", "0.9",
                                               "--min-angle", "20"],
                               {"q": 0.9, "min_angle": 20.0, "genus_kept": True,
                                "closed": True}),
    "skull_mc": ("skull", "skull_mc.ply", ["--quality", "0.8"], {"q": 0.8}),
    "skull_mc_sinc": ("skull", "skull_mc_sinc.ply", ["--quality", "0.8"], {"q": 0.8}),
    # Thinner walls smoothed through each other (164 crossing pairs by CGAL): every crossing
    # cut out, every hole closed.
    "skull_mc4_sinc": ("skull", "skull_mc4_sinc.ply", ["--quality", "0.8"],
                       {"q": 0.8, "closed": True, "genus_kept": True}),
    "skull_discrete_mc": ("skull", "skull_discrete_mc.ply", ["--quality", "0.8"], {"q": 0.8}),
    "skull_skimage": ("skull", "skull_skimage.ply", ["--quality", "0.8"], {"q": 0.8}),
}
FRAMES = {"frame_ch2": "frame_ch2.nii.gz", "frame_skull": "frame_skull.nrrd",
          "frame_ch2_oblique": "frame_ch2_oblique.nii.gz"}
FRAME_TOLERANCE_MM = 1.0
SKIPPED = 77  # ctest's SKIP_RETURN_CODE: nothing selected could run


_cgal_cache = {}


def cgal_check(tool, path, cache=False):
    if cache and path in _cgal_cache:
        return _cgal_cache[path]
    if not os.path.exists(path):
        return None
    r = subprocess.run([tool, path], capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": (r.stderr or r.stdout).strip()}
    result = json.loads(r.stdout.strip().splitlines()[-1])
    if cache:
        _cgal_cache[path] = result
    return result


def run_refine(args, volume, mesh, options, out_mesh, report, log):
    cmd = [args.refine_mesh, volume] + ([mesh] if mesh else []) + options + [
        "-o", out_mesh, "--report", report, "--progress", "none"]
    if args.threads is not None:
        cmd += ["--threads", str(args.threads)]
    for stale in (out_mesh, report):
        if os.path.exists(stale):
            os.remove(stale)
    start = time.monotonic()
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
        code, output = r.returncode, r.stdout + r.stderr
    except subprocess.TimeoutExpired as e:
        code = "timeout"
        output = (e.stdout or b"").decode(errors="replace") + (e.stderr or b"").decode(
            errors="replace")
    seconds = time.monotonic() - start
    with open(log, "w") as f:
        f.write(" ".join(cmd) + "\n" + output)
    return code, seconds, output


def missing_input(name, manifest):
    """The input of case or frame `name` that make_real_inputs.py did not make, or None."""
    if name in FRAMES:
        return None if FRAMES[name] in manifest["frames"] else FRAMES[name]
    volume_key, mesh_name = CASES[name][:2]
    if volume_key not in manifest["volumes"]:
        return "the volume " + volume_key
    if mesh_name and mesh_name not in manifest["meshes"]:
        return mesh_name
    return None


def last_line(text):
    lines = [l for l in text.strip().splitlines() if l.strip()]
    return lines[-1] if lines else ""


def mesh_centre(path):
    import vtk
    from vtk.util import numpy_support
    reader = vtk.vtkPLYReader()
    reader.SetFileName(path)
    reader.Update()
    pts = numpy_support.vtk_to_numpy(reader.GetOutput().GetPoints().GetData())
    return ((pts.min(axis=0) + pts.max(axis=0)) / 2).tolist()  # of the bounding box


def fmt(v, spec="{}"):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return spec.format(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--refine-mesh", required=True)
    ap.add_argument("--cgal-mesh-check", required=True)
    ap.add_argument("--out", required=True, help="working directory (inputs/ and outputs/)")
    ap.add_argument("--case", action="append", choices=sorted(CASES) + sorted(FRAMES),
                    help="run only these (repeatable); default all")
    ap.add_argument("--assert", dest="check", action="store_true")
    ap.add_argument("--inputs-only", action="store_true", help="build the inputs and stop")
    ap.add_argument("--reuse-inputs", action="store_true",
                    help="use OUT/inputs as it is when its inputs.json exists")
    ap.add_argument("--timeout", type=float, default=600.0, help="kill a run after this (s)")
    ap.add_argument("--threads", type=int, default=None, help="refine-mesh --threads")
    args = ap.parse_args()

    inputs = os.path.join(args.out, "inputs")
    outputs = os.path.join(args.out, "outputs")
    os.makedirs(outputs, exist_ok=True)
    manifest_path = os.path.join(inputs, "inputs.json")
    if not (args.reuse_inputs and os.path.exists(manifest_path)):
        r = subprocess.run([sys.executable, os.path.join(HERE, "make_real_inputs.py"), inputs])
        if r.returncode != 0:
            print("FAIL: make_real_inputs.py exited %d (are mricron-data, libcgal-demo, "
                  "python3-vtk9 and python3-nibabel installed?)" % r.returncode)
            return 1
    if args.inputs_only:
        return 0
    with open(manifest_path) as f:
        manifest = json.load(f)
    for tool in (args.refine_mesh, args.cgal_mesh_check):
        if not os.access(tool, os.X_OK):
            print("FAIL: not an executable: " + tool)
            return 1

    selected = args.case or (sorted(FRAMES) + list(CASES))
    failures, rows, frame_rows, ran, skipped = [], [], [], [], []
    for name in selected:
        missing = missing_input(name, manifest)
        if missing:
            print(f"{name}: skipped, {missing} was not made (python3-scipy or python3-skimage "
                  "missing, or an inputs.json from before it was added reused)")
            skipped.append(name)
            continue
        ran.append(name)
        if name in FRAMES:
            fname = FRAMES[name]
            frame = manifest["frames"][fname]
            out_mesh = os.path.join(outputs, name + ".ply")
            code, seconds, output = run_refine(
                args, os.path.join(inputs, fname), None,
                ["--init-threshold", str(frame["threshold"])], out_mesh,
                os.path.join(outputs, name + ".report.json"), os.path.join(outputs, name + ".log"))
            centre = mesh_centre(out_mesh) if code == 0 and os.path.exists(out_mesh) else None
            off = (None if centre is None else
                   max(abs(a - b) for a, b in zip(centre, frame["centre_lps"])))
            frame_rows.append((name, code, frame["centre_lps"], centre, off))
            if code != 0:
                failures.append(f"{name}: exit {code}: {last_line(output)}")
            elif off is None:
                failures.append(f"{name}: exit 0 but no mesh was written")
            elif off > FRAME_TOLERANCE_MM:
                failures.append(f"{name}: refine-mesh's surface is centred at {centre}, the "
                                f"block is at LPS {frame['centre_lps']} ({off:.2f} mm off)")
            continue
        volume_key, mesh_name, options, targets = CASES[name]
        volume = manifest["volumes"][volume_key]["path"]
        mesh = os.path.join(inputs, mesh_name) if mesh_name else None
        out_mesh = os.path.join(outputs, name + ".ply")
        report_path = os.path.join(outputs, name + ".report.json")
        code, seconds, output = run_refine(args, volume, mesh, options, out_mesh, report_path,
                                           os.path.join(outputs, name + ".log"))
        before = cgal_check(args.cgal_mesh_check, mesh, cache=True) if mesh else None
        after = cgal_check(args.cgal_mesh_check, out_mesh) if code in (0, 3) else None
        report = None
        if code in (0, 3) and os.path.exists(report_path):
            with open(report_path) as f:
                report = json.load(f)
        qa = report["quality_after"] if report else None
        mean_q = qa["q_area"]["mean"] if qa else None
        min_angle = qa["min_angle_deg"]["min"] if qa else None
        # Genus means something only on a polygon mesh ("n/m": not a manifold mesh).
        genus_of = lambda c: (None if not c or "error" in c else
                              c["genus"] if c["polygon_mesh"] else "n/m")
        genus_before = genus_of(before)
        if genus_before is None and report:  # from a threshold: refine-mesh's own surface
            genus_before = report["topology_before"]["genus"]
        row = {
            "case": name, "exit": code, "seconds": seconds,
            "vertices": (after or {}).get("vertices"), "mean_q": mean_q, "min_angle": min_angle,
            "si_before": (before or {}).get("self_intersections"),
            "si_after": (after or {}).get("self_intersections"),
            "manifold": None if not after or "error" in after else
                        after["manifold"] and after["polygon_mesh"],
            "closed": (after or {}).get("closed"),
            "genus_before": genus_before, "genus_after": genus_of(after),
            "message": last_line(output),
        }
        rows.append(row)
        with open(os.path.join(outputs, name + ".cgal.json"), "w") as f:
            json.dump({"before": before, "after": after}, f, indent=1)

        def fail(why):
            failures.append(f"{name}: {why}")
        if code != 0:
            fail(f"exit {code}: {row['message']}")
        if seconds > MAX_SECONDS:
            fail(f"took {seconds:.1f} s > {MAX_SECONDS:.0f} s")
        if code in (0, 3):
            if after is None or "error" in after:
                fail("cgal-mesh-check cannot read the output: " + str((after or {}).get("error")))
            else:
                if not row["manifold"]:
                    fail("output is not a consistently oriented 2-manifold (CGAL: %d non-manifold "
                         "edges, %d non-manifold vertices, %d inconsistent edges)" %
                         (after["non_manifold_edges"], after["non_manifold_vertices"],
                          after["inconsistent_edges"]))
                if after["self_intersections"] != 0:
                    fail("%d self-intersecting triangle pairs (CGAL)" % after["self_intersections"])
                if targets.get("genus_kept") and after["genus"] != genus_before:
                    fail(f"genus {genus_before} of the threshold surface became {after['genus']}")
                if targets.get("closed") and not after["closed"]:
                    fail("the output is not closed (CGAL)")
            if mean_q is None:
                fail("no report")
            else:
                if mean_q < targets["q"]:
                    fail(f"mean q_area {mean_q:.3f} < {targets['q']}")
                if "min_angle" in targets and min_angle < targets["min_angle"]:
                    fail(f"min angle {min_angle:.1f} deg < {targets['min_angle']}")

    # The tables.
    if frame_rows:
        print("\nframe checks (refine-mesh --init-threshold on a block at voxel (30, 50, 40)):")
        for name, code, want, got, off in frame_rows:
            print(f"  {name}: exit {code}, expected LPS {[round(v, 2) for v in want]}, "
                  f"surface centre {None if got is None else [round(v, 2) for v in got]}, "
                  f"off {fmt(off, '{:.3f}')} mm")
    if _cgal_cache:
        print("\ninputs as the tools wrote them (cgal-mesh-check):")
        keys = [("vertices", "vertices"), ("triangles", "triangles"),
                ("polygon_mesh", "polygon mesh"), ("non_manifold_edges", "NM edges"),
                ("non_manifold_vertices", "NM vertices"), ("inconsistent_edges", "inconsistent"),
                ("boundary_edges", "boundary"), ("duplicate_points", "dup. points"),
                ("degenerate_triangles", "degenerate"), ("components", "components"),
                ("genus", "genus"), ("self_intersections", "SI")]
        head = ["input"] + [k[1] for k in keys]
        table = [[os.path.basename(p)] +
                 [fmt(c[k[0]] if k[0] != "genus" or c["polygon_mesh"] else "n/m") for k in keys]
                 for p, c in _cgal_cache.items() if c and "error" not in c]
        widths = [max(len(x) for x in col) for col in zip(head, *table)]
        line = lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"
        print(line(head))
        print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
        for t in table:
            print(line(t))
    if rows:
        head = ["case", "exit", "s", "vertices", "mean q", "min angle", "SI before", "SI after",
                "manifold", "closed", "genus before", "genus after"]
        table = [[r["case"], str(r["exit"]), f"{r['seconds']:.1f}", fmt(r["vertices"]),
                  fmt(r["mean_q"], "{:.3f}"), fmt(r["min_angle"], "{:.1f}"),
                  fmt(r["si_before"]), fmt(r["si_after"]), fmt(r["manifold"]),
                  fmt(r["closed"]), fmt(r["genus_before"]), fmt(r["genus_after"])]
                 for r in rows]
        widths = [max(len(x) for x in col) for col in zip(head, *table)]
        line = lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"
        print()
        print(line(head))
        print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
        for t in table:
            print(line(t))
        print()
        for r in rows:
            if r["exit"] != 0:
                print(f"  {r['case']}: {r['message']}")
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump({"rows": rows, "frames": frame_rows, "failures": failures}, f, indent=1)
    if args.check:
        for msg in failures:
            print("FAIL " + msg)
        failed = {m.split(":")[0] for m in failures}
        print(f"real scans: {len(ran) - len(failed)} passed, {len(failed)} failed, "
              f"{len(skipped)} skipped")
        if failures:
            return 1
        return SKIPPED if skipped and not ran else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
