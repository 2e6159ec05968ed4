"""The bead chain against the continuous rod: buckling thresholds and the rigid period
(docs/VALIDATION.md, "The continuum limit"; issue 24).

    .venv/bin/python benchmarks/continuum_limit.py                 # ~1 min of CPU
    .venv/bin/python benchmarks/continuum_limit.py --chart docs/figures/continuum_limit.png \
        --markdown docs/reproduce/continuum_limit.md
    .venv/bin/python benchmarks/continuum_limit.py --class-map \
        --markdown docs/reproduce/continuum_class_map.md     # the class map on mu_bar, ~5 s
    .venv/bin/python benchmarks/continuum_limit.py --shear-onset \
        --markdown docs/reproduce/continuum_shear_onset.md   # the onset in shear, ~1 min

**Buckling.** The straight chain along the compressional axis of planar and uniaxial
extension and of shear (frozen at 45 degrees: the rotation dropped), standard kappas 0.1
(``l = 1.2``), its C-mode threshold ``k_b*_c`` by the frozen criterion
(``fibersim.studies.buckling.onset``: the even block of the shape dynamics' Jacobian, affine
in ``k_b*``, the same numbers as ``fibersim modes --flow F --beads N --onset-only --json``),
for both mobilities:

* free-draining: given as ``zeta gammadot L^4 / B = 3 N^4 l^2 / k_b*`` (``zeta = 3/l``,
  ``L = N l``, ``B = k_b l``), against the isotropic-drag rod of
  ``fibersim.studies.continuum``;
* RPY: given as ``mu_bar = 8 pi eta gammadot L^4 / (B c)``, ``c = -ln(eps^2 e)``,
  ``eps = d/L = 1/(N l)`` (``fibersim.model.elastoviscous``), against the nonlocal
  slender-body rod (Keller-Rubinow) at the same ``eps``.

The error's order in ``N`` is the least-squares slope of ``log|error|`` against ``log N``.

**Rigid period.** The rigid straight chain's Jeffery period ``2 pi (a_re + 1/a_re)``
(free-draining closed form, ``initial.rigid_equivalent_aspect_ratio``; RPY,
``rpy.rigid_equivalent_aspect_ratio``, the rigid-body mobility problem) against Jeffery's
period of a slender cylinder with Cox's equivalent aspect ratio
``r_e = 1.24 r / sqrt(ln r)`` (Cox, J. Fluid Mech. 45, 625, 1971), ``r = L/d`` with the
same ``L = N l`` and ``d = 1`` as ``eps`` (and, in brackets, the nominal
``r = a_r = 1 + (N - 1) l``). Slender-body theory itself (local or Keller-Rubinow) gives
the Jeffery parameter ``B_J = 1`` at every ``eps``, so no finite period without Cox's
end correction.

**The onset in shear** (``--shear-onset``). The frozen criterion of the N = 15 fiber in shear
(``buckling.onset``) with both mobilities; the one-flip amplification of in-plane C bends
from the start of compression (``buckling.flip_amplification(FiberParams(bending_stiffness=KB))``)
at ``FLIP_STIFFNESSES`` and at the onset; and Southwell's plot of the nonlinear model: each
``SOUTHWELL_STIFFNESSES`` run is ``fibersim simulate --bending-stiffness KB
--intrinsic-curvature 0.05 --periods 0.6 --save-every 0.1 --accuracy orbit --json`` (with
``--hydrodynamics rpy`` for the RPY row), its bow's growth ``A = max_even_bend_deg / 0.05``;
the least-squares line of ``1/A`` against ``1/k_b*`` reaches 0 at Southwell's estimate of the
critical stiffness (a column under a steady load has ``A = 1/(1 - k_c/k_b*)``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

# this checkout's fibersim (not an installed one)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.model import elastoviscous as ev  # noqa: E402
from fibersim.model import initial, rpy  # noqa: E402
from fibersim.params import FiberParams  # noqa: E402
from fibersim.studies import buckling  # noqa: E402
from fibersim.studies import continuum as cont  # noqa: E402

BEADS = (15, 22, 30, 60)
FLOWS = ("planar-extension", "uniaxial-extension", "shear")


def order(ns, errors) -> float:
    """Least-squares slope of ``log|error|`` against ``log N`` (NaN with < 2 points)."""
    e = np.abs(np.asarray(errors, dtype=float))
    ok = e > 0
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(np.asarray(ns, dtype=float)[ok]), np.log(e[ok]), 1)[0])


def buckling_table(beads, flows) -> list[dict]:
    rows = []
    for kind in flows:
        iso = cont.flow_threshold(kind, "isotropic")
        for n in beads:
            fib = FiberParams(beads=n)
            fd = buckling.onset(fib, kind, "free-draining")
            hi = buckling.onset(fib, kind, "rpy")
            rows.append(
                {
                    "flow": kind,
                    "beads": n,
                    "eps": fd.mu_bar_eps,
                    "c": ev.slenderness_log(fd.mu_bar_eps),
                    "fd": fd.critical_drag_number,
                    "iso": iso,
                    "rpy": hi.mu_bar,
                    "kr": cont.flow_threshold(kind, "nonlocal", eps=fd.mu_bar_eps),
                    "kb_fd": fd.critical_bending_stiffness,
                    "kb_rpy": hi.critical_bending_stiffness,
                    "mu_fd": fd.mu_bar,
                }
            )
    return rows


def period_table(beads) -> list[dict]:
    rows = []
    for n in beads:
        fib = FiberParams(beads=n)
        l = fib.spacing  # noqa: E741
        fd = cont.jeffery_period(initial.rigid_equivalent_aspect_ratio(fib))
        hi = cont.jeffery_period(rpy.rigid_equivalent_aspect_ratio(n, l))
        cox = cont.jeffery_period(cont.cox_equivalent_aspect_ratio(n * l))
        cox_nominal = cont.jeffery_period(cont.cox_equivalent_aspect_ratio(fib.aspect_ratio))
        rows.append({"beads": n, "fd": fd, "rpy": hi, "cox": cox, "cox_nominal": cox_nominal})
    return rows


def print_continuum() -> None:
    """The rod's own thresholds (``fibersim.studies.continuum``, degree 24)."""
    print("Continuum rod on the compressional axis (frozen flows): C mode / S mode\n")
    print(
        "| flow | isotropic drag, zeta gammadot L^4/B | slender-body local (ratio 1/2), "
        "mu_bar | same without the tilt coupling |"
    )
    print("|---|---|---|---|")
    for kind in cont.FLOW_GRADIENTS:
        cells = [
            " / ".join(f"{cont.flow_threshold(kind, m, p, **kw):.2f}" for p in cont.PARITIES)
            for m, kw in (
                ("isotropic", {}),
                ("slender-body", {}),
                ("slender-body", {"tension_coupling": False}),
            )
        ]
        print(f"| {kind} | " + " | ".join(cells) + " |")
    print()
    print("Keller-Rubinow rod, planar extension, C mode: mu_bar against eps\n")
    print("| eps | c = -ln(eps^2 e) | mu_bar |")
    print("|---|---|---|")
    for eps in (1 / 18, 1 / 36, 1 / 72, 1e-2, 1e-3, 1e-4, 1e-6, 1e-10):
        print(
            f"| {eps:.4g} | {cont.elastoviscous_log(eps):.3f} | "
            f"{cont.threshold(model='nonlocal', eps=eps):.2f} |"
        )
    print(f"| 0 (local) | inf | {cont.threshold(model='slender-body'):.2f} |")
    print()


