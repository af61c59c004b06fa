#!/usr/bin/python3
"""Render a vrquad scene with vispy 0.6's Volume visual, method='translucent' (external renderer protocol).

  /usr/bin/python3 vispy_render.py [--timed N] [--volume-format default|rgba32f] SCENE.json VOLUME.nrrd OUT.raw

OUT.raw: float32 little-endian RGBA, row 0 = top (v_hi), column 0 = left (u_lo); R, G, B = the
emission over black (premultiplied), A = 1 - T. One JSON line on stdout. Exit 2: the scene asks for
something vispy's Volume cannot do (stderr "vispy_render: refused: ..."); exit 3: vispy/GL failed.

Read: vispy/visuals/volume.py (0.6.6, Debian 12's python3-vispy): VERT_SHADER, FRAG_SHADER.main,
TRANSLUCENT_SNIPPETS, VolumeVisual.set_data / _create_vertex_data / relative_step_size;
vispy/color/colormap.py (Colormap, _glsl_mix, texture_lut, LUT_len); vispy/gloo/glir.py
(GlirTexture*.set_size: internalformat = format when none is given); vispy/gloo/wrappers.py
(the 'translucent' gl-state preset, read_pixels). App backend: 'egl' (vispy.app.backends._egl,
Mesa's libEGL, llvmpipe); PyQt5, glfw, SDL2, pyglet are not installed and osmesa has no libOSMesa.

What vispy does, per ray (FRAG_SHADER.main), in visual coordinates = voxel indices:
  - the cube spans [-0.5, n - 0.5] per axis (_create_vertex_data: "the -0.5 offset is to center
    pixels/voxels"): voxel i is centred at i, the box ends half a voxel past the outer samples, so
    the Volume is CELL-centred by design. The ray is the segment from the near clipping plane or the
    cube's front face, whichever is later, to the back-face fragment being shaded;
  - nsteps = int(L / u_relative_step_size + 0.5), step = L / nsteps, samples at the entry point and
    nsteps - 1 further steps (the last one a step before the exit): a left Riemann sum with a step
    rounded so that a whole number fits L; nsteps < 1 discards the pixel (rays shorter than half a step);
  - the sample is $sample(u_volumetex, loc) at loc = position / u_shape in texture coordinates. Texel
    i's centre is at (i + 1/2) / n, so position p reads the interpolant at index p - 1/2, not p: the
    data are shifted by half a voxel against the cube (fixed in vispy 0.9, PR vispy/vispy#2239
    "Fix volume rendering's wrong offset"). Left visible;
  - val = color.g, normalised by clim on the CPU (set_data: (v - clim0) / (clim1 - clim0)), then
    color = $cmap(val) = texture2D(texture2D_LUT, vec2(0, clamp(t, 0, 1))) on a 1024 x 1 LUT
    (_glsl_mix: np.interp of the colormap's controls at linspace(0, 1, 1024)). Texel k's centre
    is at t = (k + 1/2)/1024 but holds the colour of t = k/1023: the LUT is read stretched by
    1/1023 about t = 1/2 (error <= half a LUT step of the data range). Left visible;
  - translucent compositing (TRANSLUCENT_SNIPPETS): a2 = a (1 - A), A' = max(A + a2, 0.001),
    rgb' = (rgb A + c a2) / A' (rgb kept un-premultiplied); the 0.001 floor inflates the opacity
    of nearly transparent rays; the loop stops when A > 0.99 (vispy's own early termination). Left visible;
  - textures are made without an internalformat (glir set_size: internalformat = format, i.e.
    unsized GL_LUMINANCE for the volume, GL_RGBA for the LUT): the driver picks the precision
    (reported in the JSON line, "textures"). Left visible unless --volume-format rgba32f (a diagnostic:
    a sized float texture for the volume only, as later vispy versions offer).

The adapter's mapping (derivations in the functions): the box onto the cube (cell-centred grids
only), the camera as the visual's own 4x4 transform to clip coordinates (the near plane on the image
plane for parallel rays), relative_step_size from d and the voxel size, the colormap from tau, C and d.
The fragment lands in our rgba32f framebuffer with the preset's blend (src_alpha, one_minus_src_alpha)
for RGB, which over black gives rgb A = sum C_i a_i T_i, and (one, one_minus_src_alpha) for alpha, so
the framebuffer's A is the shader's A (the preset's own alpha factor would store A^2).
"""
import json, math, os, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":  # a render the adapter's shared process takes ends here, before numpy is imported
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import (Refusal, colors, effects_named, read_nrrd, read_scene, refuse_unless, rules,  # noqa: E402
                      adapter_parser, run_adapter, tf_eval)

