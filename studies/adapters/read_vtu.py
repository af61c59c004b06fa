#!/usr/bin/python3
"""Read a VTK unstructured grid with VTK's own readers, for vrquad: .vtu (XML, any encoding VTK
writes) or .vtk (legacy, as TetGen's -k and Gmsh write).

  /usr/bin/python3 read_vtu.py MESH.vtu|MESH.vtk ARRAY OUTDIR

ARRAY "" reads the geometry alone (values.f64 is then zeros), for a mesh whose values the caller
samples itself.
Writes OUTDIR/points.f64 (x y z per point), OUTDIR/tets.i64 (four point indices per tetrahedron,
VTK's order), OUTDIR/values.f64 (the point array ARRAY) as little-endian raw arrays, and
OUTDIR/mesh.json with the counts and what was done. 3-D cells other than tetrahedra are cut into
tetrahedra first (vtkDataSetTriangleFilter, as VTK's unstructured ray caster asks); a mesh with
0-, 1- or 2-D cells is refused (the filter would drop them without a word). The mesh is not checked here: vrquad's Tetrahedra refuses inverted, degenerate and
non-manifold ones, naming them. Exit 2 with "read_vtu: refused: REASON" on stderr for a file
VTK cannot read or an array it lacks.
"""
import json, os, sys


def refuse(why):
    print(f"read_vtu: refused: {why}", file=sys.stderr)
    sys.exit(2)


def main():
    if len(sys.argv) != 4: print(__doc__, file=sys.stderr); sys.exit(2)
    path, array, out = sys.argv[1:]
    if not os.path.isfile(path): refuse(f"no such file {path}")
    import numpy as np
    from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
    from vtkmodules.util.numpy_support import vtk_to_numpy
    log = vtkStringOutputWindow(); vtkOutputWindow.SetInstance(log)
    if path.endswith(".vtk"):
        from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader as Reader
    else:
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader as Reader
    reader = Reader(); reader.SetFileName(path); reader.Update()
    grid = reader.GetOutput()
    if "ERROR" in log.GetOutput() or grid is None or grid.GetNumberOfPoints() == 0:
        refuse(f"VTK cannot read {path} as an unstructured grid: {log.GetOutput().strip()[:400]}")
    values = grid.GetPointData().GetArray(array) if array else None
    if array and values is None:
        names = [grid.GetPointData().GetArrayName(i) for i in range(grid.GetPointData().GetNumberOfArrays())]
        refuse(f"{path} has no point array {array!r} (its point arrays: {names})")
    if values is not None and values.GetNumberOfComponents() != 1: refuse(f"the point array {array!r} has {values.GetNumberOfComponents()} components, not 1")
    types = {grid.GetCellType(i) for i in range(grid.GetNumberOfCells())}
    from vtkmodules.vtkCommonDataModel import vtkGenericCell
    cell = vtkGenericCell()
    def dimension(t): cell.SetCellType(t); return cell.GetCellDimension()  # noqa: E306
    flat = sorted(t for t in types if dimension(t) < 3)
    if flat: refuse(f"{path} holds cells of fewer than 3 dimensions (VTK cell types {flat}): a volume mesh has 3-D cells only")
    triangulated = False
    if types - {10}:
        from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
        f = vtkDataSetTriangleFilter(); f.SetInputData(grid); f.TetrahedraOnlyOn(); f.Update()
        grid, triangulated = f.GetOutput(), True
        values = grid.GetPointData().GetArray(array) if array else None
        if grid.GetNumberOfCells() == 0: refuse(f"no 3-D cells in {path} (VTK cell types {sorted(types)})")
    cells = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).astype("<i8")
    offsets = vtk_to_numpy(grid.GetCells().GetOffsetsArray())
    if not np.all(np.diff(offsets) == 4): refuse("cells other than tetrahedra remain after triangulation")
    os.makedirs(out, exist_ok=True)
    vtk_to_numpy(grid.GetPoints().GetData()).astype("<f8").tofile(os.path.join(out, "points.f64"))
    cells.tofile(os.path.join(out, "tets.i64"))
    (vtk_to_numpy(values).astype("<f8") if values is not None else np.zeros(grid.GetNumberOfPoints(), "<f8")).tofile(
        os.path.join(out, "values.f64"))
    with open(os.path.join(out, "mesh.json"), "w") as f:
        json.dump({"points": grid.GetNumberOfPoints(), "tets": grid.GetNumberOfCells(), "cell_types": sorted(types),
                   "triangulated": triangulated}, f)


if __name__ == "__main__":
    main()
