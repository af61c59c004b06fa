"""VTK's GPU mapper with UseJittering on (studies/adapters/vtk_render.py --mapper gpu --jitter), and
ParaView, which turns it on (paraview_render.py --jitter paraview, its default), as the report card
certifies them: deterministic renderers, since the noise texture is made once and is the same in
every render. Run by CTest `vtk_gpu_jitter` (pytest; the adapter starts its X server, as in the card).

The jitter is visible (it moves each sample by a fraction of d = 0.05: the image changes by O(d)
against UseJittering off) and repeatable (two renders are byte-identical), which is what lets the
card judge it without seeds.
"""
import json, os, subprocess

import numpy as np
import pytest

from test_web_adapters import scene

ADAPTER = os.path.join(os.path.dirname(__file__), "..", "..", "studies", "adapters", "vtk_render.py")
PARAVIEW = ["/bin/sh", os.path.join(os.path.dirname(ADAPTER), "paraview_xvfb.sh")]  # as the card runs it
GPU = ["/usr/bin/python3", ADAPTER, "--mapper", "gpu"]


def render(sc, vol, out, *flags, command=GPU):
    run = subprocess.run([*command, *flags, str(sc), str(vol), str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return np.fromfile(out, "<f4")


def varying_scene(tmp_path):
    sc, vol = scene(tmp_path, tau=1.0, centering="node", width=16, step=0.05)
    data = json.loads(sc.read_text())
    data["tau"] = {"type": "ramp", "lo": 1, "hi": 2, "scale": 3}  # tau varies along the rays
    sc.write_text(json.dumps(data))
    return sc, vol


def test_jitter_is_visible_and_fixed(tmp_path):
    sc, vol = varying_scene(tmp_path)
    one, two = render(sc, vol, tmp_path / "1.raw", "--jitter"), render(sc, vol, tmp_path / "2.raw", "--jitter")
    off = render(sc, vol, tmp_path / "off.raw")
    assert np.array_equal(one, two)
    assert 1e-3 < np.abs(one - off).max() < 0.1  # O(d) = 0.05 times the tau variation along a step


@pytest.mark.skipif(subprocess.run([*PARAVIEW, "--installed"]).returncode != 0, reason="no ParaView (.ci/setup paraview)")
def test_paraview_jitter_is_visible_and_fixed(tmp_path):
    sc, vol = varying_scene(tmp_path)
    pv = dict(command=[*PARAVIEW, "--mode", "smart"])
    one, two = render(sc, vol, tmp_path / "1.raw", **pv), render(sc, vol, tmp_path / "2.raw", **pv)
    off = render(sc, vol, tmp_path / "off.raw", "--jitter", "off", **pv)
    assert np.array_equal(one, two)
    assert 1e-3 < np.abs(one - off).max() < 0.1


def test_jitter_needs_the_gpu_mapper(tmp_path):
    sc, vol = scene(tmp_path, tau=1.0, centering="node")
    run = subprocess.run(["/usr/bin/python3", ADAPTER, "--mapper", "fp", "--jitter", str(sc), str(vol), str(tmp_path / "x.raw")],
                         capture_output=True, text=True)
    assert run.returncode == 2 and "refused" in run.stderr