LUT_LEN = 1024  # vispy.color.colormap.LUT_len: the colormap texture has this many texels


class VispyFailure(Exception):
    """vispy / GL failed or produced no usable image (exit 3)."""


# ---------------------------------------------------------------- scene pieces

def check_scene(sc):
    """Refuse what vispy's translucent Volume cannot honour."""
    field = sc["field"]
    refuse_unless(field.get("type") == "grid", "only grid fields come through the protocol")
    refuse_unless(field.get("centering", "node") == "cell",
                  "node-centred grids: vispy's Volume is cell-centred (its cube spans [-0.5, n-0.5] voxels, half a "
                  "voxel past the outer samples, clamped there), so a node grid's box cannot be expressed")
    on = effects_named(sc)
    refuse_unless(not on, f"effects {on}: vispy's Volume has none of them (its own early termination at A > 0.99 is fixed)")
    refuse_unless(not sc.get("exact_rays", False), "exact_rays: vispy samples along the ray")
    refuse_unless(sc.get("shading") is None, "shading: method='translucent' is unshaded (only 'iso' lights, with fixed lights)")
    inner, outer, trans = rules(sc)
    extra = set(sc.get("rules", {})) - {"inner", "outer", "transmittance", "summation"}
    refuse_unless(not extra, f"rules keys {sorted(extra)}")
    refuse_unless(inner == "riemann" and outer == "riemann",
                  f"rules {inner}/{outer}: vispy takes one colormap sample per step, a left Riemann sum (riemann/riemann only)")
    refuse_unless(trans in ("exp", "product"), f"transmittance {trans!r}")
    # compositing front_to_back / back_to_front: the same sum; vispy composites front to back.
    cam = sc["camera"]
    frame = np.array([cam["right"], cam["up"], cam["forward"]], float)
    refuse_unless(frame.shape == (3, 3) and np.allclose(frame @ frame.T, np.eye(3), atol=1e-9),
                  "camera right/up/forward are not orthonormal")
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    refuse_unless(uhi > ulo and vhi > vlo, "camera window is empty")
    refuse_unless(cam["projection"] in ("parallel", "perspective"), f"projection {cam['projection']!r}")
    if cam["projection"] == "perspective": refuse_unless(float(cam["focal"]) > 0, "focal must be > 0")


def geometry(sc, shape):
    """Voxel size h (per axis, x y z) and the 4x4 map from vispy's visual coordinates to the scene.

    A cell-centred grid of n cells on [lo, hi] has cell i's centre at lo + (i + 1/2) h, h = (hi - lo)/n;
    vispy centres voxel i at visual coordinate i and its cube spans [-1/2, n - 1/2]. So
    x = lo + h (p + 1/2) maps the cube exactly onto the box, and voxel centres onto cell centres
    (vispy's intended geometry; that the shader then reads index p - 1/2 is its bug, left visible).
    """
    n = np.array(shape[::-1], float)  # (nx, ny, nz); the NRRD array is [k, j, i], as vispy wants [z, y, x]
    lo, hi = sc["lo"], sc["hi"]
    refuse_unless(np.all(hi > lo), "box: hi must exceed lo on every axis")
    h = (hi - lo) / n
    A = np.eye(4)
    A[:3, :3] = np.diag(h)
    A[:3, 3] = lo + 0.5 * h
    return h, A


