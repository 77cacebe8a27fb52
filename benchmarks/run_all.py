"""Run every benchmark of the suite and print its ratios.

Each ``benchmarks/bench_*.py`` has a ``main()`` that measures its baseline in the same run and
prints ratios against it; this script runs them one after another (a missing benchmark is
reported, not fatal) and exits non-zero if any of them raised.

    python benchmarks/run_all.py
"""
from __future__ import annotations

import importlib.util
import sys
import time
import traceback
from pathlib import Path

BENCHMARKS = ("bench_hb", "bench_shooting", "bench_pll")


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> int:
    here = Path(__file__).resolve().parent
    failed = []
    for name in BENCHMARKS:
        path = here / f"{name}.py"
        print(f"== {name}", flush=True)
        if not path.is_file():
            print(f"   not available ({path.name} does not exist yet)")
            continue
        t0 = time.perf_counter()
        try:
            _load(path).main()
        except Exception:
            traceback.print_exc()
            failed.append(name)
        print(f"   ({time.perf_counter() - t0:.1f} s)", flush=True)
    print(f"benchmarks: {len(BENCHMARKS) - len(failed)} ran or were absent, {len(failed)} failed"
          + (f" ({', '.join(failed)})" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
