#!/usr/bin/python3
"""Render a vrquad scene with vtk.js 37's volume mapper in headless Chromium (external renderer protocol).

  /usr/bin/python3 vtkjs_render.py [--seed S] [--readback float|canvas] SCENE.json VOLUME.nrrd OUT.raw

OUT.raw: float32 little-endian RGBA, row 0 = top, column 0 = left; RGB premultiplied emission,
A = 1 - T. One JSON line on stdout. Exit 2: the scene asks for something vtk.js cannot do; exit 3:
the browser or vtk.js failed. The page is studies/web/vtkjs.mjs, driven by studies/web/render_page.mjs
(Debian's Chromium through playwright-core, WebGL2 on SwiftShader where there is no GPU).

vtk.js as read in its source (@kitware/vtk.js 37.4.3, the files named):
  - Rendering/OpenGL/glsl/vtkVolumeFS.glsl.js, applyBlend (composite): the first sample is at the
    ray's entry and weighs a fraction j = 0.01 + 0.99 u of a step (alpha 1 - (1 - a)^j); then samples
    at entry + (j + i) d, each a whole step; the last at the exit, weighing the steps left. Samples
    are composited front to back, C a + (1 - A) ..., and a ray stops at A > 0.99 with A set to 1.
    u (getFragmentSeed) is a hash of the pixel's coordinates plus a 32 x 32 texture of Math.random()
    (Rendering/OpenGL/VolumeMapper.js), so vtk.js always jitters; there is no switch. --seed seeds
    Math.random (render_page.mjs): a stochastic renderer, certified with --seeds.
  - VolumeMapper.js: the opacity table holds 1 - (1 - alpha)^(d / u) for ScalarOpacityUnitDistance
    u; this adapter sets u = d and alpha = 1 - exp(-tau d), so a whole step's opacity is exact. The
    tables are 1024 texels (Core/VolumeMapper.js's default opacityTextureWidth and colorTextureWidth,
    left as a user leaves them) sampled at evenly spaced nodes over the function's range and
    read with linear filtering at (s - lo) / (hi - lo), half a texel off at the ends (as VTK's GPU
    mapper). The opacity table is float where OES_texture_float_linear exists (SwiftShader has it);
    the colour table is 8-bit (Uint8ClampedArray of 255 C): C is rounded to a multiple of 1/255.
  - The blend state (RenderWindow.js: SRC_ALPHA, ONE_MINUS_SRC_ALPHA on colour; ONE,
    ONE_MINUS_SRC_ALPHA on alpha) over a zero background turns the shader's (C / A, A) into the
    premultiplied (I, 1 - T) that the protocol wants.
  - The camera is VTK's (Rendering/Core/Camera.js): set as vtk_render.py sets VTK's.

Read-back (--readback): "float" (the default) renders into an RGBA32F framebuffer put in place of
the canvas's (vtkjs.mjs), so the image is the shader's float32 output; "canvas" reads the canvas,
8 bits per channel, a floor of 1/510 under every error.
"""
import json, os, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":  # a render the adapter's shared process takes ends here, before numpy is imported
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import Refusal, adapter_parser, load_scene, read_nrrd, run_adapter, write_raw  # noqa: E402
from web import render_in_page  # noqa: E402
from vtk_render import camera_setup, check_scene, tables  # noqa: E402  (VTK's scene mapping; VTK itself is not imported)


def prepare(args):
    sc = load_scene(args.scene)
    if sc.get("shading") is not None:
        raise Refusal("shading: this adapter does not map vtk.js's lighting (its volume shading is not the scene's Blinn-Phong)")
    lo, hi, cam, W, H, d = check_scene(sc, jitters=True, centering="cell")
    vol = read_nrrd(args.volume)
    s, alpha, rgb = tables(sc, vol, d)
    view = camera_setup(cam, lo, hi, d)
    nz, ny, nx = vol.shape
    h = (hi - lo) / np.array([nx, ny, nz])  # cell-centred: sample i at lo + (i + 1/2) h, the box is the cells'
    job = {"width": W, "height": H, "dims": [nx, ny, nz], "origin": (lo + h / 2).tolist(), "spacing": h.tolist(),
           "opacity": {"s": s.tolist(), "alpha": alpha.tolist()},
           "color": {"s": s.tolist(), "rgb": [c.tolist() for c in rgb]},
           "sample_distance": d, "opacity_unit_distance": d, "readback": args.readback, "timed": args.timed,
           "camera": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in view.items() if k != "flip"}}
    return job, vol, view["flip"]


def render(args, job, vol, flip):
    img, report = render_in_page("vtkjs", job, np.ascontiguousarray(vol, "<f4").tobytes(), "volume.f32", args.seed)  # x fastest
    if flip: img = img[:, ::-1]
    write_raw(args.out, img)
    print(json.dumps({"renderer": "vtk.js 37.4.3", "seed": args.seed, **report}))


def main():
    p = adapter_parser(__doc__)
    p.add_argument("--seed", type=int, default=1, help="seeds Math.random, which vtk.js draws its jitter from")
    p.add_argument("--readback", choices=("float", "canvas"), default="float")
    run_adapter("vtkjs_render", "vtk.js", p, prepare, render, isolate=False)


if __name__ == "__main__":
    served(main, warm=[])  # shared_process.served: numpy and the protocol imported once, forked per render
