#!/usr/bin/python3
"""Render a vrquad scene with yt 4.1's volume renderer (external renderer protocol).

  /usr/bin/python3 yt_render.py [--vertices exact|yt] [--perspective] [--timed N] SCENE.json VOLUME.nrrd OUT.raw

OUT.raw: float32 little-endian RGBA, row 0 = top (v_hi), column 0 = left (u_lo); R, G, B the VRI,
A = 1 - T. One JSON line on stdout. Exit 2: the scene asks for what yt cannot do faithfully; exit 3:
yt failed. No OpenGL (yt's KDTree volume renderer is Cython on the CPU): no xvfb needed.

How yt renders (sources read: /usr/lib/python3/dist-packages/yt/...):
  - data: yt.load_uniform_grid holds cell-centred data, but its volume renderer never samples it:
    utilities/amr_kdtree/amr_kdtree.py:AMRKDTree.get_brick_data asks the grid for
    get_vertex_centered_data (data_objects/index_subobjects/grid_patch.py; by default, no ghost
    zones, interpolators.pyx:ghost_zone_interpolate: trilinear from the cell centres to the
    vertices, linearly extrapolated at the faces) and image_samplers.pyx:VolumeRenderSampler.sample
    interpolates those vertex values trilinearly (fixed_interpolator.cpp:offset_interpolate).
    So yt's interpolant is a node-centred trilinear field on the cells' vertices.
    --vertices exact (default): the uniform grid is loaded with the vertices of the scene's
    interpolant as its cell corners, and the grid's get_vertex_centered_data is replaced by one
    returning those vertex values (the cell data yt holds are their cell averages; the renderer
    does not read them). Node-centred: n nodes -> n - 1 cells whose vertices ARE the nodes, so yt's
    trilinear interpolant is exactly the scene's. Cell-centred: 2n cells per axis, vertices at the
    faces and centres of the scene's cells, valued by vrquad's clamped cell-centred trilinear
    interpolant (multilinear on every fine cell, hence reproduced exactly).
    --vertices yt: cell-centred scenes only, the stock yt path: the n^3 cells are loaded as they
    are and yt makes its own vertex values (a smoothed, extrapolated reconstruction, not the scene's
    field: a finding, not a mapping). Node-centred scenes are refused under it (yt has no nodal
    grid data; the nodes as cells would move the box by half a cell).
  - step: the KDTree traversal (grid_traversal.pyx:walk_volume) visits every cell a ray crosses and
    VolumeRenderSampler.sample takes n = num_samples (old_camera.py's `sub_samples`, now
    VolumeSource.num_samples) samples per crossing, at the midpoints of n equal parts of it: the
    step is (length of the crossing) / n, varying from cell to cell; the first sample is half a
    step inside each cell. The adapter sets n = max(1, round(L / d)), L = min over axes of
    h_a / |f_a| (the longest chord of a cell along the view direction f; for axis-aligned rays
    every chord); the effective step L / n equals d only when L / d is an integer (printed as
    "effective_step"). Left visible: steps not d, partial chords at oblique rays, and n >= 1: yt
    never steps over a cell, so cells shorter than d get a sample each (steps below d).
  - rules: riemann/riemann accepted with either transmittance (yt's is the product one, below;
    the expected step order, 1, is the same); other inner/outer rules are refused.
  - compositing (utilities/lib/field_interpolation_tables.pxd:FIT_eval_transfer, grey_opacity on):
    per sample of length dt (in units of the ray parameter t, t = 0..1 over the ray vector),
        rgba[c] = dt * E_c + max(1 - dt * A, 0) * rgba[c],  c = R, G, B, A,
    new samples going in front of what is accumulated (back to front). ColorTransferFunction
    weights the R, G, B tables by the alpha table (weight_table_id = 3): E_c = C_c(s) * alpha(s),
    and A = alpha(s) (channel 3's "emission" is the alpha table too: rgba[3] = 1 - prod(1 - dt A)).
    With alpha(s) = L_t tau(s), C_c(s) = the scene's colour, L_t = |ray vector| (the physical
    length of t = 0..1), dt * A = tau * (step length), dt * E_c = C_c tau (step length):
        I_c = sum_k C_c tau_k dl_k prod_{j in front of k} (1 - tau_j dl_j),   A = 1 - prod (1 - tau dl)
    the Riemann sum with the product transmittance, converging to the VRI at first order. yt's
    own 1 - tau dl (not exp(-tau dl)), its clamp at 0, its midpoint placement, its tables (linear
    interpolation between TF_BINS nodes, the data range [smin, smax] spanning all but the two outer
    bins; 0 at and beyond the bounds and at s = 0 / subnormal s: FIT_get_value tests isnormal)
    are left visible.
  - camera (visualization/volume_rendering/lens.py, camera.py, utilities/lib/lenses.pyx):
    PlaneParallelLens rays start on the plane back_center = focus - width[2]/2 normal and run along
    normal * width[2] (normal = focus - position), compositing back to front: the image is seen
    from the +normal side. So normal = -forward and the image plane is front_center. Pixel vi sits
    at width[0] (vi / (res - 1) - 1/2) (edge to edge, lenses.pyx:generate_vector_info_plane_parallel),
    so width[0] = (u_hi - u_lo)(W - 1)/W puts yt's pixels on vrquad's pixel centres (W, H >= 2).
    Scene.composite rotates the image by 180 degrees; east = north x normal = up x (-forward).
  - PerspectiveLens is refused: its rays start at the camera and march away from it with the same
    back-to-front update, so the nearest sample ends up at the back (the emission is weighted as
    seen from the far side); and its ray vectors have per-pixel lengths (max_length / width[2] times
    the vector to the image plane point), so one table cannot hold tau per unit length for every
    pixel. --perspective renders it anyway (alpha scaled by the central ray's length, pixels placed
    as above with width[2] = focal) to measure what that does.
"""
import json, os, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":  # a render the adapter's shared process takes ends here, before numpy is imported
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import (Refusal, centering, colors, effects_named, read_nrrd, read_scene, refuse_unless,  # noqa: E402
                      adapter_parser, rules, run_adapter, tf_eval, trilinear, write_raw)