def camera_matrix(sc):
    """4x4 map (column vectors) from scene points to GL clip coordinates, and a description.

    Pixel (i, j) is the image-plane point center + u right + v up; GL puts pixel column i's centre
    at x_ndc = -1 + (2i + 1)/W and row r (from the bottom) at y_ndc = -1 + (2r + 1)/H, so
    x_ndc = 2 (u - u_lo)/(u_hi - u_lo) - 1 and y_ndc = 2 (v - v_lo)/(v_hi - v_lo) - 1 hit
    u = u_lo + (i + 1/2)(u_hi - u_lo)/W exactly, v_hi at the top (row 0 after the read-back flip).

    The vertex shader finds each fragment's ray by un-projecting clip z = -w and z = +w (the near
    and far planes), and FRAG_SHADER starts the ray at max(near plane, cube entry). Parallel: the
    near plane is the image plane (depth w = (x - center).forward = 0), where vrquad's rays start,
    so the box in front of it is integrated and the part behind it is not, as in vrquad.
    Perspective: with eye e = center - focal forward and camera coordinates (x', y', z') =
    ((x-e).right, (x-e).up, (x-e).forward), u = focal x'/z' (the image plane is z' = focal), an
    off-axis frustum: x_clip = (2 focal x' - (u_hi + u_lo) z')/(u_hi - u_lo), w_clip = z'. The near
    plane is put before the box (refused unless the box lies entirely in front of the eye), so rays
    start at the box as vrquad's (which start at the eye) do.
    """
    cam = sc["camera"]
    c, r, u, f = (np.asarray(cam[k], float) for k in ("center", "right", "up", "forward"))
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    lo, hi = sc["lo"], sc["hi"]
    corners = np.array([[(lo, hi)[(m >> a) & 1][a] for a in range(3)] for m in range(8)])
    diag = float(np.linalg.norm(hi - lo))
    V = np.eye(4)
    V[:3, :3] = np.array([r, u, f])
    if cam["projection"] == "parallel":
        V[:3, 3] = -V[:3, :3] @ c
        far = max(float(((corners - c) @ f).max()), 0.0) + 0.1 * diag + 1e-6
        P = np.zeros((4, 4))
        P[0, 0], P[0, 3] = 2 / (uhi - ulo), -(uhi + ulo) / (uhi - ulo)
        P[1, 1], P[1, 3] = 2 / (vhi - vlo), -(vhi + vlo) / (vhi - vlo)
        P[2, 2], P[2, 3] = 2 / far, -1.0  # depth 0 (the image plane) -> -1, far -> +1
        P[3, 3] = 1.0
        return P @ V, {"near_depth": 0.0, "far_depth": far}
    F = float(cam["focal"])
    eye = c - F * f
    V[:3, 3] = -V[:3, :3] @ eye
    depth = (corners - eye) @ f
    refuse_unless(depth.min() > 1e-6 * diag, "perspective camera: the box is not entirely in front of the eye")
    near, far = 0.5 * float(depth.min()), 1.1 * float(depth.max())
    P = np.zeros((4, 4))
    P[0, 0], P[0, 2] = 2 * F / (uhi - ulo), -(uhi + ulo) / (uhi - ulo)
    P[1, 1], P[1, 2] = 2 * F / (vhi - vlo), -(vhi + vlo) / (vhi - vlo)
    P[2, 2], P[2, 3] = (far + near) / (far - near), -2 * far * near / (far - near)
    P[3, 2] = 1.0
    return P @ V, {"near_depth": near, "far_depth": far}


def relative_step(sc, h):
    """u_relative_step_size: the shader steps rss in visual (voxel) units along the visual-space ray.

    A visual direction v has scene length |diag(h) v|; the ray along the scene's unit direction f
    runs along diag(h)^-1 f in visual space, so a visual step rss is a scene step rss / |f / h|:
    rss = d |f / h| makes it d. Parallel rays share f; perspective ones do not, so they need cubic
    voxels (then rss = d / h).
    """
    cam, d = sc["camera"], sc["d"]
    if cam["projection"] == "parallel":
        return d * float(np.linalg.norm(np.asarray(cam["forward"], float) / h))
    refuse_unless(np.allclose(h, h[0], rtol=1e-9, atol=0),
                  f"perspective with non-cubic voxels {h.tolist()}: vispy's step is in voxel units, so the scene step "
                  "would differ from ray to ray")
    return d / float(h[0])


