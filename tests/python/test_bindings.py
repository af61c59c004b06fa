"""The Python bindings against the C++ library on the same input, their errors, and their threading.

Run by CTest (python_bindings) with PYTHONPATH at the build tree's package and VRQUAD at the vrquad
program; the C++ side of each comparison is that program's output.
"""
import csv
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import vrquad

VRQUAD = os.environ.get("VRQUAD", "vrquad")
SOURCE = Path(__file__).resolve().parents[2]
SCENES = SOURCE / "studies" / "scenes"


def run(*args, check=True):
    return subprocess.run([VRQUAD, *map(str, args)], check=check, capture_output=True, text=True)


# --- Facts ----------------------------------------------------------------------------------------

def test_facts_are_the_rules_headers():
    # Orders as each rule's header documents them (quadrature/*.hpp).
    orders = {"riemann": 1, "trapezoid": 2, "simpson": 4, "gauss_legendre3": 6, "monte_carlo": 0.5, "jittered": 1.5}
    for name, k in orders.items():
        assert vrquad.rules[name].order == k, name
    assert vrquad.rules["monte_carlo"].stochastic and not vrquad.rules["riemann"].stochastic
    assert vrquad.rules["preintegrated"].exact_for_linear_scalar
    assert math.isinf(vrquad.transmittances["exp"].order) and vrquad.transmittances["taylor2"].order == 2
    assert set(vrquad.summations) == {"plain", "pairwise", "compensated"}
    assert vrquad.parse_composition("simpson/riemann/exp/compensated") == "simpson/riemann/exp"
    assert vrquad.expected_order("simpson/trapezoid/taylor3") == 2
    assert math.isinf(vrquad.expected_order("preintegrated/preintegrated/exp", scalar_is_linear=True))


# --- integrate_vri against vrquad table1 (Table 1's ray: s = l, tau = cos s, C = sin s, D = 1) ------

def table1_tau(s):  # Table1Ray's evaluation (quadrature/integrand.hpp), argument reduced the same way
    return np.where(s <= math.pi / 4, np.cos(s), np.sin(math.pi / 2 - s))


def table1_color(s):
    return np.where(s <= math.pi / 4, np.sin(s), np.cos(math.pi / 2 - s))


@pytest.fixture(scope="module")
def table1_curve(tmp_path_factory):
    out = tmp_path_factory.mktemp("table1")
    # In double, the order-6 pairs reach the rounding floor before their orders settle and the study
    # exits 1 (studies/README.md: why it runs them in long double); the curve is what is compared.
    run("table1", "--quick", "--no-cost", "--precision", "double", "--seeds", 4, "--out", out, check=False)
    with open(out / "table1_convergence.csv") as f:
        return list(csv.DictReader(f))


def test_integrate_vri_is_table1s_integral(table1_curve):
    exact = 1 - math.exp(-math.sin(1)) * (math.sin(1) + 1)
    checked = 0
    for row in table1_curve:
        composition = f"{row['inner']}/{row['outer']}/{row['transmittance']}"
        n, error = int(row["steps"]), float(row["error"])
        stochastic = vrquad.rules[row["inner"]].stochastic or vrquad.rules[row["outer"]].stochastic
        if error < 1e-7 or n > 4096:
            continue  # near the rounding floor the two evaluations of cos may differ in the last ulp
        seeds = range(4) if stochastic else [0]
        errors = [vrquad.integrate_vri(composition, 1.0, n, tau=table1_tau, color=table1_color, seed=seed).intensity - exact
                  for seed in seeds]
        ours = math.sqrt(np.mean(np.square(errors))) if stochastic else abs(errors[0])
        # The CSV has 10 significant digits (half a unit of the 10th: 5e-10 relative); both sides run
        # in double with compensated sums, whose rounding (~n eps |I| < 1e-12 here) is far below.
        assert ours == pytest.approx(error, rel=1e-9, abs=1e-13), (composition, n)
        checked += 1
    assert checked > 300


def test_inputs_given_as_samples_tables_and_callables_agree():
    via_none = vrquad.integrate_vri("trapezoid/simpson/exp", 2.0, 50, tau=0.7, color=1.0)
    via_samples = vrquad.integrate_vri("trapezoid/simpson/exp", 2.0, 50, scalar=[0.0, 2.0], tau=0.7, color=1.0)
    via_callable = vrquad.integrate_vri("trapezoid/simpson/exp", 2.0, 50, scalar=lambda l: l, tau=lambda s: 0.7 + 0 * s,
                                        color=lambda s: np.ones_like(s))
    assert via_samples.intensity == via_none.intensity == via_callable.intensity
    # Constant tau and C: I = C (1 - exp(-tau D)) exactly, and trapezoid x Simpson integrates a
    # constant tau exactly, leaving Simpson's O(d^4) on C tau e^{-tau l}.
    assert via_none.intensity == pytest.approx(1 - math.exp(-1.4), abs=1e-9)
    assert via_none.optical_depth == pytest.approx(1.4, rel=1e-15)
    x, y = np.array([0.0, 1.0, 2.0]), np.array([0.2, 1.0, 0.4])
    table = vrquad.integrate_vri("riemann/riemann/exp", 2.0, 64, tau=(x, y), color=0.5)
    interp = vrquad.integrate_vri("riemann/riemann/exp", 2.0, 64, tau=lambda s: np.interp(s, x, y), color=0.5)
    assert table.intensity == pytest.approx(interp.intensity, rel=1e-14)