TF_BINS = 16385  # yt's table nodes: linear interpolation between them (FIT_get_value)
FIELD = ("stream", "scalar")


class YtFailure(Exception):
    """yt reported an error or produced no usable image (exit 3)."""


# ---------------------------------------------------------------- scene pieces

def check_scene(sc, args):
    """Refuse what yt cannot honour."""
    cent = centering(sc)
    refuse_unless(cent in ("node", "cell"), f"unknown centering {cent!r}")
    if args.vertices == "yt":
        refuse_unless(cent == "cell", "--vertices yt needs cell-centred data: yt has no node-centred grids "
                                      "(the nodes as cells would move the box by half a cell)")
    inner, outer, trans = rules(sc)
    refuse_unless(inner == "riemann" and outer == "riemann",
                  f"rules {inner}/{outer}: yt takes midpoint samples per cell crossing (Riemann) only")
    refuse_unless(trans in ("exp", "product"), f"transmittance {trans!r}")
    on = effects_named(sc)
    refuse_unless(not on, f"effects {on}: yt's KDTree renderer has no counterpart")
    refuse_unless(sc.get("shading") is None,
                  "shading: yt's LightSourceRenderSampler adds (1 + l.grad) to unnormalized gradients, not Blinn-Phong")
    refuse_unless(not sc.get("exact_rays", False), "exact_rays cannot be rendered by yt")
    W, H = sc["W"], sc["H"]
    refuse_unless(W >= 2 and H >= 2, "images narrower than 2 pixels: yt places pixel i at i / (res - 1)")
    cam = sc["camera"]
    c, r, u, f = (np.array(cam[k], float) for k in ("center", "right", "up", "forward"))
    frame = np.array([r, u, f])
    refuse_unless(np.allclose(frame @ frame.T, np.eye(3), atol=1e-9), "camera right/up/forward are not orthonormal")
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    refuse_unless(uhi > ulo and vhi > vlo, "empty window")
    if cam["projection"] == "perspective":
        refuse_unless(args.perspective,
                      "perspective: yt's PerspectiveLens composites back to front along rays that start at the "
                      "camera (the nearest sample ends up behind), and its per-pixel ray lengths make tau per "
                      "unit length impossible to set for all pixels (--perspective renders it anyway)")
        refuse_unless(W == H and abs((uhi - ulo) - (vhi - vlo)) <= 1e-12 * (vhi - vlo),
                      "perspective: yt forces width[1] = width[0] H / W over H - 1 pixel gaps: needs W = H, square window")
        refuse_unless(abs(ulo + uhi) <= 1e-12 * (uhi - ulo) and abs(vlo + vhi) <= 1e-12 * (vhi - vlo),
                      "perspective: yt's image plane is centred on the view axis (off-centre window)")
        refuse_unless(float(cam["focal"]) > 0, "perspective: focal must be > 0")
    else:
        refuse_unless(cam["projection"] == "parallel", f"unknown projection {cam['projection']!r}")
    return cent


