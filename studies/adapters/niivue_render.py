#!/usr/bin/python3
"""Render a vrquad scene with NiiVue 0.69's 3D render view in headless Chromium (external renderer protocol).

  /usr/bin/python3 niivue_render.py [--readback float|canvas] SCENE.json VOLUME.nrrd OUT.raw

OUT.raw: float32 little-endian RGBA, row 0 = top, column 0 = left; RGB what NiiVue shows over black,
A its opacity. One JSON line on stdout. Exit 2: the scene asks for something NiiVue cannot do;
exit 3: the browser or NiiVue failed. The page is studies/web/niivue.mjs, driven by
studies/web/render_page.mjs (Debian's Chromium through playwright-core, WebGL2 on SwiftShader).

NiiVue as read in its source (@niivue/niivue 0.69.0; the paths are those of its build's source map):
  - src/shader-srcs.ts, fragRenderShader (kRenderInit, the loop, kRenderTail): a ray starts where it
    enters the volume's box and steps one voxel (sliceSize = len / lenVox): NiiVue's step is fixed
    by the grid, and the scene's d is not expressible (it is reported beside the step used). A
    first pass strides 1.9 voxels to the first sample of opacity >= 0.01 and backs up one stride;
    the start is then moved by ran = fract(sin(dot(gl_FragCoord.xy, ...)) * 43758.5453) of a step, a
    hash of the pixel, the same in every frame: a deterministic jitter, with no switch. Samples of
    opacity < 0.01 are skipped; the rest are composited front to back with no correction for the
    step (opacityCorrection = stepSize / sliceSize = 1), so the colormap's alpha is per voxel: this
    adapter sets it to 1 - exp(-tau h), h the voxel's size along the ray, so that the opacity is
    per distance. The ray stops at A > 0.95, and the output alpha is A / 0.95.
  - The colormap is applied before the ray cast (fragOrientShader into an RGBA8 3-D texture,
    interpolated linearly by the ray caster): colours and opacities are interpolated after the
    lookup, 8 bits each. The lookup table is 256 RGBA8 entries read with linear filtering at
    t = (f - cal_min) / (cal_max - cal_min), entry m at t = (m + 1/2) / 256; this adapter puts entry
    m at s = s_min + m (s_max - s_min) / 255 by its choice of cal_min and cal_max. A value just above
    cal_min is raised to t = 2/256 (fragOrientShader).
  - The final blend (src/niivue/rendering/VolumeRenderer.ts, drawImage3D: SRC_ALPHA,
    ONE_MINUS_SRC_ALPHA) multiplies the premultiplied colour by the alpha again: over black a pixel
    shows I A', and the framebuffer's alpha, over a transparent background, is A'^2 (A' = A / 0.95);
    OUT.raw holds that I A' and A' (the root of the alpha read back), with A' clamped to 1 as the
    canvas clamps the blend's source (a ray stopped past 0.95 shows I and A = 1).
  - The volume box is the voxels' outer edges (src/nvimage/RenderingUtils.ts, toNiivueObject3D):
    cell-centred grids. The projection is orthographic only (SceneRenderer.ts, calculateMvpMatrix),
    centred on the volume's centre with half height 0.8 furthestFromPivot / volScaleMultiplier; the
    view comes from azimuth and elevation. This adapter writes the volume as NIfTI with an affine
    that puts the camera's forward, right and up on NiiVue's view at azimuth 180, elevation 0
    (rays along -Y, screen right -X, up +Z in RAS), so it takes axis-aligned parallel cameras
    centred on the box.

Read-back (--readback): "float" (the default) an RGBA32F framebuffer in place of the canvas's
(studies/web/readback.mjs); "canvas" the canvas's 8 bits. NiiVue's own textures are 8-bit either way.
"""
import json, os, struct, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":  # a render the adapter's shared process takes ends here, before numpy is imported
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import Refusal, adapter_parser, colors, read_nrrd, read_scene, run_adapter, tf_eval, write_raw  # noqa: E402
from web import render_in_page  # noqa: E402

AZIMUTH, ELEVATION = 180.0, 0.0
VIEW = {"forward": np.array([0, -1, 0]), "right": np.array([-1, 0, 0]), "up": np.array([0, 0, 1])}  # in RAS, at AZIMUTH, ELEVATION


def axis(v, name):
    v = np.asarray(v, float)
    a = int(np.argmax(np.abs(v)))
    if abs(abs(v[a]) - 1) > 1e-12 or np.abs(np.delete(v, a)).max() > 1e-12:
        raise Refusal(f"camera {name} {v.tolist()} is not a coordinate axis: NiiVue reorients volumes to the nearest axes "
                      "(its oblique path is not mapped here)")
    return a, np.sign(v[a])


def to_ras(cam):
    """The 3x3 M with RAS = M p: the camera's right, up and forward onto NiiVue's view's."""
    M = np.zeros((3, 3))
    for name in ("right", "up", "forward"):
        a, sign = axis(cam[name], name)
        M[:, a] += sign * VIEW[name]
    if abs(abs(np.linalg.det(M)) - 1) > 1e-9: raise Refusal("camera right, up and forward are not three distinct axes")
    return M


def nifti(vol, lo, h, M):
    """A NIfTI-1 file (float32, sform) of vol [k, j, i], sample (i, j, k) at RAS M (lo + (idx + 1/2) h)."""
    nz, ny, nx = vol.shape
    head = bytearray(352)
    struct.pack_into("<i", head, 0, 348)
    struct.pack_into("<8h", head, 40, 3, nx, ny, nz, 1, 1, 1, 1)
    struct.pack_into("<hhh", head, 70, 16, 32, 0)  # datatype float32, bitpix
    struct.pack_into("<8f", head, 76, 1, *h, 1, 1, 1, 1)
    struct.pack_into("<fff", head, 108, 352, 1, 0)  # vox_offset, scl_slope, scl_inter
    struct.pack_into("<hh", head, 252, 0, 2)  # qform unknown, sform aligned
    A = M * h[None, :]
    offset = M @ (lo + h / 2)
    for r in range(3): struct.pack_into("<4f", head, 280 + 16 * r, *A[r], offset[r])
    head[344:348] = b"n+1\0"
    return bytes(head) + np.ascontiguousarray(vol, "<f4").tobytes()


