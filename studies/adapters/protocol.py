"""The external-renderer protocol of vrquad, for adapters written in Python (raycast/README.md,
"Verifying your own renderer"): read a level's scene.json and volume.nrrd, evaluate its transfer
functions, trace its camera's pixel rays, and write the image back.

Conventions (the same as vrquad's, raycast/problem/*.hpp):
  - pixel (i, j), column i from the left, row j from the top, is the ray through the image-plane
    point center + u right + v up, u = u_lo + (i + 1/2)(u_hi - u_lo)/W, v = v_hi - (j + 1/2)(v_hi - v_lo)/H;
    parallel rays run along `forward`, perspective ones start at eye = center - focal forward;
  - a node-centred grid of n samples along an axis puts sample i at lo + i (hi - lo)/(n - 1), a
    cell-centred one at lo + (i + 1/2)(hi - lo)/n, holding the edge value in the half cell at a face;
  - the image is R, G, B = I per channel and A = 1 - T, written as float32 RGBA (raw), row 0 on top.

Exit statuses an adapter uses: 0 written, 2 refused (the scene asks for what the renderer cannot
express: raise Refusal), 3 the renderer failed.
"""
import argparse, json, os, sys

import numpy as np


class Refusal(Exception):
    """The scene asks for something the renderer cannot render faithfully (exit 2)."""


SCENE_KEYS = {"field", "box", "tau", "color", "camera", "image", "step", "rules", "compositing", "effects", "shading",
              "exact_rays", "seed", "threads"}


def load_scene(path):
    """scene.json as written, a Refusal when it cannot be read."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise Refusal(f"cannot read the scene: {e}")


def read_scene(path):
    """scene.json with the defaults of raycast/README.md filled in: the box's lo and hi as arrays,
    the camera dict complete, W and H, the step d."""
    sc = load_scene(path)
    if set(sc) - SCENE_KEYS: raise Refusal(f"scene keys this adapter does not know: {sorted(set(sc) - SCENE_KEYS)}")
    box = sc.get("box", {})
    sc["lo"], sc["hi"] = np.array(box.get("lo", [0, 0, 0]), float), np.array(box.get("hi", [1, 1, 1]), float)
    cam = {"projection": "parallel", "center": [0, 0, 0], "right": [1, 0, 0], "up": [0, 1, 0], "forward": [0, 0, 1],
           "window": [0, 1, 0, 1], "focal": 1.0}
    cam.update(sc.get("camera", {}))
    sc["camera"] = cam
    image = sc.get("image", {})
    sc["W"] = int(image.get("width", 32)); sc["H"] = int(image.get("height", sc["W"]))
    sc["d"] = float(sc.get("step", 1 / 64))
    if not sc["d"] > 0: raise Refusal("step must be > 0")
    return sc


def refuse_unless(condition, reason):
    if not condition: raise Refusal(reason)


def rules(sc):
    """(inner, outer, transmittance) of the scene, vrquad's defaults filled in."""
    r = sc.get("rules", {})
    return r.get("inner", "riemann"), r.get("outer", "riemann"), r.get("transmittance", "exp")


def effects_named(sc):
    """The names of the effects the scene turns on (raycast/problem/scene.hpp, Effects)."""
    e = sc.get("effects", {})
    on = [k for k in ("early_termination", "quantize_bits") if e.get(k, 0)]
    if e.get("jitter_start", False): on.append("jitter_start")
    if any(e.get("sample_offset", [0, 0, 0])): on.append("sample_offset")
    return on


def tf_eval(tf, s):
    """vrquad's transfer functions (raycast/problem/transfer.hpp), vectorised over the numpy array s."""
    t, k = tf.get("type"), float(tf.get("scale", 1.0))
    if t == "identity": return k * s
    if t == "sin": return k * np.sin(s)
    if t == "cos": return k * np.cos(s)
    if t == "constant": return np.full_like(s, float(tf["value"]))
    if t == "ramp": return k * np.clip((s - tf["lo"]) / (tf["hi"] - tf["lo"]), 0.0, 1.0)
    if t in ("piecewise_linear", "piecewise_constant"):
        x, y = np.asarray(tf["x"], float), np.asarray(tf["y"], float)
        if t == "piecewise_linear": return k * np.interp(s, x, y)  # constant beyond the ends
        return k * y[np.clip(np.searchsorted(x, s, side="right") - 1, 0, len(x) - 1)]
    if t == "opacity":
        a = tf_eval(tf["alpha"], s)
        if np.any((a < 0) | (a > 1)): raise Refusal("opacity transfer function leaves [0, 1]")
        with np.errstate(divide="ignore"):
            return -np.log1p(-a) / float(tf["reference_step"])
    raise Refusal(f"unknown transfer function type {t!r}")


