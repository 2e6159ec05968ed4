"""`fibersim modes`: the buckling onset of a straight fiber on the compressional axis of every
flow (``fibersim.studies.buckling.onset``, ``--onset-only``); in shear the one-flip
amplification from the start of compression and the even (C, U-turn) and odd (S)
deformations of a straight start's motion; with ``--flow planar-extension`` (or
``uniaxial-extension``) the buckling runs along the compressional axis Y."""

from __future__ import annotations

import argparse
import json
import math
import sys

from fibersim.cli.common import float_arg as _float
from fibersim.cli.options import add_option
from fibersim.parameters import TWIST_DEFINITIONS, default

MIN_MODE_BEADS = 3
"""The shear modes split the joints' deformations into even (C) and odd (S) parts: that needs
two joints at least (with one, there is no odd part)."""


def _check_arguments(args: argparse.Namespace) -> None:
    """Every argument, before the output folder is made (a refused command leaves nothing)."""
    from fibersim.params import FiberParams

    for kb in args.bending_stiffness or ():
        if not (kb > 0 and math.isfinite(kb)):
            raise ValueError(f"bending-stiffness must be a finite number > 0, got {kb!r}")
    for n in args.beads:
        if args.flow == "shear" and n < MIN_MODE_BEADS:
            raise ValueError(
                f"beads must be at least {MIN_MODE_BEADS} for the shear modes "
                f"(the even and odd deformations need two joints), got {n}"
            )
        FiberParams(beads=n)  # the declared range, named in the message
    for c0 in args.orbit_constant:
        if not c0 >= 0:
            raise ValueError(f"orbit-constant must be in [0, inf], got {c0!r}")
    if not (args.epsilon > 0 and math.isfinite(args.epsilon)):
        raise ValueError(f"epsilon must be a positive finite number, got {args.epsilon!r}")
    if args.onset_only and (args.bending_stiffness or args.quick):
        given = "--bending-stiffness" if args.bending_stiffness else "--quick"
        raise ValueError(
            f"{given} sets the runs, and --onset-only makes none (the frozen criterion "
            f"alone): drop one of them"
        )


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _print_json(args: argparse.Namespace, entries: list[dict], paths: dict[str, str]) -> None:
    """One JSON object on stdout (docs/CLI.md, ``fibersim modes --json``)."""
    from fibersim.io.jsonsafe import to_json_safe

    doc = {
        "flow": args.flow,
        "hydrodynamics": args.hydrodynamics,
        "mu_bar_convention": "mu_bar = 8 pi eta gammadot L^4/(B c), B = k_b* l, L = N l, "
        "c = -ln(eps^2 e), eps = d/L; k_b* at unit rate",
        "beads": entries,
        "files": paths,
    }
    print(json.dumps(to_json_safe(doc)))


def _onsets(args: argparse.Namespace) -> list:
    from fibersim.params import FiberParams
    from fibersim.studies.buckling import onset

    out = []
    for n in args.beads:
        o = onset(
            FiberParams(beads=n, twist_definition=args.twist_definition),
            args.flow,
            args.hydrodynamics,
        )
        _log(o.text())
        out.append(o)
    return out


def cmd_modes(args: argparse.Namespace) -> int:
    from fibersim.studies.modes import check_output_folder, format_row, sweep_modes, write_outputs

    _check_arguments(args)
    # before any run: a bad folder fails at once (the onset alone writes no file)
    out = "" if args.onset_only else check_output_folder(args.out)
    if args.flow != "shear":
        return _cmd_buckling(args, out)
    onsets = _onsets(args)
    entries = [o.to_dict() for o in onsets]
    if args.onset_only:
        return _finish_onsets(args, onsets, entries)
    stiffnesses = args.bending_stiffness or (
        [50.0] if args.quick else [10.0, 20.0, 30.0, 50.0, 70.0, 100.0, 200.0]
    )
    results = sweep_modes(
        tuple(stiffnesses),
        beads=tuple(args.beads),
        orbit_constants=tuple(args.orbit_constant),
        twist_definition=args.twist_definition,
        samples=40 if args.quick else 100,
        settle_periods=1.0 if args.quick else 2.0,
        epsilon=args.epsilon,
        hydrodynamics=args.hydrodynamics,
        log=_log,
    )
    amplification = _flip_amplifications(args, stiffnesses)
    for r in results:
        key = (r.params["beads"], r.params["bending_stiffness"])
        r.params["flip_amplification_compression"] = amplification[key]
    paths = write_outputs(results, out)
    for entry in entries:
        entry["modes"] = [r.row() for r in results if r.params["beads"] == entry["beads"]]
    if args.json:
        _print_json(args, entries, paths)
        return 0
    for o in onsets:
        print(o.text())
    for r in results:
        print(format_row(r.row()))
    print(f"wrote {paths['csv']} and {paths['png']}")
    return 0