def print_tables(brows, prows) -> None:
    print("Buckling of the straight chain on the compressional axis, C mode (kappas 0.1;")
    print("frozen criterion, shear at 45 degrees): `fibersim modes --flow F --onset-only`\n")
    print(
        "| flow | N | k_b*_c free-draining | 3N^4l^2/k_b*_c | isotropic rod | error | "
        "k_b*_c RPY | RPY mu_bar (eps = d/L) | Keller-Rubinow rod, same eps | difference |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in brows:
        print(
            f"| {r['flow']} | {r['beads']} | {r['kb_fd']:.6g} | {r['fd']:.3f} | {r['iso']:.3f} | "
            f"{r['fd'] / r['iso'] - 1:+.2%} | {r['kb_rpy']:.6g} | {r['rpy']:.2f} | "
            f"{r['kr']:.2f} | {r['rpy'] / r['kr'] - 1:+.1%} |"
        )
    print()
    for kind in dict.fromkeys(r["flow"] for r in brows):
        rs = [r for r in brows if r["flow"] == kind]
        ns = [r["beads"] for r in rs]
        print(
            f"{kind}: error order in N, free-draining vs isotropic rod: "
            f"{order(ns, [r['fd'] / r['iso'] - 1 for r in rs]):.2f}; "
            f"RPY vs Keller-Rubinow: {order(ns, [r['rpy'] / r['kr'] - 1 for r in rs]):.2f}"
        )
    sb = {k: cont.flow_threshold(k, "slender-body") for k in FLOWS}
    print(
        "local slender-body rod (eps -> 0), mu_bar: "
        + ", ".join(f"{k} {v:.2f}" for k, v in sb.items())
    )
    print()
    print("Rigid period [strain] against Cox's slender cylinder (r = L/d = N l; nominal a_r)\n")
    print("| N | free-draining | RPY | Cox, r = N l | RPY/Cox - 1 | Cox, r = a_r |")
    print("|---|---|---|---|---|---|")
    for r in prows:
        print(
            f"| {r['beads']} | {r['fd']:.2f} | {r['rpy']:.2f} | {r['cox']:.2f} | "
            f"{r['rpy'] / r['cox'] - 1:+.1%} | {r['cox_nominal']:.2f} |"
        )
    print()
    ns = [r["beads"] for r in prows]
    print(
        f"order in N of RPY/Cox - 1: {order(ns, [r['rpy'] / r['cox'] - 1 for r in prows]):.2f}"
        f"; free-draining/Cox - 1: {order(ns, [r['fd'] / r['cox'] - 1 for r in prows]):.2f}"
    )


def chart(brows, prows, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fibersim.io.atomic import save_figure

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for kind, mk in zip(dict.fromkeys(r["flow"] for r in brows), "osD", strict=False):
        rs = [r for r in brows if r["flow"] == kind]
        ns = np.array([r["beads"] for r in rs])
        axes[0].plot(ns, [r["fd"] for r in rs], mk + "-", label=f"chain, free-draining, {kind}")
        axes[0].axhline(rs[0]["iso"], ls=":", color="k", lw=0.8)
        axes[1].plot(ns, [r["rpy"] for r in rs], mk + "-", label=f"chain, RPY, {kind}")
        axes[1].plot(ns, [r["kr"] for r in rs], mk + "--", label=f"Keller-Rubinow, {kind}")
        axes[2].loglog(
            ns,
            [abs(r["fd"] / r["iso"] - 1) for r in rs],
            mk + "-",
            label=f"free-draining vs rod, {kind}",
        )
        axes[2].loglog(
            ns,
            [abs(r["rpy"] / r["kr"] - 1) for r in rs],
            mk + "--",
            label=f"RPY vs Keller-Rubinow, {kind}",
        )
    pn = [r["beads"] for r in prows]
    axes[2].loglog(
        pn, [abs(r["rpy"] / r["cox"] - 1) for r in prows], "^:", label="rigid period, RPY vs Cox"
    )
    axes[0].set_ylabel("zeta gammadot L^4 / B at the threshold")
    axes[1].set_ylabel("mu_bar at the threshold (eps = d/L)")
    axes[2].set_ylabel("relative difference")
    for ax in axes:
        ax.set_xlabel("N (beads)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(
        "The bead chain against the continuous rod (dotted: isotropic-drag rod)", fontsize=10
    )
    fig.tight_layout()
    save_figure(fig, path)


CLASS_MAP = Path(__file__).resolve().parent.parent / "docs/figures/flex/curvature_map_inf.csv"
"""The class map at C = inf, azimuth 0 (``benchmarks/curvature_map.py --orbits inf --azimuths
0 --stiffnesses 10 20 50 70 100 200 300 500 --periods 5``), committed."""


def class_map_on_mu_bar(path: Path) -> None:
    """The class map of ``path`` (a ``curvature_map.csv``, the standard N = 15 fiber at unit
    shear rate) with ``k_b*`` converted to ``mu_bar`` (no run), against the frozen buckling
    onset in shear; and where the S-turn (3C1) and U-turn (3B) onsets sit on it."""
    import csv

    fib = FiberParams(beads=15)
    onset = buckling.onset(fib, "shear")
    onset_rpy = buckling.onset(fib, "shear", "rpy")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for c0, az in dict.fromkeys((r["orbit_constant"], r["azimuth_deg"]) for r in rows):
        cells = {
            (float(r["curvature_deg"]), float(r["bending_stiffness"])): r
            for r in rows
            if (r["orbit_constant"], r["azimuth_deg"]) == (c0, az)
        }
        degs = sorted({d for d, _ in cells})
        kbs = sorted({k for _, k in cells})
        mu = {kb: ev.elastoviscous_number(fib, 1.0, kb) for kb in kbs}
        print(
            f"\nClass map on mu_bar (C0 = {c0}, azimuth {az} deg; {path.name}), buckling "
            f"onset in shear mu_bar_c = {onset.mu_bar:.1f} "
            f"(k_b* {onset.critical_bending_stiffness:.1f}; RPY {onset_rpy.mu_bar:.1f})\n"
        )
        print(
            "| k_b* | mu_bar | mu_bar / mu_bar_c | " + " | ".join(f"{d:g} deg" for d in degs) + " |"
        )
        print("|---" * (len(degs) + 3) + "|")
        for kb in kbs:
            txt = [
                f"{cells[d, kb]['late_class'] or 'undecided'} ({cells[d, kb]['u_turn_periods']}/"
                f"{cells[d, kb]['periods']})"
                for d in degs
            ]
            print(
                f"| {kb:g} | {mu[kb]:.0f} | {mu[kb] / onset.mu_bar:.1f} | " + " | ".join(txt) + " |"
            )
        print()
        for d in degs:
            for label, name in (("3B", "U-turn"), ("3C1", "S-turn")):
                have = [kb for kb in kbs if cells[d, kb]["late_class"] == label]
                if not have:
                    continue
                stiffest = max(have)
                above = [kb for kb in kbs if kb > stiffest]
                lo = mu[min(above)] if above else 0.0
                print(
                    f"{d:g} deg: {name} ({label}) from mu_bar between {lo:.0f} and "
                    f"{mu[stiffest]:.0f} ({lo / onset.mu_bar:.1f}-{mu[stiffest] / onset.mu_bar:.1f}"
                    f" x the buckling onset)"
                )


FLIP_STIFFNESSES = (200.0, 400.0, 600.0, 800.0)
"""Stiffnesses below the shear onset at which the one-flip amplification is measured."""
SOUTHWELL_CURVATURE_DEG = 0.05
SOUTHWELL_STIFFNESSES = {
    "free-draining": (1100.0, 1600.0, 3000.0, 20000.0),
    "rpy": (650.0, 900.0, 1700.0, 10000.0),
}


def southwell_growth(kb: float, hydrodynamics: str) -> float:
    """``A = max_even_bend_deg / curvature`` of the documented ``fibersim simulate`` run."""
    cmd = [
        *(sys.executable, "-m", "fibersim", "simulate", "--bending-stiffness", f"{kb:g}"),
        *("--intrinsic-curvature", f"{SOUTHWELL_CURVATURE_DEG:g}", "--periods", "0.6"),
        *("--save-every", "0.1", "--accuracy", "orbit", "--json"),
    ]
    if hydrodynamics != "free-draining":
        cmd += ["--hydrodynamics", hydrodynamics]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)["max_even_bend_deg"] / SOUTHWELL_CURVATURE_DEG


def shear_onset() -> None:
    """The onset in shear: frozen criterion, one-flip amplification, Southwell's plot."""
    fib = FiberParams(beads=15)
    onsets = {h: buckling.onset(fib, "shear", h) for h in SOUTHWELL_STIFFNESSES}
    print("\nFrozen criterion, N = 15 in shear\n")
    print("| hydrodynamics | critical_bending_stiffness | mu_bar |")
    print("|---|---|---|")
    for h, o in onsets.items():
        print(f"| {h} | {o.critical_bending_stiffness:.2f} | {o.mu_bar:.2f} |")
    kc = onsets["free-draining"].critical_bending_stiffness
    print("\nOne-flip amplification from the start of compression, free-draining\n")
    print("| k_b* | amplification |")
    print("|---|---|")
    for kb in (*FLIP_STIFFNESSES, kc):
        amp = buckling.flip_amplification(FiberParams(bending_stiffness=kb)).amplification
        print(f"| {kb:.0f} | {amp:.3g} |")
    print(
        f"\nSouthwell: bow growth A over one flip, curvature {SOUTHWELL_CURVATURE_DEG:g} deg "
        "per joint\n"
    )
    print("| hydrodynamics | k_b* | A |")
    print("|---|---|---|")
    fits = []
    for h, kbs in SOUTHWELL_STIFFNESSES.items():
        growth = [southwell_growth(kb, h) for kb in kbs]
        for kb, a in zip(kbs, growth, strict=True):
            print(f"| {h} | {kb:g} | {a:.2f} |")
        x, y = 1.0 / np.asarray(kbs), 1.0 / np.asarray(growth)
        slope, icept = np.polyfit(x, y, 1)
        fits.append((h, -slope / icept, np.corrcoef(x, y)[0, 1]))
    print()
    for h, k0, r in fits:
        kf = onsets[h].critical_bending_stiffness
        print(
            f"- Southwell zero, {h}: k_b* {k0:.0f} (correlation {r:.3f}), "
            f"{100 * (1 - k0 / kf):.1f} % below the frozen onset {kf:.1f}"
        )


class _Tee(io.StringIO):
    """stdout that also keeps what it printed (for ``--markdown``)."""

    def __init__(self, out) -> None:
        super().__init__()
        self.out = out

    def write(self, text: str) -> int:
        self.out.write(text)
        return super().write(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--beads", type=int, nargs="+", default=list(BEADS))
    ap.add_argument("--flows", nargs="+", default=list(FLOWS), choices=FLOWS)
    ap.add_argument("--chart", metavar="PNG", help="write the chart to this file")
    ap.add_argument(
        "--markdown",
        metavar="MD",
        help="also write the tables to this Markdown file (docs/VALIDATION.md quotes "
        "docs/reproduce/continuum_limit.md and continuum_class_map.md)",
    )
    ap.add_argument(
        "--class-map",
        nargs="*",
        metavar="CSV",
        default=None,
        help="only the class map on mu_bar, from these curvature_map.csv files "
        f"(none given: {CLASS_MAP.relative_to(CLASS_MAP.parents[3])})",
    )
    ap.add_argument(
        "--shear-onset",
        action="store_true",
        help="only the onset in shear: frozen criterion, one-flip amplification, Southwell",
    )
    args = ap.parse_args(argv)
    if args.class_map is None and any(n < 4 or n > 200 for n in args.beads):
        ap.error("--beads must be in [4, 200]")
    tee = _Tee(sys.stdout)
    with contextlib.redirect_stdout(tee):
        if args.shear_onset:
            print("# The onset in shear (benchmarks/continuum_limit.py --shear-onset)")
            shear_onset()
        elif args.class_map is not None:
            print("# The class map on mu_bar (benchmarks/continuum_limit.py --class-map)")
            for path in args.class_map or [CLASS_MAP]:
                class_map_on_mu_bar(Path(path))
        else:
            t0 = time.perf_counter()
            print("# The chain against the continuous rod (benchmarks/continuum_limit.py)\n")
            print_continuum()
            brows = buckling_table(args.beads, args.flows)
            prows = period_table(args.beads)
            print_tables(brows, prows)
    if args.markdown:  # the results only: no path, no wall time (make check-docs compares it)
        from fibersim.io.atomic import write_text

        write_text(args.markdown, tee.getvalue())
    if args.class_map is None and not args.shear_onset:
        if args.chart:
            chart(brows, prows, args.chart)
            print(f"\nchart: {args.chart}")
        print(f"\n({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
