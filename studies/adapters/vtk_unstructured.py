#!/usr/bin/python3
"""Render a vrquad tetrahedral scene with VTK 9.1's unstructured-grid volume mappers (external renderer protocol).

  /usr/bin/python3 vtk_unstructured.py --path raycast|zsweep|projected [--integrator auto|homogeneous|linear|partial|preintegration]
                                       SCENE.json MESH.vtu OUT.raw

SCENE.json's field is {"type": "tetrahedra", "file": "mesh.vtu", "array": NAME}; MESH.vtu is read by
VTK's own XML reader. OUT.raw: float32 little-endian RGBA, row 0 = top, column 0 = left; RGB
premultiplied emission, A = 1 - T. Exit 2: refused; exit 3: VTK failed.

What the adapter sets, and what it cannot:
  * the transfer functions as a user gives them: the opacity function's nodes at tau's own nodes
    (and the data range's ends), the colour's at C's; VTK's extinction is opacity / unit distance
    in every integrator, so the opacity values are tau * u with u = 1 / (2 tau_max) (values <= 1/2);
  * AutoAdjustSampleDistances off and ImageSampleDistance 1 (on, an interactive render is
    downsampled); the mappers' images are 8-bit RGBA (the ray-cast mapper's buffer, ZSweep's after its
    float one), which no setting changes: the window is read back in float (vtkFramebufferPass) and
    holds that 8-bit image. Projected tetrahedra blend in the float framebuffer directly;
  * the ray integrator, unless --integrator auto (VTK's choice: pre-integration for point data).
Nothing of VTK's is corrected: rays at pixel corners, 8-bit truncation, early termination at A >= 0.99.
"""
import json, os, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import Refusal, adapter_parser, colors, load_scene, run_adapter, tf_eval, tf_nodes, write_raw  # noqa: E402
from vtk_render import VtkFailure, apply_camera, camera_setup, read_gpu, vtk_view  # noqa: E402  (the grid adapter's camera and read-back)

INTEGRATORS = {"homogeneous": "vtkUnstructuredGridHomogeneousRayIntegrator", "linear": "vtkUnstructuredGridLinearRayIntegrator",
               "partial": "vtkUnstructuredGridPartialPreIntegration", "preintegration": "vtkUnstructuredGridPreIntegration"}
# A transfer function without nodes (sin, cos) is given on this many nodes over the data range.
SAMPLED_NODES = 1025


def check_scene(sc):
    field = sc.get("field", {})
    if field.get("type") != "tetrahedra": raise Refusal("only tetrahedral fields (a .vtu mesh) are rendered by VTK's unstructured mappers")
    eff = sc.get("effects", {})
    if any(eff.get(k) for k in ("early_termination", "quantize_bits", "jitter_start")):
        raise Refusal("effects are not modelled by VTK's unstructured mappers")
    if sc.get("shading") is not None: raise Refusal("shading: VTK's unstructured mappers do not shade")
    lo, hi, cam, W, H = vtk_view(sc)
    return field, lo, hi, cam, W, H


def nodes(tf, smin, smax):
    """Where VTK gets this transfer function's nodes: its own nodes in the data range and the range's ends."""
    x = tf_nodes(tf)
    if tf.get("type") in ("sin", "cos", "opacity", "piecewise_constant"): x = list(np.linspace(smin, smax, SAMPLED_NODES))
    return np.array(sorted({smin, smax} | {v for v in x if smin < v < smax}), float)


def build(sc, grid, path, integrator):
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction, vtkRenderer, vtkRenderWindow, vtkVolume, vtkVolumeProperty
    import vtkmodules.vtkRenderingVolume as rv
    import vtkmodules.vtkRenderingOpenGL2, vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401 (factories)

    field, lo, hi, cam, W, H = check_scene(sc)
    smin, smax = grid.GetPointData().GetScalars().GetRange()
    if smax <= smin: smax = smin + 1
    xs = nodes(sc.get("tau", {"type": "identity"}), smin, smax)
    tau = tf_eval(sc.get("tau", {"type": "identity"}), xs)
    if np.any(~np.isfinite(tau) | (tau < 0)): raise Refusal("tau < 0 or not finite on the data range")
    unit = 0.5 / max(float(tau.max()), 1e-300)
    otf = vtkPiecewiseFunction()
    for x, t in zip(xs, tau): otf.AddPoint(float(x), float(t * unit))
    ctf = vtkColorTransferFunction()
    cols = colors(sc)
    xc = np.array(sorted(set().union(*[set(nodes(c, smin, smax)) for c in cols])), float)
    rgb = [tf_eval(c, xc) for c in cols]
    if any(np.any((c < -1e-12) | (c > 1 + 1e-12)) for c in rgb): raise Refusal("emission outside [0, 1]: VTK's colours are 8-bit")
    for i, x in enumerate(xc): ctf.AddRGBPoint(float(x), *(float(np.clip(c[i], 0, 1)) for c in rgb))
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(otf); prop.SetColor(ctf); prop.SetScalarOpacityUnitDistance(unit)
    prop.SetInterpolationTypeToLinear(); prop.ShadeOff()

    if path == "projected":
        mapper = rv.vtkProjectedTetrahedraMapper()
    else:
        mapper = rv.vtkUnstructuredGridVolumeRayCastMapper() if path == "raycast" else rv.vtkUnstructuredGridVolumeZSweepMapper()
        mapper.SetAutoAdjustSampleDistances(0); mapper.SetImageSampleDistance(1)
        if integrator != "auto": mapper.SetRayIntegrator(getattr(rv, INTEGRATORS[integrator])())
    mapper.SetInputData(grid)
    volume = vtkVolume(); volume.SetMapper(mapper); volume.SetProperty(prop)
    ren = vtkRenderer(); ren.AddVolume(volume); ren.SetBackground(0, 0, 0); ren.SetBackgroundAlpha(0)
    win = vtkRenderWindow(); win.SetOffScreenRendering(1); win.SetMultiSamples(0); win.SetSize(W, H); win.AddRenderer(ren)
    view = camera_setup(cam, lo, hi, 0.01 * float(np.linalg.norm(hi - lo)))
    apply_camera(ren.GetActiveCamera(), view)
    return win, ren, mapper, view["flip"], W, H


