"""shared_process.own_x_server, the X server VTK's adapter renders on (one per shared adapter process):
it accepts this user's connections with its cookie and no other, and it goes with its process,
whether that leaves the block or is killed. Run by CTest `x_server` (pytest, where Xvfb is)."""
import ctypes, glob, os, signal, subprocess, sys, time

import pytest

ADAPTERS = os.path.join(os.path.dirname(__file__), "..", "..", "studies", "adapters")
sys.path.insert(0, ADAPTERS)
import shared_process  # noqa: E402

try:
    X11 = ctypes.CDLL("libX11.so.6")
except OSError:
    pytest.skip("no libX11 to connect with", allow_module_level=True)
X11.XOpenDisplay.restype = ctypes.c_void_p
X11.XOpenDisplay.argtypes = [ctypes.c_char_p]
X11.XCloseDisplay.argtypes = [ctypes.c_void_p]


def connects(display, auth):
    os.environ["XAUTHORITY"] = auth
    d = X11.XOpenDisplay(display.encode())
    if d: X11.XCloseDisplay(d)
    return bool(d)


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"  # a zombie has gone
    except FileNotFoundError:  # reaped meanwhile
        return False


def test_cookie_and_end(tmp_path):
    with shared_process.own_x_server() as x:
        assert os.environ["DISPLAY"] == x.env["DISPLAY"]
        assert oct(os.stat(x.env["XAUTHORITY"]).st_mode & 0o777) == "0o600"
        assert connects(x.env["DISPLAY"], x.env["XAUTHORITY"])
        assert not connects(x.env["DISPLAY"], str(tmp_path / "no-cookie"))  # another user's process has no cookie
        pid, auth, display = x.process.pid, x.env["XAUTHORITY"], x.env["DISPLAY"]
    assert not alive(pid) and not os.path.exists(auth)
    assert not os.path.exists(f"/tmp/.X11-unix/X{display[1:]}")  # SIGTERM: Xvfb removed its socket
    assert os.environ.get("XAUTHORITY") != auth  # the environment restored


def test_dies_with_its_process():
    code = ("import sys, time; sys.path.insert(0, sys.argv[1]); import shared_process\n"
            "with shared_process.own_x_server() as x:\n    print(x.process.pid, flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code, ADAPTERS], stdout=subprocess.PIPE, text=True)
    pid = int(holder.stdout.readline())
    assert alive(pid)
    holder.send_signal(signal.SIGKILL)  # no finally runs: the kernel's parent-death signal ends Xvfb
    holder.wait()
    for _ in range(100):
        if not alive(pid): break
        time.sleep(0.05)
    assert not alive(pid)
    for left in glob.glob(os.path.join(shared_process.private_directory(), f"xauth-{holder.pid}*")):
        os.remove(left)  # the cookie a killed process could not remove
