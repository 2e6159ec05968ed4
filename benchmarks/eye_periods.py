"""Every example and exercise case watched 16 rigid periods the app's way: per-period classes,
their measures, the margins from every cut, and a strip of a typical period per class.

    PYTHONPATH=. python benchmarks/eye_periods.py [--out docs/figures/eye] [--periods 16]
        [--markdown docs/reproduce/eye-periods.md]

Prints one line per period and a Markdown table of the smallest margin of each deciding
measure over periods 2-15 (the table in docs/APP.md and docs/CLASSIFY.md; ``--markdown``
also writes it to a file, atomically); writes
``OUT/CLASS.png``, the snapshot strip (YZ, XZ, XY) of the last half period of one case per
class (the pictures in docs/CLASSIFY.md, "What the eye sees").
"""

from __future__ import annotations

import argparse
import os

from app.exercise import watch
from app.presets import watched_cases
from fibersim.io.atomic import write_text
from fibersim.science.periods import margins, strip_frames
from fibersim.studies.strip import strip_png

CHECKED = range(2, 16)
"""The periods checked: every one after the first, to the 15th."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/figures/eye")
    ap.add_argument("--periods", type=float, default=16.5)
    ap.add_argument("--markdown", default=None, help="also write the table to this file")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows, drawn = [], set()
    for name, settings, code in watched_cases():
        sim = watch(settings, args.periods)
        periods = list(sim.eye.tracker.periods)
        print(f"== {name} (expected {code}): {len(periods)} periods")
        worst: dict[str, float] = {}
        ok = True
        for p in periods:
            m = p.measures
            print(
                f"  {p.index:2d} {p.label:5s} bend {m['largest_bend_deg']:6.1f} ends "
                f"{m['ends_turned_deg']:6.1f} one-sided {m['one_sided']:.2f} out of plane "
                f"{m['loop']:.2f} tilt {m['max_tilt_deg']:5.1f}"
            )
            if p.index in CHECKED:
                ok &= p.label == code
                for k, v in margins(m, code).items():
                    worst[k] = min(worst.get(k, v), v)
        rows.append((name, code, ok, len(periods), worst))
        if code not in drawn and sim.eye.tracker.last_half is not None:
            png = strip_png(strip_frames(sim.eye.tracker.last_half), f"{code}: {name}")
            with open(os.path.join(args.out, f"{code}.png"), "wb") as f:
                f.write(png)
            drawn.add(code)
    lines = [
        "| case | class | every period 2-15 | smallest margin over periods 2-15 |",
        "|---|---|---|---|",
    ]
    for name, code, ok, n, worst in rows:
        text = ", ".join(
            f"{k.replace('_deg', '')} {v:+.1f} deg" if k.endswith("_deg") else f"{k} {v:+.2f}"
            for k, v in worst.items()
        )
        lines.append(
            f"| {name} | {code} | {'yes' if ok and n >= 15 else 'NO'} ({n} periods) | {text} |"
        )
    table = "\n".join(lines)
    print("\n" + table)
    if args.markdown:
        write_text(
            args.markdown,
            "# Every example and exercise case, period by period (benchmarks/eye_periods.py)\n\n"
            'The smallest margin from each deciding cut (docs/CLASSIFY.md, "What the eye '
            "sees\"; + on the class's side) over periods 2-15, the app's own `Simulation` and "
            f"per-period classes, {args.periods:g} rigid periods each.\n\n{table}\n",
        )


if __name__ == "__main__":
    main()
