#!/usr/bin/env python3
"""vrquad from Python: a transfer function defined in numpy, its image, its verification by step
refinement (Algorithm 1 against the known solution, eq. 38) and the convergence plot.

    PYTHONPATH=build/release/python python3 raycast/python/example.py [convergence.png]

Exits 1 when the observed order misses the expected one. The expected k = 1 is Riemann's: the
linear table's kinks would allow 2 (raycast/problem/scene.hpp, smoothness_order).
"""
import sys

import matplotlib
matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt
import numpy as np

import vrquad

s = np.linspace(0, 1, 9)  # the transfer functions' nodes in s
scene = {"field": {"type": "xyz"},  # s = xyz on the unit cube, the paper's parallel camera
         "tau": {"type": "piecewise_linear", "x": s, "y": 4 * s * (1 - s) + 0.5},  # extinction per unit length
         "color": {"type": "piecewise_linear", "x": s, "y": np.sqrt(s)},
         "image": {"width": 32, "height": 32}, "step": 0.25}
image = vrquad.render(scene)  # (32, 32, 4): R, G, B, A = 1 - T
result = vrquad.verify(scene, "step", levels=6)  # d = 1/4 .. 1/128
levels = result.to_dict()
plt.loglog(levels["r"], levels["error"], "o-", label=f"observed k = {result.fit.order:.2f}")
plt.loglog(levels["r"], levels["error"][0] * (levels["r"] / levels["r"][0]) ** result.expected, "--",
           label=f"expected k = {result.expected:g}")
plt.xlabel("step d"), plt.ylabel("max |I - F| over pixels"), plt.legend()
plt.savefig(sys.argv[1] if len(sys.argv) > 1 else "convergence.png", dpi=100)

print(f"image {image.shape}, alpha {image[..., 3].min():.3f} .. {image[..., 3].max():.3f}")
print(f"{result.verdict}: k = {result.fit.order:.3f}, expected {result.expected:g}: {'PASS' if result.passed else 'FAIL'}")
sys.exit(0 if result.passed else 1)
