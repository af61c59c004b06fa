#!/usr/bin/python3
"""Render a vrquad scene with ParaView 5.11's volume representation (external renderer protocol).

  xvfb-run -a pvbatch paraview_render.py [--mode smart|fp|gpu] [--step scene|paraview]
                                         [--jitter paraview|off] [--timed N] SCENE.json VOLUME.nrrd OUT.raw
  (/usr/bin/python3 in place of pvbatch works too: both load the same paraview.simple)

OUT.raw: float32 little-endian RGBA, row 0 = top (v_hi), column 0 = left (u_lo); RGB premultiplied
emission, A = 1 - T. One JSON line on stdout. Exit 2: the scene asks for something ParaView cannot
do; exit 3: ParaView failed.

What a ParaView user does: paraview.simple, the grid as vtkImageData (PVTrivialProducer), Show() in
a RenderView, Representation 'Volume', ColorBy the array, GetColorTransferFunction /
GetOpacityTransferFunction, ScalarOpacityUnitDistance, the view's Camera* properties and
VolumeRenderingMode ('Smart' = 0, 'Ray Cast Only' = 1, 'GPU Based' = 2: the XML of
UniformGridRepresentation in libvtkRemotingApplication-pv5.11.so). Behind it (ParaView
Remoting/Views/vtkImageVolumeRepresentation.cxx) is a vtkMultiBlockVolumeMapper, which makes one
vtkSmartVolumeMapper per block at its first render (VTK Rendering/VolumeOpenGL2/
vtkMultiBlockVolumeMapper.cxx, CreateMapper: UseJitteringOn()), which picks
vtkFixedPointVolumeRayCastMapper or vtkOpenGLGPUVolumeRayCastMapper (vtkSmartVolumeMapper.cxx,
ComputeRenderMode: Default = GPU if IsRenderSupported, else FP).

What ParaView does not let a user set, and what this adapter does about it:
  - the nodes' cost. The proxies' RGBPoints and Points add the transfer functions' nodes one at a
    time, re-sorting them all each time (2 s of a 4 s render at 4097 nodes); the adapter sets the
    same nodes on the VTK objects behind the proxies (fill_vtk_tables) and sets no LUT property
    after them, so the proxies' own points are never pushed again.
  - the step. vtkSmartVolumeMapper locks both mappers' sample distance to the input spacing
    (LockSampleDistanceToInputSpacingOn in its constructor): vtkVolumeMapper::
    SpacingAdjustedSampleDistance gives d_pv = mean(spacing)/2 * (0.01 + 0.99 n/100) for
    n = (number of cells)^0.333 < 100, and the FP mapper (PerImageInitialization) and the GPU
    mapper (vtkInternal::UpdateSamplingDistance) override any other SampleDistance with it.
    No ParaView property reaches it. --step scene (default) sets the scene's d on the smart
    mapper and unlocks its two mappers; --step paraview leaves d_pv (then the image does not
    depend on the scene's d at all, and ScalarOpacityUnitDistance is set to d_pv).
  - the mappers themselves. vtkMultiBlockVolumeMapper keeps its smart mappers in a private
    std::vector and the smart mapper has no getter for its FP mapper; the adapter finds them by
    their vtable pointer in the owner's memory (read through /proc/self/mem, which fails cleanly
    on unmapped addresses, so no unverified pointer is dereferenced) and wraps them by address.
    They are needed for --step scene, for the FP mapper's image and for GetLastUsedRenderMode.
  - jitter: ParaView turns the GPU mapper's jitter on (a per-pixel random first-sample offset in
    [0, d) from a noise texture); --jitter paraview (default) leaves it, off turns it off.
  - the near clipping plane: ParaView resets it at every render from the data bounds; the FP
    mapper's samples sit at near + k d, so their phase is ParaView's choice (reported, not set).

Read-back, float: the FP mapper's own ray-cast image (15-bit fixed point, premultiplied; the
window would show it as 8-bit), or for the GPU mapper a vtkFramebufferPass with a float32 colour
texture set as the view renderer's pass (ParaView leaves a pass set from Python in place).

Transfer functions: --nodes (4097) nodes over the data range (the GPU mapper sizes its tables from the node
spacing). Opacity per sample: VTK corrects alpha to 1-(1-alpha)^(step/u) for the opacity unit
distance u (only where alpha > 1e-4); with u = the step used the factor is 1 and alpha = 1 -
exp(-tau d) exactly, so sum C_i alpha_i T_i is the Riemann sum of the VRI with exp transmittance.
"""
import argparse, ctypes, json, math, os, struct, sys, time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from protocol import Refusal, colors, effects_named, fill_vtk_tables, read_nrrd, read_scene, rules, tf_eval  # noqa: E402