def _flip_amplifications(args: argparse.Namespace, stiffnesses) -> dict:
    """``(N, k_b*) -> `` the one-flip amplification from the start of compression."""
    from fibersim.params import FiberParams
    from fibersim.studies.buckling import flip_amplification

    out = {}
    for n in args.beads:
        for kb in stiffnesses:
            fib = FiberParams(beads=n, bending_stiffness=kb, twist_definition=args.twist_definition)
            a = flip_amplification(fib, args.hydrodynamics, samples=40 if args.quick else 80)
            _log(
                f"N={n} k_b*={kb:g}: one-flip amplification from the start of compression "
                f"{a.amplification:.4g}"
            )
            out[(n, float(kb))] = a.amplification
    return out


def _finish_onsets(args: argparse.Namespace, onsets: list, entries: list[dict]) -> int:
    if args.json:
        _print_json(args, entries, {})
    else:
        for o in onsets:
            print(o.text())
    return 0


def _cmd_buckling(args: argparse.Namespace, out: str) -> int:
    """The compressional flows: critical stiffness of a straight fiber along Y."""
    from fibersim.params import FiberParams
    from fibersim.studies.buckling import buckling, write_outputs

    if args.onset_only:
        onsets = _onsets(args)
        return _finish_onsets(args, onsets, [o.to_dict() for o in onsets])
    results = []
    for n in args.beads:
        fiber = FiberParams(beads=n, twist_definition=args.twist_definition)
        r = buckling(
            fiber,
            args.flow,
            stiffnesses=args.bending_stiffness,
            numerical_rel=1e-2 if args.quick else 1e-5,
            hydrodynamics=args.hydrodynamics,
        )
        _log(r.text())
        results.append(r)
    paths = write_outputs(results, out)
    if args.json:
        _print_json(args, [r.to_dict() for r in results], paths)
        return 0
    for r in results:
        print(r.text())
    print(f"wrote {paths['csv']} and {paths['png']}")
    return 0


def add_parser(sub) -> None:
    """Register ``fibersim modes``."""
    p = sub.add_parser(
        "modes",
        help="linear stability of a straight start's motion: even "
        "(C, U-turn) and odd (S) deformations",
    )
    p.add_argument(
        "--flow",
        choices=["shear", "planar-extension", "uniaxial-extension"],
        default="shear",
        help="every flow: the buckling onset (frozen criterion) per N; shear: also the "
        "one-flip amplification from the start of compression and the deformations of a "
        "straight start's flips; an extensional "
        "flow: the buckling of a straight fiber along the compressional axis "
        "Y, its critical k_b* per unit strain rate (linear, nonlinear runs, "
        "continuum rod) and the growth rates around it (shear)",
    )
    p.add_argument(
        "--bending-stiffness",
        type=_float,
        nargs="+",
        default=None,
        metavar="KB",
        help="k_b* values (10 20 30 50 70 100 200; --quick: 50; extensional "
        "flows: 9 values from 1/4 to 4 times the critical one)",
    )
    beads, c0 = default("beads"), default("orbit_constant")  # fibersim.parameters.TABLE
    p.add_argument(
        "--beads", type=int, nargs="+", default=[beads], metavar="N", help=f"bead counts ({beads})"
    )
    p.add_argument(
        "--orbit-constant",
        type=_float,
        nargs="+",
        default=[c0],
        metavar="C0",
        help=f"orbit constants of the straight start ({c0:g})",
    )
    # modes' own default: swing-twist keeps the symmetry exactly
    p.add_argument(
        "--twist-definition",
        choices=TWIST_DEFINITIONS,
        default="swing-twist",
        help="twist angle (swing-twist: keeps the symmetry exactly)",
    )
    p.add_argument(
        "--epsilon", type=_float, default=1e-6, help="finite-difference deformation [rad] (1e-6)"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="k_b* = 50 only, 40 samples, 1 settling period (about a minute)",
    )
    add_option(p, "hydrodynamics")  # fibersim.parameters.TABLE: the model's mobility
    p.add_argument(
        "--onset-only",
        action="store_true",
        help="the buckling onset alone: the frozen-time criterion's critical k_b* and "
        "mu_bar for each N and the continuum rod's, no runs (seconds)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", default="modes-out", help="output folder (modes-out)")
    p.set_defaults(func=cmd_modes)
