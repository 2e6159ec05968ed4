"""Speed against accuracy: the script behind `fibersim bench`.

Usage: python benchmarks/speed_accuracy.py [--out DIR] [--quick] [--only PART]
Prints the summary tables and writes CSV + PNG charts (docs/INTEGRATORS.md explains them).
"""

from __future__ import annotations

import sys

from fibersim.cli.main import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
