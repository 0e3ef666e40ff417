"""A child forked while locks are held (by "another thread"): its exit code, or None if it hung.

For the tests that the workbench's locks are made anew in a forked child
(os.register_at_fork): a lock held in the parent at fork time is held forever in the child.
"""
import os
import time


def forked_exit_code(child, held, timeout: float = 15.0) -> int | None:
    """Hold every lock of ``held``, fork, release them in the parent; the child runs
    ``child()`` (True: success) and exits 0 or 3. Returns the child's exit code, or None
    (the child killed) if it has not exited within ``timeout`` [s]."""
    for lock in held:
        lock.acquire()
    try:
        pid = os.fork()
        if pid == 0:
            ok = False
            try:
                ok = bool(child())
            finally:
                os._exit(0 if ok else 3)
    finally:
        for lock in held:
            lock.release()
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status)
        time.sleep(0.05)
    os.kill(pid, 9)
    os.waitpid(pid, 0)
    return None
