"""``fibersim bench``: speed against accuracy, measured (docs/INTEGRATORS.md).

Produces, in ``--out DIR``:

1. ``work_precision.csv`` / ``.png``: error against wall time and against
   right-hand-side evaluations for every integrator (and scipy's BDF with a
   finite-difference Jacobian as the generic baseline) on three cases:
   ``stiff`` (N = 15, k_b* = 2500, C = inf; relative error of one period),
   ``planar`` (k_b* = 20, C = inf; max bead-position error after one rigid period),
   ``flexible3d`` (k_b* = 10, C0 = 0.5; rock-angle error in degrees at the last
   XZ crossing within three periods). Errors are against a tight reference run
   (seulex3, rtol 1e-10) of the same case.
   The stiff methods are ros34pw2 (Rosenbrock-W, auto's choice) and seulex3.
2. ``stability.csv`` / ``.png``: the largest stable fixed step of each explicit
   method against k_b* and N, found by bisection, beside the linear estimate
   ``beta / |lambda_max|`` from the Jacobian's spectrum; the stiff methods at fixed
   steps of 10, 100 and 1000 times explicit Euler's limit.
3. ``scaling.csv`` / ``.png``: CPU cost of a right-hand side, of a stiff step and of a
   period against N (15 to 400) with fitted exponents, for both stiff methods.
4. ``summary.md``: the tables printed on stdout, with the machine.

Timings are medians of repeats for runs shorter than a second (single runs
otherwise), all in one process on one machine, so ratios are comparable.
"""

from __future__ import annotations

import csv
import math
import os
import platform
import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from fibersim.io.atomic import save_figure, write_csv, write_text

CASES = ("stiff", "planar", "flexible3d")
EXPLICIT = ("euler", "rk4")
STIFF = ("ros34pw2", "seulex3")
"""The stiff methods: the Rosenbrock-W method (auto's choice) and the extrapolation one."""
IMPLICIT_STEP_FACTORS = (10.0, 100.0, 1000.0)
"""Fixed steps tried on the stiff methods, in units of explicit Euler's linear limit."""


# --- cases ---------------------------------------------------------------------------
def case_config(case: str, **run_kwargs):
    """RunConfig of one benchmark case (method settings from ``run_kwargs``)."""
    from fibersim.params import FiberParams, ModelParams
    from fibersim.simulate import RunConfig

    if case == "stiff":
        fiber, c0, periods = FiberParams(beads=15, bending_stiffness=2500.0), math.inf, 1.6
    elif case == "planar":
        fiber, c0, periods = FiberParams(beads=15, bending_stiffness=20.0), math.inf, 1.0
    elif case == "flexible3d":
        fiber, c0, periods = FiberParams(beads=15, bending_stiffness=10.0), 0.5, 3.0
    else:
        raise ValueError(f"case must be one of {CASES}, got {case!r}")
    kwargs = {"save_every": 1e9, "check_stability": False, **run_kwargs}
    return RunConfig(model=ModelParams(fiber=fiber), orbit_constant=c0, periods=periods, **kwargs)


def _crossings_after_start(strains: np.ndarray, times: np.ndarray) -> np.ndarray:
    return strains[times > 1.0]


@dataclass
class Measurement:
    """What one run of a case delivers: the quantity compared and the work it took."""

    quantity: Any
    wall: float
    nfev: int
    steps: int
    status: str
    cpu: float = math.nan
    """Median CPU time of the whole ``run()`` [s]: what other jobs on the machine change least."""


def _quantity(
    case: str, strains: np.ndarray, times: np.ndarray, rock: np.ndarray, positions_end: np.ndarray
) -> Any:
    if case == "stiff":
        s = _crossings_after_start(strains, times)
        return float(s[2] - s[0]) if s.size >= 3 else math.nan
    if case == "planar":
        return positions_end
    return rock  # flexible3d: rock angles at every crossing (degrees)