# Transfer-function nodes (--nodes). The GPU mapper sizes its tables from the node spacing (a power
# of two) and reads them half a texel off, stretching the TFs by 1/(N-1) about the range centre
# (vtk_render.py). 4097 is the default: chosen while the proxies set the nodes one at a time (36 s
# of setup at 16384), and kept, so that the card's ParaView rows stay comparable with earlier runs.
MODES = {"smart": "Smart", "fp": "Ray Cast Only", "gpu": "GPU Based"}
RENDER_MODES = {1: "vtkFixedPointVolumeRayCastMapper", 2: "vtkOpenGLGPUVolumeRayCastMapper"}  # vtkSmartVolumeMapper enum


class ParaViewFailure(Exception):
    """ParaView reported an error or gave no usable image (exit 3)."""


# ---------------------------------------------------------------- scene checks (before ParaView)

def check(sc):
    f = sc.get("field", {})
    if f.get("type") != "grid": raise Refusal("only grid fields reach ParaView")
    if f.get("centering", "node") != "node":
        raise Refusal("cell-centred grid: vtkImageData is node-centred (the half cells at the faces would be lost)")
    if effects_named(sc): raise Refusal(f"effects {effects_named(sc)}: ParaView's volume rendering has none of them")
    if sc.get("exact_rays", False): raise Refusal("exact_rays: ParaView samples")
    if "shading" in sc: raise Refusal("shading: not mapped onto ParaView's Shade/light kit by this adapter")
    # Riemann for both integrals; the transmittance asked for (exp or product) is vrquad's own
    # rule's detail: both are first order, and the battery measures against the exact image.
    if rules(sc)[:2] != ("riemann", "riemann"):
        raise Refusal(f"rules {rules(sc)}: both mappers composite one sample per step (Riemann)")
    cam, W, H = sc["camera"], sc["W"], sc["H"]
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    if abs((uhi - ulo) / W - (vhi - vlo) / H) > 1e-9 * (vhi - vlo) / H:
        raise Refusal("non-square pixels: the view has one scale for both axes")
    if cam["projection"] == "perspective" and (abs(ulo + uhi) > 1e-9 or abs(vlo + vhi) > 1e-9):
        raise Refusal("off-centre perspective window: ParaView's view angle is centred on the view axis")
    r, u, fw = (np.array(cam[k], float) for k in ("right", "up", "forward"))
    M = np.array([r, u, fw])
    if not np.allclose(M @ M.T, np.eye(3), atol=1e-9): raise Refusal("camera right/up/forward are not orthonormal")
    corners = np.array([[(sc["lo"], sc["hi"])[(m >> a) & 1][a] for a in range(3)] for m in range(8)])
    c = np.array(cam["center"], float)
    if cam["projection"] == "parallel":
        if ((corners - c) @ fw).min() < -1e-9: raise Refusal("parallel camera: the box reaches behind the image plane")
    elif ((corners - (c - float(cam["focal"]) * fw)) @ fw).min() <= 1e-9:
        raise Refusal("perspective camera: the box is not entirely in front of the eye")


