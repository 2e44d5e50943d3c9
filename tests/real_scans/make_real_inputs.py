#!/usr/bin/python3
"""Builds the real-scan test inputs (issue 11) into OUTDIR from two Debian packages:

  mricron-data   /usr/share/mricron/templates/ch2.nii.gz  1 mm T1 MR head (181x217x181, uint8)
  libcgal-demo   /usr/share/doc/libcgal-dev/data.tar.gz   data/images/skull_2.9.inr, a 64^3 CT
                                                          (3.94 x 3.94 x 3.65 mm, float, bone ~2.9)

and writes
  skull.nrrd                 the INRIMAGE-4 skull as NRRD (LPS, origin 0, identity directions)
  ch2_flying_edges.ply       (a) vtkFlyingEdges3D at 40, largest component, vtkQuadricDecimation
                                 to about 4k vertices, triangles only
  ch2_flying_edges_30.ply    (a') as (a) at level 30, to about 3k vertices
  ch2_flying_edges_2000.ply  (a'') as (a), to about 2k vertices
  skull_mc.ply               (b) vtkMarchingCubes at 2.9, all components, raw
  skull_mc_sinc.ply          (c) (b) through vtkWindowedSincPolyDataFilter (3D Slicer's defaults)
  skull_mc4_sinc.ply         (c') as (c) at 4.0, where the skull's walls are thinner: the
                                 smoothing pushes them through each other (input crossings)
  skull_discrete_mc.ply      (d) vtkDiscreteMarchingCubes of the label map skull >= 2.9
  skull_skimage.ply          (e) skimage.measure.marching_cubes of the skull at 2.9 (if installed)
  skull_labels.nrrd          the label map of (d)
  ch2_oblique.nii.gz         ch2 on an oblique 2 x 2 x 3 mm grid, turned 20 degrees about z and
                             10 about x, each voxel the mean over its box, int16 (needs scipy)
  ch2_oblique_flying_edges.ply  (f) as (a), on ch2_oblique.nii.gz
  ch2bet_flying_edges.ply    (g) as (a) at 60 on ch2bet.nii.gz (mricron-data: ch2's brain alone)
  inia19_flying_edges.ply    (h) as (a) at 60 on inia19-t1-brain.nii.gz (mricron-data: a 0.5 mm
                                 macaque brain template, float, touching the scan's border)
  frame_ch2.nii.gz, frame_skull.nrrd, frame_ch2_oblique.nii.gz
                             a bright block at voxel (30, 50, 40) in each geometry
  inputs.json                what was written, with the volume each mesh belongs to

Every mesh is in world LPS millimetres exactly as refine-mesh (ITK) reads the volume, and is
tagged `comment SPACE=LPS`. The meshes are kept as the tools make them: no cleaning, no merging,
no re-orientation. For each one this prints points, triangles and what a quick edge count finds
(an independent CGAL check is tests/tools/cgal_mesh_check.cpp).

Usage: make_real_inputs.py OUTDIR [--ch2 PATH] [--cgal-data PATH]
"""
import argparse
import gzip
import json
import os
import sys
import tarfile

import numpy as np
import nibabel
import vtk
from vtk.util import numpy_support

CH2 = "/usr/share/mricron/templates/ch2.nii.gz"
CGAL_DATA = "/usr/share/doc/libcgal-dev/data.tar.gz"
SKULL_MEMBER = "data/images/skull_2.9.inr"
RAS_TO_LPS = np.diag([-1.0, -1.0, 1.0])


# --- volumes ----------------------------------------------------------------------------------