def measure_fibersim(case: str, method: str, repeats: int = 3, **settings) -> Measurement:
    """Run a case with one of fibersim's integrators."""
    from fibersim.simulate import run

    cfg = case_config(case, method=method, **settings)
    walls, cpus, res = [], [], None
    for _ in range(repeats):
        cpu = time.process_time()
        res = run(cfg)
        cpus.append(time.process_time() - cpu)
        walls.append(res.wall_time)
        if res.wall_time > 1.0 or res.status != "ok":
            break
    assert res is not None, "repeats must be at least 1"
    q = _quantity(
        case,
        res.orbit.crossing_strains,
        res.orbit.crossing_times,
        np.degrees(res.orbit.rock_angles),
        res.positions[-1],
    )
    return Measurement(
        q,
        statistics.median(walls),
        res.counters["nfev"],
        res.counters["steps"],
        res.status,
        statistics.median(cpus),
    )


def measure_scipy(
    case: str, method: str = "BDF", rtol: float = 1e-6, repeats: int = 1
) -> Measurement:
    """scipy.integrate.solve_ivp (finite-difference Jacobian) on fibersim's right-hand side
    (the compiled one: the product has no other; the numpy oracle lives in tests/)."""
    from scipy.integrate import solve_ivp

    from fibersim.model.fiber import FiberModel
    from fibersim.science.orbits import rock_angle

    cfg = case_config(case)
    model = FiberModel(cfg.model)
    y0 = cfg.initial_state()
    t_end = cfg.duration()
    rhs = model.rhs

    def crossing(t, y):
        return model.end_to_end(y)[1]

    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        sol = solve_ivp(
            rhs,
            (0.0, t_end),
            y0,
            method=method,
            rtol=rtol,
            atol=rtol * 1e-2,
            events=crossing,
            dense_output=False,
        )
        walls.append(time.perf_counter() - start)
    ev_t = sol.t_events[0]
    ev_y = sol.y_events[0]
    rock = np.array([math.degrees(float(rock_angle(model.end_to_end(yy)))) for yy in ev_y])
    # the start lies on the XZ plane (a crossing at t = 0 that event location may miss)
    if ev_t.size == 0 or ev_t[0] > 1.0:
        ev_t = np.concatenate([[0.0], ev_t])
        rock = np.concatenate([[math.degrees(float(rock_angle(model.end_to_end(y0))))], rock])
    positions_end = model.configuration(sol.y[:, -1]).positions
    q = _quantity(case, ev_t, ev_t, rock, positions_end)
    return Measurement(
        q,
        statistics.median(walls),
        int(sol.nfev + sol.njev * y0.size),
        int(sol.t.size - 1),
        "ok" if sol.success else "failed",
    )


def error_of(case: str, value: Any, reference: Any) -> float:
    """Scalar error of a case's quantity against the reference."""
    if case == "stiff":
        return abs(value - reference) / reference if math.isfinite(value) else math.nan
    if case == "planar":
        return float(np.max(np.linalg.norm(value - reference, axis=-1)))
    k = min(len(value), len(reference)) - 1
    if k < len(reference) - 2:  # missed crossings: the run is wrong
        return math.nan
    return abs(float(value[k]) - float(reference[k]))


# --- 1. work-precision ---------------------------------------------------------------
def _stability_bound(method: str) -> float:
    """The real-axis stability bound of an explicit method (``Integrator.stability_bound``)."""
    from fibersim.integrators import get_integrator

    bound = get_integrator(method).stability_bound
    assert bound is not None, f"method {method!r} has no stability bound"  # explicit ones do
    return bound


def explicit_limit(case: str, method: str) -> float:
    from fibersim.integrators.stability import stable_step_estimate
    from fibersim.model.fiber import FiberModel

    cfg = case_config(case)
    return stable_step_estimate(
        FiberModel(cfg.model), cfg.initial_state(), _stability_bound(method)
    )