def vertex_grid(sc, vol, cent):
    """The vertex values [i, j, k] (x first, yt's order) yt's sampler is to interpolate, and the
    number of cells per axis: the nodes themselves, or vrquad's cell-centred interpolant at the
    faces and centres of its cells (2n cells)."""
    if cent == "node":
        return np.ascontiguousarray(vol.transpose(2, 1, 0), np.float64)
    lo, hi = sc["lo"], sc["hi"]
    n = np.array(vol.shape[::-1])
    axes = [lo[a] + np.arange(2 * n[a] + 1) * (hi[a] - lo[a]) / (2 * n[a]) for a in range(3)]
    X = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    return np.ascontiguousarray(trilinear(vol, lo, hi, True, X), np.float64)


def yt_vertex_range(cells):
    """The range of the vertex values yt itself makes from cell data (grid_patch.py:
    get_vertex_centered_data, no ghost zones: interpolators.pyx:ghost_zone_interpolate, which
    extrapolates linearly at the faces, so beyond the cells' range)."""
    from yt.utilities.lib.interpolators import ghost_zone_interpolate
    out = np.zeros(np.array(cells.shape) + 1)
    ghost_zone_interpolate(1, np.ascontiguousarray(cells, "=f8"), np.full(3, 0.5), out, np.zeros(3))
    return float(out.min()), float(out.max())


def tables(sc, smin, smax, length):
    """yt's ColorTransferFunction tables, [smin, smax] strictly inside their bounds (FIT_get_value
    returns 0 at and beyond them): alpha = length * tau, R, G, B = C (weighted by alpha in yt)."""
    # One bin beyond each end, so that smin and smax are table nodes: the bins over the data are
    # those of [smin, smax], and the outer nodes (never interpolated towards by data in range) hold
    # the end values.
    if not smax > smin: smin, smax = smin - 0.5e-3 * max(1.0, abs(smin)), smax + 0.5e-3 * max(1.0, abs(smax))
    dbin = (smax - smin) / (TF_BINS - 3)
    b0, b1 = smin - dbin, smax + dbin
    x = np.linspace(b0, b1, TF_BINS)
    xs = np.clip(x, smin, smax)
    tau = tf_eval(sc.get("tau", {"type": "identity"}), xs)
    rgb = [np.asarray(tf_eval(t, xs), float) for t in colors(sc)]
    refuse_unless(np.all(np.isfinite(tau)) and all(np.all(np.isfinite(c)) for c in rgb),
                  "tau or C not finite on the data range")
    refuse_unless(np.all(tau >= 0), f"tau < 0 on the data range [{smin:.6g}, {smax:.6g}] of the vertex values yt samples")
    return (b0, b1), x, length * tau, rgb