def read_inrimage(raw):
    """INRIMAGE-4: a text header of 256 bytes (or a multiple) '#INRIMAGE-4#{ ... ##}', then the
    voxels, x fastest. Returns (array [z, y, x], spacing (x, y, z), origin (x, y, z))."""
    if not raw.startswith(b"#INRIMAGE-4#{"):
        raise ValueError("not an INRIMAGE-4 file")
    end = raw.index(b"##}") + 4  # '##}\n'
    header_len = ((end + 255) // 256) * 256
    fields = {}
    for line in raw[:end].decode("ascii").splitlines():
        if "=" in line:
            k, v = line.split("=", 1)
            fields[k.strip()] = v.strip()
    nx, ny, nz = (int(fields[k]) for k in ("XDIM", "YDIM", "ZDIM"))
    if int(fields.get("VDIM", "1")) != 1:
        raise ValueError("only scalar INRIMAGE files")
    bits = int(fields["PIXSIZE"].split()[0])
    kind = fields["TYPE"]
    big = fields.get("CPU", "decm") in ("sun", "sgi")
    if kind == "float":
        dtype = {32: "f4", 64: "f8"}[bits]
    elif kind == "unsigned fixed":
        dtype = {8: "u1", 16: "u2", 32: "u4"}[bits]
    elif kind == "signed fixed":
        dtype = {8: "i1", 16: "i2", 32: "i4"}[bits]
    else:
        raise ValueError("INRIMAGE TYPE " + kind)
    dtype = np.dtype((">" if big else "<") + dtype)
    data = np.frombuffer(raw, dtype=dtype, count=nx * ny * nz, offset=header_len)
    spacing = tuple(float(fields.get(k, "1")) for k in ("VX", "VY", "VZ"))
    origin = tuple(float(fields.get(k, "0")) for k in ("XO", "YO", "ZO"))
    return data.reshape(nz, ny, nx), spacing, origin


def write_nrrd(path, zyx, spacing, origin):
    """A NRRD that ITK reads as LPS with the given spacing and origin, identity directions."""
    zyx = np.ascontiguousarray(zyx, dtype=zyx.dtype.newbyteorder("<"))
    kind = {"f4": "float", "f8": "double", "u1": "uchar", "i1": "char", "i2": "short",
            "u2": "ushort", "i4": "int", "u4": "uint"}[zyx.dtype.str[1:]]
    nz, ny, nx = zyx.shape
    sx, sy, sz = spacing
    header = (
        "NRRD0004\n"
        "# skull_2.9.inr of CGAL's data (libcgal-demo), converted by make_real_inputs.py\n"
        f"type: {kind}\n"
        "dimension: 3\n"
        "space: left-posterior-superior\n"
        f"sizes: {nx} {ny} {nz}\n"
        f"space directions: ({sx!r},0,0) (0,{sy!r},0) (0,0,{sz!r})\n"
        "kinds: domain domain domain\n"
        "endian: little\n"
        "encoding: gzip\n"
        f"space origin: ({origin[0]!r},{origin[1]!r},{origin[2]!r})\n"
        "\n")
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(gzip.compress(zyx.tobytes(), 6))


def image_data(xyz_major, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0)):
    """vtkImageData from an array indexed [z, y, x] (x fastest in memory, as VTK wants)."""
    zyx = np.ascontiguousarray(xyz_major)
    img = vtk.vtkImageData()
    img.SetDimensions(zyx.shape[2], zyx.shape[1], zyx.shape[0])
    img.SetSpacing(*spacing)
    img.SetOrigin(*origin)
    arr = numpy_support.numpy_to_vtk(zyx.ravel(), deep=True)
    arr.SetName("scalars")
    img.GetPointData().SetScalars(arr)
    return img


# --- meshes -----------------------------------------------------------------------------------

def transform_points(poly, matrix4):
    """Applies a 4x4 (index -> LPS) to the points of poly in place."""
    pts = numpy_support.vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64)
    out = pts @ matrix4[:3, :3].T + matrix4[:3, 3]
    poly.GetPoints().SetData(numpy_support.numpy_to_vtk(out.astype(np.float32), deep=True))
    return poly


def triangles_of(poly):
    """(points Nx3 float64, triangles Mx3 int64) of a polydata of triangles only."""
    pts = numpy_support.vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64)
    polys = poly.GetPolys()
    offsets = numpy_support.vtk_to_numpy(polys.GetOffsetsArray())
    conn = numpy_support.vtk_to_numpy(polys.GetConnectivityArray())
    sizes = np.diff(offsets)
    if poly.GetNumberOfStrips() or poly.GetNumberOfLines() or poly.GetNumberOfVerts():
        raise ValueError("expected triangles only")
    if len(sizes) and not np.all(sizes == 3):
        raise ValueError("expected triangles only, found polygons of %s corners" %
                         sorted(set(sizes.tolist())))
    return pts, conn.reshape(-1, 3).astype(np.int64)


