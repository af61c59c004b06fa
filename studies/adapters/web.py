"""The browser half of the web adapters (vtkjs_render.py, niivue_render.py): a job and its volume
rendered by studies/web/render_page.mjs in headless Chromium, read back as float32 RGBA, row 0 on
top.

Chromium is shared: the first render starts `render_page.mjs --serve`, which keeps one Chromium
until two minutes pass without a render, and later renders post their jobs to it (a render that
starts Chromium and loads vtk.js afresh takes 1.8 s, one posted to a running server 0.46 s).
Its address is in CHROMIUM_ENDPOINT (default $TMPDIR/vrquad-UID/chromium-TAG.json, TAG from this
checkout's path and its pages' versions; taken under a lock, so that concurrent adapters start
one). A render posts its job there itself (HTTP, with the server's token); only a render with no
server to post to runs `render_page.mjs` as a client, which starts a browser of its own (a node
process per render was 0.19 CPU-s of a vtk.js render's 1, 2026-12-25). VRQUAD_SHARED_BROWSER=0
starts a browser per render instead.
"""
import hashlib, json, os, subprocess, sys, tempfile, urllib.request

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from shared_process import private_directory, shared_server  # noqa: E402

WEB = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "web")


def _alive(pid):
    try:
        os.kill(pid, 0)
        return True
    except OSError:
        return False


def shared_browser():
    """The address file of a running render server, started here if none runs; None when sharing is off."""
    if os.environ.get("VRQUAD_SHARED_BROWSER", "1") == "0": return None
    # One server per user, checkout and version of its pages: a server serves the pages it loaded.
    pages = sorted(f for f in os.listdir(WEB) if f.endswith(".mjs"))
    stamp = os.path.realpath(WEB) + "".join(f"{f}:{os.stat(os.path.join(WEB, f)).st_mtime_ns}" for f in pages)
    tag = hashlib.sha1(stamp.encode()).hexdigest()[:12]
    path = os.environ.get("CHROMIUM_ENDPOINT", os.path.join(private_directory(), f"chromium-{tag}.json"))

    def running():  # its address file, written once it serves, names a live process
        try:
            with open(path) as f:
                return _alive(json.load(f)["pid"])
        except (OSError, ValueError, KeyError):
            return False
    # outlives this adapter: the next render connects to it
    return shared_server(path, ["node", os.path.join(WEB, "render_page.mjs"), "--serve", path], running, 15)


def render_in_page(renderer, job, volume, name, seed=0):
    """Renders job with studies/web/RENDERER.mjs, its volume the bytes `volume` (the page fetches
    job["volume"], here `name`), Math.random seeded with seed; returns (rgba [H, W, 4] row 0 on
    top, the page's report)."""
    with tempfile.TemporaryDirectory(prefix=f"{renderer}_") as tmp:
        job = dict(job, volume=name)
        with open(os.path.join(tmp, name), "wb") as f:
            f.write(volume)
        raw, job_file = os.path.join(tmp, "image.raw"), os.path.join(tmp, "job.json")
        with open(job_file, "w") as f:
            json.dump(job, f)
        browser = shared_browser()
        reply = _post(browser, {"renderer": renderer, "seed": seed, "job": job_file, "out": raw}) if browser else None
        if reply is None:  # a browser of its own (the server has just closed, or sharing is off)
            command = ["node", os.path.join(WEB, "render_page.mjs"), "--renderer", renderer, "--seed", str(seed), job_file, raw]
            run = subprocess.run(command, capture_output=True, text=True)
            sys.stderr.write(run.stderr)
            if run.returncode == 2: raise RuntimeError(f"render_page.mjs usage: {run.stderr.strip()}")
            if run.returncode != 0: raise RuntimeError(f"the page failed (exit {run.returncode})")
            reply = {"ok": True, "report": json.loads(run.stdout.strip().splitlines()[-1])}
        if not reply.get("ok"): raise RuntimeError(f"the page failed: {reply.get('error')}")
        img = np.fromfile(raw, "<f4").reshape(job["height"], job["width"], 4)[::-1]  # GL row 0 is the bottom
    return img, reply["report"]


_direct = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # 127.0.0.1, whatever http_proxy says


def _post(server, request):
    """render_page.mjs's reply to the job posted to the server whose address file is `server`
    ({ok, report} or {ok: false, error}); None when no server answers there."""
    try:
        with open(server) as f:
            address = json.load(f)
        post = urllib.request.Request(address["url"] + "/render", data=json.dumps(request).encode(), method="POST",
                                      headers={"x-vrquad-token": address["token"], "Content-Type": "application/json"})
        with _direct.open(post) as answer:
            return json.load(answer)
    except (OSError, ValueError, KeyError) as e:
        print(f"web.py: the browser's server in {server} did not answer ({e}): rendering in a browser of its own", file=sys.stderr)
        return None