def prepare(args):
    sc = load_scene(args.scene)
    field, lo, hi, cam, W, H = check_scene(sc)
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
    from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
    log = vtkStringOutputWindow(); vtkOutputWindow.SetInstance(log)
    if not os.path.exists(args.volume): raise Refusal(f"no mesh file {args.volume}")
    reader = vtkXMLUnstructuredGridReader(); reader.SetFileName(args.volume); reader.Update()
    grid = reader.GetOutput()
    if "ERROR" in log.GetOutput() or grid.GetNumberOfCells() == 0: raise Refusal(f"VTK cannot read the mesh: {log.GetOutput().strip()}")
    array = field.get("array")
    if not array or grid.GetPointData().GetArray(array) is None: raise Refusal(f"the mesh has no point array {array!r}")
    grid.GetPointData().SetActiveScalars(array)
    types = {grid.GetCellType(i) for i in range(grid.GetNumberOfCells())}
    if types != {10}: raise Refusal(f"cells other than tetrahedra (VTK types {sorted(types)}): run vtkDataSetTriangleFilter first")
    camera_setup(cam, lo, hi, 0.01 * float(np.linalg.norm(hi - lo)))
    return sc, grid


def render(args, sc, grid):
    from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow, vtkVersion
    from vtkmodules.vtkRenderingOpenGL2 import vtkFramebufferPass, vtkRenderStepsPass, vtkTextureObject
    log = vtkStringOutputWindow(); vtkOutputWindow.SetInstance(log)
    win, ren, mapper, flip, W, H = build(sc, grid, args.path, args.integrator)
    # Read back in float: the mappers' 8-bit images as they are, projected tetrahedra's blending unrounded.
    win.SetStencilCapable(0)
    fbpass = vtkFramebufferPass(); fbpass.SetDelegatePass(vtkRenderStepsPass())
    fbpass.SetColorFormat(vtkTextureObject.Float32); fbpass.SetDepthFormat(vtkTextureObject.Fixed32)
    ren.SetPass(fbpass)
    times = []
    for _ in range(1 + args.timed):
        t0 = time.perf_counter(); win.Render(); win.WaitForCompletion(); times.append(time.perf_counter() - t0)
    img = read_gpu(win, fbpass, W, H)
    messages = log.GetOutput().strip()
    if messages: print(messages, file=sys.stderr)
    if "ERROR" in messages: raise VtkFailure("VTK reported errors (above)")
    img = img[::-1]
    if flip: img = img[:, ::-1]
    write_raw(args.out, img)
    integrator = args.integrator
    if args.path != "projected" and mapper.GetRayIntegrator() is not None: integrator = mapper.GetRayIntegrator().GetClassName()
    print(json.dumps({"path": args.path, "class": mapper.GetClassName(), "integrator": integrator, "render_seconds": min(times[1:]),
                      "first_render_seconds": times[0], "width": W, "height": H, "vtk": vtkVersion.GetVTKVersion()}))


def main():
    p = adapter_parser(__doc__)
    p.add_argument("--path", choices=("raycast", "zsweep", "projected"), required=True)
    p.add_argument("--integrator", choices=("auto",) + tuple(INTEGRATORS), default="auto")
    run_adapter("vtk_unstructured", "VTK", p, prepare, render)


if __name__ == "__main__":
    served(main, x_server=True, warm=["vtkmodules.vtkCommonDataModel", "vtkmodules.vtkRenderingCore", "vtkmodules.vtkRenderingVolume",
                                      "vtkmodules.vtkRenderingOpenGL2", "vtkmodules.vtkRenderingVolumeOpenGL2", "vtkmodules.vtkIOXML"])