def write_ply(path, points, tris, comments):
    """Binary little-endian PLY, float32 points, uchar/int faces, tagged SPACE=LPS."""
    points = np.asarray(points, dtype="<f4")
    tris = np.asarray(tris, dtype="<i4")
    header = ["ply", "format binary_little_endian 1.0", "comment SPACE=LPS"]
    header += ["comment " + c for c in comments]
    header += [f"element vertex {len(points)}", "property float x", "property float y",
               "property float z", f"element face {len(tris)}",
               "property list uchar int vertex_indices", "end_header"]
    faces = np.zeros(len(tris), dtype=[("n", "u1"), ("v", "<i4", (3,))])
    faces["n"] = 3
    faces["v"] = tris
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(points.tobytes())
        f.write(faces.tobytes())


def quick_check(points, tris):
    """Edge-use counts with numpy only: what a user would see before any CGAL tool."""
    tris = np.asarray(tris, dtype=np.int64)
    directed = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    und = np.sort(directed, axis=1)
    keys, inverse, counts = np.unique(und, axis=0, return_inverse=True, return_counts=True)
    forward = np.bincount(inverse.ravel(), weights=(directed[:, 0] < directed[:, 1]),
                          minlength=len(keys))
    used = np.unique(tris)
    _, dup_counts = np.unique(np.asarray(points)[used], axis=0, return_counts=True)
    p = np.asarray(points, dtype=np.float64)
    # Divergence theorem: > 0 when a closed surface's triangles face outwards.
    signed_volume = np.einsum("ij,ij->i", p[tris[:, 0]],
                              np.cross(p[tris[:, 1]], p[tris[:, 2]])).sum() / 6.0
    return {
        "points": int(len(points)),
        "triangles": int(len(tris)),
        "unused_points": int(len(points) - len(used)),
        "duplicate_points": int((dup_counts - 1).sum()),
        "boundary_edges": int((counts == 1).sum()),
        "non_manifold_edges": int((counts > 2).sum()),
        "inconsistent_edges": int(((counts == 2) & (forward != 1)).sum()),
        "euler": int(len(used) - len(keys) + len(tris)),
        "signed_volume_ml": round(float(signed_volume) / 1000.0, 3),
        "bounds_lps_mm": [[round(float(v), 2) for v in np.asarray(points)[used].min(0)],
                          [round(float(v), 2) for v in np.asarray(points)[used].max(0)]],
    }


def nifti_index_to_lps(path):
    """The voxel-index -> LPS 4x4 that ITK gives this NIfTI: nibabel's affine (index -> RAS)
    flipped to LPS. ch2 has qform_code 0 and sform_code 4, so both nibabel and ITK 5.2 take the
    sform; a file with both codes set and different transforms is refused here, since the two
    libraries need not agree on it. The frame case checks the result against refine-mesh."""
    img = nibabel.load(path)
    h = img.header
    if int(h["qform_code"]) > 0 and int(h["sform_code"]) > 0 and not np.allclose(
            h.get_qform(), h.get_sform(), atol=1e-4):
        raise ValueError(path + ": qform and sform differ; which one ITK uses is not checked")
    flip = np.diag([-1.0, -1.0, 1.0, 1.0])
    return img, flip @ img.affine


def rotation_z_then_x(z_degrees, x_degrees):
    """R_z(z) @ R_x(x), right-handed rotations."""
    cz, sz = np.cos(np.radians(z_degrees)), np.sin(np.radians(z_degrees))
    cx, sx = np.cos(np.radians(x_degrees)), np.sin(np.radians(x_degrees))
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return rz @ rx


