#!/usr/bin/python3
"""Reads a mesh file with VTK's own readers (python3-vtk9) and prints what VTK sees as JSON:
point and cell counts, the first point, point/cell array names, per point array its NaN count
and the median of its other values, and the SPACE tag where the format carries one in VTK's
terms (VTP field data). An independent check of our writers."""
import json
import sys

import math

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
point_data = poly.GetPointData()
stats = {}
for i in range(point_data.GetNumberOfArrays()):
    array = point_data.GetArray(i)
    values = [array.GetValue(k) for k in range(array.GetNumberOfTuples())]
    finite = sorted(v for v in values if not math.isnan(v))
    stats[point_data.GetArrayName(i)] = {
        "nan": len(values) - len(finite),
        "median": finite[len(finite) // 2] if finite else None,
    }
out["point_array_stats"] = stats
field = poly.GetFieldData().GetAbstractArray("SPACE")
if field is not None:
    out["space"] = field.GetValue(0)
if ext == "vtk":
    out["header"] = reader.GetHeader()
print(json.dumps(out))
