"""The browser adapters (studies/adapters/vtkjs_render.py, niivue_render.py) on scenes whose image
is known in closed form, rendered in headless Chromium. Run by CTest `web_adapters` (pytest).

With tau and C constant, every ray of the default parallel camera crosses the unit box along z,
D = 1. vtk.js's per-sample opacities 1 - (1 - a)^w with a = 1 - exp(-tau d) (the adapter's table,
vtkjs_render.py) multiply to exactly exp(-tau D) whatever the jitter: A = 1 - exp(-tau), I = C A,
to float32 rounding over ~100 samples (1e-5). C = 0.6 is 153 / 255 exactly, so neither renderer's
8-bit colour table rounds it.
"""
import json, os, subprocess, sys

import numpy as np
import pytest

ADAPTERS = os.path.join(os.path.dirname(__file__), "..", "..", "studies", "adapters")
ADAPTER = os.path.join(ADAPTERS, "vtkjs_render.py")
NIIVUE = os.path.join(ADAPTERS, "niivue_render.py")


def scene(tmp_path, tau, color=0.6, centering="cell", step=0.01, width=8):
    n = 8
    s = np.linspace(1, 2, n * n * n).reshape(n, n, n)  # any field: tau and C are constant
    head = f"NRRD0004\ntype: double\ndimension: 3\nsizes: {n} {n} {n}\nendian: little\nencoding: raw\n\n"
    with open(tmp_path / "volume.nrrd", "wb") as f:
        f.write(head.encode() + s.astype("<f8").tobytes())
    sc = {"field": {"type": "grid", "source": "nrrd", "file": "volume.nrrd", "centering": centering},
          "tau": {"type": "constant", "value": tau}, "color": {"type": "constant", "value": color},
          "image": {"width": width, "height": width}, "step": step}
    (tmp_path / "scene.json").write_text(json.dumps(sc))
    return tmp_path / "scene.json", tmp_path / "volume.nrrd"


def render(sc, vol, out, *flags, adapter=ADAPTER):
    run = subprocess.run([sys.executable, adapter, *flags, str(sc), str(vol), str(out)], capture_output=True, text=True)
    image = np.fromfile(out, "<f4").reshape(-1, 4) if run.returncode == 0 else None
    return run, image


def test_constant_medium_is_exact(tmp_path):
    sc, vol = scene(tmp_path, tau=1.0)
    run, img = render(sc, vol, tmp_path / "a.raw", "--seed", "3")
    assert run.returncode == 0, run.stderr
    a = 1 - np.exp(-1.0)
    assert np.abs(img[:, 3] - a).max() < 1e-5
    assert np.abs(img[:, :3] - 0.6 * a).max() < 1e-5
    assert json.loads(run.stdout)["render_seconds"] > 0


def test_shared_page_is_a_fresh_page(tmp_path):
    # A render posted to the shared server, in a page that rendered before, equals one in a browser
    # of its own (VRQUAD_SHARED_BROWSER=0), byte for byte, for the same seed.
    sc, vol = scene(tmp_path, tau=1.0)
    data = json.loads(sc.read_text())
    data["tau"] = {"type": "ramp", "lo": 1, "hi": 2, "scale": 3}
    sc.write_text(json.dumps(data))
    render(sc, vol, tmp_path / "warm.raw", "--seed", "5")
    posted, shared = render(sc, vol, tmp_path / "s.raw", "--seed", "7")
    assert posted.returncode == 0 and "did not answer" not in posted.stderr, posted.stderr  # posted, not a browser of its own
    run = subprocess.run([sys.executable, ADAPTER, "--seed", "7", str(sc), str(vol), str(tmp_path / "f.raw")], capture_output=True,
                         text=True, env=dict(os.environ, VRQUAD_SHARED_BROWSER="0"))
    assert run.returncode == 0, run.stderr
    assert np.array_equal(shared, np.fromfile(tmp_path / "f.raw", "<f4").reshape(-1, 4))


def test_seed_reproduces_and_varies(tmp_path):
    # tau varying along the rays, so that where the jitter puts the samples shows in the image.
    sc, vol = scene(tmp_path, tau=1.0)
    data = json.loads(sc.read_text())
    data["tau"] = {"type": "ramp", "lo": 1, "hi": 2, "scale": 3}
    sc.write_text(json.dumps(data))
    _, one = render(sc, vol, tmp_path / "1.raw", "--seed", "1")
    _, again = render(sc, vol, tmp_path / "1b.raw", "--seed", "1")
    _, other = render(sc, vol, tmp_path / "2.raw", "--seed", "2")
    assert one is not None and np.array_equal(one, again)
    assert not np.array_equal(one, other)
    assert np.abs(one - other).max() < 0.05  # the jitter moves each sample by less than a step


