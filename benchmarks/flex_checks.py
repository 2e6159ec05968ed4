"""The side checks behind docs/VALIDATION.md's flexible-fiber discussion and docs/CLASSIFY.md.

    .venv/bin/python benchmarks/flex_checks.py end-turn    # 3A/3C1 threshold calibration (~1 min)
    .venv/bin/python benchmarks/flex_checks.py euler       # does explicit Euler change the drift?
    .venv/bin/python benchmarks/flex_checks.py symmetry    # does a broken symmetry grow? (~6 min)
    .venv/bin/python benchmarks/flex_checks.py wall        # does a wall change the drift?
    .venv/bin/python benchmarks/flex_checks.py all
    .venv/bin/python benchmarks/flex_checks.py euler --out DIR   # also DIR/flex_checks_euler.md

Standard fiber (N = 15, kappas 0.1, k_t/k_b = 2/3), simple shear, started straight in the XZ
plane. Each check prints a Markdown table (with ``--out DIR`` also written, atomically, to
``DIR/flex_checks_CHECK.md``); everything is dimensionless, angles in degrees.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from fibersim.io.atomic import write_text
from fibersim.model import initial
from fibersim.model.fiber import FiberModel
from fibersim.model.initial import rigid_period
from fibersim.params import FiberParams, FlowParams, ModelParams, WallParams
from fibersim.science.classify import classify_run, classify_window, drift, drift_of_run
from fibersim.simulate import RunConfig, Stepper, run


def _fiber(bending_stiffness, **kw) -> FiberParams:
    return FiberParams(beads=15, kappa1=0.1, kappa2=0.1, bending_stiffness=bending_stiffness, **kw)


def _config(fiber: FiberParams, c0: float, wall: WallParams | None = None, **kw) -> RunConfig:
    model = ModelParams(
        fiber=fiber, flow=FlowParams(kind="shear", channel_height=25.0), wall=wall or WallParams()
    )
    kw.setdefault("save_every", rigid_period(fiber) / 100)
    return RunConfig(model=model, orbit_constant=c0, **kw)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
    ]


def end_turn() -> list[str]:
    """End turn of the last period's bend at C0 = inf against k_b* (the 140-deg threshold)."""
    rows = []
    for kb in (40, 50, 55, 60, 65, 70, 80, 100):
        res = run(_config(_fiber(kb), math.inf, periods=6, method="seulex3", rtol=1e-5, atol=1e-7))
        c = classify_run(res)
        f = c.features
        rows.append(
            [
                f"{kb:g}",
                c.label or "-",
                f"{c.confidence:.2f}",
                f"{f['max_end_turn_deg']:.1f}",
                f"{f['max_bend_deg']:.1f}",
                f"{f['max_shortening']:.3f}",
            ]
        )
    header = ["k_b*", "label", "confidence", "max_end_turn_deg", "max_bend_deg", "max_shortening"]
    return _table(header, rows)


def euler() -> list[str]:
    """Drift of k_b* = 30, C0 = 0.1 (equivalent mapping), 6 periods: implicit vs Euler."""
    rows = []
    for method, dt in (("seulex3", None), ("euler", 0.01), ("euler", 0.003)):
        kw = {"rtol": 1e-6, "atol": 1e-8} if dt is None else {"dt": dt}
        start = time.perf_counter()
        res = run(_config(_fiber(30.0), 0.1, periods=6, method=method, save_every=0.8, **kw))
        d = drift_of_run(res)
        rows.append(
            [
                method,
                f"{dt or '-'}",
                d.direction,
                f"{d.rate_deg_per_period:+.3f}",
                f"{time.perf_counter() - start:.1f}",
            ]
        )
    return _table(["method", "dt", "drift", "rate_deg_per_period", "wall_s"], rows)


