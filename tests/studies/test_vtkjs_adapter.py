"""The vtk.js adapter (studies/adapters/vtkjs_render.py) on scenes whose image is known in closed
form, rendered in headless Chromium. Run by CTest `vtkjs_adapter` (pytest).

With tau and C constant, every ray of the default parallel camera crosses the unit box along z,
D = 1, and vtk.js's per-sample opacities 1 - (1 - a)^w with a = 1 - exp(-tau d) (the adapter's
table, vtkjs_render.py) multiply to exactly exp(-tau D) whatever the jitter: A = 1 - exp(-tau),
I = C A, to float32 rounding over ~100 samples (1e-5). C = 0.6 is 153 / 255 exactly, so vtk.js's
8-bit colour table does not round it.
"""
import json, os, subprocess, sys

import numpy as np
import pytest

ADAPTER = os.path.join(os.path.dirname(__file__), "..", "..", "studies", "adapters", "vtkjs_render.py")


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


def render(sc, vol, out, *flags):
    run = subprocess.run([sys.executable, ADAPTER, *flags, str(sc), str(vol), str(out)], capture_output=True, text=True)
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
    sc, vol = scene(tmp_path, tau=0.05)
    run, img = render(sc, vol, tmp_path / "f.raw")
    assert run.returncode == 0, run.stderr
    assert np.abs(img).max() == 0


@pytest.mark.parametrize("what,change", [("node-centred", {"centering": "node"}), ("shading", {"shading": {}})])
def test_refusals(tmp_path, what, change):
    sc, vol = scene(tmp_path, tau=1.0)
    data = json.loads(sc.read_text())
    if "centering" in change: data["field"]["centering"] = change["centering"]
    else: data.update(change)
    sc.write_text(json.dumps(data))
    run, _ = render(sc, vol, tmp_path / "r.raw")
    assert run.returncode == 2 and "refused" in run.stderr, (what, run.stderr)
