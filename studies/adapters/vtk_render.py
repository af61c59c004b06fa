#!/usr/bin/python3
"""Render a vrquad scene with VTK 9.1's volume mappers (external renderer protocol).

  /usr/bin/python3 vtk_render.py --mapper fp|gpu SCENE.json VOLUME.nrrd OUT.raw

OUT.raw: float32 little-endian RGBA, row 0 = top (v_hi), column 0 = left (u_lo); RGB premultiplied
emission, A = 1 - T. One JSON line on stdout. Exit 2: the scene asks for something VTK cannot do;
exit 3: VTK failed. Both mappers composite sum C_i a_i T_i with a_i = 1 - exp(-tau_i d).

What VTK itself does is left visible, not corrected: the FP mapper drops rays within a pixel of
the volume's silhouette, trims 0.01 voxel off every face, composites in 15-bit fixed point; the
GPU mapper's first sample is entry + d, its lookup tables are stretched by half a texel.
"""
import ctypes, json, math, os, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":  # a render the adapter's shared process takes ends here, before numpy is imported
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import Refusal, adapter_parser, fill_vtk_tables, load_scene, read_nrrd, run_adapter, tf_eval  # noqa: E402  (the shared protocol, next to this file)

# Transfer-function nodes over the data range. The GPU mapper sizes its lookup textures from the
# node spacing (power of two, at most the GL texture limit, 16384 on llvmpipe) and looks them up
# half a texel off, stretching the TF by 1/(N-1) about the range centre: many nodes shrink that.
TF_POINTS = 16384  # 16383 intervals: VTK asks for a 16384-texel table (16385 would ask 32768)


class VtkFailure(Exception):
    """VTK reported an error or produced no usable image (exit 3)."""


# ---------------------------------------------------------------- scene pieces

def check_scene(sc, jitters=False, centering="node"):
    """Refuse what VTK cannot honour; return (box lo, hi, camera dict, W, H, step). jitters: the
    renderer jitters its ray starts whatever it is asked (vtk.js), so a scene's jitter_start is its;
    centering: the grids it renders (vtk.js's volume spans the cells around its samples)."""
    field = sc.get("field", {})
    if field.get("type") != "grid": raise Refusal("only grid fields can be handed to VTK")
    if field.get("centering", "node") != centering:
        raise Refusal("cell-centred grids: VTK image data is node-centred (the half cell at each face would be lost)"
                      if centering == "node" else
                      "node-centred grids: vtk.js's volume spans half a voxel past the outer samples (VolumeMapper.js: "
                      "its box is dimensions x spacing from the spatial extent's corner), so its grids are cell-centred")
    eff = sc.get("effects", {})
    if eff.get("early_termination", 0) > 0 or eff.get("quantize_bits", 0) > 0 or (eff.get("jitter_start", False) and not jitters):
        raise Refusal("effects (early_termination / quantize_bits / jitter_start) are not modelled in VTK")
    if sc.get("exact_rays", False): raise Refusal("exact_rays cannot be rendered by VTK")
    sh = sc.get("shading")
    if sh is not None:
        if not sh.get("normalize", True):
            raise Refusal("shading with an unnormalized gradient: VTK's volume shading always normalizes")
        known = {"ambient", "diffuse", "specular", "shininess", "light", "normalize", "two_sided", "gradient", "offset"}
        if set(sh) - known: raise Refusal(f"shading keys VTK has no counterpart for: {sorted(set(sh) - known)}")
    known = {"field", "box", "tau", "color", "camera", "image", "step", "rules", "compositing", "effects", "shading",
             "exact_rays", "seed", "threads"}
    if set(sc) - known: raise Refusal(f"scene keys this adapter does not know: {sorted(set(sc) - known)}")
    lo, hi, cam, W, H = vtk_view(sc)
    d = float(sc.get("step", 0.01))
    if not d > 0: raise Refusal("step must be > 0")
    return lo, hi, cam, W, H, d