def colormap_table(sc, vol):
    """clim and the colormap's RGBA at the 1024 LUT abscissae t_k = k/1023.

    set_data maps a sample s to t = (s - clim0)/(clim1 - clim0); the adapter sets clim = the data
    range, so t in [0, 1] covers every sample (trilinear interpolation stays within it). The
    translucent loop is, per sample (a = the colormap's alpha, c its rgb):
        A_{i+1} = A_i + a_i (1 - A_i),  A_{i+1} rgb_{i+1} = A_i rgb_i + c_i a_i (1 - A_i),
    i.e. T_{i+1} = T_i (1 - a_i) and (A rgb)_n = sum_i c_i a_i T_i (the 0.001 floor aside). With
    a(s) = 1 - exp(-tau(s) d) the transmittance is exp(-sum tau_i d) and the sum is vrquad's
    Riemann rule for the VRI (transmittance "product": a = tau d, the first-order Taylor form,
    where tau d <= 1 on the whole range, else the exponential's); c(s) = C(s). The step d is the scene's: vispy applies no opacity
    correction for its own (rounded) step. Both are evaluated at the LUT's own abscissae, so vispy's
    np.interp over our controls reproduces them exactly; what the LUT lookup then does is vispy's.
    """
    vmin, vmax = float(vol.min()), float(vol.max())
    clim = (vmin, vmax) if vmax > vmin else (vmin - 0.5, vmin + 0.5)
    t = np.linspace(0.0, 1.0, LUT_LEN)
    s = clim[0] + t * (clim[1] - clim[0])
    tau = tf_eval(sc.get("tau", {"type": "identity"}), s)
    refuse_unless(np.all(np.isfinite(tau)) and np.all(tau >= 0), "tau < 0 (or not finite) on the data range")
    d = sc["d"]
    # Either transmittance is a first-order Riemann rule (eqs. 24-29); the product's a = tau d leaves
    # [0, 1] where tau d > 1, which an opacity cannot hold, so there the exponential's is taken.
    alpha = -np.expm1(-tau * d)
    if rules(sc)[2] == "product" and np.all(tau * d <= 1): alpha = tau * d
    rgb = [tf_eval(c, s) for c in colors(sc)]
    refuse_unless(all(np.all(np.isfinite(c) & (c >= -1e-12) & (c <= 1 + 1e-12)) for c in rgb),
                  "emission outside [0, 1]: vispy's colormap (ColorArray, an RGBA texture) holds [0, 1] only")
    rgba = np.column_stack([np.clip(c, 0, 1) for c in rgb] + [alpha])
    return clim, t, rgba


# ---------------------------------------------------------------- vispy

def gl_texture_info(canvas, tex):
    """What the driver made of a gloo texture (glGetTexLevelParameteriv through libGL)."""
    import ctypes
    try:
        gl = ctypes.CDLL("libGL.so.1")
        handle = canvas.context.shared.parser._objects[tex.id].handle
        target = {2: 0x0DE1, 3: 0x806F}[len(tex.shape) - 1]  # GL_TEXTURE_2D, GL_TEXTURE_3D
        gl.glBindTexture(target, handle)
        out = {}
        for name, enum in (("internal_format", 0x1003), ("red_bits", 0x805C), ("luminance_bits", 0x8060),
                           ("alpha_bits", 0x805F), ("red_type", 0x8C10), ("luminance_type", 0x8C14)):
            v = ctypes.c_int(0)
            gl.glGetTexLevelParameteriv(target, 0, enum, ctypes.byref(v))
            out[name] = hex(v.value) if name in ("internal_format", "red_type", "luminance_type") else v.value
        gl.glBindTexture(target, 0)
        return out
    except Exception as e:  # a diagnostic only
        return {"error": repr(e)}


