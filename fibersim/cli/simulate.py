"""`fibersim simulate`: one fiber, its summary as text or JSON, optionally its trajectory."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from fibersim.cli.common import EXIT_INTERRUPTED, EXIT_UNSTABLE, EXIT_WRITE_FAILED
from fibersim.cli.common import float_arg as _float
from fibersim.io.jsonsafe import to_json_safe
from fibersim.params import DEFAULT_WALL_ROUGHNESS, HYDRODYNAMICS, LINEAR_FLOWS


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
    g.add_argument("--intrinsic-curvature", type=_float, default=0.0, metavar="DEG",
                   help="permanent curvature: rest bend per joint, degrees in [-90, 90] "
                        "(0: straight, the paper's fiber)")
    g.add_argument("--curvature-azimuth", type=_float, default=0.0, metavar="DEG",
                   help="direction of the permanent curvature about the rod, degrees; 0 bends "
                        "a straight start towards +Y (0)")
    f = p.add_argument_group("flow and wall")
    f.add_argument("--flow", default="shear",
                   help="shear, parabolic, none, planar-extension (stretching along X, "
                        "compression along Y), uniaxial-extension (stretching along X) or "
                        "linear (with --velocity-gradient) (shear)")
    f.add_argument("--velocity-gradient", type=_gradient, default=None,
                   metavar="G11,G12,...,G33",
                   help="flow linear: U_i = G_ij r_j about the origin, 9 numbers row-major "
                        "(G12 = dU_x/dy: simple shear is 0,1,0,0,0,0,0,0,0), traceless")
    f.add_argument("--channel-height", type=_float, default=None,
                   help="H, > 0 (25; 50 with a wall)")
    f.add_argument("--wall", action=argparse.BooleanOptionalAction, default=False,
                   help="lower wall at y = -H/2 with repulsion (off)")
    f.add_argument("--wall-hydrodynamics", action=argparse.BooleanOptionalAction,
                   default=True, help="wall-corrected drag when the wall is on (on)")
    f.add_argument("--wall-shift", type=_float, default=0.0,
                   help="delta_shift of the wall repulsion, 0..10 (0)")
    f.add_argument("--wall-roughness", type=_float, default=DEFAULT_WALL_ROUGHNESS,
                   help="delta_r: lubrication cut-off and asperity contact, bead diameters "
                        f"0..0.5 (0: smooth wall) ({DEFAULT_WALL_ROUGHNESS:g})")
    f.add_argument("--wall-distance", type=_float, default=None,
                   help="initial centre-of-mass distance from the wall (half the fiber length)")
    f.add_argument("--hydrodynamics", choices=HYDRODYNAMICS, default="free-draining",
                   help="bead-bead hydrodynamic interactions: free-draining (none, the "
                        "paper's) or rpy (Rotne-Prager-Yamakawa; not with --wall) "
                        "(free-draining)")


def _gradient(text: str) -> list[float]:
    """argparse type: ``G11,G12,...,G33``, nine comma-separated numbers (row-major)."""
    parts = [p for p in text.replace(" ", ",").split(",") if p]
    if len(parts) != 9:
        raise argparse.ArgumentTypeError(
            f"needs 9 comma-separated numbers G11,G12,G13,G21,...,G33, got {len(parts)}: "
            f"{text!r}")
    return [_float(p) for p in parts]


def _model_params(args: argparse.Namespace):
    from fibersim.params import (
        FiberParams,
        FlowParams,
        ModelParams,
        WallParams,
        default_channel_height,
    )

    height = args.channel_height
    if height is None:
        height = default_channel_height(args.wall)
    fiber = FiberParams(beads=args.beads, kappa1=args.kappa[0], kappa2=args.kappa[1],
                        bending_stiffness=args.bending_stiffness, twist_ratio=args.twist_ratio,
                        repulsion_strength=args.repulsion_strength,
                        neighbour_repulsion=args.neighbour_repulsion,
                        twist_definition=args.twist_definition,
                        intrinsic_curvature=math.radians(args.intrinsic_curvature),
                        curvature_azimuth=math.radians(args.curvature_azimuth))
    flow = FlowParams(kind=args.flow, channel_height=height,
                      velocity_gradient=args.velocity_gradient)
    return ModelParams(fiber=fiber, flow=flow,
                       wall=WallParams(enabled=args.wall, hydrodynamics=args.wall_hydrodynamics,
                                       shift=args.wall_shift, roughness=args.wall_roughness),
                       hydrodynamics=getattr(args, "hydrodynamics", "free-draining"))


def _run_config(args: argparse.Namespace):
    from fibersim.simulate import RunConfig

    if args.periods is None and args.time is None:
        if args.flow in LINEAR_FLOWS:
            raise ValueError(f"flow {args.flow} has no Jeffery period: give --time "
                             "(in 1/rate, the strain)")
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
    from fibersim.io.h5md import write_trajectory
    from fibersim.io.outpath import OutputWriteError, check_output_file, write_or_rescue
    from fibersim.simulate import run

    config = _run_config(args)
    if args.out:
        check_output_file(args.out, "--out")  # before the work: exit 2 naming the option
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    result = run(config, progress=progress)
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
        print(f"fibersim simulate: {result.message}", file=sys.stderr)
        return EXIT_INTERRUPTED if result.status == "interrupted" else EXIT_UNSTABLE
    return 0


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


def add_parser(sub) -> None:
    """Register ``fibersim simulate``."""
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
                     help="duration in rigid Jeffery periods of this fiber (2; shear and "
                          "parabolic flow only)")
    dur.add_argument("--time", type=_float, default=None,
                     help="duration in 1/shear rate (the strain; required for the linear flows)")
    run.add_argument("--method", default="auto",
                     help="integrator: auto, euler, rk4, dopri5, seulex2, seulex3, ros34pw2 (auto)")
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