def vtk_view(sc):
    """The box, the camera (defaults filled in), W and H, refusing what a VTK camera cannot be."""
    box = sc.get("box", {})
    lo, hi = np.array(box.get("lo", [0, 0, 0]), float), np.array(box.get("hi", [1, 1, 1]), float)
    cam = {"projection": "parallel", "center": [0, 0, 0], "right": [1, 0, 0], "up": [0, 1, 0],
           "forward": [0, 0, 1], "window": [0, 1, 0, 1], "focal": 1.0}
    cam.update(sc.get("camera", {}))
    W = int(sc["image"]["width"]); H = int(sc["image"].get("height", W))
    ulo, uhi, vlo, vhi = cam["window"]
    if abs((uhi - ulo) / W - (vhi - vlo) / H) > 1e-9 * (vhi - vlo) / H:
        raise Refusal("non-square pixels: VTK's projection has one scale for both axes")
    if cam["projection"] == "perspective" and (abs(ulo + uhi) > 1e-9 or abs(vlo + vhi) > 1e-9):
        raise Refusal("off-centre perspective window: VTK's view angle frustum is centred on the view axis")
    return lo, hi, cam, W, H


def tables(sc, vol, d):
    """Transfer-function nodes over the data range (both mappers build their tables there only).

    VTK's opacity is per ScalarOpacityUnitDistance u, corrected as 1-(1-alpha)^(d/u) but only where
    alpha > 1e-4 (smaller ones are used uncorrected!). The adapter sets u = d: the factor is 1 and
    the per-sample opacity is exactly alpha = 1 - exp(-tau d) for every tau.
    """
    smin, smax = float(vol.min()), float(vol.max())
    if smax <= smin: smin, smax = smin - 0.5, smax + 0.5
    s = np.linspace(smin, smax, TF_POINTS)
    tau = tf_eval(sc.get("tau", {"type": "identity"}), s)
    col = sc.get("color", {"type": "constant", "value": 1})
    rgb = [tf_eval(col[c], s) for c in "rgb"] if any(c in col for c in "rgb") else [tf_eval(col, s)] * 3
    if np.any(np.isnan(tau) | (tau < 0)): raise Refusal("tau < 0 somewhere on the data range")
    if any(np.any(np.isnan(c) | (c < -1e-12) | (c > 1 + 1e-12)) for c in rgb):
        raise Refusal("emission outside [0, 1]: VTK's colour tables (15-bit fixed point in FP) cannot hold it")
    return s, -np.expm1(-tau * d), [np.clip(c, 0, 1) for c in rgb]


# ---------------------------------------------------------------- VTK pipeline