def camera_setup(sc, lo, hi):
    """yt camera parameters (focus, position, north, width) mapping its pixels onto vrquad's, the
    physical length of the ray parameter t = 0..1, the column flip."""
    cam, W, H = sc["camera"], sc["W"], sc["H"]
    c, r, up, f = (np.array(cam[k], float) for k in ("center", "right", "up", "forward"))
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    corners = np.array([[(lo, hi)[(m >> a) & 1][a] for a in range(3)] for m in range(8)])
    w0, w1 = (uhi - ulo) * (W - 1) / W, (vhi - vlo) * (H - 1) / H
    if cam["projection"] == "parallel":
        pc = c + 0.5 * (ulo + uhi) * r + 0.5 * (vlo + vhi) * up  # the window centre: front_center
        depth = float(max(((corners - pc) @ f).max(), 0.0))
        w2 = 1.01 * depth + 1e-3 * float(np.linalg.norm(hi - lo))  # back_center just beyond the box
        normal = -f
        focus = pc + 0.5 * w2 * f
        position = focus - w2 * normal  # only its direction from the focus matters here
        east = np.cross(up, normal)
        return dict(lens="plane-parallel", focus=focus, position=position, north=up,
                    width=[w0, w1, w2], length=w2, flip=bool(east @ r > 0))
    eye = c - float(cam["focal"]) * f
    fl = float(cam["focal"])
    # lens.py:PerspectiveLens._get_sampler_params: ray vector = (plane point) * max_length / width[2],
    # max_length = |position - domain centre| + |domain width| / 2; the central ray is that long.
    max_length = float(np.linalg.norm(eye - 0.5 * (lo + hi)) + 0.5 * np.linalg.norm(hi - lo))
    east = np.cross(up, f)
    return dict(lens="perspective", focus=eye + fl * f, position=eye, north=up, width=[w0, w1, fl],
                length=max_length, flip=bool(east @ r > 0))


def sub_samples(sc, h):
    """n per cell crossing and the effective step L / n (see the docstring)."""
    f = np.abs(np.array(sc["camera"]["forward"], float))
    L = float(min(h[a] / f[a] for a in range(3) if f[a] > 1e-12))
    n = max(1, int(round(L / sc["d"])))
    return n, L / n


# ---------------------------------------------------------------- yt

def build(sc, vol, args, cent):
    import yt
    from yt.visualization.volume_rendering.api import ColorTransferFunction, Scene, create_volume_source
    yt.set_log_level(40)
    lo, hi = sc["lo"], sc["hi"]
    bbox = np.column_stack([lo, hi])
    if args.vertices == "exact":
        vert = vertex_grid(sc, vol, cent)
        cells = 0.125 * sum(vert[a:a + vert.shape[0] - 1, b:b + vert.shape[1] - 1, e:e + vert.shape[2] - 1]
                            for a in (0, 1) for b in (0, 1) for e in (0, 1))
        smin, smax = float(vert.min()), float(vert.max())
    else:
        vert, cells = None, np.ascontiguousarray(vol.transpose(2, 1, 0), np.float64)
        smin, smax = yt_vertex_range(cells)
    dims = np.array(cells.shape)
    ds = yt.load_uniform_grid({FIELD[1]: (cells, "")}, cells.shape, bbox=bbox, nprocs=1,
                              periodicity=(False, False, False))
    used = []
    if vert is not None:
        grid = ds.index.grids[0]
        refuse_unless(len(ds.index.grids) == 1, "yt split the grid")

        def vertex_data(fields, smoothed=True, no_ghost=False):  # replaces grid_patch.py's averaging
            used.append(True)
            return {fld: vert for fld in fields}
        grid.get_vertex_centered_data = vertex_data
    view = camera_setup(sc, lo, hi)
    bounds, x, alpha, rgb = tables(sc, smin, smax, view["length"])
    tf = ColorTransferFunction(bounds, nbins=TF_BINS, grey_opacity=True)
    for table, y in zip(tf.funcs, rgb + [alpha]):
        if not np.allclose(table.x, x, rtol=0, atol=1e-12 * max(1.0, abs(bounds[0]), abs(bounds[1]))):
            raise YtFailure("transfer function abscissae differ from the adapter's")
        table.y = np.ascontiguousarray(y, np.float64)
    n, step = sub_samples(sc, (hi - lo) / dims)

    scene = Scene()
    src = create_volume_source(ds.all_data(), FIELD)
    src.set_log(False)
    src.set_use_ghost_zones(False)
    src.transfer_function = tf
    src.num_samples = n
    src.num_threads = int(sc.get("threads", 0))
    scene.add_source(src)
    cam = scene.add_camera(ds, lens_type=view["lens"])
    cam.resolution = (sc["W"], sc["H"])
    cam.focus = ds.arr(view["focus"], "code_length")
    cam.set_position(ds.arr(view["position"], "code_length"), north_vector=view["north"])
    cam.width = ds.arr(view["width"], "code_length")
    uv = np.asarray(cam.unit_vectors)
    want_normal = (view["focus"] - view["position"]) / np.linalg.norm(view["focus"] - view["position"])
    if not (np.allclose(uv[2], want_normal, atol=1e-12) and np.allclose(uv[1], view["north"], atol=1e-12)):
        raise YtFailure(f"camera unit vectors {uv.tolist()} are not the requested frame")
    return scene, src, view, n, step, used


