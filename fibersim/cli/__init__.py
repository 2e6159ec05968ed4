"""The ``fibersim`` command line: one module per sub-command (docs/CLI.md)."""

from fibersim.cli.main import main

__all__ = ["main"]