def work_precision(quick: bool = False, log=print) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for case in CASES:
        ref = measure_fibersim(case, "seulex3", repeats=1, rtol=1e-10, atol=1e-12)
        log(f"[work-precision] {case}: reference done ({ref.wall:.2f} s)")
        plans: list[tuple[str, dict[str, Any]]] = []
        tols_adaptive = [1e-3, 1e-5] if quick else [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
        for method in (*STIFF, "seulex2", "dopri5"):
            tols = tols_adaptive if method != "seulex2" else tols_adaptive[:4]
            if method == "dopri5" and case == "stiff" and not quick:
                tols = [1e-3, 1e-6]  # stability-limited: the cost barely moves
            plans += [(method, {"rtol": r, "atol": r * 1e-2}) for r in tols]
        for method in EXPLICIT:
            limit = explicit_limit(case, method)
            fractions = [0.9] if (quick or case == "stiff") else [0.9, 0.3, 0.1]
            if method == "euler" and case == "stiff" and quick:
                fractions = []
            if method == "rk4" and case == "stiff" and not quick:
                fractions = [0.9, 0.3]
            plans += [(method, {"dt": f * limit}) for f in fractions]
        for method, settings in plans:
            m = measure_fibersim(case, method, **settings)
            rows.append(_row(case, method, settings, m, error_of(case, m.quantity, ref.quantity)))
            log(
                f"[work-precision] {case} {method} {settings}: error "
                f"{rows[-1]['error']:.3g}, {m.wall:.3g} s"
            )
        baselines = [
            ("scipy-bdf (compiled rhs)", r) for r in ([1e-5] if quick else [1e-4, 1e-5, 1e-6])
        ]
        for label, rtol in baselines:
            m = measure_scipy(case, "BDF", rtol=rtol)
            rows.append(
                _row(case, label, {"rtol": rtol}, m, error_of(case, m.quantity, ref.quantity))
            )
            log(
                f"[work-precision] {case} {label} rtol={rtol}: error {rows[-1]['error']:.3g},"
                f" {m.wall:.3g} s"
            )
    return rows


def _row(case, method, settings, m: Measurement, error: float) -> dict[str, Any]:
    cfg = case_config(case)
    return {
        "case": case,
        "method": method,
        "rtol": settings.get("rtol", ""),
        "dt": settings.get("dt", ""),
        "error": error,
        "wall_s": m.wall,
        "wall_per_period_s": m.wall / cfg.periods,
        "nfev": m.nfev,
        "steps": m.steps,
        "status": m.status,
    }


def cheapest_at(rows, case: str, target: float) -> dict[str, dict[str, Any]]:
    """For each method, the cheapest run of ``case`` with error <= target."""
    best: dict[str, dict[str, Any]] = {}
    for r in rows:
        if r["case"] != case or not (r["error"] <= target) or r["status"] != "ok":
            continue
        if r["method"] not in best or r["wall_s"] < best[r["method"]]["wall_s"]:
            best[r["method"]] = r
    return best


# --- 2. stability map ----------------------------------------------------------------
STABILITY_STEPS = 2000
"""Fixed steps a stable step must take without the elastic energy growing."""

STABILITY_KICK = 1e-3
"""Each bead of the straight fiber the stability test starts from is turned by this angle
(radians, about a random axis)."""

BISECTION_HALVINGS = 9
"""Geometric halvings of ``BRACKET`` in the stability map (6 with ``--quick``)."""


def _is_stable(method: str, beads: int, kb: float, dt: float, steps: int = STABILITY_STEPS) -> bool:
    from fibersim.integrators import make_integrator
    from fibersim.model import initial
    from fibersim.model.fiber import FiberModel
    from fibersim.params import FiberParams, FlowParams, ModelParams

    fiber = FiberParams(beads=beads, bending_stiffness=kb)
    model = FiberModel(ModelParams(fiber=fiber, flow=FlowParams(kind="none")))
    y = _perturbed(fiber, initial)
    e0 = model.energy(y)
    integ = make_integrator(method, model, dt=dt)
    for i in range(steps):
        y = integ.fixed_step(i * dt, y, dt)
        if not np.all(np.isfinite(y)):
            return False
    return model.energy(y) <= e0


def _perturbed(fiber, initial):
    rng = np.random.default_rng(7)
    from fibersim.model.geometry import quat_from_axis_angle, quat_multiply

    y = initial.straight(fiber, np.array([1.0, 0.0, 0.0]))
    q = y[3:].reshape(-1, 4)
    for i in range(q.shape[0]):
        q[i] = quat_multiply(quat_from_axis_angle(rng.standard_normal(3), STABILITY_KICK), q[i])
    return np.concatenate([y[:3], q.reshape(-1)])


BRACKET = (0.3, 2.5)
"""Start of the bisection for the stable step, in units of the linear estimate."""


def stability_map(quick: bool = False, log=print) -> list[dict[str, Any]]:
    """Largest stable fixed step of each explicit method, as the bracket a bisection leaves.

    Each row gives ``dt_stable_measured`` (the largest step found stable) and
    ``dt_unstable_measured`` (the smallest found unstable): the limit lies between them.
    """
    from fibersim.integrators.stability import stable_step_estimate
    from fibersim.model import initial
    from fibersim.model.fiber import FiberModel
    from fibersim.params import FiberParams, FlowParams, ModelParams

    kbs = [10.0, 100.0, 2500.0] if quick else [10.0, 30.0, 100.0, 300.0, 1000.0, 2500.0]
    beads_list = [15] if quick else [5, 15, 50]
    rows = []
    for method in EXPLICIT:
        bound = _stability_bound(method)
        for beads in beads_list:
            for kb in kbs:
                fiber = FiberParams(beads=beads, bending_stiffness=kb)
                model = FiberModel(ModelParams(fiber=fiber, flow=FlowParams(kind="none")))
                estimate = stable_step_estimate(model, _perturbed(fiber, initial), bound)
                # a bracket that does not start on the estimate: a geometric bisection of
                # [e/4, 4e] would test the estimate itself first and report it bit for bit
                lo, hi = BRACKET[0] * estimate, BRACKET[1] * estimate
                if not _is_stable(method, beads, kb, lo):
                    lo = hi = math.nan
                iterations = 6 if quick else BISECTION_HALVINGS
                for _ in range(iterations if math.isfinite(lo) else 0):
                    mid = math.sqrt(lo * hi)
                    if _is_stable(method, beads, kb, mid):
                        lo = mid
                    else:
                        hi = mid
                rows.append(
                    {
                        "method": method,
                        "beads": beads,
                        "bending_stiffness": kb,
                        "dt_stable_measured": lo,
                        "dt_unstable_measured": hi,
                        "dt_linear_estimate": estimate,
                        "measured_over_estimate": lo / estimate,
                        "unstable_over_estimate": hi / estimate,
                    }
                )
                log(
                    f"[stability] {method} N={beads} k_b={kb:g}: limit in [{lo:.4g}, {hi:.4g}] "
                    f"(estimate {estimate:.4g})"
                )
    euler_bound = _stability_bound("euler")
    for method in STIFF:
        for kb in kbs:
            fiber = FiberParams(beads=15, bending_stiffness=kb)
            model = FiberModel(ModelParams(fiber=fiber, flow=FlowParams(kind="none")))
            estimate = stable_step_estimate(model, _perturbed(fiber, initial), euler_bound)
            stable = [
                f * estimate
                for f in IMPLICIT_STEP_FACTORS
                if _is_stable(method, 15, kb, f * estimate, steps=200)
            ]
            failed = [f * estimate for f in IMPLICIT_STEP_FACTORS if f * estimate not in stable]
            lo = max(stable, default=math.nan)
            hi = min(failed, default=math.nan)
            rows.append(
                {
                    "method": method,
                    "beads": 15,
                    "bending_stiffness": kb,
                    "dt_stable_measured": lo,
                    "dt_unstable_measured": hi,
                    "dt_linear_estimate": estimate,
                    "measured_over_estimate": lo / estimate,
                    "unstable_over_estimate": hi / estimate,
                }
            )
            log(
                f"[stability] {method} N=15 k_b={kb:g}: stable at {lo / estimate:g}x Euler's "
                f"limit{'' if math.isnan(hi) else f', unstable at {hi / estimate:g}x'}"
            )
    return rows


# --- 3. scaling ------------------------------------------------------------------------
def _time_call(func, min_time: float = 0.2) -> float:
    """Median CPU seconds per call over batches lasting at least ``min_time`` (CPU time:
    other jobs on a shared machine change it least)."""
    func()
    count, start = 0, time.process_time()
    while time.process_time() - start < min_time / 5:
        func()
        count += 1
    per_batch = max(1, count)
    samples = []
    for _ in range(5):
        t0 = time.process_time()
        for _ in range(per_batch):
            func()
        samples.append((time.process_time() - t0) / per_batch)
    return statistics.median(samples)


def scaling(quick: bool = False, log=print) -> list[dict[str, Any]]:
    from fibersim.integrators import make_integrator
    from fibersim.model import initial
    from fibersim.model.fiber import FiberModel
    from fibersim.params import FiberParams, ModelParams
    from fibersim.simulate import RunConfig, run

    beads_list = [15, 50, 200] if quick else [15, 30, 50, 100, 200, 400]
    rows = []
    for beads in beads_list:
        fiber = FiberParams(beads=beads, bending_stiffness=2500.0)
        model = FiberModel(ModelParams(fiber=fiber))
        y = initial.arc(fiber, 0.01, 0.005)
        row: dict[str, Any] = {"beads": beads}
        # the lambdas run right here, inside this iteration (B023 does not apply)
        row["rhs_compiled_s"] = _time_call(lambda: model.rhs(0.0, y))  # noqa: B023
        # a whole period up to N = 100; a quarter (N <= 200) or a twentieth beyond, scaled
        fraction = 1.0 if beads <= 100 else 0.25 if beads <= 200 else 0.05
        for method in STIFF:
            integ = make_integrator(method, model, dt=0.1, rtol=1e-4, atol=1e-6)
            row[f"{method}_step_s"] = _time_call(lambda: integ.fixed_step(0.0, y, 0.1))  # noqa: B023
            cfg = RunConfig(
                model=ModelParams(fiber=fiber),
                periods=fraction,
                method=method,
                rtol=1e-4,
                atol=1e-6,
                save_every=1e9,
            )
            # warm-up: the first run loads the method's compiled step from numba's cache
            run(
                RunConfig(
                    model=ModelParams(fiber=fiber),
                    periods=0.01,
                    method=method,
                    rtol=1e-4,
                    atol=1e-6,
                    save_every=1e9,
                ),
                model=model,
            )
            cpu = time.process_time()
            res = run(cfg, model=model)
            row[f"{method}_period_s"] = (time.process_time() - cpu) / fraction
            row[f"{method}_steps_per_period"] = res.counters["steps"] / fraction
        row["rigid_period"] = initial.rigid_period(fiber)
        rows.append(row)
        log(
            f"[scaling] N={beads}: rhs {row['rhs_compiled_s'] * 1e6:.1f} us, ros34pw2 step "
            f"{row['ros34pw2_step_s'] * 1e6:.0f} us, period {row['ros34pw2_period_s']:.3g} s "
            f"(seulex3: {row['seulex3_step_s'] * 1e6:.0f} us, {row['seulex3_period_s']:.3g} s)"
        )
    return rows


SCALING_COLUMNS = (
    ("rhs_compiled_s", "rhs (compiled)"),
    ("ros34pw2_step_s", "ros34pw2 step"),
    ("seulex3_step_s", "seulex3 step"),
    ("ros34pw2_period_s", "ros34pw2 period (k_b*=2500, rtol 1e-4)"),
    ("seulex3_period_s", "seulex3 period (k_b*=2500, rtol 1e-4)"),
)
"""The timed columns of ``scaling.csv`` [s] and their labels."""


def fitted_exponent(ns, values) -> float:
    return float(np.polyfit(np.log(ns), np.log(values), 1)[0])


# --- output ----------------------------------------------------------------------------
def plot_work_precision(rows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    labels = {
        "stiff": "stiff N=15, k_b*=2500, C=inf: period rel. error",
        "planar": "planar k_b*=20, C=inf: bead position error",
        "flexible3d": "3-D k_b*=10, C0=0.5: rock angle error (deg)",
    }
    methods = sorted({r["method"] for r in rows})
    markers = dict(zip(methods, "osD^v<>p*h"))
    for col, case in enumerate(CASES):
        for method in methods:
            # in the order of the setting (error falls), so timing noise cannot zigzag a line
            pts = sorted(
                (
                    (r["wall_s"], r["nfev"], r["error"])
                    for r in rows
                    if r["case"] == case
                    and r["method"] == method
                    and r["error"] == r["error"]
                    and r["error"] > 0
                ),
                key=lambda p: -p[2],
            )
            if not pts:
                continue
            w, n, e = zip(*pts)
            axes[0, col].loglog(w, e, marker=markers[method], label=method)
            axes[1, col].loglog(n, e, marker=markers[method], label=method)
        axes[0, col].set_title(labels[case], fontsize=10)
        axes[0, col].set_xlabel("wall time (s)")
        axes[1, col].set_xlabel("right-hand-side evaluations")
        for row in (0, 1):
            axes[row, col].set_ylabel("error")
            axes[row, col].grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(
        f"fibersim work-precision ({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores)"
    )
    save_figure(fig, path, bbox_inches="tight")


def plot_stability(rows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for method, color in zip(EXPLICIT, ("C0", "C3")):
        for beads, marker in zip(
            sorted({r["beads"] for r in rows if r["method"] == method}), "os^"
        ):
            pts = sorted(
                (r["bending_stiffness"], r["dt_stable_measured"], r["dt_linear_estimate"])
                for r in rows
                if r["method"] == method and r["beads"] == beads
            )
            kb, meas, est = zip(*pts)
            ax.loglog(
                kb,
                meas,
                marker=marker,
                color=color,
                ls="none",
                label=f"{method} N={beads} measured",
            )
            ax.loglog(kb, est, color=color, alpha=0.5, lw=1)
    # the stiff methods: the same steps tried, so shifted apart a little to be seen
    for (method, color, marker), shift in zip(zip(STIFF, ("C2", "C4"), "^v"), (0.93, 1.07)):
        found = sorted(
            (r["bending_stiffness"], r["dt_stable_measured"])
            for r in rows
            if r["method"] == method and math.isfinite(r["dt_stable_measured"])
        )
        if found:
            kb, meas = zip(*found)
            ax.loglog(
                [shift * x for x in kb],
                meas,
                marker=marker,
                color=color,
                ls="none",
                label=f"{method} N=15: stable at 1000x Euler's limit (largest tried)",
            )
    ax.set_xlabel("bending stiffness k_b*")
    ax.set_ylabel("largest stable fixed step")
    ax.set_title("Stability limits of fixed steps (lines: explicit beta / |lambda_max|)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    save_figure(fig, path, bbox_inches="tight")


def plot_scaling(rows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns = [r["beads"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 5))
    for key, label in SCALING_COLUMNS:
        if key not in rows[0]:
            continue  # a CSV from before the column existed (--replot)
        vals = [r[key] for r in rows]
        ax.loglog(ns, vals, marker="o", label=f"{label}: N^{fitted_exponent(ns, vals):.2f}")
    ax.set_xlabel("beads N")
    ax.set_ylabel("seconds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path, bbox_inches="tight")


def machine_line() -> str:
    return (
        f"{platform.node()} {platform.machine()} {platform.processor() or ''} "
        f"{os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    ).strip()


def summary_tables(wp, stab, scal) -> str:
    lines = [f"Machine: {machine_line()}", ""]
    if wp:
        lines += [
            "## Stiff standard fiber (N=15, k_b*=2500, C=inf): cheapest run with period "
            "error <= 1e-4",
            "",
            "| method | setting | error | wall per period (s) | rhs evals | steps |",
            "|---|---|---|---|---|---|",
        ]
        best = cheapest_at(wp, "stiff", 1e-4)
        for method, r in sorted(best.items(), key=lambda kv: kv[1]["wall_s"]):
            setting = f"rtol {r['rtol']:g}" if r["rtol"] != "" else f"dt {r['dt']:.3g}"
            lines.append(
                f"| {method} | {setting} | {r['error']:.2g} | "
                f"{r['wall_per_period_s']:.4g} | {r['nfev']} | {r['steps']} |"
            )
        fastest = next(
            (m for m in sorted(best, key=lambda m: best[m]["wall_s"]) if m in STIFF), None
        )
        if fastest is not None:
            for other in (
                "seulex3",
                "scipy-bdf (numpy rhs)",
                "scipy-bdf (compiled rhs)",
                "euler",
                "rk4",
                "dopri5",
            ):
                if other in best and other != fastest:
                    ratio = best[other]["wall_s"] / best[fastest]["wall_s"]
                    lines.append(
                        f"\n{fastest} is {ratio:.1f}x faster than {other} at period "
                        "error <= 1e-4 (same run)."
                    )
        lines += [
            "",
            "## Flexible planar (k_b*=20, C=inf): cheapest run with position error <= 1e-3",
            "",
            "| method | setting | error | wall per period (s) |",
            "|---|---|---|---|",
        ]
        for method, r in sorted(
            cheapest_at(wp, "planar", 1e-3).items(), key=lambda kv: kv[1]["wall_s"]
        ):
            setting = f"rtol {r['rtol']:g}" if r["rtol"] != "" else f"dt {r['dt']:.3g}"
            lines.append(
                f"| {method} | {setting} | {r['error']:.2g} | {r['wall_per_period_s']:.4g} |"
            )
    if stab:
        lines += [
            "",
            "## Stability limits of explicit fixed steps",
            "",
            "| method | N | k_b* | largest stable step | smallest unstable step | "
            "linear estimate | limit / estimate in |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in stab:
            lines.append(
                f"| {r['method']} | {r['beads']} | {r['bending_stiffness']:g} | "
                f"{r['dt_stable_measured']:.4g} | {r['dt_unstable_measured']:.4g} | "
                f"{r['dt_linear_estimate']:.4g} | "
                f"[{r['measured_over_estimate']:.3f}, "
                f"{r['dt_unstable_measured'] / r['dt_linear_estimate']:.3f}] |"
            )
    if scal:
        ns = [r["beads"] for r in scal]
        columns = [(k, label) for k, label in SCALING_COLUMNS if k in scal[0]]
        lines += [
            "",
            "## Cost against N (k_b* = 2500; steps in us, periods in s)",
            "",
            "| N | " + " | ".join(label for _, label in columns) + " |",
            "|---|" + "---|" * len(columns),
        ]
        for r in scal:
            cells = [
                f"{r[k]:.3g}" if k.endswith("period_s") else f"{r[k] * 1e6:.1f}" for k, _ in columns
            ]
            lines.append(f"| {r['beads']} | " + " | ".join(cells) + " |")
        lines.append("")
        for key, _ in columns:
            lines.append(
                f"fitted exponent of {key} in N: {fitted_exponent(ns, [r[key] for r in scal]):.2f}"
            )
    return "\n".join(lines) + "\n"


def run_bench(out: str, parts: list[str], quick: bool = False, log=print) -> str:
    os.makedirs(out, exist_ok=True)
    wp = stab = scal = []
    if "work-precision" in parts:
        wp = work_precision(quick, log)
        write_csv(os.path.join(out, "work_precision.csv"), wp)
        plot_work_precision(wp, os.path.join(out, "work_precision.png"))
    if "stability" in parts:
        stab = stability_map(quick, log)
        write_csv(os.path.join(out, "stability.csv"), stab)
        plot_stability(stab, os.path.join(out, "stability.png"))
    if "scaling" in parts:
        scal = scaling(quick, log)
        write_csv(os.path.join(out, "scaling.csv"), scal)
        plot_scaling(scal, os.path.join(out, "scaling.png"))
    text = summary_tables(wp, stab, scal)
    if "targets" in parts:
        tg = targets(log)
        write_csv(os.path.join(out, "targets.csv"), tg)
        text += "\n" + targets_table(tg)
    write_text(os.path.join(out, "summary.md"), text)
    return text


PARTS = ("work-precision", "stability", "scaling", "targets")

TARGETS = (("stiff", 1e-4, 0.015), ("planar", 1e-3, 0.05))
"""(case, error bound, wall-time target per period in s): docs/INTEGRATORS.md's targets."""


def targets(log=print) -> list[dict[str, Any]]:
    """Each stiff method on a fine tolerance grid: the cheapest setting meeting each bound.

    Medians of 7 repeats (these runs take tens of milliseconds).
    """
    rows = []
    for case, bound, budget in TARGETS:
        ref = measure_fibersim(case, "seulex3", repeats=1, rtol=1e-9, atol=1e-11)
        periods = case_config(case).periods
        for method in STIFF:
            for rtol in (1e-3, 7e-4, 5e-4, 3e-4, 2e-4, 1e-4, 5e-5):
                m = measure_fibersim(case, method, repeats=7, rtol=rtol, atol=rtol * 1e-2)
                err = error_of(case, m.quantity, ref.quantity)
                rows.append(
                    {
                        "case": case,
                        "method": method,
                        "rtol": rtol,
                        "error": err,
                        "error_bound": bound,
                        "wall_per_period_s": m.wall / periods,
                        "cpu_per_period_s": m.cpu / periods,
                        "target_s": budget,
                        "meets_bound": bool(err <= bound),
                        "status": m.status,
                    }
                )
                log(
                    f"[targets] {case} {method} rtol={rtol:g}: error {err:.3g}, "
                    f"{m.wall / periods:.4f} s per period"
                )
    return rows


def targets_table(rows) -> str:
    lines = [
        "## Speed targets (median of 7)",
        "",
        "| case | method | error bound | cheapest rtol meeting it | error | "
        "wall per period (s) | CPU per period (s) | target (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for case, bound, budget in TARGETS:
        for method in STIFF:
            ok = [
                r
                for r in rows
                if r["case"] == case
                and r.get("method", "seulex3") == method
                and r["meets_bound"]
                and r["status"] == "ok"
            ]
            if ok:
                best = min(ok, key=lambda r: r["wall_per_period_s"])
                cpu = best.get("cpu_per_period_s", math.nan)
                lines.append(
                    f"| {case} | {method} | {bound:g} | {best['rtol']:g} | "
                    f"{best['error']:.2g} | {best['wall_per_period_s']:.4f} | "
                    f"{cpu:.4f} | {budget:g} |"
                )
    return "\n".join(lines) + "\n"


def read_csv_rows(path: str) -> list[dict[str, Any]]:
    """Rows of a CSV this module wrote, numbers parsed back (for ``--replot``)."""
    if not os.path.exists(path):
        return []
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            parsed: dict[str, Any] = {}
            for k, v in row.items():
                try:
                    parsed[k] = int(v) if v.lstrip("-").isdigit() else float(v)
                except ValueError:
                    parsed[k] = v
            out.append(parsed)
    return out


def replot(out: str) -> str:
    """Redraw the charts and the summary from the CSV files in ``out`` (no new runs)."""
    wp = read_csv_rows(os.path.join(out, "work_precision.csv"))
    stab = read_csv_rows(os.path.join(out, "stability.csv"))
    scal = read_csv_rows(os.path.join(out, "scaling.csv"))
    if wp:
        plot_work_precision(wp, os.path.join(out, "work_precision.png"))
    if stab:
        plot_stability(stab, os.path.join(out, "stability.png"))
    if scal:
        plot_scaling(scal, os.path.join(out, "scaling.png"))
    text = summary_tables(wp, stab, scal)
    tg = read_csv_rows(os.path.join(out, "targets.csv"))
    if tg:
        for r in tg:
            r["meets_bound"] = str(r["meets_bound"]) == "True"
        text += "\n" + targets_table(tg)
    write_text(os.path.join(out, "summary.md"), text)
    return text