def colors(sc):
    """The R, G and B transfer functions (one for all three, or one per channel)."""
    c = sc.get("color", {"type": "constant", "value": 1.0})
    if "type" in c: return [c, c, c]
    return [c.get(ch, {"type": "constant", "value": 1.0}) for ch in "rgb"]


def tf_nodes(tf):
    """The abscissae where a transfer function's slope changes (piecewise ones), else []."""
    if tf.get("type") in ("piecewise_linear", "piecewise_constant"): return list(map(float, tf["x"]))
    if tf.get("type") == "ramp": return [float(tf["lo"]), float(tf["hi"])]
    if tf.get("type") == "opacity": return tf_nodes(tf["alpha"])
    return []


def fill_vtk_tables(otf, ctf, s, alpha, rgb):
    """Set a vtkPiecewiseFunction (opacity alpha) and a vtkColorTransferFunction (rgb) to the nodes s,
    midpoint 0.5 and sharpness 0 each (AddPoint's and AddRGBPoint's). Node by node, VTK re-sorts
    every node at each one it adds: through ParaView's proxies, 1 s for each table at 4097 nodes;
    VTK's colour table alone, 2 s at 16384 (FillFromDataPointer adds them so). FillFromDataPointer
    (opacity) and BuildFunctionFromTable (colour) sort once; the latter places its evenly spaced
    nodes itself, at positions that can differ from np.linspace's in the last bit (the last node
    does), and those are set to s."""
    otf.FillFromDataPointer(len(s), np.ascontiguousarray(np.column_stack([s, alpha]).ravel()))
    ctf.BuildFunctionFromTable(s[0], s[-1], len(s), np.ascontiguousarray(np.column_stack(rgb).ravel()))
    node = [0.0] * 6
    for i in range(len(s)):
        ctf.GetNodeValue(i, node)
        want = [s[i], rgb[0][i], rgb[1][i], rgb[2][i], 0.5, 0.0]
        if node != want and ctf.SetNodeValue(i, want) != 1:
            raise RuntimeError(f"colour node {i} cannot be set to {want}")


def read_nrrd(path):
    """A 3-D raw float/double NRRD (the header vrquad/Teem writes) as an array [k, j, i]."""
    with open(path, "rb") as f:
        data = f.read()
    if not data.startswith(b"NRRD000"): raise Refusal(f"{path}: not a NRRD file")
    head, pos = {}, data.find(b"\n") + 1
    while True:  # "key: value" lines (and # comments) up to the first blank line
        nl = data.find(b"\n", pos)
        if nl < 0: raise Refusal(f"{path}: NRRD header has no blank line")
        line, pos = data[pos:nl].decode("ascii", "replace").rstrip("\r"), nl + 1
        if not line: break
        if line.startswith("#") or ":" not in line: continue
        key, _, value = line.partition(":")
        head[key.strip().lower()] = value.lstrip("=").strip()
    dtypes = {"float": "f4", "double": "f8"}
    if head.get("type", "").lower() not in dtypes: raise Refusal(f"{path}: type {head.get('type')!r}, need float/double")
    if head.get("encoding", "").lower() != "raw": raise Refusal(f"{path}: encoding {head.get('encoding')!r}, need raw")
    if "data file" in head or "datafile" in head: raise Refusal(f"{path}: detached data is not supported")
    if any(int(head.get(k, 0)) for k in ("line skip", "byte skip")): raise Refusal(f"{path}: skips unsupported")
    if head.get("dimension") != "3": raise Refusal(f"{path}: dimension {head.get('dimension')}, need 3")
    sizes = [int(v) for v in head.get("sizes", "").split()]
    if len(sizes) != 3 or min(sizes) < 2: raise Refusal(f"{path}: sizes {sizes}, need three sizes >= 2")
    order = ">" if head.get("endian", "little").lower() == "big" else "<"
    dt = np.dtype(order + dtypes[head["type"].lower()])
    n = sizes[0] * sizes[1] * sizes[2]
    body = data[pos:]
    if len(body) < n * dt.itemsize: raise Refusal(f"{path}: data section too short")
    vol = np.frombuffer(body, dt, count=n).astype(dt.newbyteorder("="))
    if not np.all(np.isfinite(vol)): raise Refusal(f"{path}: non-finite samples")
    return vol.reshape(sizes[2], sizes[1], sizes[0])


def centering(sc):
    f = sc.get("field", {})
    refuse_unless(f.get("type") == "grid", "only grid fields come through the protocol")
    return f.get("centering", "node")


