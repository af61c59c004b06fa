"""The shared adapter process: an adapter renders in a child forked from one process per adapter
that has imported its renderer once, instead of importing it for every render (studies/adapters/
README.md, "One process per adapter"). An adapter calls render_in_shared_process() before its heavy
imports and served(main, warm) at its end. shared_server() starts any server that outlives its
client (the browsers' too, web.py), own_x_server() the X server VTK renders on. It imports nothing
but the standard library, so that a render's own process stays a small client.
"""
import contextlib, ctypes, fcntl, hashlib, importlib, json, os, select, signal, socket, struct, subprocess, sys, tempfile, threading, time, traceback, types

# A render is a process: vrquad runs the adapter's command once per level. Most of what such a
# process took was Python importing the renderer (yt 1.04 s of a 1.3 s render, vispy 0.46 s, VTK
# 0.37 s, 2026-12-25). This module keeps one process per adapter that has imported the renderer's
# modules, and forks it for each render: the child takes the render's argv, working directory,
# environment and standard streams, runs main(), and its exit status is the command's (3 if it
# died without one). The child is a copy of a process that has only imported modules (no window,
# context or renderer made). It dies with the render's command: when that process ends or is
# killed (vrquad's --timeout kills its process group), the child kills its own group, which
# run_isolated's grandchild is in. What a process reads only when it starts (the interpreter's
# flags, PYTHON*, LD_*, locale and thread-count variables, PATH, whose Xvfb it runs, and HOME,
# XDG_*, YT_* and VISPY_*, which yt and vispy read as they import) is part of the server's key, so
# a render that differs there gets a server of its own.
_KEYED_ENV = ("PYTHON", "LD_", "LANG", "LC_", "OMP_", "OPENBLAS", "MKL_", "PATH", "HOME", "XDG_", "YT_", "VISPY_")


def render_in_shared_process():
    """The client half, which an adapter calls first, before it imports numpy or its renderer (a
    tenth of a CPU-second per render for numpy alone): when the adapter's shared process (started
    here if none runs; it exits after two minutes with no render running or arriving) takes this
    render, this process exits here with the render's exit status. It returns when the render is
    this process's to do: the sharing is off (VRQUAD_SHARED_ADAPTER=0) or cannot be set up, the
    server went away before it took the render, or this process is the server."""
    global _asked
    _asked = True
    if _serving() or os.environ.get("VRQUAD_SHARED_ADAPTER", "1") == "0": return
    try:
        path = _adapter_socket()
        try:
            s = _connected(path)  # the server runs: no lock, no probe
        except OSError:
            shared_server(path, [sys.executable, *subprocess._args_from_interpreter_flags(), os.path.realpath(sys.argv[0]),
                                 "--serve-adapter", path], lambda: _accepts(path), 30)
            s = _connected(path)
    except Exception as e:  # noqa: BLE001 (no temp directory, a renderer that does not import: render here)
        print(f"{os.path.basename(sys.argv[0])}: no shared process ({e}); rendering in this one", file=sys.stderr)
        return
    request = json.dumps({"argv": sys.argv, "cwd": os.getcwd(), "env": dict(os.environ)}).encode()
    with s:
        try:
            socket.send_fds(s, [struct.pack("<I", len(request)) + request], [0, 1, 2])
            taken = _receive(s, 1)  # the child has the request, before it touches a stream
        except OSError:
            taken = None
        if taken is None: return  # the server went away before it took the render: render here
        try:
            status = _receive(s, 4)
        except OSError:
            status = None
    if status is None:
        print(f"{os.path.basename(sys.argv[0])}: the render's process ended without an exit status (crashed?)", file=sys.stderr)
        sys.exit(3)
    sys.exit(struct.unpack("<i", status)[0])


def served(main, warm, x_server=False):
    """The adapter's entry point, last: the server's loop when this process is the adapter's shared
    process, which starts its X server (x_server) and imports `warm` first; else main() here, render_in_shared_process() having left
    the render to this process (called here if the adapter did not). x_server: main() renders on
    an X server of the adapter's own (own_x_server), the server's or one for this render alone."""
    if _serving(): return _serve(sys.argv[2], main, warm, x_server)
    if not _asked: render_in_shared_process()
    return _on_own_x_server(main) if x_server else main()


_asked = False  # whether render_in_shared_process ran


def _serving():
    return len(sys.argv) == 3 and sys.argv[1] == "--serve-adapter"


def _receive(conn, n):
    data = b""
    while len(data) < n:
        part = conn.recv(n - len(data))
        if not part: return None
        data += part
    return data


