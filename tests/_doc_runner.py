"""Run the pages' ``ebcage`` commands without paying the interpreter's start and imports each time.

A page's shell lines run in bash as a user types them; only the ``ebcage`` they call is this
module's stand-in (first on ``PATH``): a small client that hands its arguments, working folder,
environment and standard streams (the file descriptors themselves) to a server that imported
numpy, matplotlib and ebcage once.  The server forks, and the fork runs ``ebcage.cli.main`` as
the console script would (a fresh process per command: nothing one command changes reaches
another), then reports its exit status and the CPU time it and its children used.  What the
command prints goes straight to the streams bash gave it.

``EBCAGE_DOCS_FORK=0`` runs the real ``ebcage`` instead.

Usage: ``python tests/_doc_runner.py SOCKET`` serves until killed; :func:`install` writes the
client into a folder.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import sys
from pathlib import Path

#: The environment variables the client reads: the server's socket, and a file it appends the
#: command's CPU seconds to (one line each).
SOCKET_VAR, CPU_LOG_VAR = "EBCAGE_DOCS_SERVER", "EBCAGE_DOCS_CPU_LOG"
#: Optional modules the server imports too (the commands import them when they need them).
EXTRAS = ("trimesh", "yourdfpy", "scipy.spatial", "shapely", "pymunk", "optuna", "ezdxf", "jinja2")

CLIENT = '''#!{python} -IS
# ebcage (tests/_doc_runner.py): this command, run by a forked ebcage process that imported ebcage once
import json, os, socket, struct, sys
s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
s.connect(os.environ["{socket_var}"])
msg = json.dumps({{"argv": sys.argv[1:], "cwd": os.getcwd(), "env": dict(os.environ)}}).encode()
socket.send_fds(s, [struct.pack("!Q", len(msg)) + msg], [0, 1, 2])
data = b""
while True:
    chunk = s.recv(65536)
    if not chunk:
        break
    data += chunk
if not data:
    sys.stderr.write("ebcage: the forked command died without an exit status\\n")
    sys.exit(1)
done = json.loads(data)
log = os.environ.get("{cpu_var}")
if log:
    with open(log, "a") as f:
        f.write(f"{{done['cpu']}}\\n")
sys.exit(done["code"])
'''


def install(folder: Path) -> Path:
    """Write the client as ``folder/ebcage`` (executable); returns its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "ebcage"
    path.write_text(CLIENT.format(python=sys.executable, socket_var=SOCKET_VAR, cpu_var=CPU_LOG_VAR))
    path.chmod(0o755)
    return path


def _receive(conn: socket.socket) -> tuple:
    data, fds, _, _ = socket.recv_fds(conn, 1 << 20, 3)
    (size,) = struct.unpack("!Q", data[:8])
    data = data[8:]
    while len(data) < size:
        chunk = conn.recv(1 << 20)
        if not chunk:
            raise EOFError("the client left")
        data += chunk
    return json.loads(data), list(fds)


def _exit_code(value: object) -> int:
    """The exit status of ``sys.exit(value)``, as the interpreter sets it."""
    if value is None:
        return 0
    if isinstance(value, int):
        return value & 0xFF
    print(value, file=sys.stderr)
    return 1


def _run(request: dict, conn: socket.socket, script: str) -> None:  # in the fork
    import atexit
    import faulthandler
    import resource
    import traceback
    faulthandler.enable()  # a crash says where (on the command's stderr)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    sys.argv = [script] + list(request["argv"])
    try:
        from ebcage.cli import main
        code = _exit_code(main())
    except SystemExit as e:
        code = _exit_code(e.code)
    except BaseException:  # noqa: BLE001 - reported as the interpreter would, with its traceback
        traceback.print_exc()
        code = 1
    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # noqa: BLE001 - a closed stream: nothing left to write
                pass
        own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime
        conn.sendall(json.dumps({"code": code, "cpu": cpu}).encode())
        conn.close()
        os._exit(code)


def serve(path: str) -> None:
    """Import what the commands share, then fork one process per connection."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import numpy  # noqa: F401

    import ebcage.cli  # noqa: F401
    import ebcage.plotting.result  # noqa: F401
    import ebcage.synthesis.pipeline  # noqa: F401
    for extra in EXTRAS:  # what the meshes, URDFs, physics and studies import, where installed
        try:
            __import__(extra)
        except ImportError:
            pass
    script = str(Path(sys.executable).with_name("ebcage"))
    parent = os.getppid()
    srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    srv.bind(path)
    srv.listen(16)
    srv.settimeout(1.0)
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the forks are reaped by the kernel
    while os.getppid() == parent:  # the test session ended without stopping it: stop
        try:
            conn, _ = srv.accept()
        except socket.timeout:
            continue
        conn.settimeout(None)
        try:
            request, fds = _receive(conn)
        except (OSError, EOFError, ValueError):
            conn.close()
            continue
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            try:
                srv.close()
                signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # the command waits for its own children
                for target, fd in zip((0, 1, 2), fds):
                    os.dup2(fd, target)
                    os.close(fd)
                _run(request, conn, script)
            finally:
                os._exit(1)  # never back into the server's loop
        for fd in fds:
            os.close(fd)
        conn.close()


if __name__ == "__main__":
    serve(sys.argv[1])