def pixel_rays(sc):
    """Origins and unit directions of every pixel's ray, arrays [H, W, 3]."""
    cam, W, H = sc["camera"], sc["W"], sc["H"]
    ulo, uhi, vlo, vhi = map(float, cam["window"])
    u = ulo + (np.arange(W) + 0.5) * (uhi - ulo) / W
    v = vhi - (np.arange(H) + 0.5) * (vhi - vlo) / H
    c, r, up, fw = (np.asarray(cam[k], float) for k in ("center", "right", "up", "forward"))
    p = c + u[None, :, None] * r + v[:, None, None] * up
    if cam["projection"] == "parallel": return p, np.broadcast_to(fw, p.shape).copy()
    refuse_unless(cam["projection"] == "perspective", f"unknown projection {cam['projection']!r}")
    eye = c - float(cam["focal"]) * fw
    d = p - eye
    return np.broadcast_to(eye, p.shape).copy(), d / np.linalg.norm(d, axis=-1, keepdims=True)


def clip(origins, dirs, lo, hi):
    """Entry and exit parameters of the rays in the box (slab test); exit <= entry where a ray misses."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (lo - origins) / dirs, (hi - origins) / dirs
    near = np.where(np.isnan(t0), -np.inf, np.minimum(t0, t1)).max(axis=-1)
    far = np.where(np.isnan(t1), np.inf, np.maximum(t0, t1)).min(axis=-1)
    return np.maximum(near, 0.0), far


def trilinear(vol, lo, hi, cell, x):
    """vol interpolated trilinearly at the points x [..., 3] (clamped to the box)."""
    n = np.array(vol.shape[::-1], float)
    g = (x - lo) / (hi - lo) * (n if cell else n - 1) - (0.5 if cell else 0.0)
    g = np.clip(g, 0, n - 1)
    i0 = np.minimum(np.floor(g), n - 2).astype(int)
    f = g - i0
    out = np.zeros(x.shape[:-1], vol.dtype)
    for dz in (0, 1):
        for dy in (0, 1):
            for dx in (0, 1):
                w = (f[..., 0] if dx else 1 - f[..., 0]) * (f[..., 1] if dy else 1 - f[..., 1]) * (f[..., 2] if dz else 1 - f[..., 2])
                out += w.astype(vol.dtype) * vol[i0[..., 2] + dz, i0[..., 1] + dy, i0[..., 0] + dx]
    return out


def write_raw(path, rgba):
    """rgba [H, W, 4], row 0 on top, as float32 little-endian; atomically (no half-written image)."""
    tmp = path + ".tmp"
    np.ascontiguousarray(rgba, "<f4").tofile(tmp)
    os.replace(tmp, path)


def adapter_parser(doc):
    """The arguments every adapter takes: SCENE VOLUME OUT and --timed N; add the adapter's own."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--timed", type=int, default=1, help="timed renders after the first; the fastest is reported")
    p.add_argument("scene"); p.add_argument("volume"); p.add_argument("out")
    return p


def _attempt(name, what, render):
    """render(); the exit status: 0, 2 for a Refusal, 3 for anything else the renderer raised."""
    try:
        render()
        return 0
    except Refusal as e:
        print(f"{name}: refused: {e}", file=sys.stderr); return 2
    except Exception as e:
        print(f"{name}: {what} failed: {e!r}", file=sys.stderr); return 3


def run_isolated(name, what, render, out):
    """render() in a forked child, so that a crash inside the renderer (a segfault in a GL driver)
    still ends in exit 3 and leaves no image behind; a Refusal raised there exits 2, any other
    exception 3. Returns the exit status for sys.exit."""
    sys.stdout.flush(); sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        code = _attempt(name, what, render)
        sys.stdout.flush(); sys.stderr.flush()
        os._exit(code)
    status = os.waitpid(pid, 0)[1]
    if os.WIFSIGNALED(status):
        print(f"{name}: {what} crashed (signal {os.WTERMSIG(status)})", file=sys.stderr)
        if os.path.exists(out + ".tmp"): os.remove(out + ".tmp")
        return 3
    return os.waitstatus_to_exitcode(status)


def run_adapter(name, what, parser, prepare, render, isolate=True):
    """An adapter's main: parse, then prepare(args) reads and checks all that can be refused before
    the renderer starts (a Refusal, an unreadable volume or a malformed scene exits 2), then
    render(args, *prepared), in a forked child (run_isolated) when isolate, else here with the same
    exit statuses."""
    args = parser.parse_args()
    if args.timed < 1: parser.error("--timed must be at least 1")
    try:
        prepared = prepare(args)
    except Refusal as e:
        print(f"{name}: refused: {e}", file=sys.stderr); sys.exit(2)
    except OSError as e:
        print(f"{name}: refused: cannot read the volume: {e}", file=sys.stderr); sys.exit(2)
    except (KeyError, IndexError, ValueError, TypeError, AttributeError) as e:
        print(f"{name}: refused: malformed scene or volume: {e!r}", file=sys.stderr); sys.exit(2)
    work = lambda: render(args, *prepared)  # noqa: E731
    if isolate: sys.exit(run_isolated(name, what, work, args.out))
    code = _attempt(name, what, work)
    if code and os.path.exists(args.out + ".tmp"): os.remove(args.out + ".tmp")
    sys.exit(code)
