"""The case folder under faults: SIGKILL mid-run and mid-swap, concurrent runs, stale folders, permissions.

The runs that are killed, interrupted or run side by side are real processes running the
driver script, forked from one server that imported the workbench once (``_campaign_forks.py``).
"""
import itertools
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from _campaign_forks import ForkServer
from _fake_cases import DRIVER, SLOW_BODY, body_case, case_module, write_cases
from workbench.report import runner, run_case

posix_only = pytest.mark.skipif(os.name != "posix", reason="SIGKILL, fork and flock are POSIX")


@pytest.fixture(scope="module")
def forks():
    if os.name != "posix":
        pytest.skip("fork")
    with ForkServer() as fs:
        yield fs


class Run:
    """A driver run forked by the server: its pid, signals, exit code and stderr (its log)."""

    _count = itertools.count()

    def __init__(self, forks: ForkServer, driver, argv: list[str], env: dict, cwd) -> None:
        self.forks, self.rc = forks, None
        self.log = driver.parent / f"run-{next(self._count)}.log"
        self.pid = forks.call("run_script", {"path": str(driver), "argv": argv, "cwd": str(cwd)}, log=self.log,
                              env=env)

    def send_signal(self, sig: int) -> None:
        self.forks.signal(self.pid, sig)

    def wait(self, timeout: float) -> int | None:
        """The exit code (negative: killed by that signal); None if it ran past ``timeout``
        seconds (then it is killed)."""
        if self.rc is None:
            self.rc = self.forks.wait(self.pid, timeout=timeout)
        return self.rc

    def stderr(self) -> str:
        return self.log.read_text()


@pytest.fixture
def slow(tmp_path, forks):
    """(launch, out): launch(tag, **env) starts the CLI on the fake 'slow' case into ``out``."""
    pkgs = tmp_path / "pkgs"
    pkg = write_cases(pkgs, {"slow": body_case("slow", SLOW_BODY)})
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    out = tmp_path / "reports"

    def launch(tag, **env):
        e = dict(FAKE_TAG=tag, **{k: str(v) for k, v in env.items()})
        return Run(forks, driver, [str(pkgs), pkg, "run", "slow", "--out", str(out)], e, tmp_path)

    return launch, out


# Generous limits: on a machine shared by many jobs a Python start (imports of numpy, CasADi, the report
# layer) can take tens of seconds of wall time; the limits only catch a run that never ends.
PATIENCE = 600.0


def wait_for(pred, timeout=PATIENCE):
    t0 = time.time()
    while not pred():
        if time.time() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:g} s")
        time.sleep(0.02)


def finish(proc, timeout=PATIENCE):
    """Wait for the process's end; on a timeout it is killed (no stray process) and the test fails."""
    rc = proc.wait(timeout)
    err = proc.stderr()
    if rc is None:
        raise AssertionError(f"the command did not end within {timeout:g} s; stderr: {err[-2000:]}")
    return rc, err


def visible_tag(out):
    d = out / "slow"
    assert (d / "report.md").exists()
    return json.loads((d / "summary.json").read_text())["tag"]


def hidden(d):
    return sorted(p.name for p in d.iterdir() if p.name.startswith("."))


@posix_only
def test_sigkill_mid_run_then_rerun(slow, tmp_path):
    launch, out = slow
    assert finish(launch("first"))[0] == 0
    marker = tmp_path / "started"
    p = launch("killed", FAKE_MARKER=marker, FAKE_GO=tmp_path / "never")
    wait_for(lambda: list(tmp_path.glob("started.*")))
    assert any(n.startswith(".slow.run-") for n in hidden(out))  # mid-run: the temporary folder
    p.send_signal(signal.SIGKILL)
    assert p.wait(60) == -signal.SIGKILL
    assert visible_tag(out) == "first"  # the previous report is untouched and complete
    assert hidden(out)  # the killed run's folder is left behind ...
    assert finish(launch("rerun"))[0] == 0
    assert hidden(out) == []  # ... and the next run of the case removes it
    assert visible_tag(out) == "rerun"


@posix_only
def test_sigkill_right_after_the_swap(slow):
    launch, out = slow
    assert finish(launch("first"))[0] == 0
    p = launch("second", KILL_AT="after_swap")
    assert p.wait(60) == -signal.SIGKILL
    assert visible_tag(out) == "second"  # complete, although the old content was not deleted yet
    assert hidden(out)
    assert finish(launch("third"))[0] == 0
    assert visible_tag(out) == "third" and hidden(out) == []


@posix_only
def test_sigkill_in_the_fallback_window_is_repaired_by_the_next_run(slow):
    """Without an atomic exchange, a kill between the two renames hides the folder until the next run."""
    launch, out = slow
    assert finish(launch("first"))[0] == 0
    p = launch("second", KILL_AT="fallback_window")
    assert p.wait(60) == -signal.SIGKILL
    assert not (out / "slow").exists() and any(".slow.old-" in n for n in hidden(out))
    p = launch("third", KILL_AT="no_exchange", FAKE_MARKER=out.parent / "m", FAKE_GO=out.parent / "go")
    wait_for(lambda: list(out.parent.glob("m.*")))
    assert visible_tag(out) == "first"  # put back before the new run started
    (out.parent / "go").write_text("")
    assert finish(p)[0] == 0
    assert visible_tag(out) == "third" and hidden(out) == []


