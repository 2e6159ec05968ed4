"""`fibersim simulate`: one fiber, its summary as text or JSON, optionally its trajectory."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from fibersim.cli.common import EXIT_INTERRUPTED, EXIT_UNSTABLE, EXIT_WRITE_FAILED
from fibersim.cli.options import add_kappa_option, add_option, flat_values
from fibersim.io.jsonsafe import to_json_safe
from fibersim.parameters import ACCURACY_PRESETS, BY_NAME, DEFAULT_ACCURACY, DEFAULT_PERIODS
from fibersim.params import LINEAR_FLOWS

MODEL_OPTIONS = {
    "fiber": (
        "beads",
        "kappa1",
        "bending_stiffness",
        "elastoviscous_number",
        "twist_ratio",
        "repulsion_strength",
        "neighbour_repulsion",
        "twist_definition",
        "intrinsic_curvature",
        "curvature_azimuth",
    ),
    "flow and wall": (
        "flow",
        "velocity_gradient",
        "channel_height",
        "wall",
        "wall_hydrodynamics",
        "wall_shift",
        "wall_roughness",
        "wall_distance",
        "hydrodynamics",
    ),
}
"""The model's options by help group, in help order (their words: fibersim.parameters)."""
RUN_OPTIONS = {
    "initial condition": (
        "initial",
        "orbit_constant",
        "c0_mapping",
        "theta0",
        "phi0",
        "init_bend",
        "init_twist",
    ),
    "integration": ("periods", "time", "method", "dt", "rtol", "atol", "save_every"),
}
"""The run's options by help group (``periods`` and ``time`` exclude each other)."""

FIXED_STEP_METHODS = ("euler", "rk4")
"""Methods without error control: ``--rtol``/``--atol`` mean nothing to them."""
ONLY_WITH = {
    "orbit_constant": ("initial", "orbit"),
    "c0_mapping": ("initial", "orbit"),
    "theta0": ("initial", "angles"),
    "phi0": ("initial", "angles"),
    "wall_hydrodynamics": ("wall", True),
    "wall_shift": ("wall", True),
    "wall_roughness": ("wall", True),
}
"""Options that act only with another option's value; given without it they would be ignored,
so the command refuses them (exit 2). Their argparse default is None ("not given")."""
NOT_GIVEN = (*ONLY_WITH, "rtol", "bending_stiffness")
"""Options whose "not given" the command must see (None on the command line; the table's
default is filled in after the checks)."""


def _add_model_options(p: argparse.ArgumentParser) -> None:
    for title, names in MODEL_OPTIONS.items():
        group = p.add_argument_group(title)
        for name in names:
            if name == "kappa1":
                add_kappa_option(group)
            elif name in NOT_GIVEN:
                add_option(group, name, default=None)
            else:
                add_option(group, name)


def _option_names() -> list[str]:
    """Every flat parameter ``fibersim simulate`` takes (``kappa1`` stands for ``--kappa``)."""
    names = [n for group in (*MODEL_OPTIONS.values(), *RUN_OPTIONS.values()) for n in group]
    names.insert(names.index("kappa1") + 1, "kappa2")
    return names


def _refuse_ignored(args: argparse.Namespace) -> None:
    """``ValueError`` naming the options that would be ignored (docs/CLI.md)."""
    ignored = []
    for name, (other, needed) in ONLY_WITH.items():
        if getattr(args, name) is not None and getattr(args, other) != needed:
            ignored.append((name, other, needed))
    problems = []
    for other, needed in dict.fromkeys((o, n) for _, o, n in ignored):
        flags = ", ".join(BY_NAME[n].flag for n, o, v in ignored if (o, v) == (other, needed))
        want = BY_NAME[other].flag + ("" if needed is True else f" {needed}")
        got = "not given" if needed is True else f"{BY_NAME[other].flag} {getattr(args, other)}"
        problems.append(
            f"{flags} only act{'s' if ',' not in flags else ''} with {want} "
            f"({got}); drop {'it' if ',' not in flags else 'them'} or give {want}"
        )
    if args.method in FIXED_STEP_METHODS:
        given = [BY_NAME[n].flag for n in ("rtol", "atol") if getattr(args, n) is not None]
        if given:
            verb = "acts" if len(given) == 1 else "act"
            problems.append(
                f"{', '.join(given)} only {verb} with an adaptive method; "
                f"--method {args.method} takes fixed steps of --dt"
            )
    if getattr(args, "accuracy", None) is not None and args.rtol is not None:
        problems.append("give --rtol or --accuracy, not both (--accuracy names an rtol)")
    if getattr(args, "accuracy", None) is not None and args.method in FIXED_STEP_METHODS:
        problems.append(
            f"--accuracy only acts with an adaptive method; --method {args.method} takes "
            "fixed steps of --dt"
        )
    if args.out is not None and not args.out.strip():
        problems.append(
            "--out needs a file name, got an empty one (drop --out to write no trajectory)"
        )
    if args.elastoviscous_number is not None and args.bending_stiffness is not None:
        problems.append(
            f"{BY_NAME['elastoviscous_number'].flag} and {BY_NAME['bending_stiffness'].flag} "
            f"both set the bending stiffness (mu_bar = 8 pi eta gammadot L^4/(B c), "
            f"B = k_b* l): give one of them"
        )
    if problems:
        raise ValueError("; ".join(problems))


