"""Wall and CPU time of ``nfa report``, cold and warm, on this machine.

    python benchmarks/bench_report.py [--runs 3] [--quick] [--fresh-venv]

*Cold* is the first report after installing: numba compiles every kernel. Each cold run gets an
empty numba cache (``NUMBA_CACHE_DIR`` set to a new temporary directory, which numba prefers
to the ``__pycache__`` beside the sources) in a fresh process; with ``--fresh-venv`` it also
runs from a virtual environment created and installed for the run (``pip install`` of this
checkout, not timed), else from the interpreter running this script, whose imports the
operating system may have cached. *Warm* is the next report with that cache filled. Each of the
``--runs`` rounds is one cold run followed by one warm run, each writing a new temporary
report directory.

CPU time is user + system time of the report process and its workers (``RUSAGE_CHILDREN``,
collected when they exit). The machine (``nproc``, CPU model), the load average before and
after, the date and the commit are printed with the times, so a quoted number can be checked
by rerunning the same command; the spread is the range over the runs.
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _fresh_venv(where: Path) -> Path:
    """A new virtual environment in ``where`` with this checkout installed; its ``nfa``."""
    subprocess.run([sys.executable, "-m", "venv", str(where)], check=True)
    subprocess.run([str(where / "bin" / "pip"), "install", "-q", str(REPO)], check=True)
    return where / "bin" / "nfa"


def run_report(nfa: Path, cache: Path, quick: bool) -> tuple[float, float]:
    """One ``nfa report`` in a fresh process with numba's cache in ``cache``: (wall s, CPU s)."""
    with tempfile.TemporaryDirectory(prefix="nfa-bench-out-") as out:
        cmd = [str(nfa), "report", "--out", str(Path(out) / "report")] + (["--quick"] if quick else [])
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg")
        cpu0, t0 = _children_cpu(), time.perf_counter()
        done = subprocess.run(cmd, env=env, cwd=out, capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    if done.returncode != 0:
        raise SystemExit(f"nfa report failed (exit {done.returncode}):\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
    return wall, cpu


def _spread(xs) -> str:
    return (f"median {statistics.median(xs):.1f} s, range {min(xs):.1f}-{max(xs):.1f} s "
            f"(spread {max(xs) - min(xs):.1f} s over {len(xs)} runs)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="cold + warm rounds (default 3)")
    ap.add_argument("--quick", action="store_true", help="time `nfa report --quick`")
    ap.add_argument("--fresh-venv", action="store_true",
                    help="run each cold report from a newly created and installed virtual environment")
    ap.add_argument("--nfa", type=Path, default=Path(sys.executable).parent / "nfa",
                    help="the nfa executable to time (default: the one beside this interpreter), e.g. "
                         "another checkout's, for a before/after comparison")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs must be >= 1, got {args.runs}")
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load0 = os.getloadavg()
    cmd = "nfa report" + (" --quick" if args.quick else "")
    print(f"bench_report: `{cmd}` ({args.nfa if not args.fresh_venv else 'fresh venv'}), {stamp}, "
          f"commit {_commit()}")
    print(f"machine: {os.cpu_count()} cores (nproc), {_cpu_model()}, Python {platform.python_version()}")
    print(f"cold: empty numba cache (NUMBA_CACHE_DIR), fresh process"
          + (", fresh venv" if args.fresh_venv else ", the running interpreter's environment"))
    cold, warm = [], []
    for i in range(args.runs):
        with tempfile.TemporaryDirectory(prefix="nfa-bench-") as tmp:
            tmp = Path(tmp)
            nfa = _fresh_venv(tmp / "venv") if args.fresh_venv else args.nfa
            cache = tmp / "numba-cache"
            cache.mkdir()
            cold.append(run_report(nfa, cache, args.quick))
            warm.append(run_report(nfa, cache, args.quick))
        print(f"  run {i + 1}: cold {cold[-1][0]:.1f} s wall, {cold[-1][1]:.1f} s CPU; "
              f"warm {warm[-1][0]:.1f} s wall, {warm[-1][1]:.1f} s CPU", flush=True)
    load1 = os.getloadavg()
    print(f"cold wall: {_spread([w for w, _ in cold])}")
    print(f"cold CPU:  {_spread([c for _, c in cold])}")
    print(f"warm wall: {_spread([w for w, _ in warm])}")
    print(f"warm CPU:  {_spread([c for _, c in warm])}")
    print(f"load average (1, 5, 15 min): before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")


if __name__ == "__main__":
    main()
