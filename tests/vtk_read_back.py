#!/usr/bin/python3
"""Reads a mesh file with VTK's own readers (python3-vtk9) and prints what VTK sees as JSON:
point and cell counts, the first point, point/cell array names, and the SPACE tag where the
format carries one in VTK's terms (VTP field data). An independent check of our writers."""
import json
import sys

import vtk

path = sys.argv[1]
ext = path.rsplit(".", 1)[-1].lower()
reader = {
    "vtk": vtk.vtkPolyDataReader,
    "vtp": vtk.vtkXMLPolyDataReader,
    "ply": vtk.vtkPLYReader,
    "stl": vtk.vtkSTLReader,
    "obj": vtk.vtkOBJReader,
}[ext]()
reader.SetFileName(path)
reader.Update()
poly = reader.GetOutput()
out = {
    "points": poly.GetNumberOfPoints(),
    "cells": poly.GetNumberOfCells(),
    "first_point": list(poly.GetPoint(0)) if poly.GetNumberOfPoints() else None,
    "point_arrays": [poly.GetPointData().GetArrayName(i)
                     for i in range(poly.GetPointData().GetNumberOfArrays())],
    "cell_arrays": [poly.GetCellData().GetArrayName(i)
                    for i in range(poly.GetCellData().GetNumberOfArrays())],
}
field = poly.GetFieldData().GetAbstractArray("SPACE")
if field is not None:
    out["space"] = field.GetValue(0)
if ext == "vtk":
    out["header"] = reader.GetHeader()
print(json.dumps(out))