@posix_only
def test_concurrent_runs_both_succeed_and_keep_each_others_folder(slow, tmp_path):
    launch, out = slow
    go = tmp_path / "go"
    a = launch("A", FAKE_MARKER=tmp_path / "a", FAKE_GO=go)
    wait_for(lambda: list(tmp_path.glob("a.*")))
    a_tmp = [n for n in hidden(out) if n.startswith(".slow.run-")]
    assert len(a_tmp) == 1
    rc, err = finish(launch("B"))  # runs to the end while A is still writing
    assert rc == 0, err
    assert visible_tag(out) == "B"
    assert (out / a_tmp[0]).is_dir()  # B's cleanup left A's live folder alone
    go.write_text("")
    rc, err = finish(a)
    assert rc == 0, err
    assert visible_tag(out) == "A" and hidden(out) == []  # the last to finish is visible


@posix_only
def test_simultaneous_runs_into_one_folder(slow):
    launch, out = slow
    procs = [launch(t) for t in "PQR"]
    assert [finish(p)[0] for p in procs] == [0, 0, 0]
    assert visible_tag(out) in "PQR" and hidden(out) == []


def _ok_case(name="ok"):
    return case_module(name, summary={"ok": 1})


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_folders_and_files_follow_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        run_case(_ok_case(), tmp_path / "ok")
    finally:
        os.umask(old)
    d = tmp_path / "ok"
    assert d.stat().st_mode & 0o777 == 0o777 & ~umask
    for f in ("report.md", "summary.json"):
        assert (d / f).stat().st_mode & 0o777 == 0o666 & ~umask


def test_fallback_swap_without_atomic_exchange(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "_RENAME", None)
    for _ in range(2):
        run_case(_ok_case(), tmp_path / "ok")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok"]
    assert (tmp_path / "ok" / "report.md").exists()


def test_legacy_temporary_folders_are_cleaned(tmp_path):
    (tmp_path / ".ok.ab_cd123").mkdir()  # mkdtemp's name in earlier versions
    (tmp_path / ".ok.old").mkdir()
    (tmp_path / ".ok.old" / "report.md").write_text("old")
    (tmp_path / ".okay.ab_cd123").mkdir()  # another case's: kept
    run_case(_ok_case(), tmp_path / "ok")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".okay.ab_cd123", "ok"]


def test_legacy_old_folder_is_put_back_before_the_run(tmp_path):
    """A kill between the two renames of earlier versions left only ``.NAME.old``."""
    (tmp_path / ".ok.old").mkdir()
    (tmp_path / ".ok.old" / "report.md").write_text("old")
    seen = {}

    def report(rep):
        seen["visible"] = (tmp_path / "ok" / "report.md").read_text()
        raise RuntimeError("fails")

    mod = case_module("ok", report=report)
    with pytest.raises(RuntimeError):
        run_case(mod, tmp_path / "ok")
    assert seen["visible"] == "old" and (tmp_path / "ok" / "report.md").read_text() == "old"


def test_stale_folder_of_a_dead_pid_is_cleaned_when_locks_are_unsupported(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "_fcntl", None)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    (tmp_path / f".ok.run-{dead}-abcd-{runner._HOST}").mkdir()
    live = tmp_path / f".ok.run-{os.getpid()}-beef-{runner._HOST}"
    live.mkdir()
    other_host = tmp_path / f".ok.run-{dead}-abcd-elsewhere"
    other_host.mkdir()
    run_case(_ok_case(), tmp_path / "ok")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, other_host.name, "ok"])


def test_output_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "ok").write_text("not a folder")
    with pytest.raises(NotADirectoryError, match="not a folder"):
        run_case(_ok_case(), tmp_path / "ok")
    assert (tmp_path / "ok").read_text() == "not a folder"


@pytest.mark.skipif(runner._libc_rename() is None, reason="no atomic exchange on this system")
def test_swap_never_moves_the_visible_folder_away(tmp_path, monkeypatch):
    """With renameat2/renamex_np the visible folder is exchanged in one step, never renamed aside."""
    run_case(_ok_case(), tmp_path / "ok")
    first = (tmp_path / "ok").stat().st_ino
    rename = os.rename

    def guarded(a, b):
        assert os.fspath(a) != os.fspath(tmp_path / "ok"), "the visible folder was moved away"
        rename(a, b)

    monkeypatch.setattr(os, "rename", guarded)
    run_case(_ok_case(), tmp_path / "ok")
    assert (tmp_path / "ok").stat().st_ino != first and sorted(p.name for p in tmp_path.iterdir()) == ["ok"]


@posix_only
def test_ctrl_c_mid_run_cleans_up_and_exits_130(slow, tmp_path):
    launch, out = slow
    assert finish(launch("first"))[0] == 0
    p = launch("interrupted", FAKE_MARKER=tmp_path / "started", FAKE_GO=tmp_path / "never")
    wait_for(lambda: list(tmp_path.glob("started.*")))
    p.send_signal(signal.SIGINT)
    rc, err = finish(p)
    assert rc == 130 and "interrupted" in err
    assert hidden(out) == [] and visible_tag(out) == "first"
