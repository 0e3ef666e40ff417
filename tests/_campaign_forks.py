"""A fork server for command-line fault tests: one process imports the workbench once, then
forks a child per command line (a real process: its own signals, locks and exit code).

Starting ``python -m workbench.cli`` costs seconds of imports on a loaded machine; a child
forked from this server starts in milliseconds, so a test can interrupt and kill many runs.

    with ForkServer(pkg_root, pkg) as fs:
        pid = fs.start(["campaign", "osc", "--serial", "--out", str(out)], log=tmp / "a.log")
        fs.signal(pid, signal.SIGINT)
        rc = fs.wait(pid, timeout=60)       # the exit code, or None if it had to be killed

``fs.call("slow_chunked_map", {"out": ...}, log=...)`` forks a child running a function of
this file instead (a chunked stability map that is slow to write its parts, to be killed);
``fs.call("run_script", {"path": ..., "argv": [...]}, log=...)`` one running a script file as
``python PATH ARGV...`` would (as ``__main__``), without the interpreter's start and imports.
``ForkServer()`` without a package serves scripts and functions only.

The server runs this file: ``python _campaign_forks.py PKG_ROOT PKG`` (or without arguments);
it reads one JSON command per line on stdin and answers one JSON line on stdout.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class ForkServer:
    """Client side: start the server process, send it commands, stop it on exit."""

    def __init__(self, pkg_root: Path | None = None, pkg: str | None = None, timeout: float = 300.0) -> None:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
               "MPLBACKEND": "Agg", "WORKBENCH_PROGRESS": "0"}
        args = [str(pkg_root), pkg] if pkg is not None else []
        self.proc = subprocess.Popen([sys.executable, __file__, *args], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                                     cwd=str(pkg_root or ROOT))
        self._ask_timeout = timeout
        reply = self._read()
        assert "ready" in reply, reply

    def _read(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the fork server died: {self.proc.stderr.read()}")
        return json.loads(line)

    def _ask(self, **cmd) -> dict:
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def start(self, argv: list[str], log: Path, env: dict | None = None) -> int:
        """Fork a child running ``workbench ARGV`` (stdout and stderr to ``log``); its pid."""
        return self._ask(op="start", argv=list(argv), log=str(log), env=dict(env or {}))["pid"]

    def call(self, function: str, kwargs: dict, log: Path, env: dict | None = None) -> int:
        """Fork a child running ``function(**kwargs)`` of this file (its return value is the
        exit code; stdout and stderr to ``log``); its pid."""
        return self._ask(op="call", function=function, kwargs=dict(kwargs), log=str(log), env=dict(env or {}))["pid"]

    def signal(self, pid: int, sig: int) -> None:
        """Send ``sig`` to the child ``pid`` (nothing if it has ended)."""
        self._ask(op="signal", pid=pid, sig=int(sig))

    def wait(self, pid: int, timeout: float = 60.0) -> int | None:
        """The child's exit code (negative: killed by that signal), or None if it was still
        running after ``timeout`` seconds (then it is killed)."""
        return self._ask(op="wait", pid=pid, timeout=timeout)["rc"]

    def __enter__(self) -> "ForkServer":
        return self

    def __exit__(self, *exc) -> None:
        self.proc.kill()          # the children it started have all been waited for
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            stream.close()


# ---------------------------------------------------------------------- functions a child can run
#: the grid of the chunked-map fault tests: the 7th-order coil isolator, 16 chunks of 4 rows
MAP_AXES = (("K1", 0.0, 6000.0, 48), ("K0", -50.0, 50.0, 64))
MAP_ROWS_PER_CHUNK = 4


def slow_chunked_map(out: str, delay: float = 0.0, resume: bool = False) -> int:
    """The chunked map of :data:`MAP_AXES` in this process, sleeping ``delay`` seconds
    before each part is written (a run that can be killed between and during writes)."""
    from _models import coil_isolator

    from workbench.campaign import chunked_stability_map
    from workbench.campaign.folder import MapFolder

    if delay:
        write = MapFolder.write_bytes

        def slow(self, name, data):
            time.sleep(delay)
            return write(self, name, data)
        MapFolder.write_bytes = slow
    chunked_stability_map(coil_isolator(), *MAP_AXES, out, serial=True, rows_per_chunk=MAP_ROWS_PER_CHUNK,
                          resume=resume, picture=(16, 16))
    return 0


def run_script(path: str, argv: list[str], cwd: str | None = None) -> int:
    """The script at ``path`` run as ``__main__`` with ``sys.argv = [path, *argv]`` (in
    ``cwd`` if given), ending as ``python PATH ARGV...`` ends: its ``sys.exit`` code (a
    message printed, code 1), 0 if none; an exception that escapes it printed, code 1; a
    KeyboardInterrupt that escapes it kills the process by SIGINT (exit code -2), as Python
    does."""
    import runpy
    import traceback

    if cwd is not None:
        os.chdir(cwd)
    sys.argv = [path, *argv]
    try:
        runpy.run_path(path, run_name="__main__")
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        print(exc.code, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        traceback.print_exc()
        sys.stderr.flush()
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGINT)     # with the default action: the process ends here
    except BaseException:
        traceback.print_exc()
        return 1
    return 0


_CALLABLE = {"slow_chunked_map": slow_chunked_map, "run_script": run_script}


# ---------------------------------------------------------------------- the server
def _serve(pkg_root: str | None = None, pkg: str | None = None) -> None:
    if pkg_root is not None:
        sys.path.insert(0, pkg_root)
    sys.path.insert(0, str(ROOT / "tests"))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401  (imported once, for every child)
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401
    import scipy.stats  # noqa: F401

    import workbench.campaign  # noqa: F401
    import workbench.cli.campaign  # noqa: F401
    from workbench import cli, registry

    import workbench.report  # noqa: F401

    if pkg is not None:
        registry.CASES_PACKAGE = pkg
        for name in registry.case_names():
            registry.load_case(name)
    print(json.dumps({"ready": os.getpid()}), flush=True)
    for line in sys.stdin:
        cmd = json.loads(line)
        if cmd["op"] in ("start", "call"):
            pid = os.fork()
            if pid == 0:
                _child(cli, cmd)
            reply = {"pid": pid}
        elif cmd["op"] == "signal":
            try:
                os.kill(cmd["pid"], cmd["sig"])
            except ProcessLookupError:
                pass
            reply = {}
        else:
            reply = {"rc": _wait(cmd["pid"], cmd["timeout"])}
        print(json.dumps(reply), flush=True)


def _child(cli, cmd: dict) -> None:
    """Run the command line in the forked child and end it with the command's exit code."""
    rc = 98
    try:
        try:
            fd = os.open(cmd["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            os.close(fd)
            sys.stdin = open(os.devnull)
            os.environ.update(cmd["env"])
            signal.signal(signal.SIGINT, signal.default_int_handler)
            if cmd["op"] == "call":
                rc = _CALLABLE[cmd["function"]](**cmd["kwargs"])
            else:
                rc = cli.main(cmd["argv"])
        except KeyboardInterrupt:   # outside main (before it or as it returned)
            rc = 130
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else 1
        except BaseException:
            import traceback

            traceback.print_exc()
            rc = 99
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(rc)


def _wait(pid: int, timeout: float) -> int | None:
    end = time.monotonic() + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        if time.monotonic() > end:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return None
        time.sleep(0.01)


if __name__ == "__main__":
    _serve(*sys.argv[1:3])