def paraview_step(lo, hi, shape):
    """vtkVolumeMapper::SpacingAdjustedSampleDistance for this grid (the step ParaView uses)."""
    n = np.array(shape[::-1]) - 1
    dist = float(np.sum((hi - lo) / n)) / 6.0
    cells = float(n[0] * n[1] * n[2]) ** 0.333
    return dist * (0.01 + 0.99 * cells / 100) if cells < 100 else dist


def tables(sc, vol, d, nodes):
    lo, hi = float(vol.min()), float(vol.max())
    if hi <= lo: lo, hi = lo - 0.5, hi + 0.5
    s = np.linspace(lo, hi, nodes)
    tau = tf_eval(sc.get("tau", {"type": "identity"}), s)
    rgb = [tf_eval(c, s) for c in colors(sc)]
    if np.any(~np.isfinite(tau) | (tau < 0)): raise Refusal("tau < 0 or not finite on the data range")
    if any(np.any(~np.isfinite(c) | (c < -1e-12) | (c > 1 + 1e-12)) for c in rgb):
        raise Refusal("emission outside [0, 1]: colour transfer functions are clamped there")
    return s, -np.expm1(-tau * d), [np.clip(c, 0, 1) for c in rgb]


def camera(sc):
    """The view's camera properties, the near/far range a correct renderer needs, and the column flip."""
    cam = sc["camera"]
    c, r, u, f = (np.array(cam[k], float) for k in ("center", "right", "up", "forward"))
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    flip = bool(np.cross(f, u) @ r < 0)  # VTK's screen right is direction x view-up
    diag = float(np.linalg.norm(sc["hi"] - sc["lo"]))
    if cam["projection"] == "parallel":
        pc = c + 0.5 * (ulo + uhi) * r + 0.5 * (vlo + vhi) * u
        return dict(parallel=1, scale=0.5 * (vhi - vlo), position=pc - 2 * diag * f, focal=pc, up=u, flip=flip)
    eye = c - float(cam["focal"]) * f
    return dict(parallel=0, angle=math.degrees(2 * math.atan(0.5 * (vhi - vlo) / float(cam["focal"]))),
                position=eye, focal=c, up=u, flip=flip)


# ---------------------------------------------------------------- finding ParaView's hidden mappers