def build(sc, vol, kind, jitter=False):
    from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer, vtkRenderWindow,
                                             vtkVolume, vtkVolumeProperty)
    from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper, vtkGPUVolumeRayCastMapper
    import vtkmodules.vtkRenderingOpenGL2, vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401 (factories)
    from vtkmodules.util.numpy_support import numpy_to_vtk

    lo, hi, cam, W, H, d = check_scene(sc, jitters=jitter)
    s, alpha, rgb = tables(sc, vol, d)
    nz, ny, nx = vol.shape
    img = vtkImageData()
    img.SetDimensions(nx, ny, nz); img.SetOrigin(*lo)
    img.SetSpacing(*((hi - lo) / (np.array([nx, ny, nz]) - 1)))
    img.GetPointData().SetScalars(numpy_to_vtk(vol.ravel(), deep=1))  # x fastest, as in the NRRD
    otf, ctf = vtkPiecewiseFunction(), vtkColorTransferFunction()
    fill_vtk_tables(otf, ctf, s, alpha, rgb)
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(otf); prop.SetColor(ctf); prop.SetScalarOpacityUnitDistance(d)
    prop.SetInterpolationTypeToLinear(); prop.ShadeOff()
    sh = sc.get("shading")
    if sh is not None:
        # vrquad's Blinn-Phong (raycast/problem/shading.hpp) in VTK's terms: the material's
        # coefficients, and one white directional light of intensity 1 shining from L (the scene
        # light points towards it) onto the volume's centre. VTK computes its own normals (the
        # scene's "gradient" estimator is vrquad's); its specular term is added, not multiplied by
        # C, which is the same where C = 1.
        prop.ShadeOn()
        prop.SetAmbient(float(sh.get("ambient", 1))); prop.SetDiffuse(float(sh.get("diffuse", 0)))
        prop.SetSpecular(float(sh.get("specular", 0))); prop.SetSpecularPower(float(sh.get("shininess", 1)))

    mapper = vtkFixedPointVolumeRayCastMapper() if kind == "fp" else vtkGPUVolumeRayCastMapper()
    mapper.SetInputData(img); mapper.SetBlendModeToComposite()
    mapper.SetAutoAdjustSampleDistances(0); mapper.SetSampleDistance(d); mapper.SetImageSampleDistance(1)
    mapper.SetLockSampleDistanceToInputSpacing(0)
    if kind == "fp":
        mapper.SetInteractiveSampleDistance(d)  # used instead of d if a render is deemed interactive
    else:
        # --jitter: UseJittering as users turn it on. Its noise is a Perlin texture of the window's
        # size made once (vtkOpenGLGPUVolumeRayCastMapper.cxx, CreateNoiseTexture), the same in
        # every render: a deterministic jitter, certified as such (no seeds).
        mapper.SetUseJittering(1 if jitter else 0)
    volume = vtkVolume(); volume.SetMapper(mapper); volume.SetProperty(prop)

    ren = vtkRenderer(); ren.AddVolume(volume); ren.SetBackground(0, 0, 0); ren.SetBackgroundAlpha(0)
    if sh is not None:
        from vtkmodules.vtkRenderingCore import vtkLight
        ren.AutomaticLightCreationOff(); ren.RemoveAllLights()
        ren.SetTwoSidedLighting(bool(sh.get("two_sided", False)))
        L = np.array(sh.get("light", [0, 0, -1]), float); L /= np.linalg.norm(L)
        centre = 0.5 * (lo + hi)
        light = vtkLight(); light.SetLightTypeToSceneLight(); light.SetPositional(False)
        light.SetFocalPoint(*centre); light.SetPosition(*(centre + L)); light.SetIntensity(1.0)
        light.SetColor(1, 1, 1); light.SetAmbientColor(1, 1, 1); light.SetDiffuseColor(1, 1, 1); light.SetSpecularColor(1, 1, 1)
        ren.AddLight(light)
    win = vtkRenderWindow(); win.SetOffScreenRendering(1); win.SetMultiSamples(0)
    win.SetSize(W, H); win.AddRenderer(ren)
    view = camera_setup(cam, lo, hi, d)
    apply_camera(ren.GetActiveCamera(), view)
    return win, ren, mapper, view["flip"], W, H


def camera_setup(cam, lo, hi, d):
    """VTK camera parameters that map pixel centres to vrquad's, and whether to mirror columns."""
    c, r, u, f = (np.array(cam[k], float) for k in ("center", "right", "up", "forward"))
    ulo, uhi, vlo, vhi = cam["window"]
    frame = np.array([r, u, f])
    if not np.allclose(frame @ frame.T, np.eye(3), atol=1e-9):
        raise Refusal("camera right/up/forward are not orthonormal")
    # VTK's screen-right is DOP x view-up: -right for vrquad's (left-handed) default frame.
    flip = bool(np.cross(f, u) @ r < 0)
    corners = np.array([[(lo, hi)[(m >> a) & 1][a] for a in range(3)] for m in range(8)])
    diag = float(np.linalg.norm(hi - lo))
    # The FP mapper places its samples at near + k d along each ray (the first one past the clipped
    # entry), so the near plane sets their phase: put it a whole number of steps before the box's
    # closest corner (then, for the default camera, both mappers sample at z = d, 2d, ...). It must
    # stay clear of the box: both mappers would start rays at the near plane.
    gap = d * math.ceil(0.05 * diag / d)
    v = dict(up=u, flip=flip, parallel=cam["projection"] == "parallel")
    if v["parallel"]:
        pc = c + 0.5 * (ulo + uhi) * r + 0.5 * (vlo + vhi) * u
        depth = (corners - pc) @ f
        if depth.min() < -1e-9 * diag:
            raise Refusal("parallel camera: the box extends behind the image plane (vrquad's rays start there)")
        back = gap + diag  # the camera position itself is arbitrary for parallel rays
        v.update(scale=0.5 * (vhi - vlo), position=pc - back * f, focal_point=pc,
                 near=back + depth.min() - gap, far=back + depth.max() + gap)
    else:
        eye = c - cam["focal"] * f
        depth = (corners - eye) @ f
        if depth.min() <= 1e-6 * diag:
            raise Refusal("perspective camera: the box is not entirely in front of the eye")
        if depth.min() - gap <= 0.05 * depth.min(): gap = 0.5 * depth.min()
        v.update(angle=math.degrees(2 * math.atan(0.5 * (vhi - vlo) / cam["focal"])),  # vertical
                 position=eye, focal_point=c, near=depth.min() - gap, far=depth.max() + gap)
    return v