def private_directory():
    """$TMPDIR/vrquad-UID, this user's alone (0700): the servers' sockets and the X cookies."""
    directory = os.path.join(tempfile.gettempdir(), f"vrquad-{os.getuid()}")
    os.makedirs(directory, mode=0o700, exist_ok=True)
    info = os.lstat(directory)
    if info.st_uid != os.getuid() or (info.st_mode & 0o077) or not os.path.isdir(directory):
        raise RuntimeError(f"{directory} is not a directory of this user's alone")
    return directory


def _adapter_socket():
    """Where this adapter's server listens. One server per user, adapter, version of the adapters'
    files (this directory's), interpreter, Python path, flags and keyed environment: a server
    serves the code it imported."""
    directory = private_directory()
    script = os.path.realpath(sys.argv[0])
    env = sorted((k, v) for k, v in os.environ.items() if k.startswith(_KEYED_ENV))
    here = os.path.dirname(os.path.realpath(__file__))
    versions = sorted((f, os.stat(os.path.join(here, f)).st_mtime_ns) for f in os.listdir(here) if f.endswith(".py"))
    stamp = json.dumps([script, os.stat(script).st_mtime_ns, versions, sys.executable, sys.path, str(sys.flags), env])
    path = os.path.join(directory, f"adapter-{hashlib.sha1(stamp.encode()).hexdigest()[:12]}.sock")
    if len(os.fsencode(path)) > 100: raise RuntimeError(f"socket path too long: {path}")
    return path


def shared_server(path, command, running, wait):
    """path, once a server that outlives this process runs there: if running() says none does, it
    is started as `command` (a new session, its output in path.log) and waited for up to `wait`
    seconds. Under path.lock, so that processes started together start one. The browser's server
    (web.py) and the adapters' (served) are started so."""
    with open(path + ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if running(): return path
        if os.path.exists(path): os.remove(path)
        with open(path + ".log", "w") as log:
            server = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=log, start_new_session=True)
        for _ in range(int(wait / 0.05)):
            if running(): return path
            if server.poll() is not None: break
            time.sleep(0.05)
    raise RuntimeError(f"{' '.join(command)} did not start within {wait} s (see {path}.log)")


def _connected(path):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.connect(path)
    except OSError:
        s.close()
        raise
    return s


def _accepts(path):
    try:
        _connected(path).close()  # the server's child for this connection sees no request and exits
        return True
    except OSError:
        return False


# The X server VTK renders on (Mesa's llvmpipe through GLX, no screen): one per adapter server,
# not one per render, since xvfb-run's shell, xauth and X server took 0.20 of a render's 0.64
# CPU-s (a VTK level render alone, 2026-12-25). -noreset: a server that resets when its last
# client leaves drops a connection made meanwhile (README.md). -displayfd: Xvfb picks a free
# display and writes its number once it accepts connections, so two servers starting together do
# not race for one. A cookie of its own (MIT-MAGIC-COOKIE-1, any display, in the private
# directory): other users' processes cannot connect.
@contextlib.contextmanager
def own_x_server(wait=30):
    """Xvfb for the duration: yields it as .process and {DISPLAY, XAUTHORITY} for it as .env, also
    set in os.environ (restored after). Xvfb ends when this process leaves the block or dies."""
    directory = private_directory()
    auth = os.path.join(directory, f"xauth-{os.getpid()}")
    field = lambda b: struct.pack(">H", len(b)) + b  # noqa: E731 (Xauthority: a family, then length-prefixed fields)
    saved = {k: os.environ.get(k) for k in ("DISPLAY", "XAUTHORITY")}
    parent, prctl = os.getpid(), ctypes.CDLL(None).prctl

    def end_with_parent():  # PR_SET_PDEATHSIG, SIGTERM: Xvfb then removes its lock and socket
        prctl(ctypes.c_int(1), ctypes.c_ulong(signal.SIGTERM))
        if os.getppid() != parent: os.kill(os.getpid(), signal.SIGTERM)  # the parent died before prctl

    x = None
    try:
        with open(os.open(auth, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), "wb") as f:
            f.write(struct.pack(">H", 0xFFFF) + field(b"") + field(b"") + field(b"MIT-MAGIC-COOKIE-1") + field(os.urandom(16)))
        read, write = os.pipe()
        try:
            with open(auth + ".log", "w") as log:
                x = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-auth", auth, "-nolisten", "tcp", "-noreset",
                                      "-screen", "0", "2048x2048x24"], pass_fds=[write], stdin=subprocess.DEVNULL,
                                     stdout=log, stderr=log, preexec_fn=end_with_parent)
            os.close(write)
            write = None
            number = b""
            while not number.endswith(b"\n") and select.select([read], [], [], wait)[0]:
                part = os.read(read, 16)
                if not part: break
                number += part
        finally:
            os.close(read)
            if write is not None: os.close(write)
        if not number.strip().isdigit():
            with open(auth + ".log") as log:
                raise RuntimeError(f"Xvfb did not start within {wait} s:\n{log.read()[-2000:]}")
        env = {"DISPLAY": f":{int(number)}", "XAUTHORITY": auth}
        os.environ.update(env)
        yield types.SimpleNamespace(process=x, env=env)
    finally:
        if x is not None:
            x.terminate()
            try:
                x.wait(5)
            except subprocess.TimeoutExpired:
                x.kill()
                x.wait()
        for k, v in saved.items():
            if v is None: os.environ.pop(k, None)
            else: os.environ[k] = v
        for name in (auth, auth + ".log"):
            try:
                os.remove(name)
            except OSError:
                pass


