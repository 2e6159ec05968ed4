"""The ``fibersim`` command line (docs/CLI.md).

Exit codes: 0 success; 2 bad input (the message names the option and its valid
range); 3 the run went unstable or a step could not be made (the message says
what to change); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's own errors exit 2 as well
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


def _add_model_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("fiber")
    g.add_argument("--beads", type=int, default=15, help="number of beads N, 2..2000 (15)")
    g.add_argument("--kappa", type=_float, nargs=2, metavar=("K1", "K2"), default=(0.1, 0.1),
                   help="rod extensions kappa1 kappa2 in bead diameters, >= 0 (0.1 0.1)")
    g.add_argument("--bending-stiffness", type=_float, default=2500.0,
                   help="k_b*, > 0 (2500)")
    g.add_argument("--twist-ratio", type=_float, default=2.0 / 3.0,
                   help="k_t*/k_b*, >= 0 (2/3)")
    g.add_argument("--repulsion-strength", type=_float, default=1.0, help="F0*, >= 0 (1)")
    g.add_argument("--neighbour-repulsion", action=argparse.BooleanOptionalAction,
                   default=False, help="joint neighbours repel too (off)")
    g.add_argument("--twist-definition", choices=["projection", "swing-twist"],
                   default="projection", help="twist angle (projection: the paper's)")
    f = p.add_argument_group("flow and wall")
    f.add_argument("--flow", default="shear", help="shear, parabolic or none (shear)")
    f.add_argument("--channel-height", type=_float, default=None,
                   help="H, > 0 (25; 50 with a wall)")
    f.add_argument("--wall", action=argparse.BooleanOptionalAction, default=False,
                   help="lower wall at y = -H/2 with repulsion (off)")
    f.add_argument("--wall-hydrodynamics", action=argparse.BooleanOptionalAction,
                   default=True, help="wall-corrected drag when the wall is on (on)")
    f.add_argument("--wall-shift", type=_float, default=0.0,
                   help="delta_shift of the wall repulsion, 0..10 (0)")
    f.add_argument("--wall-distance", type=_float, default=None,
                   help="initial centre-of-mass distance from the wall (half the fiber length)")


def _model_params(args: argparse.Namespace):
    from .params import FiberParams, FlowParams, ModelParams, WallParams, default_channel_height

    height = args.channel_height
    if height is None:
        height = default_channel_height(args.wall)
    fiber = FiberParams(beads=args.beads, kappa1=args.kappa[0], kappa2=args.kappa[1],
                        bending_stiffness=args.bending_stiffness, twist_ratio=args.twist_ratio,
                        repulsion_strength=args.repulsion_strength,
                        neighbour_repulsion=args.neighbour_repulsion,
                        twist_definition=args.twist_definition)
    return ModelParams(fiber=fiber, flow=FlowParams(kind=args.flow, channel_height=height),
                       wall=WallParams(enabled=args.wall, hydrodynamics=args.wall_hydrodynamics,
                                       shift=args.wall_shift))


def _run_config(args: argparse.Namespace):
    from .simulate import RunConfig

    if args.periods is None and args.time is None:
        args.periods = 2.0
    for name in ("init_bend", "init_twist", "theta0", "phi0"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{name.replace('_', '-')} must be a finite number of degrees")
    return RunConfig(
        model=_model_params(args), initial=args.initial, orbit_constant=args.orbit_constant,
        c0_mapping=args.c0_mapping, theta0=math.radians(args.theta0),
        phi0=math.radians(args.phi0), init_bend=math.radians(args.init_bend),
        init_twist=math.radians(args.init_twist), wall_distance=args.wall_distance,
        periods=args.periods, time=args.time, method=args.method, dt=args.dt, rtol=args.rtol,
        atol=args.atol if args.atol is not None else args.rtol * 1e-2,
        save_every=args.save_every)


def cmd_simulate(args: argparse.Namespace) -> int:
    from .h5md import write_trajectory
    from .simulate import run

    config = _run_config(args)
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    result = run(config, progress=progress)
    if args.out:
        write_trajectory(args.out, result)
    summary = result.summary()
    if args.out:
        summary["out"] = args.out
    if args.json:
        print(json.dumps(_json_safe(summary)))
    else:
        _print_human(summary)
    if result.status != "ok":
        print(f"fibersim simulate: {result.message}", file=sys.stderr)
        return EXIT_INTERRUPTED if result.status == "interrupted" else EXIT_UNSTABLE
    return 0


def _json_safe(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj


def _print_human(s: dict[str, Any]) -> None:
    print(f"status            {s['status']}  ({s['method']})")
    print(f"beads, a_r, a_re  {s['beads']}, {s['aspect_ratio']:.4g}, "
          f"{s['equivalent_aspect_ratio_rigid']:.4g} (rigid)")
    print(f"time end          {s['time_end']:.4g} ({s['steps']} steps, "
          f"{s['rhs_evaluations']} rhs evaluations, {s['wall_time_s']:.3g} s)")
    if s["periods"]:
        print("periods           " + ", ".join(f"{p:.5g}" for p in s["periods"]))
    if s["rock_angles_deg"]:
        print("rock angles (deg) " + ", ".join(f"{a:.3f}" for a in s["rock_angles_deg"][:12]))
    if s.get("out"):
        print(f"trajectory        {s['out']}")


def cmd_jeffery(args: argparse.Namespace) -> int:
    from . import jeffery

    r, c = args.aspect_ratio, args.orbit_constant
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"aspect-ratio must be a finite number in (0, inf), got {r!r}")
    if math.isnan(c) or c < 0:
        raise ValueError(f"orbit-constant must be in [0, inf], got {c!r}")
    out = {
        "aspect_ratio": r,
        "orbit_constant": c,
        "period": jeffery.period(r),
        "rock_angle_xz_deg": math.degrees(jeffery.rock_angle_xz(r, c)),
        "rock_angle_yz_deg": math.degrees(jeffery.rock_angle_yz(c)),
        "spin_count": jeffery.spin_count(r, c),
    }
    if args.json:
        print(json.dumps(_json_safe(out)))
    else:
        for k, v in out.items():
            print(f"{k:20s} {v:.8g}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fibersim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser("simulate", help="simulate one fiber")
    _add_model_options(sim)
    ic = sim.add_argument_group("initial condition")
    ic.add_argument("--initial", choices=["orbit", "angles", "arc"], default="orbit",
                    help="straight on orbit C0 in the XZ plane (orbit), along "
                         "--theta0/--phi0 (angles) or an arc along X (arc)")
    ic.add_argument("--orbit-constant", type=_float, default=math.inf,
                    help="initial orbit constant C0 in [0, inf] (inf)")
    ic.add_argument("--c0-mapping", choices=["equivalent", "nominal"], default="equivalent",
                    help="aspect ratio turning C0 into the start angle (equivalent)")
    ic.add_argument("--theta0", type=_float, default=90.0, help="degrees from Z (90)")
    ic.add_argument("--phi0", type=_float, default=90.0, help="degrees from Y (90)")
    ic.add_argument("--init-bend", type=_float, default=0.0,
                    help="initial bend per joint, degrees in [0, 180) (0)")
    ic.add_argument("--init-twist", type=_float, default=0.0,
                    help="initial twist per joint, degrees in (-180, 180) (0)")
    run = sim.add_argument_group("integration")
    dur = run.add_mutually_exclusive_group()
    dur.add_argument("--periods", type=_float, default=None,
                     help="duration in rigid Jeffery periods of this fiber (2)")
    dur.add_argument("--time", type=_float, default=None, help="duration in 1/shear rate")
    run.add_argument("--method", default="auto",
                     help="integrator: auto, euler, rk4, dopri5, seulex2, seulex3 (auto)")
    run.add_argument("--dt", type=_float, default=None,
                     help="fixed step (euler, rk4) or first trial step")
    run.add_argument("--rtol", type=_float, default=1e-5, help="relative tolerance (1e-5)")
    run.add_argument("--atol", type=_float, default=None, help="absolute tolerance (rtol/100)")
    run.add_argument("--save-every", type=_float, default=None,
                     help="time between saved frames (rigid period / 100)")
    out = sim.add_argument_group("output")
    out.add_argument("--out", default=None, help="write the trajectory to FILE.h5 (H5MD)")
    out.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    out.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="progress bar on stderr (when stderr is a terminal)")
    sim.set_defaults(func=cmd_simulate)

    jef = sub.add_parser("jeffery", help="Jeffery's analytic orbit quantities")
    jef.add_argument("--aspect-ratio", type=_float, required=True)
    jef.add_argument("--orbit-constant", type=_float, default=math.inf)
    jef.add_argument("--json", action="store_true")
    jef.set_defaults(func=cmd_jeffery)

    for add_parser in _extra_commands():
        add_parser(sub)
    return parser


EXTRA_COMMAND_MODULES = ("bench", "reproduce", "sweep", "plot", "export")


def _extra_commands():
    """``add_parser`` of each sub-command module (each registers its own command)."""
    import importlib

    return [importlib.import_module(f"fibersim.{name}").add_parser
            for name in EXTRA_COMMAND_MODULES]


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"fibersim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"fibersim {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
