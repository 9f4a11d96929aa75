"""``quadruped-gui sweep STUDY.json --out RESULTS.csv``: solve every candidate of a study.

One CSV row per candidate in study order.  Rows are appended to ``RESULTS.csv.partial``
as they arrive (in the order they finish), and ``RESULTS.csv`` is written atomically,
in study order, at the end — also after Ctrl-C, with the rows finished by then.
Without ``--scheduler`` the candidates run on ``--workers`` local processes; with
``--scheduler tcp://host:port`` on that Dask cluster, by the same runner.
"""

from __future__ import annotations

import argparse
import csv
import os
import signal
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from ..errors import InputError

EXIT_OK, EXIT_FAIL = 0, 1


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: all cores); ignored with --scheduler")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster of this scheduler (tcp://host:port)")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="time limit per candidate in s (default: the study's timeout, else 300); "
                        "a candidate still running is stopped, and killed if it hangs")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", help="study file (quadruped-gui/study@1)")
    p.add_argument("--out", required=True, help="the CSV file of results (one row per candidate)")
    add_executor_arguments(p)
    p.add_argument("--keep-results", default=None, metavar="DIR",
                   help="also write every candidate's result file into DIR")
    p.add_argument("--no-check", action="store_true",
                   help="skip the RK4 check of each result (faster; the defect columns stay empty)")


def check_executor_arguments(args) -> None:
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: must be ≥ 1, got {args.workers}")
    if args.timeout is not None and not args.timeout > 0:
        raise InputError(f"--timeout: must be a positive number of seconds, got {args.timeout}")
    if args.scheduler is not None and "://" not in args.scheduler:
        raise InputError(f"--scheduler: expected an address such as tcp://host:8786, got {args.scheduler!r}")


@contextmanager
def runner_from_args(args, fn=None):
    """A ``batch.Runner`` on a local pool or on the Dask cluster of ``--scheduler``, and a
    sentence saying where it runs."""
    from .batch import LocalPool, Runner, dask_client, solve_candidate

    fn = fn or solve_candidate
    if args.scheduler:
        client = dask_client(args.scheduler)
        try:
            n = sum(client.nthreads().values())
            runner = Runner(fn=fn, make_executor=lambda: client.get_executor(pure=False))
            try:
                yield runner, f"the Dask cluster at {args.scheduler} ({n} worker threads)"
            finally:
                runner.close()
        finally:
            client.close()
    else:
        workers = args.workers or os.cpu_count() or 1
        runner = Runner(fn=fn, make_executor=lambda: LocalPool(workers))
        try:
            yield runner, f"{workers} local worker{'s' if workers > 1 else ''}"
        finally:
            runner.close()


@contextmanager
def ctrl_c_stops():
    """While inside: Ctrl-C sets the returned event (the work stops cleanly); a second
    Ctrl-C interrupts at once.  Only in the main thread; elsewhere a plain event."""
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum, frame):
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()
        print("\nstopping: keeping the finished rows (Ctrl-C again to quit at once)", file=sys.stderr)

    old = signal.signal(signal.SIGINT, handler)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, old)


def progress_bar(total: int, desc: str):
    from tqdm import tqdm

    tqdm.monitor_interval = 0  # no monitor thread: worker processes are forked
    return tqdm(total=total, desc=desc, unit="cand", file=sys.stderr, dynamic_ncols=True,
                disable=None, mininterval=0.2)


def run(args) -> int:
    from .study import csv_header, csv_row, load_study, run_study, summary, write_csv_atomic

    check_executor_arguments(args)
    study = load_study(args.study)
    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"--out: no such directory {str(out.parent)!r}")
    keep = args.keep_results is not None
    if keep:
        try:
            Path(args.keep_results).mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise InputError(f"--keep-results: cannot use {args.keep_results!r} as a directory ({e.strerror})") from None
    keys = study.keys
    total = len(study)
    partial = out.with_name(out.name + ".partial")
    t0 = time.perf_counter()
    with runner_from_args(args) as (runner, where), open(partial, "w", encoding="utf-8", newline="") as fh, \
            ctrl_c_stops() as stop:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(csv_header(keys, keep))
        print(f"{study.name}: {total} candidates ({' × '.join(str(len(v)) for _, v in study.vary)}) "
              f"on {where}", flush=True)
        bar = progress_bar(total, study.name)
        counts: dict[str, int] = {}

        seen: dict[int, dict] = {}

        def on_row(r):
            seen[r["index"]] = r
            writer.writerow(csv_row(r, keys, keep))
            fh.flush()
            counts[r["status"]] = counts.get(r["status"], 0) + 1
            bar.set_postfix_str(" ".join(f"{s} {n}" for s, n in sorted(counts.items())), refresh=False)
            bar.update(1)

        try:
            rows, stopped = run_study(study, runner, time_limit=args.timeout, keep_dir=args.keep_results,
                                      on_row=on_row, should_stop=stop.is_set, check=not args.no_check)
        except KeyboardInterrupt:  # the second Ctrl-C: stop at once, keep what is finished
            from .batch import stop_executor
            if runner.executor is not None:
                stop_executor(runner.executor)
                runner.executor = None
            rows, stopped = [seen[i] for i in sorted(seen)], True
        finally:
            bar.close()
    write_csv_atomic(out, keys, rows, keep)
    partial.unlink(missing_ok=True)
    print(summary(rows, total, time.perf_counter() - t0, where, stopped) + f"; wrote {out}", flush=True)
    return EXIT_FAIL if stopped else EXIT_OK