def render(args, sc, vol, cent):
    import yt
    scene, src, view, n, step, used = build(sc, vol, args, cent)
    W, H = sc["W"], sc["H"]
    times, img = [], None
    for _ in range(1 + args.timed):  # the first builds the bricks (vertex data): setup
        t0 = time.perf_counter(); img = scene.render(); times.append(time.perf_counter() - t0)
    img = np.asarray(img, np.float64)
    if img.shape != (W, H, 4): raise YtFailure(f"yt image is {img.shape}, not {(W, H, 4)}")
    if args.vertices == "exact" and not used: raise YtFailure("yt did not ask the grid for its vertex data")
    # Scene.composite's image, after its 180-degree turn: [a, b] with east decreasing along a,
    # north (= up) decreasing along b, so row j = b; column i = a when east = -right.
    out = img.transpose(1, 0, 2)
    if view["flip"]: out = out[:, ::-1]
    if not np.all(np.isfinite(out)): raise YtFailure("non-finite pixels")
    write_raw(args.out, out)
    print(json.dumps({"renderer": "yt", "version": yt.__version__, "lens": view["lens"],
                      "render_seconds": min(times[1:]), "timed_render_seconds": times[1:],
                      "first_render_seconds": times[0], "width": W, "height": H, "sub_samples": n,
                      "step": sc["d"], "effective_step": step, "vertices": args.vertices, "centering": cent,
                      "tf_bins": TF_BINS, "ray_length": view["length"]}))


def prepare(args):
    """Read and check everything that can be refused, before yt is touched (exit 2)."""
    sc = read_scene(args.scene)
    cent = check_scene(sc, args)
    vol = read_nrrd(args.volume)
    if args.vertices == "exact":
        vr = vertex_grid(sc, vol, cent); srange = (float(vr.min()), float(vr.max()))
    else:
        srange = yt_vertex_range(vol.transpose(2, 1, 0))
    view = camera_setup(sc, sc["lo"], sc["hi"])
    tables(sc, *srange, view["length"])
    return sc, vol, cent


def main():
    p = adapter_parser(__doc__)
    p.add_argument("--vertices", choices=("exact", "yt"), default="exact",
                   help="exact: yt samples the scene's interpolant; yt: yt's own cell-to-vertex reconstruction")
    p.add_argument("--perspective", action="store_true", help="render perspective scenes although yt cannot faithfully")
    # yt's renderer is Cython on the CPU: no driver to crash, so it runs here (YtFailure or
    # anything yt raised is exit 3).
    run_adapter("yt_render", "yt", p, prepare, render, isolate=False)


if __name__ == "__main__":
    served(main, warm=["yt"])  # shared_process.served: one process that imported these, forked per render