def test_callables_are_called_per_batch_never_per_sample():
    calls = {"scalar": 0, "tau": 0, "color": 0}

    def counted(name, f):
        def g(x):
            calls[name] += 1
            return f(x)
        return g

    for composition in ["riemann/riemann/exp", "simpson/simpson/exp", "monte_carlo/gauss_legendre3/taylor2",
                        "preintegrated/preintegrated/exp"]:
        for k in calls:
            calls[k] = 0
        r = vrquad.integrate_vri(composition, 1.0, 10_000, scalar=counted("scalar", lambda l: 0.5 * l),
                                 tau=counted("tau", np.cos), color=counted("color", np.sin))
        assert r.steps == 10_000
        # One call per pass that lacked values: at most 4 passes ask (bindings.cpp); 10^4 steps ask
        # for at least 10^4 samples.
        assert max(calls.values()) <= 4 and r.evaluations["tau"] >= 10_000, (composition, calls)


def test_integrate_vri_refuses_bad_input():
    with pytest.raises(ValueError, match="unknown inner rule 'riemman'"):
        vrquad.integrate_vri("riemman/riemann/exp", 1.0, 4, tau=1.0, color=1.0)
    with pytest.raises(ValueError, match="n: at least one step"):
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 0, tau=1.0, color=1.0)
    with pytest.raises(ValueError, match="length"):
        vrquad.integrate_vri("riemann/riemann/exp", -1.0, 4, tau=1.0, color=1.0)
    with pytest.raises(ValueError, match="tau: must be >= 0"):
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 4, tau=-1.0, color=1.0)
    with pytest.raises(ValueError, match="tau: the callable returned -1"):
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 4, tau=lambda s: -1 + 0 * s, color=1.0)
    with pytest.raises(ValueError, match="color: the callable returned nan"):
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 4, tau=1.0, color=lambda s: np.full_like(s, np.nan))
    with pytest.raises(ValueError, match=r"returned 2 values for \d+ arguments"):
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 4, tau=lambda s: np.ones(2), color=1.0)
    with pytest.raises(TypeError, match="scalar: expected None"):
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 4, scalar=[[1.0]], tau=1.0, color=1.0)
    with pytest.raises(ZeroDivisionError):  # the callable's own exception comes through
        vrquad.integrate_vri("riemann/riemann/exp", 1.0, 4, tau=lambda s: 1 / 0, color=1.0)


# --- Scenes, render and exact_image against vrquad render ------------------------------------------

def rendered_by_vrquad(scene_file, tmp_path):
    out = tmp_path / "image.raw"
    run("render", scene_file, "-o", out)
    return out


@pytest.mark.parametrize("name", ["xyz.json", "perspective_rgb.json", "random_grid.json"])
def test_render_is_vrquad_renders_image(name, tmp_path):
    image = vrquad.render(SCENES / name)
    assert image.dtype == np.float64 and image.shape[2] == 4
    raw = np.fromfile(rendered_by_vrquad(SCENES / name, tmp_path), dtype="<f4").reshape(image.shape)
    # The raw file is the same doubles rounded to float32 (raycast/io/image_io.hpp): equal exactly.
    assert np.array_equal(image.astype(np.float32), raw)


def test_exact_image_is_the_exact_rays_render(tmp_path):
    import json
    scene = json.loads((SCENES / "perspective_rgb.json").read_text())
    scene["image"] = {"width": 16, "height": 12}
    exact = vrquad.exact_image(scene)
    scene["exact_rays"] = True
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    raw = np.fromfile(rendered_by_vrquad(tmp_path / "scene.json", tmp_path), dtype="<f4").reshape(exact.shape)
    assert np.array_equal(exact.astype(np.float32), raw)
    # And a dict with numpy values is the same scene as its lists.
    scene["image"] = {"width": np.int64(16), "height": 12}
    scene["color"]["b"]["y"] = np.array(scene["color"]["b"]["y"])
    assert np.array_equal(vrquad.render(scene), exact)