def oblique_resample(img, ndimage):
    """img on a 2 x 2 x 3 mm grid turned 20 degrees about z and 10 about x (RAS), centred on the
    volume's centre (it cuts the neck obliquely); NIfTI int16 with qform = sform (code 1). Each
    new voxel is the mean of 3 x 3 x 3 linear samples spread over it, a box profile of its size,
    as thick slices integrate the signal, not a point sample of the 1 mm data."""
    data = np.asarray(img.dataobj).astype(np.float32)
    affine = img.affine
    shape = (100, 118, 68)
    axes = rotation_z_then_x(20, 10) @ np.diag([2.0, 2.0, 3.0])
    centre = affine[:3, :3] @ ((np.array(data.shape) - 1) / 2) + affine[:3, 3]
    new_affine = np.eye(4)
    new_affine[:3, :3] = axes
    new_affine[:3, 3] = centre - axes @ ((np.array(shape) - 1) / 2)
    index = np.indices(shape).reshape(3, -1).astype(np.float64)
    values = np.zeros(index.shape[1])
    offsets = (-1.0 / 3, 0.0, 1.0 / 3)
    for du in offsets:
        for dv in offsets:
            for dw in offsets:
                at = index + np.array([[du], [dv], [dw]])
                old_index = np.linalg.solve(
                    affine[:3, :3], axes @ at + (new_affine[:3, 3] - affine[:3, 3])[:, None])
                values += ndimage.map_coordinates(data, old_index, order=1, mode="constant",
                                                  cval=0.0)
    values = np.clip(np.rint(values / 27), 0, 255).astype(np.int16).reshape(shape)
    out = nibabel.Nifti1Image(values, new_affine)
    out.set_qform(new_affine, code=1)
    out.set_sform(new_affine, code=1)
    return out, np.diag([-1.0, -1.0, 1.0, 1.0]) @ new_affine


def marching_cubes(image, level):
    """vtkMarchingCubes at `level`, all components, raw (updated)."""
    mc = vtk.vtkMarchingCubes()
    mc.SetInputData(image)
    mc.SetValue(0, level)
    mc.ComputeNormalsOff()
    mc.ComputeGradientsOff()
    mc.ComputeScalarsOff()
    mc.Update()
    return mc


def slicer_smoothed(source):
    """3D Slicer's closed-surface smoothing (vtkClosedSurfaceConversion... / model maker) of
    `source`'s output: 20 iterations, pass band 10^(-4 * 0.5), no boundary/feature smoothing,
    non-manifold on (updated)."""
    sinc = vtk.vtkWindowedSincPolyDataFilter()
    sinc.SetInputConnection(source.GetOutputPort())
    sinc.SetNumberOfIterations(20)
    sinc.SetPassBand(10 ** (-4.0 * 0.5))
    sinc.BoundarySmoothingOff()
    sinc.FeatureEdgeSmoothingOff()
    sinc.NonManifoldSmoothingOn()
    sinc.NormalizeCoordinatesOn()
    sinc.Update()
    return sinc


