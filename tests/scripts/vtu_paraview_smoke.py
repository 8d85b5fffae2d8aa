#!/usr/bin/env python3
"""Smoke test: VTK's own reader opens a field file the main job writes (compressed binary VTU) and finds its
arrays. Exits 77 (CTest: skipped) where the vtk Python module is absent."""
import sys
try:
    import vtk
except ImportError:
    print("vtk Python module not available: skipped")
    sys.exit(77)
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
g = r.GetOutput()
assert g.GetNumberOfPoints() > 0 and g.GetNumberOfCells() > 0, "empty grid"
for name in ("displacement_mm", "von_mises_MPa"):
    assert g.GetPointData().GetArray(name) is not None, name + " missing"
print("read", g.GetNumberOfPoints(), "points,", g.GetNumberOfCells(), "cells")
