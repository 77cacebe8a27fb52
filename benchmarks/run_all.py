"""Run every benchmark of the suite and print its ratios.

Each ``benchmarks/bench_*.py`` has a ``main()`` that measures its baseline in the same run and
prints ratios against it; this script runs every one of them in turn and exits non-zero if any
of them raised.

    python benchmarks/run_all.py
"""
from __future__ import annotations

import importlib.util
import sys
import time
import traceback
from pathlib import Path

def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> int:
    paths = sorted(Path(__file__).resolve().parent.glob("bench_*.py"))
    failed = []
    for path in paths:
        name = path.stem
        print(f"== {name}", flush=True)
        t0 = time.perf_counter()
        try:
            _load(path).main()
        except Exception:
            traceback.print_exc()
            failed.append(name)
        print(f"   ({time.perf_counter() - t0:.1f} s)", flush=True)
    print(f"benchmarks: {len(paths) - len(failed)} ran, {len(failed)} failed"
          + (f" ({', '.join(failed)})" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