def flying_edges_decimated(volume_ijk, index_to_lps, target_vertices, level=40):
    """What a VTK user makes of a head: vtkFlyingEdges3D at `level` in index space, the largest
    region, vtkCleanPolyData (defaults), vtkQuadricDecimation to about target_vertices,
    vtkTriangleFilter; in LPS. Also the largest region's own check, before cleaning."""
    fe = vtk.vtkFlyingEdges3D()
    fe.SetInputData(image_data(np.transpose(volume_ijk, (2, 1, 0))))
    fe.SetValue(0, level)
    fe.ComputeNormalsOff()
    fe.ComputeGradientsOff()
    fe.ComputeScalarsOff()
    conn = vtk.vtkPolyDataConnectivityFilter()
    conn.SetInputConnection(fe.GetOutputPort())
    conn.SetExtractionModeToLargestRegion()
    conn.Update()
    largest = transform_points(conn.GetOutput(), index_to_lps)
    raw_check = quick_check(*triangles_of(largest))
    # What a user does before decimating: vtkCleanPolyData with its defaults. Flying edges on
    # this uint8 volume at the integer level 40 puts several vertices on a voxel whose value is
    # exactly 40; vtkQuadricDecimation leaves such a mesh untouched, so they must be merged
    # (the triangles this collapses become lines and points, dropped below).
    clean = vtk.vtkCleanPolyData()
    clean.SetInputData(largest)
    clean.Update()
    dec = vtk.vtkQuadricDecimation()
    dec.SetInputConnection(clean.GetOutputPort())
    n = clean.GetOutput().GetNumberOfPolys()
    # A closed surface has about twice as many triangles as vertices.
    dec.SetTargetReduction(max(0.0, 1.0 - 2.0 * target_vertices / float(n)))
    tri = vtk.vtkTriangleFilter()
    tri.SetInputConnection(dec.GetOutputPort())
    tri.PassVertsOff()
    tri.PassLinesOff()
    tri.Update()
    return tri.GetOutput(), raw_check


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("outdir")
    ap.add_argument("--ch2", default=CH2)
    ap.add_argument("--cgal-data", default=CGAL_DATA)
    ap.add_argument("--target-vertices", type=int, default=4000)
    args = ap.parse_args()
    os.makedirs(args.outdir, exist_ok=True)
    out = lambda name: os.path.join(args.outdir, name)
    manifest = {"volumes": {}, "meshes": {}}

    def save(name, poly_or_arrays, volume, tool, comments=()):
        if isinstance(poly_or_arrays, tuple):
            pts, tris = poly_or_arrays
        else:
            pts, tris = triangles_of(poly_or_arrays)
        write_ply(out(name), pts, tris, [tool] + list(comments))
        check = quick_check(pts, tris)
        manifest["meshes"][name] = {"volume": volume, "tool": tool, "check": check}
        print(f"{name}: {check['points']} points, {check['triangles']} triangles; "
              f"boundary edges {check['boundary_edges']}, non-manifold edges "
              f"{check['non_manifold_edges']}, inconsistently oriented edges "
              f"{check['inconsistent_edges']}, duplicate points {check['duplicate_points']}, "
              f"unused points {check['unused_points']}, Euler {check['euler']}, signed volume "
              f"{check['signed_volume_ml']} ml; "
              f"LPS bounds {check['bounds_lps_mm']}")

    # ch2: 1 mm T1 head, uint8, RAS affine from the sform (qform_code 0, sform_code 4).
    ch2_img, ch2_to_lps = nifti_index_to_lps(args.ch2)
    ch2 = np.asarray(ch2_img.dataobj)  # [i, j, k]
    manifest["volumes"]["ch2"] = {"path": os.path.abspath(args.ch2),
                                  "index_to_lps": ch2_to_lps.tolist(),
                                  "shape_ijk": list(ch2.shape)}
    ch2_fe, raw_check = flying_edges_decimated(ch2, ch2_to_lps, args.target_vertices)
    save("ch2_flying_edges.ply", ch2_fe, "ch2",
         "vtkFlyingEdges3D 40, vtkPolyDataConnectivityFilter largest, vtkQuadricDecimation",
         ["largest component as flying edges wrote it: %(points)d points, %(triangles)d "
          "triangles, %(duplicate_points)d duplicate points, %(unused_points)d unused" %
          raw_check])
    print("  (before vtkCleanPolyData and decimation: %s)" % json.dumps(raw_check))
    # Another user's choice for the same head: level 30, about 3000 vertices (its caps at the
    # scan's border, crossings and holes differ from (a)'s).
    ch2_fe30, _ = flying_edges_decimated(ch2, ch2_to_lps, 3000, level=30)
    save("ch2_flying_edges_30.ply", ch2_fe30, "ch2",
         "vtkFlyingEdges3D 30, vtkPolyDataConnectivityFilter largest, vtkQuadricDecimation")
    # Coarser still: level 40 to about 2000 vertices, whose decimation leaves slits (holes whose
    # rims' two sides lie a fraction of an edge apart) that no patch closes: zipped
    # (hole_zipping.h).
    ch2_fe2000, _ = flying_edges_decimated(ch2, ch2_to_lps, 2000)
    save("ch2_flying_edges_2000.ply", ch2_fe2000, "ch2",
         "vtkFlyingEdges3D 40, vtkPolyDataConnectivityFilter largest, vtkQuadricDecimation")
    # Level 50, about 5000 vertices: the cut at the neck holds another object's cut (an island
    # in the head's loop, running its way round), so no ring-shaped cap fits; the island is
    # capped and the head's loop gets a lid over it (hole_filling.h).
    ch2_fe50, _ = flying_edges_decimated(ch2, ch2_to_lps, 5000, level=50)
    save("ch2_flying_edges_50.ply", ch2_fe50, "ch2",
         "vtkFlyingEdges3D 50, vtkPolyDataConnectivityFilter largest, vtkQuadricDecimation")

    # Brains, not heads: the same package's brain-extracted ch2 (a folded cortex, 1 mm) and a
    # 0.5 mm macaque template whose brain touches the scan's lower border, as a user meshes
    # them at a level between tissue and background.
    for key, path, level, mesh_name in (
            ("ch2bet", os.path.join(os.path.dirname(args.ch2), "ch2bet.nii.gz"), 60,
             "ch2bet_flying_edges.ply"),
            ("inia19", os.path.join(os.path.dirname(args.ch2), "inia19-t1-brain.nii.gz"), 60,
             "inia19_flying_edges.ply")):
        if not os.path.exists(path):
            print(f"{mesh_name}: skipped ({path} missing)")
            continue
        img, to_lps = nifti_index_to_lps(path)
        manifest["volumes"][key] = {"path": os.path.abspath(path), "index_to_lps": to_lps.tolist(),
                                    "shape_ijk": list(img.shape)}
        brain, _ = flying_edges_decimated(np.asarray(img.dataobj), to_lps, 4000, level=level)
        save(mesh_name, brain, key,
             f"vtkFlyingEdges3D {level}, vtkPolyDataConnectivityFilter largest, "
             "vtkQuadricDecimation")

    # ch2 as an oblique 2 x 2 x 3 mm acquisition of the same head would be: what clinical MR
    # gives (thick slices, a tilted slab), read through the qform and sform (both code 1).
    try:
        from scipy import ndimage
    except ImportError:
        ndimage = None
        print("ch2_oblique.nii.gz: skipped (python3-scipy missing)")
    if ndimage is not None:
        oblique, oblique_to_lps = oblique_resample(ch2_img, ndimage)
        nibabel.save(oblique, out("ch2_oblique.nii.gz"))
        manifest["volumes"]["ch2_oblique"] = {"path": os.path.abspath(out("ch2_oblique.nii.gz")),
                                              "index_to_lps": oblique_to_lps.tolist(),
                                              "shape_ijk": list(oblique.shape)}
        print(f"ch2_oblique.nii.gz: {oblique.shape} voxels of 2 x 2 x 3 mm")
        oblique_fe, _ = flying_edges_decimated(np.asarray(oblique.dataobj), oblique_to_lps,
                                               args.target_vertices)
        save("ch2_oblique_flying_edges.ply", oblique_fe, "ch2_oblique",
             "vtkFlyingEdges3D 40, vtkPolyDataConnectivityFilter largest, vtkQuadricDecimation")

    # Skull CT: INRIMAGE-4 out of CGAL's data tarball.
    with tarfile.open(args.cgal_data) as tar:
        raw = tar.extractfile(SKULL_MEMBER).read()
    skull, spacing, origin = read_inrimage(raw)
    write_nrrd(out("skull.nrrd"), skull, spacing, origin)
    skull_to_lps = np.eye(4)
    skull_to_lps[:3, :3] = np.diag(spacing)
    skull_to_lps[:3, 3] = origin
    manifest["volumes"]["skull"] = {"path": os.path.abspath(out("skull.nrrd")),
                                    "index_to_lps": skull_to_lps.tolist(),
                                    "shape_ijk": [skull.shape[2], skull.shape[1], skull.shape[0]],
                                    "threshold": 2.9}
    skull_vtk = image_data(skull.astype(np.float32), spacing, origin)  # LPS = VTK world here

    mc = marching_cubes(skull_vtk, 2.9)
    save("skull_mc.ply", mc.GetOutput(), "skull", "vtkMarchingCubes 2.9, all components, raw")
    save("skull_mc_sinc.ply", slicer_smoothed(mc).GetOutput(), "skull",
         "vtkMarchingCubes 2.9 + vtkWindowedSincPolyDataFilter (20 it., pass band 0.01)")
    # The same at 4.0: thinner walls, which Slicer's smoothing pushes through each other.
    save("skull_mc4_sinc.ply", slicer_smoothed(marching_cubes(skull_vtk, 4.0)).GetOutput(),
         "skull", "vtkMarchingCubes 4.0 + vtkWindowedSincPolyDataFilter (20 it., pass band 0.01)")

    labels = (skull >= 2.9).astype(np.uint8)
    write_nrrd(out("skull_labels.nrrd"), labels, spacing, origin)
    dmc = vtk.vtkDiscreteMarchingCubes()
    dmc.SetInputData(image_data(labels, spacing, origin))
    dmc.SetValue(0, 1)
    dmc.ComputeNormalsOff()
    dmc.ComputeGradientsOff()
    dmc.ComputeScalarsOff()
    dmc.Update()
    save("skull_discrete_mc.ply", dmc.GetOutput(), "skull",
         "vtkDiscreteMarchingCubes of label map skull >= 2.9")

    try:
        from skimage import measure
    except ImportError:
        print("skimage not installed: no skull_skimage.ply")
    else:
        # skimage indexes the array as given: pass it [x, y, z] with the spacing, so that its
        # vertices come out as (x, y, z) mm = LPS here (origin 0, identity directions).
        xyz = np.ascontiguousarray(np.transpose(skull, (2, 1, 0)), dtype=np.float32)
        verts, faces, _, _ = measure.marching_cubes(xyz, level=2.9, spacing=spacing)
        save("skull_skimage.ply", (verts + np.asarray(origin), faces), "skull",
             "skimage.measure.marching_cubes 2.9 (Lewiner), all components")

    # Frame checks: a bright block at a known voxel in each volume's own geometry (the ch2
    # header as it is, the skull NRRD header), with the LPS centre this script assumes. The
    # harness runs refine-mesh --init-threshold on them: its surface must be centred there.
    # ch2's head is nearly symmetric, so a left-right flip would not show in the real cases.
    block = (slice(25, 36), slice(45, 56), slice(35, 46))  # [i, j, k], centre (30, 50, 40)
    centre = np.array([30.0, 50.0, 40.0, 1.0])
    ch2_block = np.zeros(ch2.shape, np.uint8)
    ch2_block[block] = 200
    frame = nibabel.Nifti1Image(ch2_block, None, header=ch2_img.header.copy())
    frame.set_sform(ch2_img.get_sform(), code=int(ch2_img.header["sform_code"]))
    frame.set_qform(ch2_img.get_qform(), code=int(ch2_img.header["qform_code"]))
    nibabel.save(frame, out("frame_ch2.nii.gz"))
    skull_block = np.zeros(skull.shape, np.uint8)
    skull_block[tuple(reversed(block))] = 200  # skull arrays are [z, y, x]
    write_nrrd(out("frame_skull.nrrd"), skull_block, spacing, origin)
    manifest["frames"] = {
        "frame_ch2.nii.gz": {"like": "ch2", "threshold": 100,
                             "centre_lps": (ch2_to_lps @ centre)[:3].tolist()},
        "frame_skull.nrrd": {"like": "skull", "threshold": 100,
                             "centre_lps": (skull_to_lps @ centre)[:3].tolist()},
    }
    if "ch2_oblique" in manifest["volumes"]:
        # The oblique grid too: its direction matrix is no flip or permutation.
        oblique_img = nibabel.load(out("ch2_oblique.nii.gz"))
        oblique_block = np.zeros(oblique_img.shape, np.int16)
        oblique_block[block] = 200
        oblique_frame = nibabel.Nifti1Image(oblique_block, oblique_img.affine)
        oblique_frame.set_qform(oblique_img.affine, code=1)
        oblique_frame.set_sform(oblique_img.affine, code=1)
        nibabel.save(oblique_frame, out("frame_ch2_oblique.nii.gz"))
        oblique_to_lps = np.array(manifest["volumes"]["ch2_oblique"]["index_to_lps"])
        manifest["frames"]["frame_ch2_oblique.nii.gz"] = {
            "like": "ch2_oblique", "threshold": 100,
            "centre_lps": (oblique_to_lps @ centre)[:3].tolist()}
    for name, fr in manifest["frames"].items():
        print(f"{name}: block at voxel (30, 50, 40) = LPS {np.round(fr['centre_lps'], 3).tolist()}")

    with open(out("inputs.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
