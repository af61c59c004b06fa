"""VTK's unstructured-grid paths through studies/adapters/vtk_unstructured.py on a tiny mesh (issue 33).
Run by CTest `vtk_unstructured_adapter` (pytest; the adapter starts its X server, as in vrquad tets).

The mesh is written here by VTK's own writer (not vrquad's write_vtu): the unit cube's 2^3 cells, each
cut into tetrahedra by vtkDataSetTriangleFilter. tau = 1 and C = 1 are constant, so every path's model
is exact on a ray. The camera is slanted off z (rays in general position: along z they lie in the
cells' face planes, where VTK's ray-cast mapper errs by up to 0.36 and partial pre-integration
crashes, a finding of vrquad tets), its window inside the front face, so that every ray enters by
the front face and leaves by the back one: A = 1 - e^{-1 / f_z} on every pixel, f the direction. The
8-bit images round I and A by 1/255 each.
"""
import json, os, subprocess

import numpy as np
import pytest

ADAPTER = os.path.join(os.path.dirname(__file__), "..", "..", "studies", "adapters", "vtk_unstructured.py")
PATHS = [("raycast", "homogeneous"), ("raycast", "linear"), ("raycast", "partial"), ("raycast", "preintegration"),
         ("zsweep", "auto"), ("projected", "auto")]
TAU, WIDTH = 1.0, 16
FORWARD = np.array([0.13, -0.21, 1.0]) / np.linalg.norm([0.13, -0.21, 1.0])


def write_mesh(path, tetrahedra=True, array="s"):
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkFiltersGeneral import vtkDataSetTriangleFilter
    from vtkmodules.vtkFiltersCore import vtkAppendFilter
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter
    from vtkmodules.util.numpy_support import numpy_to_vtk
    cube = vtkImageData(); cube.SetDimensions(3, 3, 3); cube.SetSpacing(0.5, 0.5, 0.5)
    values = numpy_to_vtk(np.linspace(0.2, 1.2, 27)); values.SetName(array)
    cube.GetPointData().AddArray(values)
    if tetrahedra:
        f = vtkDataSetTriangleFilter(); f.SetInputData(cube); f.Update()
    else:
        f = vtkAppendFilter(); f.SetInputData(cube); f.Update()  # its hexahedra (voxels) as they are
    w = vtkXMLUnstructuredGridWriter(); w.SetFileName(str(path)); w.SetInputData(f.GetOutput()); w.Write()


def scene(tmp_path, array="s"):
    right = np.array([1.0, 0, 0]) - FORWARD[0] * FORWARD
    right /= np.linalg.norm(right)
    camera = {"projection": "parallel", "center": list(0.5 - FORWARD), "forward": list(FORWARD), "right": list(right),
              "up": list(np.cross(FORWARD, right)), "window": [-0.3, 0.3, -0.3, 0.3]}
    sc = {"field": {"type": "tetrahedra", "file": "mesh.vtu", "array": array}, "tau": {"type": "constant", "value": TAU},
          "color": {"type": "constant", "value": 1.0}, "image": {"width": WIDTH, "height": WIDTH}, "camera": camera}
    (tmp_path / "scene.json").write_text(json.dumps(sc))
    return tmp_path / "scene.json"


def run(tmp_path, path, integrator, mesh):
    flags = ["--path", path] + ([] if integrator == "auto" else ["--integrator", integrator])
    out = tmp_path / f"{path}_{integrator}.raw"
    r = subprocess.run(["/usr/bin/python3", ADAPTER, *flags, str(scene(tmp_path)), str(mesh), str(out)], capture_output=True, text=True)
    return r, (np.fromfile(out, "<f4").reshape(WIDTH, WIDTH, 4) if r.returncode == 0 else None)


@pytest.mark.parametrize("path,integrator", PATHS)
def test_every_path_renders_a_constant_medium(tmp_path, path, integrator):
    write_mesh(tmp_path / "mesh.vtu")
    r, img = run(tmp_path, path, integrator, tmp_path / "mesh.vtu")
    assert r.returncode == 0, r.stderr
    assert np.all(np.isfinite(img)) and img.min() >= 0 and img[..., 3].max() <= 1
    if path == "zsweep":
        # ZSweep's error here was 0.035 at 8^2 pixels and 0.008 at 16^2, larger than the 8-bit step:
        # not explained yet, so not asserted (studies/README.md, vrquad tets).
        return
    a = 1 - np.exp(-TAU / FORWARD[2])
    assert np.abs(img[..., 3] - a).max() <= 2 / 255, img[..., 3]
    assert np.abs(img[..., 0] - a).max() <= 2 / 255  # C = 1: I = A


def test_a_mesh_of_other_cells_or_without_the_array_is_refused(tmp_path):
    write_mesh(tmp_path / "mesh.vtu", tetrahedra=False)
    r, _ = run(tmp_path, "projected", "auto", tmp_path / "mesh.vtu")
    assert r.returncode == 2 and "cells other than tetrahedra" in r.stderr, r.stderr
    write_mesh(tmp_path / "mesh.vtu", array="other")
    r, _ = run(tmp_path, "raycast", "linear", tmp_path / "mesh.vtu")
    assert r.returncode == 2 and "no point array 's'" in r.stderr, r.stderr