def prepare(args):
    sc = read_scene(args.scene)
    field = sc.get("field", {})
    if field.get("type") != "grid": raise Refusal("only grid fields can be handed to NiiVue")
    if field.get("centering", "node") != "cell":
        raise Refusal("node-centred grids: NiiVue's volume box is the voxels' outer edges (RenderingUtils.ts), its grids are cell-centred")
    if sc.get("shading") is not None: raise Refusal("shading: NiiVue's render shader has no Blinn-Phong lighting to map the scene's onto")
    eff = sc.get("effects", {})
    if eff.get("early_termination", 0) > 0 or eff.get("quantize_bits", 0) > 0 or any(eff.get("sample_offset", [0, 0, 0])):
        raise Refusal("effects (early_termination / quantize_bits / sample_offset) are not modelled in NiiVue")
    if sc.get("exact_rays", False): raise Refusal("exact_rays cannot be rendered by NiiVue")
    cam, W, H, lo, hi = sc["camera"], sc["W"], sc["H"], sc["lo"], sc["hi"]
    if cam["projection"] != "parallel": raise Refusal("perspective: NiiVue's 3-D view is orthographic only (SceneRenderer.ts, calculateMvpMatrix)")
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    if abs((uhi - ulo) / W - (vhi - vlo) / H) > 1e-9 * (vhi - vlo) / H: raise Refusal("non-square pixels: NiiVue's view has one scale")
    M = to_ras(cam)
    c, r, u, f = (np.asarray(cam[k], float) for k in ("center", "right", "up", "forward"))
    centre = 0.5 * (lo + hi)
    window_centre = c + 0.5 * (ulo + uhi) * r + 0.5 * (vlo + vhi) * u
    lateral = (centre - window_centre) - ((centre - window_centre) @ f) * f
    if np.abs(lateral).max() > 1e-9 * np.abs(hi - lo).max():
        raise Refusal("the window is not centred on the box: NiiVue centres its view on the volume's centre")
    corners = np.array([[(lo, hi)[(m >> a) & 1][a] for a in range(3)] for m in range(8)])
    if ((corners - window_centre) @ f).min() < -1e-9 * np.abs(hi - lo).max():
        raise Refusal("the box extends behind the image plane (vrquad's rays start there, NiiVue's at the box)")
    vol = read_nrrd(args.volume)
    nz, ny, nx = vol.shape
    h = (hi - lo) / np.array([nx, ny, nz])
    step = float(h[axis(f, "forward")[0]])  # one voxel along the ray: NiiVue's step
    smin, smax = float(vol.min()), float(vol.max())
    if smax <= smin: smin, smax = smin - 0.5, smax + 0.5
    s = np.linspace(smin, smax, 256)
    tau = tf_eval(sc.get("tau", {"type": "identity"}), s)
    if np.any(np.isnan(tau) | (tau < 0)): raise Refusal("tau < 0 somewhere on the data range")
    rgb = [tf_eval(tf, s) for tf in colors(sc)]
    if any(np.any(np.isnan(x) | (x < -1e-12) | (x > 1 + 1e-12)) for x in rgb):
        raise Refusal("emission outside [0, 1]: NiiVue's colormap entries are 8-bit")
    byte = lambda x: np.rint(255 * np.clip(x, 0, 1)).astype(int).tolist()  # noqa: E731
    span = (smax - smin) * 256 / 255  # entry m of 256, read at (m + 1/2) / 256 of it, is at s_min + m (s_max - s_min) / 255
    cal_min = smin - (smax - smin) / 510
    job = {"width": W, "height": H, "readback": args.readback, "timed": args.timed,
           "colormap": {"R": byte(rgb[0]), "G": byte(rgb[1]), "B": byte(rgb[2]), "A": byte(-np.expm1(-tau * step)),
                        "I": list(range(256))},
           "cal_min": cal_min, "cal_max": cal_min + span, "azimuth": AZIMUTH, "elevation": ELEVATION,
           "pivot": (M @ centre).tolist(), "half_height": 0.5 * ((vhi - vlo) if W >= H else (uhi - ulo))}
    return job, nifti(vol, lo, h, M), step, sc["d"]


def render(args, job, volume, step, asked):
    img, report = render_in_page("niivue", job, volume, "volume.nii")
    # The framebuffer holds C_acc A' and A'^2 (the final blend's SRC_ALPHA on both), unclamped;
    # the canvas clamps the blend's source to [0, 1] first, so past early termination (A' up to
    # 1/0.95) it shows C_acc and an alpha of 1. That is applied here (read-back float; the canvas
    # read-back has it already).
    alpha = np.sqrt(img[..., 3])
    over = alpha > 1
    img[..., :3][over] /= alpha[over][:, None]
    img[..., 3] = np.minimum(alpha, 1)
    write_raw(args.out, img)
    print(json.dumps({"renderer": "NiiVue 0.69.0", "step_used": step, "step_asked": asked, **report}))


def main():
    p = adapter_parser(__doc__)
    p.add_argument("--readback", choices=("float", "canvas"), default="float")
    run_adapter("niivue_render", "NiiVue", p, prepare, render, isolate=False)


if __name__ == "__main__":
    served(main, warm=[])  # shared_process.served: numpy and the protocol imported once, forked per render