def symmetry() -> list[str]:
    """Symmetric part of the bend when the 180-degree symmetry of the start is broken.

    At C0 = 0.1 (the documented Table II disagreement) and 0.5, k_b* = 50, nominal C0
    mapping (the reproduction's) for both parts, strain 1000: (a) every bead's orientation
    perturbed by 1e-3 (random); (b) a 10 % linear stiffness gradient along the chain.
    """
    kb = 50.0
    fiber = _fiber(kb)
    period = rigid_period(fiber)
    s = np.linspace(0.0, 1.0, 14)
    graded = _fiber(
        tuple(kb * (1 + 0.1 * (s - 0.5))),
        twisting_stiffness=tuple(kb * (1 + 0.1 * (s - 0.5)) * 2 / 3),
    )
    lines: list[str] = []
    for c0 in (0.1, 0.5):
        model = FiberModel(
            ModelParams(fiber=fiber, flow=FlowParams(kind="shear", channel_height=25.0))
        )
        y0 = initial.straight_on_orbit(fiber, c0, mapping="nominal").copy()
        q = y0[3:].reshape(-1, 4)
        q[:, 1:] += 1e-3 * np.random.default_rng(1).standard_normal((q.shape[0], 3))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        y0[3:] = q.ravel()
        stepper = Stepper(model, "seulex3", y0, rtol=1e-6, atol=1e-8)
        times, frames = [], []
        while not times or times[-1] < 1000.0:
            stepper.advance_to((len(times) + 1) * period / 100)
            times.append(stepper.t)
            frames.append(model.configuration(stepper.y).positions.copy())
        lines += _symmetry_table(
            f"C0 = {c0}: (a) random 1e-3 perturbation",
            np.array(times),
            np.array(frames),
            np.array([c.time for c in stepper.observer.crossings]),
            np.array([c.rock_angle for c in stepper.observer.crossings]),
            period,
        )
        res = run(_config(graded, c0, c0_mapping="nominal", time=1000.0, rtol=1e-6, atol=1e-8))
        lines += _symmetry_table(
            f"C0 = {c0}: (b) 10 % stiffness gradient",
            res.times,
            res.positions,
            res.orbit.crossing_times,
            res.orbit.rock_angles,
            period,
        )
    return lines


def _symmetry_table(title: str, times, positions, crossings, rock_angles, period) -> list[str]:
    d = drift(rock_angles)
    rows, fractions = [], []
    for k in range(2, len(crossings), 3):
        w = (times >= crossings[k - 2]) & (times <= crossings[k])
        c = classify_window(positions[w])
        fractions.append(c.features["symmetric_fraction"])
        rows.append(
            [
                f"{crossings[k] / period:.1f}",
                c.label or "-",
                f"{c.features['symmetric_fraction']:.4f}",
                f"{c.features['travel_span']:.2f}",
            ]
        )
    head = (
        f"- {title}: drift {d.direction} ({d.rate_deg_per_period:+.3f} deg/period); "
        f"symmetric fraction from {min(fractions):.2e} to {max(fractions):.2e}"
    )
    header = ["periods", "label", "symmetric_fraction", "travel_span"]
    return [head, "", *_table(header, rows), ""]


def wall() -> list[str]:
    """k_b* = 30, C0 = 0.1 (nominal mapping), 6 periods, with a lower wall 12.5 below."""
    rows = []
    for hydro in (False, True):
        cfg = _config(
            _fiber(30.0),
            0.1,
            wall=WallParams(enabled=True, hydrodynamics=hydro, shift=0.0),
            c0_mapping="nominal",
            periods=6,
            wall_distance=12.5,
            rtol=1e-6,
            atol=1e-8,
        )
        d = drift_of_run(run(cfg).raise_for_status())
        rows.append([str(hydro), d.direction, f"{d.rate_deg_per_period:+.3f}"])
    return _table(["wall hydrodynamics", "drift", "rate_deg_per_period"], rows)


CHECKS = {"end-turn": end_turn, "euler": euler, "symmetry": symmetry, "wall": wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("check", choices=[*CHECKS, "all"])
    parser.add_argument("--out", help="also write DIR/flex_checks_CHECK.md for each check")
    args = parser.parse_args()
    if args.out:
        os.makedirs(args.out, exist_ok=True)
    for name, func in CHECKS.items():
        if args.check in (name, "all"):
            doc = "\n".join([f"# flex_checks {name}: {func.__doc__.splitlines()[0]}", "", *func()])
            print(doc, flush=True)
            if args.out:
                write_text(
                    os.path.join(args.out, f"flex_checks_{name.replace('-', '_')}.md"), doc + "\n"
                )


if __name__ == "__main__":
    main()