def test_faint_samples_vanish(tmp_path):
    # vtk.js drops a sample whose opacity is below 0.001 (vtkVolumeFS.glsl.js, getColorForValue):
    # tau d = 5e-4 renders nothing, though the exact image has A = 1 - exp(-0.05) = 0.049.
    # tau d = 2e-3, above the threshold, renders (A = 1 - exp(-0.2)), so the black is the threshold's.
    sc, vol = scene(tmp_path, tau=0.05)
    run, img = render(sc, vol, tmp_path / "f.raw")
    assert run.returncode == 0, run.stderr
    assert np.abs(img).max() == 0
    sc, vol = scene(tmp_path, tau=0.2)
    run, img = render(sc, vol, tmp_path / "g.raw")
    assert run.returncode == 0, run.stderr
    assert np.abs(img[:, 3] - -np.expm1(-0.2)).max() < 1e-5


def test_niivue_constant_medium(tmp_path):
    # NiiVue steps one voxel, h = 1/8, with the colormap's alpha 1 - exp(-tau h) in 8 bits
    # (niivue_render.py), from entry + ran h while the position is <= the ray's length: 8 samples,
    # or 9 where its pixel hash ran rounds to 0 (then both the entry and the exit are sampled). So
    # A = 1 - (1 - a8)^N, a8 = round(255 a) / 255, N = 8 or 9, output as A' = A / 0.95, and over
    # black a pixel shows C A A' (the final blend multiplies by the alpha again). All exact in
    # float32 but the 8-bit a8, so 1e-5 again.
    sc, vol = scene(tmp_path, tau=1.0, width=16)
    run, img = render(sc, vol, tmp_path / "n.raw", adapter=NIIVUE)
    assert run.returncode == 0, run.stderr
    a8 = np.rint(255 * -np.expm1(-1.0 / 8)) / 255
    closed = {n: (1 - (1 - a8) ** n) / 0.95 for n in (8, 9)}
    n = np.where(np.abs(img[:, 3] - closed[8]) < 1e-5, 8, np.where(np.abs(img[:, 3] - closed[9]) < 1e-5, 9, 0))
    assert np.all(n > 0), img[n == 0]
    assert np.mean(n == 8) > 0.95
    a = np.where(n == 8, closed[8], closed[9])
    assert np.abs(img[:, :3] - (0.6 * a * a * 0.95)[:, None]).max() < 1e-5
    assert json.loads(run.stdout)["step_used"] == 1 / 8


REFUSALS = [("node-centred", {"centering": "node"}), ("shading", {"shading": {}})]
NIIVUE_REFUSALS = [("perspective", {"camera": {"projection": "perspective"}}),
                   ("oblique", {"camera": {"forward": [0, 0.6, 0.8], "up": [0, 0.8, -0.6]}}),
                   ("off-centre", {"camera": {"window": [0, 0.8, 0, 0.8]}})]


def test_niivue_early_termination(tmp_path):
    # tau h = 0.5: a8 = 100 / 255 per voxel, and A = 1 - (1 - a8)^k passes 0.95 at k = 7 (0.9692),
    # where the ray stops. A' = A / 0.95 = 1.02 > 1: the canvas clamps the blend's source, so a
    # pixel shows C A and an alpha of 1 (niivue_render.py applies that to the float read-back).
    sc, vol = scene(tmp_path, tau=4.0)
    run, img = render(sc, vol, tmp_path / "t.raw", adapter=NIIVUE)
    assert run.returncode == 0, run.stderr
    a8 = np.rint(255 * -np.expm1(-0.5)) / 255
    a = 1 - (1 - a8) ** 7
    assert 1 - (1 - a8) ** 6 <= 0.95 < a
    assert np.abs(img[:, 3] - 1).max() < 1e-6
    assert np.abs(img[:, :3] - 0.6 * a).max() < 1e-5


@pytest.mark.parametrize("adapter,what,change", [(ADAPTER, *r) for r in REFUSALS] + [(NIIVUE, *r) for r in REFUSALS + NIIVUE_REFUSALS])
def test_refusals(tmp_path, adapter, what, change):
    sc, vol = scene(tmp_path, tau=1.0)
    data = json.loads(sc.read_text())
    if "centering" in change: data["field"]["centering"] = change["centering"]
    else: data.update(change)
    sc.write_text(json.dumps(data))
    run, _ = render(sc, vol, tmp_path / "r.raw", adapter=adapter)
    assert run.returncode == 2 and "refused" in run.stderr, (what, run.stderr)