def apply_camera(vc, v):
    vc.SetParallelProjection(v["parallel"])
    if v["parallel"]: vc.SetParallelScale(v["scale"])
    else: vc.SetViewAngle(v["angle"])
    vc.SetPosition(*v["position"]); vc.SetFocalPoint(*v["focal_point"]); vc.SetViewUp(*v["up"])
    vc.SetClippingRange(v["near"], v["far"])


# ---------------------------------------------------------------- float read-back

def address(pointer):
    """VTK wraps a raw pointer as the string '_<hex address>_p_<type>'."""
    return int(pointer.split("_")[1], 16)


def read_fp(mapper, W, H):
    """The FP mapper's own ray-cast image: 15-bit fixed point (32767 = 1), premultiplied RGBA.
    Only ImageInUseSize pixels from ImageOrigin are in use, rows ImageMemorySize[0] apart, row 0 at
    the bottom (the window read-back would be 8-bit)."""
    im = mapper.GetRayCastImage()
    vp, mem, use, org = (im.GetImageViewportSize(), im.GetImageMemorySize(),
                         im.GetImageInUseSize(), im.GetImageOrigin())
    if tuple(vp) != (W, H): raise VtkFailure(f"FP ray-cast image is {vp[0]} x {vp[1]}, not {W} x {H}")
    out = np.zeros((H, W, 4), np.float32)
    if use[0] <= 0 or use[1] <= 0: return out
    raw = (ctypes.c_uint16 * (mem[0] * mem[1] * 4)).from_address(address(im.GetImage()))
    block = np.frombuffer(raw, np.uint16).reshape(mem[1], mem[0], 4)[:use[1], :use[0]]
    out[org[1]:org[1] + use[1], org[0]:org[0] + use[0]] = block / np.float32(32767)
    return out


def read_gpu(win, fbpass, W, H):
    """Download the float32 colour texture vtkFramebufferPass rendered into (row 0 = bottom)."""
    from vtkmodules.vtkCommonCore import VTK_FLOAT
    win.MakeCurrent()
    tex = fbpass.GetColorTexture()
    if (tex.GetWidth(), tex.GetHeight()) != (W, H):
        raise VtkFailure(f"float colour texture is {tex.GetWidth()} x {tex.GetHeight()}, not {W} x {H}")
    pbo = tex.Download()
    out = np.zeros((H, W, 4), np.float32)
    ok = pbo is not None and pbo.Download2D(VTK_FLOAT, out, [W, H], 4, [0, 0])
    if not ok: raise VtkFailure("could not download the float colour texture")
    return out


# ---------------------------------------------------------------- main

def prepare(args):
    """Read and check everything that can be refused, before VTK is touched (exit 2)."""
    sc = load_scene(args.scene)
    try:
        if args.jitter and args.mapper != "gpu": raise Refusal("--jitter: only the GPU mapper has UseJittering")
        lo, hi, cam, W, H, d = check_scene(sc, jitters=args.jitter)
        vol = read_nrrd(args.volume)
        tables(sc, vol, d)
        camera_setup(cam, lo, hi, d)
    except OSError as e:
        raise Refusal(f"cannot read the volume: {e}")
    except (KeyError, IndexError, ValueError, TypeError, AttributeError) as e:
        raise Refusal(f"malformed scene or volume: {e!r}")
    return sc, vol


