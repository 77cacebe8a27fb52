"""Speed of the simulated PLL: periods per second and the wall time of a 12-level experiment.

Baseline measured in the same run: the shooting structure kernel alone (``shooting.engine._rk`` with
``shooting.plant._structure.rhs``, same tableau and fixed steps, no controller), so the printed ratio
is the cost of the closed loop (filters, PI, records) over the bare plant. With the shaker in
the loop (``shooting.pll.ec_loop``, default ``sandia_50lbf``): periods per second of a two-level
Duffing voltage test and the cost ratio per period against the ideal-exciter PLL of the same
run (the shaker's stiffness sets ~1.5e4 fixed steps a period instead of 128).

    python benchmarks/bench_pll.py
"""
from __future__ import annotations

import time

import numpy as np


def _bare_plant_periods_per_second(system, periods: int) -> float:
    from shooting.engine import _rk
    from shooting.plant import _layout as L, _structure
    from shooting.plant.model import StructureModel
    from shooting.pll.loop import PLLOptions
    from shooting.engine.tableaux import TABLEAUX

    m = StructureModel.from_system(system)
    fp, ip = m.params(1.0, [1], [0.01], harmonics=0, sensitivities=False)
    ip[L.IP_NHARM] = -1
    tab = TABLEAUX[PLLOptions().tableau]
    arrs = [np.array(getattr(tab, k)) for k in ("a", "c", "b", "e", "e_aux", "dense")]
    S = PLLOptions().steps_per_period
    h = 2 * np.pi / S
    tau = np.arange(1, 8 * periods + 1) * (2 * np.pi / 8)
    out = np.zeros((tau.size, m.n_y))
    modes = np.zeros(m.n_el, dtype=np.int64)
    args = (_structure.rhs, _structure.events, _structure.apply_event, m.n_el, m.n_y, 0.0,
            2 * np.pi * periods, np.zeros(m.n_y), fp, ip, modes, *arrs, float(tab.error_order),
            1e-12, 1e-12, h, h, 1 << 40, tau, out, np.zeros(5, dtype=np.int64))
    _rk.integrate(*args)  # compile / load
    t0 = time.perf_counter()
    _rk.integrate(*args)
    return periods / (time.perf_counter() - t0)


def main() -> None:
    from systems import make_system
    from shooting.pll.experiment import run_experiment

    system = make_system("duffing")
    levels = np.linspace(0.0035, 0.042, 12)  # X1 from about 0.07 to 1.16 m
    run_experiment(system, levels[:1])  # compile / load
    t0 = time.perf_counter()
    run = run_experiment(system, levels)
    wall = time.perf_counter() - t0
    periods = sum(lv.settle_periods + lv.hold_periods + 4 for lv in run.levels)
    pll_rate = periods / wall
    bare = _bare_plant_periods_per_second(system, 2000)
    settled = sum(lv.status.ok for lv in run.levels)
    print(f"bench_pll: 12-level Duffing experiment: {wall:.2f} s wall, {settled}/12 settled, "
          f"{periods} periods simulated, {pll_rate:.0f} periods/s")
    print(f"bench_pll: bare plant (same integrator and steps): {bare:.0f} periods/s; "
          f"closed loop / bare plant time ratio {bare / pll_rate:.2f}")
    from systems import make_shaker

    shaker = make_shaker()
    run_experiment(system, [10.0], mode="voltage", shaker=shaker)  # compile / load
    t0 = time.perf_counter()
    run = run_experiment(system, [10.0, 20.0], mode="voltage", shaker=shaker)
    wall = time.perf_counter() - t0
    periods = sum(lv.settle_periods + lv.hold_periods + 4 for lv in run.levels)
    ec_rate = periods / wall
    settled = sum(lv.status.ok for lv in run.levels)
    print(f"bench_pll: shaker in the loop, 2-level Duffing voltage test: {wall:.2f} s wall, "
          f"{settled}/2 settled, {periods} periods, {ec_rate:.2f} periods/s; "
          f"cost per period / ideal exciter {pll_rate / ec_rate:.0f}x")


if __name__ == "__main__":
    main()
