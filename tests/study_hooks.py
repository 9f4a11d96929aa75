"""Test-only candidate functions for the batch runner (importable by its workers)."""
import math
import os
import signal
import time

from quadruped_gui.studies.batch import row, solve_candidate


def fake(task):
    """A quick row without a solve, or a misbehaving candidate (``task.payload["hook"]``):
    ``hang`` sleeps for ever, ``die`` kills its own process, ``kill_worker`` kills the
    worker process that runs it, ``slow`` takes 0.3 s; with ``pid_file`` it first writes
    its process id there."""
    hook = task.payload.get("hook")
    if "pid_file" in task.payload:
        with open(task.payload["pid_file"], "w") as fh:
            fh.write(str(os.getpid()))
    if hook == "hang":
        time.sleep(1000)
    elif hook == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    elif hook == "kill_worker":
        os.kill(os.getppid(), signal.SIGKILL)
        time.sleep(1000)
    elif hook == "slow":
        time.sleep(0.3)
    return row("optimal", f"fake, check {task.check}", iterations=1, objective=float(task.index), solve_seconds=0.0,
               max_violation=0.0, max_pos_defect_m=0.0, max_rot_defect_deg=0.0, effort=math.nan)


def hooked_solve(task):
    """``solve_candidate``, unless the task carries a hook (see ``fake``)."""
    if task.payload.get("hook"):
        return fake(task)
    return solve_candidate(task)
