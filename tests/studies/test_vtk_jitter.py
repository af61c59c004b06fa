"""VTK's GPU mapper with UseJittering on (studies/adapters/vtk_render.py --mapper gpu --jitter), as
the report card certifies it: a deterministic renderer, since its noise texture is made once and
is the same in every render. Run by CTest `vtk_gpu_jitter` (pytest, under xvfb-run as the card).

The jitter is visible (it moves each sample by a fraction of d = 0.05: the image changes by O(d)
against UseJittering off) and repeatable (two renders are byte-identical), which is what lets the
card judge it without seeds.
"""
import json, os, subprocess

import numpy as np

from test_web_adapters import scene

ADAPTER = os.path.join(os.path.dirname(__file__), "..", "..", "studies", "adapters", "vtk_render.py")
XVFB = ["xvfb-run", "-a", "-s", "-screen 0 2048x2048x24", "/usr/bin/python3", ADAPTER, "--mapper", "gpu"]


def render(sc, vol, out, *flags):
    run = subprocess.run([*XVFB, *flags, str(sc), str(vol), str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return np.fromfile(out, "<f4")


def test_jitter_is_visible_and_fixed(tmp_path):
    sc, vol = scene(tmp_path, tau=1.0, centering="node", width=32, step=0.05)
    data = json.loads(sc.read_text())
    data["tau"] = {"type": "ramp", "lo": 1, "hi": 2, "scale": 3}  # tau varies along the rays
    sc.write_text(json.dumps(data))
    one, two = render(sc, vol, tmp_path / "1.raw", "--jitter"), render(sc, vol, tmp_path / "2.raw", "--jitter")
    off = render(sc, vol, tmp_path / "off.raw")
    assert np.array_equal(one, two)
    assert 1e-3 < np.abs(one - off).max() < 0.1  # O(d) = 0.05 times the tau variation along a step


def test_jitter_needs_the_gpu_mapper(tmp_path):
    sc, vol = scene(tmp_path, tau=1.0, centering="node")
    run = subprocess.run(["/usr/bin/python3", ADAPTER, "--mapper", "fp", "--jitter", str(sc), str(vol), str(tmp_path / "x.raw")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "refused" in run.stderr
