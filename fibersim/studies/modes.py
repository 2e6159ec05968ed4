"""Linear stability of the periodic motion of a straight start: even (C, U-turn) and odd (S)
deformations (``fibersim modes``, docs/VALIDATION.md "Why a straight fiber never U-turns").

A straight fiber started straight in simple shear keeps the 180-degree symmetry ``S`` about
its centre (bead ``i`` <-> ``N-1-i``, ``r -> -r``), so its motion stays an odd (S-shaped)
flex. The question is whether a small symmetry-breaking deformation grows. Deformations are
the joints' relative rotation vectors ``d_j = w_{j+1} - w_j`` (``w_i`` the small world-frame
rotation of bead ``i`` from the base motion; rigid rotations of the whole fiber drop out).
``S`` maps ``d_j -> -d_{N-2-j}``, so the deformations split into

* **even**: ``d_j = d_{N-2-j}`` (a C, the start of a U-turn), which break the symmetry, and
* **odd**: ``d_j = -d_{N-2-j}`` (an S), which keep it;

and the linearised flow map of a symmetric base motion maps each part into itself. Starting
at an XZ crossing of the settled motion (fiber aligned with the flow, nearly straight), the
flow map over one period is differentiated by finite differences (one run per basis vector
of each part, the compiled model and the stiff integrator with tight tolerances): ``M(t)``,
its largest singular value on each part during the period is the largest growth of that
part during a flip, and the largest eigenvalue modulus of ``M(T)`` the multiplier over the
whole period (the monodromy). A multiplier below 1 means such deformations die out, period
after period.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fibersim.model.fiber import FiberModel
from fibersim.model.geometry import quat_conjugate, quat_from_axis_angle, quat_multiply
from fibersim.params import FiberParams, FlowParams, ModelParams
from fibersim.simulate import RunConfig, Stepper, run

CSV_COLUMNS = (
    "beads",
    "bending_stiffness",
    "orbit_constant",
    "twist_definition",
    "intrinsic_curvature_deg",
    "period",
    "flip_growth_even",
    "flip_growth_odd",
    "multiplier_even",
    "multiplier_odd",
    "leak",
    "epsilon",
    "hydrodynamics",
    "flip_amplification_compression",
)


@dataclass
class ModeResult:
    """The two parts' growth over one period of the base motion.

    Attributes
    ----------
    times : (K,) sample times from the start crossing (0 .. period)
    growth_even, growth_odd : (K,) largest singular value of ``M(t)`` on each part
    flip_growth_even, flip_growth_odd : max of those over the period (the largest growth
        during a flip)
    multiplier_even, multiplier_odd : largest eigenvalue modulus of ``M(period)`` per part
    leak : largest singular value of the even -> odd and odd -> even blocks of ``M(period)``
        (0 for an exactly symmetric base motion; a check of the split)
    """

    params: dict[str, Any]
    period: float
    times: np.ndarray
    growth_even: np.ndarray
    growth_odd: np.ndarray
    flip_growth_even: float
    flip_growth_odd: float
    multiplier_even: float
    multiplier_odd: float
    leak: float
    eigenvalues_even: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    eigenvalues_odd: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    def row(self) -> dict[str, Any]:
        p = self.params
        return {
            "beads": p["beads"],
            "bending_stiffness": p["bending_stiffness"],
            "orbit_constant": p["orbit_constant"],
            "twist_definition": p["twist_definition"],
            "intrinsic_curvature_deg": p["intrinsic_curvature_deg"],
            "period": self.period,
            "flip_growth_even": self.flip_growth_even,
            "flip_growth_odd": self.flip_growth_odd,
            "multiplier_even": self.multiplier_even,
            "multiplier_odd": self.multiplier_odd,
            "leak": self.leak,
            "epsilon": p["epsilon"],
            "hydrodynamics": p.get("hydrodynamics", "free-draining"),
            # fibersim.studies.buckling.flip_amplification (set by `fibersim modes`)
            "flip_amplification_compression": p.get("flip_amplification_compression"),
        }


def parity_bases(beads: int) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases (K, N-1, 3) of the even and odd joint deformations."""
    m = beads - 1
    even, odd = [], []
    for j in range(m):
        k = m - 1 - j
        if k < j:
            break
        for a in range(3):
            v = np.zeros((m, 3))
            if k == j:  # the middle joint (odd N - 1): even only
                v[j, a] = 1.0
                even.append(v)
                continue
            v[j, a], v[k, a] = 1.0, 1.0
            even.append(v / math.sqrt(2.0))
            w = np.zeros((m, 3))
            w[j, a], w[k, a] = 1.0, -1.0
            odd.append(w / math.sqrt(2.0))
    return np.array(even), np.array(odd)


