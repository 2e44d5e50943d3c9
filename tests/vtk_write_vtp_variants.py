#!/usr/bin/python3
"""Writes a legacy .vtk mesh again as VTK XML PolyData in every encoding vtkXMLPolyDataWriter
has (python3-vtk9): ascii, inline binary and appended raw or base64, each uncompressed and
zlib-compressed, with UInt32 and UInt64 headers; as triangle strips; and with a vertex cell,
a line cell and 3D Slicer's SPACE field array (RAS). Prints the files written, one a line."""
import sys

import vtk

source, out_dir = sys.argv[1], sys.argv[2]
reader = vtk.vtkPolyDataReader()
reader.SetFileName(source)
reader.Update()
poly = reader.GetOutput()
written = []


def write(data, name, mode, zlib, header64, raw=False):
    w = vtk.vtkXMLPolyDataWriter()
    w.SetInputData(data)
    w.SetFileName(f"{out_dir}/{name}.vtp")
    w.SetDataMode(mode)
    if zlib:
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    if mode == vtk.vtkXMLWriter.Appended:
        w.SetEncodeAppendedData(0 if raw else 1)
    if not w.Write():
        sys.exit(f"vtkXMLPolyDataWriter failed on {name}")
    written.append(f"{out_dir}/{name}.vtp")


write(poly, "ascii", vtk.vtkXMLWriter.Ascii, False, False)
for zlib in (False, True):
    for header64 in (False, True):
        tag = f"{'zlib' if zlib else 'none'}_{64 if header64 else 32}"
        write(poly, f"binary_{tag}", vtk.vtkXMLWriter.Binary, zlib, header64)
        write(poly, f"appended_base64_{tag}", vtk.vtkXMLWriter.Appended, zlib, header64)
        write(poly, f"appended_raw_{tag}", vtk.vtkXMLWriter.Appended, zlib, header64, raw=True)

stripper = vtk.vtkStripper()
stripper.SetInputData(poly)
stripper.Update()
write(stripper.GetOutput(), "strips", vtk.vtkXMLWriter.Appended, True, False, raw=True)

# What a Slicer model can hold besides its triangles: a vertex, a line, its SPACE tag.
extra = vtk.vtkPolyData()
extra.DeepCopy(poly)
verts = vtk.vtkCellArray()
verts.InsertNextCell(1)
verts.InsertCellPoint(0)
extra.SetVerts(verts)
lines = vtk.vtkCellArray()
lines.InsertNextCell(2)
lines.InsertCellPoint(0)
lines.InsertCellPoint(1)
extra.SetLines(lines)
space = vtk.vtkStringArray()
space.SetName("SPACE")
space.InsertNextValue("RAS")
extra.GetFieldData().AddArray(space)
write(extra, "slicer_ras", vtk.vtkXMLWriter.Appended, True, False, raw=True)
print("\n".join(written))