class Memory:
    def __init__(self):
        self.fd = os.open("/proc/self/mem", os.O_RDONLY)

    def word(self, a):
        if not (4096 <= a < 1 << 47) or a % 8: return None
        try:
            b = os.pread(self.fd, 8, a)
        except OSError:
            return None
        return struct.unpack("<Q", b)[0] if len(b) == 8 else None

    def words(self, a, n):
        b = os.pread(self.fd, 8 * n, a)
        return struct.unpack(f"<{len(b) // 8}Q", b[:len(b) // 8 * 8])


def address(obj):
    return int(obj.__this__.split("_")[1], 16)  # '_<hex>_p_<class>'


def members(mem, owner, vtable, indirect=False, span=512):
    """Addresses of objects with this vtable held by owner (directly, or through one more pointer:
    the first element of a std::vector), in member order."""
    out = []
    for w in mem.words(address(owner), span):
        p = mem.word(w) if indirect else w
        if p is not None and mem.word(p) == vtable and p not in out: out.append(p)
    return out


def wrap(cls, a):
    return cls(f"_{a:016x}_p_{cls.__name__}")


# ---------------------------------------------------------------- ParaView pipeline

def say(fd, text):
    """Write a line to fd 1 or 2 directly: pvbatch routes Python's sys.stdout/stderr through
    vtkOutputWindow, which the child replaces with a string window to collect VTK's errors."""
    os.write(fd, (text.rstrip("\n") + "\n").encode())


def render(args, sc, vol):
    import paraview
    from paraview import simple as pv
    from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow, vtkVersion, VTK_FLOAT
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper, vtkGPUVolumeRayCastMapper
    from vtkmodules.vtkRenderingVolumeOpenGL2 import vtkSmartVolumeMapper
    from vtkmodules.vtkRenderingOpenGL2 import vtkFramebufferPass, vtkRenderStepsPass, vtkTextureObject

    log = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(log)
    W, H, lo, hi = sc["W"], sc["H"], sc["lo"], sc["hi"]
    nz, ny, nx = vol.shape
    d_pv = paraview_step(lo, hi, vol.shape)
    d = sc["d"] if args.step == "scene" else d_pv
    s, alpha, rgb = tables(sc, vol, d, args.nodes)

    img = vtkImageData()
    img.SetDimensions(nx, ny, nz); img.SetOrigin(*lo); img.SetSpacing(*((hi - lo) / (np.array([nx, ny, nz]) - 1)))
    arr = numpy_to_vtk(np.ascontiguousarray(vol.ravel()), deep=1); arr.SetName("s")
    img.GetPointData().SetScalars(arr)
    src = pv.PVTrivialProducer()
    src.GetClientSideObject().SetOutput(img)

    view = pv.CreateView("RenderView")
    view.ViewSize = [W, H]
    view.OrientationAxesVisibility = 0
    view.UseColorPaletteForBackground = 0
    view.Background = [0, 0, 0]
    view.StencilCapable = 0  # see the float read-back below
    view.MultiSamples = 0
    view.UseFXAA = 0
    rep = pv.Show(src, view)
    rep.Representation = "Volume"
    pv.ColorBy(rep, ("POINTS", "s"))
    rep.VolumeRenderingMode = MODES[args.mode]
    rep.InterpolationType = "Linear"
    rep.Shade = 0
    lut = pv.GetColorTransferFunction("s")
    otf = pv.GetOpacityTransferFunction("s")
    lut.AutomaticRescaleRangeMode = "Never"  # else ParaView rescales the nodes to the data range
    lut.ColorSpace = "RGB"
    lut.Discretize = 0
    # The nodes go to the VTK objects behind the proxies (fill_vtk_tables): the proxies' RGBPoints
    # and Points add them one at a time, 2 s of a 4 s render. The proxies keep their own points, and
    # nothing pushes those again: no rescaling (above), no property of theirs set later.
    fill_vtk_tables(otf.GetClientSideObject(), lut.GetClientSideObject(), s, alpha, rgb)
    rep.ScalarOpacityUnitDistance = d
    vv = view.GetClientSideObject()
    win, ren = vv.GetRenderWindow(), vv.GetRenderer()
    fbpass = None

    def draw():
        pv.Render(view); win.WaitForCompletion()

    # paraview.simple.Render resets the camera at a session's first render (simple.py, Render:
    # first_render): render once, then set the camera. This also makes the smart mapper
    # (vtkMultiBlockVolumeMapper::LoadDataSet runs at its first render).
    draw()
    cam = camera(sc)
    view.CameraParallelProjection = cam["parallel"]
    if cam["parallel"]: view.CameraParallelScale = cam["scale"]
    else: view.CameraViewAngle = cam["angle"]
    view.CameraPosition = list(cam["position"]); view.CameraFocalPoint = list(cam["focal"])
    view.CameraViewUp = list(cam["up"])

    draw()
    mem = Memory()
    mb = rep.GetClientSideObject().GetActiveRepresentation().GetActor().GetMapper()
    if mb.GetClassName() != "vtkMultiBlockVolumeMapper": raise ParaViewFailure(f"volume mapper is {mb.GetClassName()}")
    vt = lambda o: mem.word(address(o))  # noqa: E731
    smarts = members(mem, mb, vt(vtkSmartVolumeMapper()), indirect=True)
    if len(smarts) != 1: raise ParaViewFailure(f"{len(smarts)} smart mappers found, expected 1")
    smart = wrap(vtkSmartVolumeMapper, smarts[0])
    gpu_probe, fp_probe = vtkGPUVolumeRayCastMapper(), vtkFixedPointVolumeRayCastMapper()  # for their vtables
    # The smart mapper's members come first: the words scanned run on past the object, where a
    # pointer to another mapper turned up in about 1 render in 16 (3 GPU mappers found). Its members
    # are GPULowResMapper, GPUMapper and RayCastMapper (vtkSmartVolumeMapper.h), in that order.
    probes = (address(gpu_probe), address(fp_probe))
    found_gpus = [a for a in members(mem, smart, vt(gpu_probe)) if a not in probes]
    found_fps = [a for a in members(mem, smart, vt(fp_probe)) if a not in probes]
    if len(found_gpus) < 2 or len(found_fps) < 1:
        raise ParaViewFailure(f"found {len(found_gpus)} GPU and {len(found_fps)} FP mappers in the smart mapper, expected 2 and 1")
    gpus = [wrap(vtkGPUVolumeRayCastMapper, a) for a in found_gpus[:2]]
    fps = [wrap(vtkFixedPointVolumeRayCastMapper, found_fps[0])]
    fp = fps[0]
    used = RENDER_MODES.get(smart.GetLastUsedRenderMode())
    if used is None: raise ParaViewFailure(f"smart mapper render mode {smart.GetLastUsedRenderMode()}: nothing rendered")
    jitter0 = smart.GetUseJittering()
    if args.step == "scene":
        smart.SetSampleDistance(d)  # handed to both mappers at every render (ComputeRenderMode)
        smart.InteractiveAdjustSampleDistancesOff(); smart.AutoAdjustSampleDistancesOff()
        for m in gpus + fps: m.LockSampleDistanceToInputSpacingOff()
        fp.SetInteractiveSampleDistance(d)
    if args.jitter == "off": smart.UseJitteringOff()
    if used.startswith("vtkOpenGLGPU"):
        # Float read-back: render the view's renderer into a float32 FBO. The mapper copies that
        # FBO's depth into its own depth texture, Fixed32 without a stencil (StencilCapable = 0
        # above); a Fixed32 depth here matches it (VTK 9.1's finding, vtk_render.py).
        fbpass = vtkFramebufferPass()
        fbpass.SetDelegatePass(vtkRenderStepsPass())
        fbpass.SetColorFormat(vtkTextureObject.Float32); fbpass.SetDepthFormat(vtkTextureObject.Fixed32)
        ren.SetPass(fbpass)
    ren.SetBackgroundAlpha(0.0)
    draw()  # setup render with the settings above (tables, shaders)
    times = []
    for _ in range(args.timed):
        t0 = time.perf_counter(); draw(); times.append(time.perf_counter() - t0)
    used_after = RENDER_MODES.get(smart.GetLastUsedRenderMode())
    if used_after != used: raise ParaViewFailure(f"the smart mapper switched from {used} to {used_after}")
    if ren.GetPass() is not fbpass and fbpass is not None: raise ParaViewFailure("ParaView replaced the float pass")
    if tuple(win.GetSize()) != (W, H): raise ParaViewFailure(f"render window is {win.GetSize()}, not {W} x {H}")

    if used.startswith("vtkFixed"):
        im = fp.GetRayCastImage()
        vp, msz, use, org = (im.GetImageViewportSize(), im.GetImageMemorySize(), im.GetImageInUseSize(), im.GetImageOrigin())
        if tuple(vp) != (W, H): raise ParaViewFailure(f"FP image viewport is {vp}, not {W} x {H}")
        out = np.zeros((H, W, 4), np.float32)
        if use[0] > 0 and use[1] > 0:
            raw = (ctypes.c_uint16 * (msz[0] * msz[1] * 4)).from_address(int(im.GetImage().split("_")[1], 16))
            blk = np.frombuffer(raw, np.uint16).reshape(msz[1], msz[0], 4)[:use[1], :use[0]]
            out[org[1]:org[1] + use[1], org[0]:org[0] + use[0]] = blk / np.float32(32767)
        readback = "FP mapper ray-cast image (uint16, 32767 = 1)"
        step_used = fp.GetSampleDistance()
    else:
        win.MakeCurrent()
        tex = fbpass.GetColorTexture()
        if (tex.GetWidth(), tex.GetHeight()) != (W, H): raise ParaViewFailure("float texture has the wrong size")
        out = np.zeros((H, W, 4), np.float32)
        pbo = tex.Download()
        if pbo is None or not pbo.Download2D(VTK_FLOAT, out, [W, H], 4, [0, 0]):
            raise ParaViewFailure("could not download the float colour texture")
        readback = "float32 FBO colour texture (vtkFramebufferPass)"
        step_used = gpus[1].GetSampleDistance()  # GPUMapper (the second member; the first is GPULowResMapper)
    messages = log.GetOutput().strip()
    if messages: say(2, messages)
    if "ERROR" in messages: raise ParaViewFailure("ParaView/VTK reported errors (above)")
    out = out[::-1]  # VTK's row 0 is the bottom
    if cam["flip"]: out = out[:, ::-1]
    tmp = args.out + ".tmp"
    np.ascontiguousarray(out, "<f4").tofile(tmp)
    os.replace(tmp, args.out)
    near, far = ren.GetActiveCamera().GetClippingRange()
    say(1, json.dumps({
        "renderer": "ParaView", "version": paraview.__version__ if hasattr(paraview, "__version__") else
        ".".join(map(str, pv.GetParaViewVersion())), "paraview": pv.GetParaViewSourceVersion(),
        "vtk": vtkVersion.GetVTKVersion(), "mode": MODES[args.mode], "mapper": used,
        "render_seconds": min(times), "timed_render_seconds": times, "float_readback": readback,
        "step": args.step, "scene_step": sc["d"], "paraview_step": d_pv, "sample_distance": step_used,
        "jitter": bool(smart.GetUseJittering()), "paraview_jitter": bool(jitter0), "clipping_range": [near, far],
        "width": W, "height": H}))


# ---------------------------------------------------------------- main

def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mode", choices=tuple(MODES), default="smart", help="VolumeRenderingMode")
    p.add_argument("--step", choices=("scene", "paraview"), default="scene",
                   help="scene: the scene's d set below ParaView; paraview: ParaView's own spacing-locked step")
    p.add_argument("--jitter", choices=("paraview", "off"), default="paraview")
    p.add_argument("--nodes", type=int, default=4097, help="transfer-function nodes over the data range")
    p.add_argument("--timed", type=int, default=1, help="timed renders after the setup ones; the fastest is reported")
    p.add_argument("scene"); p.add_argument("volume"); p.add_argument("out")
    args = p.parse_args()
    if args.timed < 1: p.error("--timed must be at least 1")
    if args.nodes < 2: p.error("--nodes must be at least 2")
    try:
        sc = read_scene(args.scene)
        check(sc)
        vol = read_nrrd(args.volume)
        tables(sc, vol, sc["d"], args.nodes)
    except Refusal as e:
        say(2, f"paraview_render: refused: {e}"); os._exit(2)
    except OSError as e:
        say(2, f"paraview_render: refused: cannot read the volume: {e}"); os._exit(2)
    except (KeyError, IndexError, ValueError, TypeError, AttributeError) as e:
        say(2, f"paraview_render: refused: malformed scene or volume: {e!r}"); os._exit(2)
    # ParaView runs in a child so that a crash in it (or in the pointer wrapping) ends in exit 3.
    sys.stdout.flush(); sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        code = 0
        try:
            render(args, sc, vol)
        except Exception as e:
            say(2, f"paraview_render: ParaView failed: {e}"); code = 3
        sys.stdout.flush(); sys.stderr.flush()
        os._exit(code)
    status = os.waitpid(pid, 0)[1]
    if os.WIFSIGNALED(status):
        say(2, f"paraview_render: ParaView crashed (signal {os.WTERMSIG(status)})")
        if os.path.exists(args.out + ".tmp"): os.remove(args.out + ".tmp")
        os._exit(3)
    os._exit(os.waitstatus_to_exitcode(status))


if __name__ == "__main__":
    main()
