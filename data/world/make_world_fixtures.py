#!/usr/bin/python3
"""Writes the world-space fixtures of tests/test_world_space.cpp with writers that share no
code with refine-mesh or ITK: nibabel (NIfTI) and VTK 9 (NIfTI, MetaImage, legacy polydata).

Every volume is 5 x 4 x 3 float32 voxels, 0 except voxel (i, j, k) = (3, 1, 2), which is 100.
The test states where each file puts that voxel in the world, computed by hand from the
affine below and each format's convention (NIfTI: RAS; MetaImage: LPS, as ITK reads it).

    /usr/bin/python3 data/world/make_world_fixtures.py data/world
"""
import math
import os
import sys

import nibabel as nib
import numpy as np
import vtk
from vtk.util import numpy_support

SIZE = (5, 4, 3)
BRIGHT = (3, 1, 2)

# RAS affine A: voxel axis i runs anterior (+y) 0.7 mm, j runs left (-x) 1.3 mm, k superior
# 2.5 mm; voxel (0, 0, 0) at RAS (10, -20, 30). An axis permutation and a flip, so that an
# axis-order or LPS/RAS mistake moves the bright voxel.
A = np.array([[0, -1.3, 0, 10], [0.7, 0, 0, -20], [0, 0, 2.5, 30], [0, 0, 0, 1]])

# RAS affine B, a qform alone: rotated 30 degrees about z, k flipped (qfac -1), voxel
# (0, 0, 0) at RAS (-5, 7, 12).
c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
B = np.array([[c * 0.7, -s * 1.3, 0, -5], [s * 0.7, c * 1.3, 0, 7], [0, 0, -2.5, 12],
              [0, 0, 0, 1]])


def voxels():
    a = np.zeros(SIZE, np.float32)  # nibabel's order: a[i, j, k]
    a[BRIGHT] = 100
    return a


def vtk_image(spacing, origin):
    im = vtk.vtkImageData()
    im.SetDimensions(*SIZE)
    im.SetSpacing(*spacing)
    im.SetOrigin(*origin)
    # VTK's point order runs i fastest: the transpose of nibabel's array, flattened.
    flat = np.ascontiguousarray(voxels().transpose(2, 1, 0)).ravel()
    im.GetPointData().SetScalars(
        numpy_support.numpy_to_vtk(flat, deep=1, array_type=vtk.VTK_FLOAT))
    return im


def main(out):
    os.makedirs(out, exist_ok=True)
    img = nib.Nifti1Image(voxels(), None)
    img.set_sform(A, code=1)
    img.set_qform(A, code=1)
    nib.save(img, os.path.join(out, "nibabel_sform.nii"))

    img = nib.Nifti1Image(voxels(), None)
    img.set_qform(B, code=1)
    img.set_sform(None, code=0)
    nib.save(img, os.path.join(out, "nibabel_qform.nii"))

    # VTK's NIfTI writer: the qform/sform map the image's (origin 0) coordinates to RAS, so
    # the matrix is A's rotation with the spacing kept on the image.
    im = vtk_image((0.7, 1.3, 2.5), (0, 0, 0))
    q = vtk.vtkMatrix4x4()
    rotation = A[:3, :3] / np.array([0.7, 1.3, 2.5])
    for r in range(3):
        for col in range(3):
            q.SetElement(r, col, rotation[r, col])
        q.SetElement(r, 3, A[r, 3])
    w = vtk.vtkNIFTIImageWriter()
    w.SetInputData(im)
    w.SetQFormMatrix(q)
    w.SetSFormMatrix(q)
    w.SetFileName(os.path.join(out, "vtk_nifti.nii"))
    w.Write()

    # VTK's MetaImage writer keeps origin and spacing (it writes an identity TransformMatrix
    # whatever the image's direction): voxel (i, j, k) at Offset + spacing * index.
    w = vtk.vtkMetaImageWriter()
    w.SetInputData(vtk_image((0.5, 0.25, 2.0), (-3, 4, 50)))
    w.SetCompression(False)
    w.SetFileName(os.path.join(out, "vtk_image.mha"))
    w.Write()

    # A sphere of radius 2 around the bright voxel of nibabel_sform.nii, in RAS (A times the
    # index), tagged SPACE=RAS on the header line as 3D Slicer tags its legacy VTK files.
    centre = A @ np.array([*BRIGHT, 1.0])
    sphere = vtk.vtkSphereSource()
    sphere.SetCenter(*centre[:3])
    sphere.SetRadius(2)
    sphere.SetThetaResolution(8)
    sphere.SetPhiResolution(6)
    w = vtk.vtkPolyDataWriter()
    w.SetInputConnection(sphere.GetOutputPort())
    w.SetHeader("sphere around voxel (3,1,2) of nibabel_sform.nii SPACE=RAS")
    w.SetFileName(os.path.join(out, "vtk_sphere_ras.vtk"))
    w.Write()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__)))