def install_texture3d_shim():
    """vispy 0.6 uploads 3-D textures through PyOpenGL only (glir._check_pyopengl_3D: `import
    OpenGL.GL`, then glTexImage3D / glTexSubImage3D / glTexImage1D / glTexSubImage1D), and PyOpenGL
    is not installed here. When it is missing, this puts a stand-in `OpenGL.GL` module in
    sys.modules holding just those four functions, forwarding the same arguments to libGL through
    ctypes (what PyOpenGL's wrappers do), so vispy's own 3-D texture path runs unchanged.
    Returns "PyOpenGL" or "ctypes shim"."""
    try:
        import OpenGL.GL  # noqa: F401
        return "PyOpenGL"
    except ImportError:
        pass
    import ctypes, types
    lib = ctypes.CDLL("libGL.so.1")
    u, i = ctypes.c_uint, ctypes.c_int
    lib.glTexImage3D.argtypes = [u, i, i, i, i, i, i, u, u, ctypes.c_void_p]
    lib.glTexSubImage3D.argtypes = [u, i, i, i, i, i, i, i, u, u, ctypes.c_void_p]
    lib.glTexImage1D.argtypes = [u, i, i, i, i, u, u, ctypes.c_void_p]
    lib.glTexSubImage1D.argtypes = [u, i, i, i, u, u, ctypes.c_void_p]

    def ptr(pixels):
        if pixels is None: return None
        a = np.ascontiguousarray(pixels)
        ptr.keep = a  # alive until the (synchronous) GL call returns
        return a.ctypes.data

    mod = types.ModuleType("OpenGL.GL")
    mod.glTexImage3D = lambda t, l, f, w, h, d, b, fmt, ty, p: lib.glTexImage3D(t, l, f, w, h, d, b, fmt, ty, ptr(p))
    mod.glTexSubImage3D = lambda t, l, x, y, z, w, h, d, fmt, ty, p: lib.glTexSubImage3D(t, l, x, y, z, w, h, d, fmt, ty, ptr(p))
    mod.glTexImage1D = lambda t, l, f, w, b, fmt, ty, p: lib.glTexImage1D(t, l, f, w, b, fmt, ty, ptr(p))
    mod.glTexSubImage1D = lambda t, l, x, w, fmt, ty, p: lib.glTexSubImage1D(t, l, x, w, fmt, ty, ptr(p))
    pkg = types.ModuleType("OpenGL"); pkg.GL = mod
    sys.modules["OpenGL"], sys.modules["OpenGL.GL"] = pkg, mod
    return "ctypes shim"


