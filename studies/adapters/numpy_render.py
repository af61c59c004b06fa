#!/usr/bin/python3
"""A small numpy ray caster speaking vrquad's external-renderer protocol: the worked example of a
renderer written from scratch, and the controls of `vrquad certify` (tests/studies/CMakeLists.txt).

  /usr/bin/python3 numpy_render.py [--sample left|right|mid] [--steps equal|fixed] [--dtype float64|float32]
                                   [--drop-last] SCENE.json VOLUME.nrrd OUT.raw

It is a Riemann sum for both integrals: per step i of length d_i, sampled at one point of the step,
I = sum C_i tau_i d_i T_i, T_i = exp(-sum_{j<i} tau_j d_j) (or prod (1 - tau_j d_j) when the scene's
transmittance is "product"), A = 1 - T. Its options are the ways a correct renderer may differ from
vrquad's, each still first order (eqs. 24-29):
  --sample    where in the step tau and C are taken: its start (vrquad's), its end, its midpoint;
  --steps     equal: ceil(D / d) equal steps over the chord D (vrquad's); fixed: steps of exactly d and
              a shorter last one;
  --dtype     the arithmetic: float32 adds ~1e-7 relative per sample, far below the errors verified.
And one defect, the one VTK's FP mapper has: --drop-last with --steps fixed leaves out the last,
partial step, an error of up to one step's contribution per ray, O(d) like Riemann's own, so the
orders can hide it; the traversal map cannot.
Refuses (exit 2) rules other than Riemann, shading and effects.
"""
import argparse, json, os, sys, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
if __name__ == "__main__":  # a render the adapter's shared process takes ends here, before numpy is imported
    from shared_process import render_in_shared_process
    render_in_shared_process()

import numpy as np  # noqa: E402
from shared_process import served  # noqa: E402
from protocol import (Refusal, centering, clip, colors, effects_named, pixel_rays, read_nrrd, read_scene,  # noqa: E402
                      refuse_unless, rules, tf_eval, trilinear, write_raw)


def render(sc, vol, args):
    dt = np.dtype(args.dtype)
    inner, outer, transmittance = rules(sc)
    refuse_unless(inner == "riemann" and outer == "riemann", f"rules {inner}/{outer}: this renderer is a Riemann sum")
    refuse_unless(sc.get("shading") is None, "shading is not implemented")
    refuse_unless(not effects_named(sc), f"effects {effects_named(sc)} are not implemented")
    refuse_unless(not sc.get("exact_rays", False), "exact_rays is vrquad's own reference")
    cell = centering(sc) == "cell"
    lo, hi, d = sc["lo"].astype(dt), sc["hi"].astype(dt), dt.type(sc["d"])
    origins, dirs = (a.reshape(-1, 3).astype(dt) for a in pixel_rays(sc))
    enter, leave = clip(origins, dirs, lo, hi)
    chord = np.maximum(leave - enter, 0).astype(dt)
    enter = np.where(chord > 0, enter, 0).astype(dt)  # a ray that misses has enter = inf
    vol = vol.astype(dt)
    tau_tf, color_tf = sc.get("tau", {"type": "identity"}), colors(sc)
    out = np.zeros((len(chord), 4), dt)
    for start in range(0, len(chord), 1024):  # rays in chunks: [rays, steps] arrays stay small
        r = slice(start, start + 1024)
        D = chord[r]
        if args.steps == "equal":
            n = np.where(D > 0, np.ceil(D / d), 0).astype(int)
            length = np.where(n > 0, D / np.maximum(n, 1), 0).astype(dt)
            m = int(n.max(initial=0))
            k = np.arange(m, dtype=dt)[None, :]
            a = k * length[:, None]                        # each step's start along the chord
            widths = np.where(k < n[:, None], length[:, None], 0).astype(dt)
        else:
            full = np.floor(D / d).astype(int)
            m = int(full.max(initial=0)) + 1
            k = np.arange(m, dtype=dt)[None, :]
            a = k * d
            widths = np.clip(D[:, None] - a, 0, d).astype(dt)  # d, then the remainder, then 0
            if args.drop_last: widths = np.where(widths < d, 0, widths).astype(dt)
        at = a + {"left": 0, "right": 1, "mid": 0.5}[args.sample] * widths
        x = origins[r, None, :] + (enter[r, None] + at)[..., None] * dirs[r, None, :]
        s = trilinear(vol, lo, hi, cell, x.astype(dt)).astype(dt)
        tau = tf_eval(tau_tf, s).astype(dt)
        depth = tau * widths
        if transmittance == "product":
            T = np.cumprod(np.concatenate([np.ones((depth.shape[0], 1), dt), 1 - depth[:, :-1]], axis=1), axis=1)
            T_end = T[:, -1] * (1 - depth[:, -1]) if m else np.ones(depth.shape[0], dt)
        else:
            before = np.cumsum(depth, axis=1) - depth
            T = np.exp(-before)
            T_end = np.exp(-depth.sum(axis=1))
        for c in range(3):
            out[r, c] = (tf_eval(color_tf[c], s).astype(dt) * depth * T).sum(axis=1)
        out[r, 3] = 1 - T_end
    return out.reshape(sc["H"], sc["W"], 4)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sample", choices=("left", "right", "mid"), default="left")
    p.add_argument("--steps", choices=("equal", "fixed"), default="equal")
    p.add_argument("--dtype", choices=("float64", "float32"), default="float64")
    p.add_argument("--drop-last", action="store_true", help="the defect: leave out each ray's last partial step")
    p.add_argument("scene"); p.add_argument("volume"); p.add_argument("out")
    args = p.parse_args()
    if args.drop_last and args.steps != "fixed": p.error("--drop-last needs --steps fixed")
    try:
        sc = read_scene(args.scene)
        vol = read_nrrd(args.volume)
        t0 = time.perf_counter()
        img = render(sc, vol, args)
        seconds = time.perf_counter() - t0
    except Refusal as e:
        print(f"numpy_render: refused: {e}", file=sys.stderr); sys.exit(2)
    except (KeyError, IndexError, ValueError, TypeError) as e:
        print(f"numpy_render: refused: malformed scene or volume: {e!r}", file=sys.stderr); sys.exit(2)
    write_raw(args.out, img)
    print(json.dumps({"renderer": "numpy_render", "version": np.__version__, "render_seconds": seconds,
                      "sample": args.sample, "steps": args.steps, "dtype": args.dtype, "drop_last": args.drop_last}))


if __name__ == "__main__":
    served(main, warm=[])  # shared_process.served: numpy and the protocol imported once, forked per render
