"""The run-folder lock has one holder at a time, across processes, even when a release races an acquire."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from agents.run_folder import RunFolderError, RunLock

ROOT = Path(__file__).resolve().parents[2]

# a contender that has opened the lock file and is about to flock it when the holder releases:
# its flock is held back until the test says go (the window RunLock.acquire has between open and flock)
CONTENDER = """
import fcntl, sys
from agents.run_folder import RunLock, RunFolderError
real_flock = fcntl.flock
def held_back(fd, op):
    print("opened", flush=True)
    sys.stdin.readline()
    return real_flock(fd, op)
fcntl.flock = held_back
try:
    RunLock(sys.argv[1]).acquire()
    print("holds", flush=True)
except RunFolderError:
    print("refused", flush=True)
sys.stdin.readline()
"""


def test_a_release_racing_an_acquire_never_leaves_two_holders(tmp_path):
    run = tmp_path / "run"
    first = RunLock(run).acquire()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", CONTENDER, str(run)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
    )
    try:
        assert proc.stdout.readline().strip() == "opened"  # the contender has the lock file open
        first.release()
        proc.stdin.write("\n")
        proc.stdin.flush()
        assert proc.stdout.readline().strip() == "holds"  # it takes the free lock
        with pytest.raises(RunFolderError, match="in use by another training"):
            RunLock(run).acquire()  # so a newcomer must be refused, not handed a fresh lock file
    finally:
        proc.stdin.write("\n")
        proc.stdin.flush()
        proc.wait(timeout=30)
    RunLock(run).acquire().release()  # once the contender has exited, the lock is free again


def test_a_lock_held_by_a_live_process_is_never_taken_over(tmp_path):
    run = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = "import sys\nfrom agents.run_folder import RunLock\nRunLock(sys.argv[1]).acquire()\nprint('ok', flush=True)\n"
    code += "input()"
    proc = subprocess.Popen([sys.executable, "-c", code, str(run)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            env=env)
    try:
        assert proc.stdout.readline().strip() == "ok"
        with pytest.raises(RunFolderError, match=f"pid {proc.pid} "):
            RunLock(run).acquire()
        proc.kill()  # its holder dies: the kernel drops the flock, the lock is taken over
        proc.wait(timeout=30)
        RunLock(run).acquire().release()
    finally:
        proc.kill()