def _rotation_vectors(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """World-frame rotation vectors taking ``q_ref`` to ``q`` per bead (N, 3)."""
    rel = quat_multiply(q, quat_conjugate(q_ref))
    rel *= np.where(rel[:, :1] < 0.0, -1.0, 1.0)
    s = np.linalg.norm(rel[:, 1:], axis=1)
    angle = 2.0 * np.arctan2(s, rel[:, 0])
    return rel[:, 1:] * np.where(s > 1e-300, angle / np.maximum(s, 1e-300), 2.0)[:, None]


def _deformation(y: np.ndarray, y_ref: np.ndarray, n: int) -> np.ndarray:
    w = _rotation_vectors(y[3:].reshape(n, 4), y_ref[3:].reshape(n, 4))
    return np.diff(w, axis=0)


def deformed(y: np.ndarray, d: np.ndarray, n: int) -> np.ndarray:
    """``y`` with joint deformation ``d`` (N-1, 3) applied, no rigid rotation added."""
    w = np.vstack([np.zeros(3), np.cumsum(d, axis=0)])
    w -= w.mean(axis=0)
    q = y[3:].reshape(n, 4).copy()
    for i in range(n):
        ang = float(np.linalg.norm(w[i]))
        if ang > 0.0:
            q[i] = quat_multiply(quat_from_axis_angle(w[i] / ang, ang), q[i])
    out = y.copy()
    out[3:] = q.reshape(-1)
    return out


def _trajectory(
    model: FiberModel, y0: np.ndarray, times: np.ndarray, method: str, rtol: float, atol: float
) -> np.ndarray:
    stepper = Stepper(model, method, y0, rtol=rtol, atol=atol)
    out = [y0.copy()]
    for t in times[1:]:
        stepper.advance_to(float(t))
        out.append(stepper.y.copy())
    return np.array(out)


def base_state(
    config: RunConfig, settle_periods: float = 2.0, method: str = "dopri5", rtol: float = 1e-10
) -> tuple[np.ndarray, float]:
    """State at an XZ crossing of the settled motion of ``config`` and the period there.

    Runs ``settle_periods`` rigid periods (plus one for the period), saving densely, and
    takes the saved frame closest to the third-last crossing (fiber aligned with the flow).
    """
    from dataclasses import replace

    cfg = replace(
        config,
        periods=settle_periods + 1.0,
        time=None,
        save_every=config.rigid_period_time() / 2000.0,
        method=method,
        rtol=rtol,
        atol=rtol * 1e-2,
    )
    model = FiberModel(cfg.model)
    res = run(cfg, model=model).raise_for_status()
    ct = np.asarray(res.orbit.crossing_times, dtype=float)
    if ct.size < 4:
        raise ValueError("the settled motion has fewer than two periods of XZ crossings")
    t_start = ct[-3] if ct.size >= 3 else ct[0]
    k = int(np.argmin(np.abs(res.times - t_start)))
    r_cm = res.positions[k].mean(axis=0)
    y = np.concatenate([r_cm, res.quaternions[k].reshape(-1)])
    period = float(ct[-1] - ct[-3])
    return y, period


def modes(
    fiber: FiberParams,
    orbit_constant: float = math.inf,
    settle_periods: float = 2.0,
    epsilon: float = 1e-6,
    samples: int = 200,
    method: str = "dopri5",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    hydrodynamics: str = "free-draining",
) -> ModeResult:
    """Even and odd growth over one period of the motion a straight start settles into.

    Parameters
    ----------
    fiber : FiberParams
        The fiber (simple shear, no wall; intrinsic curvature allowed, but then the base
        motion is not symmetric and ``leak`` says by how much the split fails).
    orbit_constant : float
        ``C0`` of the straight start (``inf``: in the shear plane).
    settle_periods : float
        Rigid periods run before the period that is linearised.
    epsilon : float
        Size of each finite-difference deformation [rad].
    samples : int
        Sample times over the period (for the growth during the flips).
    method, rtol, atol : str, float, float
        Integrator of the flow map (default the explicit ``dopri5`` with tight tolerances,
        the fastest for ``k_b* <= 200``; use ``seulex3`` for stiffer fibers).
    hydrodynamics : {"free-draining", "rpy"}
        The mobility of the model (``ModelParams.hydrodynamics``).
    """
    if not (epsilon > 0 and math.isfinite(epsilon)):
        raise ValueError(f"epsilon must be a positive finite number, got {epsilon!r}")
    if samples < 4:
        raise ValueError(f"samples must be >= 4, got {samples!r}")
    params = ModelParams(fiber=fiber, flow=FlowParams(kind="shear"), hydrodynamics=hydrodynamics)
    config = RunConfig(model=params, orbit_constant=orbit_constant, periods=1.0)
    y0, period = base_state(config, settle_periods, method, rtol)
    model = FiberModel(params)
    n = fiber.beads
    times = np.linspace(0.0, period, samples + 1)
    base = _trajectory(model, y0, times, method, rtol, atol)
    even, odd = parity_bases(n)
    basis = np.concatenate([even, odd])
    flat = basis.reshape(len(basis), -1)
    columns = []
    for v in basis:
        traj = _trajectory(model, deformed(y0, epsilon * v, n), times, method, rtol, atol)
        d = np.array([_deformation(traj[k], base[k], n).reshape(-1) for k in range(len(times))])
        columns.append(d @ flat.T / epsilon)  # (K, dim): components on the basis
    m_all = np.stack(columns, axis=2)  # (K, out, in)
    ne = len(even)
    m_ee, m_oo = m_all[:, :ne, :ne], m_all[:, ne:, ne:]
    growth_e = np.linalg.svd(m_ee, compute_uv=False)[:, 0]
    growth_o = np.linalg.svd(m_oo, compute_uv=False)[:, 0]
    eig_e = np.linalg.eigvals(m_ee[-1])
    eig_o = np.linalg.eigvals(m_oo[-1])
    leak = max(
        float(np.linalg.svd(m_all[-1, ne:, :ne], compute_uv=False)[0]),
        float(np.linalg.svd(m_all[-1, :ne, ne:], compute_uv=False)[0]),
    )
    info = {
        "beads": n,
        "bending_stiffness": fiber.uniform_bending_stiffness,
        "orbit_constant": orbit_constant,
        "twist_definition": fiber.twist_definition,
        "intrinsic_curvature_deg": float(np.degrees(np.mean(fiber.intrinsic_curvature))),
        "epsilon": epsilon,
        "hydrodynamics": hydrodynamics,
    }
    return ModeResult(
        params=info,
        period=period,
        times=times,
        growth_even=growth_e,
        growth_odd=growth_o,
        flip_growth_even=float(growth_e.max()),
        flip_growth_odd=float(growth_o.max()),
        multiplier_even=float(np.abs(eig_e).max()),
        multiplier_odd=float(np.abs(eig_o).max()),
        leak=leak,
        eigenvalues_even=eig_e,
        eigenvalues_odd=eig_o,
    )


def sweep_modes(
    stiffnesses=(20.0, 30.0, 50.0, 70.0, 100.0, 200.0),
    beads=(15,),
    orbit_constants=(math.inf,),
    twist_definition: str = "swing-twist",
    log=None,
    **kw,
) -> list[ModeResult]:
    """``modes`` over a grid of ``k_b*``, ``N`` and ``C0`` (standard kappas 0.1)."""
    out = []
    for n in beads:
        for c0 in orbit_constants:
            for kb in stiffnesses:
                fib = FiberParams(beads=n, bending_stiffness=kb, twist_definition=twist_definition)
                r = modes(fib, c0, **kw)
                if log is not None:
                    log(format_row(r.row()))
                out.append(r)
    return out


def format_row(row: dict[str, Any]) -> str:
    return (
        f"N={row['beads']} k_b*={row['bending_stiffness']:g} C0={row['orbit_constant']:g} "
        f"period={row['period']:.2f}  even: flip growth {row['flip_growth_even']:.3g}, "
        f"multiplier {row['multiplier_even']:.3g}  odd: flip growth "
        f"{row['flip_growth_odd']:.3g}, multiplier {row['multiplier_odd']:.3g}  "
        f"leak {row['leak']:.1e}"
    )


def check_output_folder(out: str | os.PathLike) -> str:
    """The output folder, created if missing; ValueError if it is a file or not writable."""
    out = os.fspath(out)
    if os.path.exists(out) and not os.path.isdir(out):
        raise ValueError(f"--out {out!r} exists and is not a folder")
    os.makedirs(out, exist_ok=True)
    if not os.access(out, os.W_OK):
        raise ValueError(f"--out {out!r} is not writable")
    return out


def write_outputs(results: list[ModeResult], out: str | os.PathLike) -> dict[str, str]:
    """``modes.csv`` and ``modes.png`` in ``out``, each written atomically."""
    from fibersim.io.atomic import save_figure, write_csv

    out = check_output_folder(out)
    csv_path = os.path.join(out, "modes.csv")
    write_csv(csv_path, [r.row() for r in results], CSV_COLUMNS)
    png_path = os.path.join(out, "modes.png")
    save_figure(plot_modes(results), png_path)
    return {"csv": csv_path, "png": png_path}


def plot_modes(results: list[ModeResult]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    groups: dict[tuple, list[ModeResult]] = {}
    for r in results:
        groups.setdefault((r.params["beads"], r.params["orbit_constant"]), []).append(r)
    for (n, c0), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], -kv[0][1])):
        rs = sorted(rs, key=lambda r: r.params["bending_stiffness"])
        kb = [r.params["bending_stiffness"] for r in rs]
        tag = f"N={n}, C0={c0:g}"
        (line,) = axes[0].plot(kb, [r.flip_growth_even for r in rs], "o-", label=f"even (C), {tag}")
        axes[0].plot(
            kb,
            [r.flip_growth_odd for r in rs],
            "s--",
            color=line.get_color(),
            label=f"odd (S), {tag}",
        )
        axes[1].plot(
            kb,
            [r.multiplier_even for r in rs],
            "o-",
            color=line.get_color(),
            label=f"even (C), {tag}",
        )
        axes[1].plot(
            kb,
            [r.multiplier_odd for r in rs],
            "s--",
            color=line.get_color(),
            label=f"odd (S), {tag}",
        )
    axes[0].set_title("largest growth during one period (the flips)", fontsize=10)
    axes[1].set_title("multiplier over one period (monodromy)", fontsize=10)
    axes[1].axhline(1.0, color="k", lw=0.8)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("k_b*")
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.suptitle("Deformations of the motion of a straight start, simple shear", fontsize=11)
    fig.tight_layout()
    return fig