def render(args, sc, vol):
    from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
    log = vtkStringOutputWindow()  # collect VTK's messages: errors there mean a failed render
    vtkOutputWindow.SetInstance(log)
    win, ren, mapper, flip, W, H = build(sc, vol, args.mapper, args.jitter)
    fbpass = None
    if args.mapper == "gpu":
        from vtkmodules.vtkRenderingOpenGL2 import vtkFramebufferPass, vtkRenderStepsPass, vtkTextureObject
        # The default framebuffer is 8-bit; render into a float32 FBO instead. The mapper blits
        # that FBO's depth into its own depth texture (ray ends), which is Fixed32 when the window
        # has no stencil (depth24-stencil8 otherwise). A blit between different depth formats
        # fails silently, leaving depth 0, and every ray is discarded: a black image. So: no
        # stencil, and a Fixed32 depth here (Fixed24 or Float32 render black on llvmpipe).
        win.SetStencilCapable(0)
        fbpass = vtkFramebufferPass()
        fbpass.SetDelegatePass(vtkRenderStepsPass())
        fbpass.SetColorFormat(vtkTextureObject.Float32); fbpass.SetDepthFormat(vtkTextureObject.Fixed32)
        ren.SetPass(fbpass)
    # The first render compiles shaders / builds tables and uploads textures: that is setup.
    # The --timed identical ones after it are timed, and the fastest is the render time (the speed
    # study asks for 3, as it times vrquad); WaitForCompletion makes the GPU work part of each.
    times = []
    for _ in range(1 + args.timed):
        t0 = time.perf_counter(); win.Render(); win.WaitForCompletion(); times.append(time.perf_counter() - t0)
    if tuple(win.GetSize()) != (W, H): raise VtkFailure(f"render window is {win.GetSize()}, not {W} x {H}")
    if args.mapper == "gpu" and mapper.GetClassName() != "vtkOpenGLGPUVolumeRayCastMapper":
        raise VtkFailure(f"GPU mapper factory gave {mapper.GetClassName()}")
    img = read_fp(mapper, W, H) if args.mapper == "fp" else read_gpu(win, fbpass, W, H)
    messages = log.GetOutput().strip()
    if messages: print(messages, file=sys.stderr)
    if "ERROR" in messages: raise VtkFailure("VTK reported errors (above)")
    img = img[::-1]  # VTK row 0 is the bottom
    if flip: img = img[:, ::-1]
    tmp = args.out + ".tmp"
    np.ascontiguousarray(img, "<f4").tofile(tmp)
    os.replace(tmp, args.out)
    from vtkmodules.vtkCommonCore import vtkVersion
    print(json.dumps({"mapper": args.mapper, "class": mapper.GetClassName(), "render_seconds": min(times[1:]),
                      "timed_render_seconds": times[1:], "first_render_seconds": times[0], "width": W, "height": H,
                      "sample_distance": float(sc.get("step", 0.01)), "vtk": vtkVersion.GetVTKVersion()}))


def main():
    p = adapter_parser(__doc__)
    p.add_argument("--mapper", choices=("fp", "gpu"), required=True)
    p.add_argument("--jitter", action="store_true", help="the GPU mapper's UseJittering on (a scene's jitter_start is then its)")
    # VTK runs in a child process so that a crash inside it (seen with unsupported GL versions:
    # a segfault) still ends in exit 3 and leaves no output behind.
    run_adapter("vtk_render", "VTK", p, prepare, render)

if __name__ == "__main__":
    served(main, x_server=True, warm=["vtkmodules.vtkCommonDataModel", "vtkmodules.vtkRenderingCore", "vtkmodules.vtkRenderingVolume", "vtkmodules.vtkRenderingOpenGL2", "vtkmodules.vtkRenderingVolumeOpenGL2", "vtkmodules.util.numpy_support"])  # shared_process.served: one process that imported these, forked per render