def test_scene_errors_name_the_key():
    with pytest.raises(ValueError, match=r"scene\.image\.width: expected a non-negative integer"):
        vrquad.render({"field": {"type": "xyz"}, "image": {"width": -3}})
    with pytest.raises(ValueError, match=r"scene\.fild: unknown key"):
        vrquad.render({"field": {"type": "xyz"}, "fild": 1})
    with pytest.raises(ValueError, match="cannot open the scene file"):
        vrquad.render("/nonexistent/scene.json")
    with pytest.raises(ValueError, match="Out of range float"):
        vrquad.render({"field": {"type": "xyz"}, "step": float("nan")})
    with pytest.raises(TypeError, match="expected a dict"):
        vrquad.render(42)
    # Physically invalid scenes (Scene::validate): a negative extinction on the field's values.
    with pytest.raises(ValueError, match=r"scene\.tau\.value: the extinction tau must be >= 0"):
        vrquad.render({"field": {"type": "xyz"}, "tau": {"type": "constant", "value": -1}})
    with pytest.raises(ValueError, match="the camera sees nothing of the box"):
        vrquad.verify({"field": {"type": "xyz"}, "camera": {"center": [10, 0, 0]}}, "step", levels=3)
    normal = vrquad.normalize_scene({"field": {"type": "xyz"}})
    assert normal["image"]["width"] == 32 and vrquad.normalize_scene(normal) == normal


# --- verify and the fits against vrquad verify -----------------------------------------------------

@pytest.mark.parametrize("refine,reference", [("step", "exact"), ("pixel", "none")])
def test_verify_is_vrquad_verify(refine, reference, tmp_path):
    scene = SCENES / "perspective_rgb.json"
    ours = vrquad.verify(scene, refine, levels=4, reference=reference)
    run("verify", scene, "--refine", refine, "--levels", 4, "--reference", reference, "--no-images", "--out", tmp_path)
    with open(tmp_path / "verify.csv") as f:
        rows = list(csv.DictReader(f))
    levels = ours.to_dict()
    assert len(rows) == len(ours.levels) == 4
    for row, level, error in zip(rows, ours.levels, levels["error"]):
        assert float(row["r"]) == pytest.approx(level.r, rel=1e-5)
        if row["error"]:  # 6 significant digits in the CSV
            assert float(row["error"]) == pytest.approx(error, rel=6e-6)
        assert (row["fitted"] == "*") == (ours.fit_first <= int(row["level"]) < ours.fit_first + ours.fit_count)
    # Trapezoid x trapezoid: k = 2 in d, which the ramp's kinks allow (scene.hpp); pixel size: k = 1
    # (eqs. 31-35).
    assert ours.passed and levels["passed"] and ours.expected == (2 if refine == "step" else 1)
    if reference == "exact":
        # E_0 is max |I_0 - F| over pixels of the red channel (eq. 38), recomputed here.
        truth = vrquad.exact_image(scene)
        assert levels["error"][0] == np.max(np.abs(ours.levels[0].image[..., 0] - truth[..., 0]))


def test_fit_order_is_the_least_squares_slope():
    r = 0.5 ** np.arange(6)
    error = 3 * r ** 2 * (1 + 0.1 * r)
    fit = vrquad.fit_order(r, error)
    slope = np.polyfit(np.log(r), np.log(error), 1)[0]
    assert fit.order == pytest.approx(slope, rel=1e-12) and fit.levels == 6
    # Eq. (49): F_i = F + beta r_i^k gives differences beta (1 - c^k) r_i^k, so k and beta return.
    F = 7 + 0.25 * r ** 1.5
    unknown = vrquad.fit_order_unknown_solution(r, np.abs(np.diff(F)))
    assert unknown.order == pytest.approx(1.5, abs=1e-12) and unknown.beta == pytest.approx(0.25, rel=1e-10)
    with pytest.raises(ValueError, match="one more parameter than differences"):
        vrquad.fit_order_unknown_solution(r, np.diff(F)[:-1])
    with pytest.raises(ValueError, match="grid refinement"):
        vrquad.verify({"field": {"type": "xyz"}}, "grid")
    with pytest.raises(ValueError, match="reference"):
        vrquad.verify({"field": {"type": "xyz"}}, reference="truth")


# --- The GIL and Ctrl-C ------------------------------------------------------------------------------

LONG = {"field": {"type": "xyz"}, "image": {"width": 1024, "height": 1024}, "step": 1e-4}


def test_render_releases_the_gil():
    scene = {"field": {"type": "xyz"}, "image": {"width": 256, "height": 256}, "step": 2e-4, "threads": 1}
    done = threading.Event()
    worker = threading.Thread(target=lambda: (vrquad.render(scene), done.set()))
    start = time.monotonic()
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    seconds = time.monotonic() - start
    # The main thread ran while the render did: about one tick per millisecond. Holding the GIL, the
    # render would have let it run only before it started and after it ended.
    assert seconds > 0.2 and ticks > 0.25 * seconds * 1000, (ticks, seconds)


def test_ctrl_c_interrupts_a_long_render():
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        vrquad.render(LONG)  # about 30 s on two cores
    assert time.monotonic() - start < 5
    # The flag is per call: the next render runs to the end.
    assert vrquad.render({"field": {"type": "xyz"}, "image": {"width": 4, "height": 4}}).shape == (4, 4, 4)


# --- The worked example ------------------------------------------------------------------------------

def test_example_script(tmp_path):
    figure = tmp_path / "convergence.png"
    done = subprocess.run([sys.executable, SOURCE / "raycast" / "python" / "example.py", figure],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "PASS" in done.stdout and figure.stat().st_size > 10_000
