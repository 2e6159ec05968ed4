"""The ``fibersim`` command line (docs/CLI.md): one module per sub-command.

Exit codes: 0 success; 2 bad input (the message names the option and its valid
range); 3 the run went unstable or a step could not be made (the message says
what to change); 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys

from fibersim.cli import bench, export, jeffery, modes, plot, reproduce, simulate, sweep
from fibersim.cli.common import EXIT_BAD_INPUT, EXIT_INTERRUPTED, Parser

COMMANDS = (simulate, jeffery, bench, reproduce, sweep, plot, export, modes)
"""Sub-command modules, in the order ``fibersim --help`` lists them; each has ``add_parser``."""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="fibersim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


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