def _on_own_x_server(main):
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(own_x_server())
        except (OSError, RuntimeError) as e:  # exit 3: the renderer cannot run here
            print(f"{os.path.basename(sys.argv[0])}: no X server to render on (Debian: xvfb): {e}", file=sys.stderr)
            sys.exit(3)
        return main()


def _serve(path, main, warm, x_server=False, idle=120):
    # SIGTERM (pkill, a session's end) leaves through the finally blocks: the socket, the X server
    # and its cookie go. The X server first: where it cannot start, the server exits before the
    # imports, and the renders waiting for it render in their own processes (which say why).
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with own_x_server() if x_server else contextlib.nullcontext() as x:
        for module in warm: importlib.import_module(module)
        _accept_renders(path, main, x, idle)


def _accept_renders(path, main, x, idle):
    """Forks a child per render until `idle` seconds pass with no render running or arriving, or
    the X server ends; then stops accepting and waits for the renders still running, which the
    X server outlives."""
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    bound = os.stat(path).st_ino
    server.listen(16)
    server.settimeout(1)
    running, last = set(), time.monotonic()
    try:
        while True:
            for pid in list(running):  # the renders that ended
                if os.waitpid(pid, os.WNOHANG)[0]: running.discard(pid)
            if running: last = time.monotonic()
            try:
                conn, _ = server.accept()
            except socket.timeout:
                if time.monotonic() - last > idle: break
                continue
            last = time.monotonic()
            if x and x.process.poll() is not None:  # no X server to render on: the client renders in its own process
                print(f"Xvfb exited ({x.process.returncode}); the server stops", file=sys.stderr)
                conn.close()
                break
            sys.stdout.flush(); sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                try:
                    signal.signal(signal.SIGTERM, signal.SIG_DFL)
                    server.close()
                    _render_child(conn, main, x.env if x else {})
                finally:
                    os._exit(3)
            running.add(pid)
            conn.close()
    finally:
        # A client that connected as the wait ran out is reset before a child took its render
        # (no "t"), and renders in its own process.
        try:
            if os.stat(path).st_ino == bound: os.remove(path)
        except OSError:
            pass
        server.close()
        for pid in running:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass


def _render_child(conn, main, x_env):
    os.setpgid(0, 0)  # the render's group: killed whole when its command goes
    head, fds, _, _ = socket.recv_fds(conn, 4, 3)
    if len(head) < 4: os._exit(0)  # a probe (_accepts), not a render
    request = json.loads(_receive(conn, struct.unpack("<I", head)[0]))
    conn.sendall(b"t")

    def watch():  # the command's end (EOF: it exited or was killed) kills this render
        try:
            conn.recv(1)
        finally:
            os.killpg(0, signal.SIGKILL)
    threading.Thread(target=watch, daemon=True).start()
    code = 3
    try:
        for fd, to in zip(fds, (0, 1, 2)):
            os.dup2(fd, to)
            os.close(fd)
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        os.environ.update(x_env)  # the server's X display, not the command's
        sys.argv = request["argv"]
        try:
            main()
            code = 0
        except SystemExit as e:
            if e.code is None or isinstance(e.code, int): code = e.code or 0
            else: print(e.code, file=sys.stderr); code = 1
    except BaseException:
        try:
            traceback.print_exc()
        except BaseException:
            pass
    try:
        sys.stdout.flush(); sys.stderr.flush()
    except BaseException:
        pass
    try:
        conn.sendall(struct.pack("<i", code))
    except OSError:
        pass
    os._exit(code)