def render(args, sc, vol):
    # Mesa's EGL, surfaceless: vispy's EGL backend unsets DISPLAY around eglGetDisplay, and Mesa's
    # platform guess then failed now and then ("Could not initialize", 1 run in ~10 under xvfb-run);
    # naming the platform makes it deterministic (the same llvmpipe, the same images).
    os.environ.setdefault("EGL_PLATFORM", "surfaceless")
    import vispy
    vispy.use(app="egl", gl="gl2")
    tex3d = install_texture3d_shim()
    from vispy import app, gloo
    from vispy.color import Colormap
    from vispy.visuals import VolumeVisual
    from vispy.visuals.transforms import MatrixTransform

    W, H = sc["W"], sc["H"]
    h, A = geometry(sc, vol.shape)
    M, planes = camera_matrix(sc)
    rss = relative_step(sc, h)
    clim, t, rgba = colormap_table(sc, vol)

    canvas = app.Canvas(size=(W, H), show=False)
    canvas.set_current()
    cmap = Colormap(rgba, controls=t, interpolation="linear")
    visual = VolumeVisual(np.asarray(vol, np.float32), clim=clim, method="translucent",
                          relative_step_size=max(rss, 0.1), cmap=cmap)
    # The relative_step_size setter refuses values below 0.1 (a UI guard); the shader takes any
    # positive step, so the uniform is set directly (reported as "step_below_setter_minimum").
    visual.shared_program["u_relative_step_size"] = float(rss)
    if args.volume_format == "rgba32f":
        # Diagnostic: a sized float32 volume texture instead of vispy's unsized GL_LUMINANCE one. No
        # single-channel float format keeps the value in .g (the shader reads color.g; an R32F
        # texture has g = 0), so the normalised value goes into all four channels of an RGBA32F one.
        v = np.repeat(normalised(vol, clim)[..., None], 4, axis=-1)
        visual._tex.resize(v.shape, format="rgba", internalformat="rgba32f")
        visual._tex.set_data(v)
    # vispy's row-vector convention: mapped = coords @ matrix.
    visual.transform = MatrixTransform((M @ A).T)
    visual.set_gl_state("translucent", cull_face=False,
                        blend_func=("src_alpha", "one_minus_src_alpha", "one", "one_minus_src_alpha"))

    color = gloo.Texture2D(shape=(H, W, 4), format="rgba", internalformat="rgba32f")
    fbo = gloo.FrameBuffer(color=color, depth=gloo.RenderBuffer((H, W)))
    times, img = [], None
    for _ in range(1 + args.timed):
        t0 = time.perf_counter()
        with fbo:
            gloo.set_viewport(0, 0, W, H)
            gloo.set_clear_color((0, 0, 0, 0)); gloo.clear(color=True, depth=True)
            visual.draw()
            img = gloo.read_pixels((0, 0, W, H), alpha=True, out_type="float")  # finishes; row 0 = top
        times.append(time.perf_counter() - t0)
    img = np.asarray(img, np.float32)
    if img.shape != (H, W, 4): raise VispyFailure(f"read back {img.shape}, not {(H, W, 4)}")
    if not np.all(np.isfinite(img)): raise VispyFailure("non-finite pixels")
    info = {"colour_buffer": gl_texture_info(canvas, color), "volume": gl_texture_info(canvas, visual._tex)}
    lut = visual.shared_program["texture2D_LUT"]
    if lut is not None: info["colormap_lut"] = gl_texture_info(canvas, lut)
    # Is the framebuffer float? Count values that are not multiples of 1/255.
    nz = img[img > 0]
    off255 = float(np.mean(np.abs(nz * 255 - np.round(nz * 255)) > 1e-3)) if nz.size else None
    tmp = args.out + ".tmp"
    np.ascontiguousarray(img, "<f4").tofile(tmp)
    os.replace(tmp, args.out)
    print(json.dumps({
        "renderer": "vispy.visuals.VolumeVisual(method='translucent')", "version": vispy.__version__,
        "render_seconds": min(times[1:]), "timed_render_seconds": times[1:], "first_render_seconds": times[0],
        "backend": "egl", "texture3d_upload": tex3d, "gl_renderer": gloo.gl.glGetParameter(gloo.gl.GL_RENDERER),
        "gl_version": gloo.gl.glGetParameter(gloo.gl.GL_VERSION), "width": W, "height": H,
        "step": sc["d"], "relative_step_size": rss, "step_below_setter_minimum": rss < 0.1,
        "voxel_size": h.tolist(), "clim": list(clim), "volume_format": args.volume_format, **planes,
        "textures": info, "fraction_nonzero_not_multiple_of_1_255": off255}))
    canvas.close()


def normalised(vol, clim):
    """set_data's clim normalisation (VolumeVisual.set_data), for re-uploading the volume."""
    v = np.array(vol, np.float32)
    v -= clim[0]; v /= clim[1] - clim[0]
    return v


# ---------------------------------------------------------------- main

def prepare(args):
    """Read and check everything that can be refused before vispy is touched (exit 2)."""
    sc = read_scene(args.scene)
    try:
        check_scene(sc)
        vol = read_nrrd(args.volume)
        geometry(sc, vol.shape); camera_matrix(sc); relative_step(sc, geometry(sc, vol.shape)[0])
        colormap_table(sc, vol)
    except OSError as e:
        raise Refusal(f"cannot read the volume: {e}")
    except (KeyError, IndexError, ValueError, TypeError, AttributeError) as e:
        raise Refusal(f"malformed scene or volume: {e!r}")
    return sc, vol


def main():
    p = adapter_parser(__doc__)
    p.add_argument("--volume-format", choices=("default", "rgba32f"), default="default",
                   help="default: vispy 0.6's unsized volume texture; rgba32f: a float32 one (diagnostic)")
    # vispy/GL run in a child so that a crash inside the driver still ends in exit 3, no image left.
    run_adapter("vispy_render", "vispy", p, prepare, render)

if __name__ == "__main__":
    served(main, warm=["vispy", "vispy.color", "vispy.visuals", "vispy.visuals.transforms"])  # shared_process.served: one process that imported these, forked per render