def _run_config(args: argparse.Namespace):
    from fibersim.simulate.config import run_config_from_flat

    _refuse_ignored(args)
    if getattr(args, "accuracy", None) is not None:
        args.rtol = ACCURACY_PRESETS[args.accuracy]
    for name in NOT_GIVEN:  # after the checks: the table's default (model units)
        if getattr(args, name) is None:
            setattr(args, name, BY_NAME[name].cli_default())
    if args.periods is None and args.time is None:
        if args.flow in LINEAR_FLOWS:
            raise ValueError(
                f"flow {args.flow} has no Jeffery period: give --time (in 1/rate, the strain)"
            )
        args.periods = DEFAULT_PERIODS
    names = _option_names()
    if args.elastoviscous_number is not None:  # k_b* comes from mu_bar (RunConfig)
        names.remove("bending_stiffness")
    return run_config_from_flat(flat_values(args, names))


def cmd_simulate(args: argparse.Namespace) -> int:
    from fibersim.io.atomic import remove_stale_temporaries
    from fibersim.io.outpath import check_output_file
    from fibersim.simulate import run
    from fibersim.simulate.signals import catch_signals, signal_name

    config = _run_config(args)
    if args.out:
        check_output_file(args.out, "--out")  # before the work: exit 2 naming the option
        # a killed earlier run's temporaries (.tmp-<pid>-*, that writer gone) beside --out
        for stale in remove_stale_temporaries(os.path.dirname(os.path.abspath(args.out))):
            print(f"removed {stale}, left by a run that was killed", file=sys.stderr)
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    # SIGINT/SIGTERM only raise a flag from here on: the run stops between two steps and
    # keeps its frames; during the final write the signal waits until the file is complete
    with catch_signals() as flag:
        result = run(config, progress=progress)
        code = _report(args, result)
    if flag.signum is not None:
        if result.status != "interrupted":  # it came after the run: the run is complete
            kept = f"; the finished run was written to {args.out}" if args.out else ""
            print(
                f"fibersim simulate: {signal_name(flag.signum)} arrived after the run ended{kept}",
                file=sys.stderr,
            )
        return 128 + flag.signum  # 130 for SIGINT, 143 for SIGTERM
    return code


def _report(args: argparse.Namespace, result) -> int:
    """Write the trajectory (if asked), print the summary and the message; the exit code."""
    from fibersim.io.h5md import write_trajectory
    from fibersim.io.outpath import OutputWriteError, write_or_rescue

    write_error = None
    summary = result.summary()
    if args.out:
        try:
            summary["out"] = write_or_rescue(lambda p: write_trajectory(p, result), args.out)
        except OutputWriteError as exc:
            write_error = exc
            summary["out"] = exc.rescued
    if args.json:
        print(json.dumps(to_json_safe(summary)))
    else:
        _print_human(summary)
    if write_error is not None:
        print(f"fibersim simulate: {write_error}", file=sys.stderr)
        if result.status == "ok":
            return EXIT_WRITE_FAILED
    if result.status != "ok":
        kept = ""
        if result.status == "interrupted" and summary.get("out") and write_error is None:
            kept = (
                f"; the completed part ({len(result.times)} frames) was written to {summary['out']}"
            )
        print(f"fibersim simulate: {result.message}{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED if result.status == "interrupted" else EXIT_UNSTABLE
    return 0


def _print_human(s: dict[str, Any]) -> None:
    print(f"status            {s['status']}  ({s['method']})")
    print(
        f"beads, a_r, a_re  {s['beads']}, {s['aspect_ratio']:.4g}, "
        f"{s['equivalent_aspect_ratio_rigid']:.4g} (rigid)"
    )
    print(
        f"time end          {s['time_end']:.4g} ({s['steps']} steps, "
        f"{s['rhs_evaluations']} rhs evaluations, {s['wall_time_s']:.3g} s)"
    )
    if s["periods"]:
        print("periods           " + ", ".join(f"{p:.5g}" for p in s["periods"]))
    if s["rock_angles_deg"]:
        print("rock angles (deg) " + ", ".join(f"{a:.3f}" for a in s["rock_angles_deg"][:12]))
    if s.get("out"):
        print(f"trajectory        {s['out']}")


def add_parser(sub) -> None:
    """Register ``fibersim simulate``."""
    sim = sub.add_parser("simulate", help="simulate one fiber")
    _add_model_options(sim)
    for title, names in RUN_OPTIONS.items():
        group = sim.add_argument_group(title)
        if title == "integration":
            duration = group.add_mutually_exclusive_group()
        for name in names:
            kw = {"default": None} if name in NOT_GIVEN else {}
            add_option(duration if name in ("periods", "time") else group, name, **kw)
            if name == "rtol":
                group.add_argument(
                    "--accuracy",
                    choices=tuple(ACCURACY_PRESETS),
                    default=None,
                    help="the rtol measured for a purpose instead of --rtol: "
                    + ", ".join(f"{k} {v:g}" for k, v in ACCURACY_PRESETS.items())
                    + f" (default {DEFAULT_ACCURACY}; docs/INTEGRATORS.md)",
                )
    out = sim.add_argument_group("output")
    out.add_argument("--out", default=None, help="write the trajectory to FILE.h5 (H5MD)")
    out.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    out.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (when stderr is a terminal)",
    )
    sim.set_defaults(func=cmd_simulate)
