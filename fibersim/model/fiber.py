"""The fiber model: state layout, configuration rebuild and the right-hand side.

State vector ``y`` (length ``3 + 4N``): the centre of mass ``r_cm`` followed by
the ``N`` bead quaternions ``(w, x, y, z)`` (body to world). Bead positions are
rebuilt from these on every evaluation, so the joints hold to round-off.

``FiberModel.rhs(t, y)`` returns ``dy/dt``: ``dr_cm/dt = V_cm`` and
``dq/dt = (1/2) (0, w) * q`` with the world-frame angular velocities ``w`` from
the inertialess balance (``_kernels.solve_velocities``, or ``_rpy`` with RPY).

The model evaluates only the terms the parameters switch on ("model no more
than a scene needs"): no wall functions without wall hydrodynamics, no wall
repulsion without a wall, no pair search when ``F0 = 0``, no flow field for a
quiescent fluid.

Every evaluation is compiled (``_laws``, ``_kernels``, ``_stiff``, ``_rpy``); the
mobility is a strategy chosen once at construction (``FreeDraining`` or ``Rpy``, by
``ModelParams.hydrodynamics``), so no method branches on it. The pure-numpy reference
is a test oracle (``tests/oracle/``), not part of the product (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from fibersim.model import _kernels as kernels
from fibersim.model import _laws, _rpy, _stepping, _stiff
from fibersim.model.elastic import bend_angles, elastic_energy, twist_angles
from fibersim.model.geometry import bead_positions, body_axes, joint_gaps
from fibersim.params import BEAD_RADIUS, ModelParams

_NO_RATE = np.empty(0)


@dataclass(frozen=True)
class Configuration:
    """Everything derived from one state: positions, body axes, quaternions."""

    r_cm: np.ndarray
    quaternions: np.ndarray
    axes: np.ndarray
    twist_refs: np.ndarray
    positions: np.ndarray


def _c(y: np.ndarray) -> np.ndarray:
    """A state as the compiled kernels take it: contiguous float64."""
    return np.ascontiguousarray(y, dtype=float)


class Mobility:
    """How the beads' velocities follow from their forces and torques: the strategy
    ``FiberModel`` delegates every dynamic evaluation to. A subclass names the compiled
    module of its rates (``rates``) and of its stiff substeps (``stiff``), both with the
    functions ``rhs``/``velocities`` and ``implicit_velocities``/``implicit_euler_column``
    of ``(y, k, ...)``."""

    name: str
    interacting: bool
    rates: Any
    stiff: Any

    def __init__(self, k: _laws.KernelParams) -> None:
        self.k = k

    def rhs(self, y: np.ndarray) -> np.ndarray:
        return self.rates.rhs(_c(y), self.k)

    def velocities(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bead velocities (N, 3), angular velocities (N, 3), unit quaternions (N, 4)."""
        return self.rates.velocities(_c(y), self.k)

    def implicit_velocities(self, y, stiffness, h):
        return self.stiff.implicit_velocities(_c(y), self.k, stiffness, h)

    def implicit_euler_column(self, y, stiffness, h, order):
        return self.stiff.implicit_euler_column(_c(y), self.k, stiffness, h, order)

    def rosenbrock_stages(
        self, y, stiffness, h, gamma, stage_a, stage_c, weights, error_weights, rate0
    ):
        """One Rosenbrock-W step (``FiberModel.rosenbrock_stages``), compiled for both
        mobilities (``_stiff.rosenbrock_stages``, branching on ``interacting``)."""
        return _stiff.rosenbrock_stages(
            _c(y),
            self.k,
            stiffness,
            h,
            gamma,
            stage_a,
            stage_c,
            weights,
            error_weights,
            rate0,
            self.interacting,
        )

    def w_matrix(self, y: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        """The dense elastic W-matrix (``FiberModel.w_matrix``): each mobility its own."""
        raise NotImplementedError


class FreeDraining(Mobility):
    """Beads without hydrodynamic interactions: diagonal mobilities (with the wall's
    resistance functions near a wall), banded ``O(N)`` solves, all compiled
    (``_kernels`` for the rates, ``_stiff`` for the stiff step)."""

    name = "free-draining"
    interacting = False
    rates = kernels
    stiff = _stiff

    def w_matrix(self, y: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        raise NotImplementedError(
            "the free-draining W-matrix is applied banded inside rosenbrock_stages, never "
            "formed; its dense form is the test oracle's (tests/oracle/model.py)"
        )


@functools.cache
def single_threaded_blas() -> None:
    """Limit BLAS/LAPACK (OpenBLAS of numpy and scipy, which numba's ``np.linalg`` calls) to
    one thread in this process, once.

    The RPY mobility's dense products and factorisations are small (N = 15: 42 x 42) to
    mid-sized (N = 200: 600 x 600); on the 2-core development machine, loaded, OpenBLAS's
    threads made the whole step 12x slower at N = 30 and 1.8x slower at N = 200
    (``OPENBLAS_NUM_THREADS=1`` against 2, ``benchmarks/rpy_scaling.py``), and sweeps run
    one process per core anyway. Process-wide (threadpoolctl), and only when an RPY model
    is built: the free-draining path calls no BLAS.
    """
    # numba's np.linalg calls scipy's LAPACK and BLAS: load them first, since a limit only
    # reaches the libraries already loaded
    import scipy.linalg.cython_blas  # noqa: F401
    import scipy.linalg.cython_lapack  # noqa: F401
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


class Rpy(Mobility):
    """Rotne-Prager-Yamakawa hydrodynamic interactions between the beads: the dense grand
    mobility, compiled (``_rpy``); the Rosenbrock-W stages invert the dense ``3N`` system
    ``I - h gamma C K`` once per step (``_rpy.dense_w_factor``), compiled like the
    free-draining stages and in the same compiled adaptive loop."""

    name = "rpy"
    interacting = True
    rates = _rpy
    stiff = _rpy

    def __init__(self, k: _laws.KernelParams) -> None:
        super().__init__(k)
        single_threaded_blas()

    def w_matrix(self, y: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        return _rpy.w_matrix(_c(y), self.k, stiffness)


MOBILITIES = {"free-draining": FreeDraining, "rpy": Rpy}
"""The mobility strategy of each ``params.HYDRODYNAMICS`` code."""


class FiberModel:
    """Right-hand side and derived quantities for one parameter set.

    Parameters
    ----------
    params : ModelParams
        Validated fiber, flow and wall parameters.

    The mobility (``MOBILITIES[params.hydrodynamics]``) is chosen here, once; every
    dynamic method delegates to it. Evaluations are counted by the integrators
    (``Integrator.stats``), not here.
    """

    def __init__(self, params: ModelParams) -> None:
        self.params = params
        fib = params.fiber
        self.n_beads = fib.beads
        self.size = 3 + 4 * fib.beads
        self.ball_arm = fib.ball_arm
        self.socket_arm = fib.socket_arm
        wall = params.wall
        # only the terms the parameters switch on are evaluated (the module docstring)
        self._kargs = _laws.KernelParams(
            n_beads=fib.beads,
            ball_arm=fib.ball_arm,
            socket_arm=fib.socket_arm,
            bending_stiffness=np.ascontiguousarray(fib.bending_stiffness, dtype=float),
            twisting_stiffness=np.ascontiguousarray(fib.twisting_stiffness, dtype=float),
            bend_eq=np.ascontiguousarray(fib.bend_eq, dtype=float),
            twist_eq=np.ascontiguousarray(fib.twist_eq, dtype=float),
            twist_code=_laws.TWIST_CODES[fib.twist_definition],
            curved=fib.curved,
            curvature_cos=np.cos(np.asarray(fib.intrinsic_curvature, dtype=float)),
            curvature_sin=np.sin(np.asarray(fib.intrinsic_curvature, dtype=float)),
            azimuth_cos=np.cos(np.asarray(fib.curvature_azimuth, dtype=float)),
            azimuth_sin=np.sin(np.asarray(fib.curvature_azimuth, dtype=float)),
            repulsion_strength=float(fib.repulsion_strength),
            min_separation=1 if fib.neighbour_repulsion else 2,
            use_pairs=bool(fib.repulsion_strength > 0 and fib.beads >= 3),
            wall_repulsion=bool(wall.enabled and fib.repulsion_strength > 0),
            wall_hydrodynamics=bool(wall.hydrodynamics_on),
            channel_height=float(params.flow.channel_height),
            wall_shift=float(wall.shift),
            flow_code=_laws.FLOW_CODES[params.flow.kind],
            shear_rate=float(params.flow.shear_rate),
            wall_contact=bool(wall.enabled and wall.roughness > 0),
            wall_roughness=float(wall.roughness if wall.enabled else 0.0),
            velocity_gradient=np.ascontiguousarray(params.flow.gradient, dtype=float),
        )
        self.mobility: Mobility = MOBILITIES[params.hydrodynamics](self._kargs)

    @property
    def interacting(self) -> bool:
        """Whether the beads interact hydrodynamically (the RPY mobility)."""
        return self.mobility.interacting

    # State ------------------------------------------------------------------
    def pack(self, r_cm: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [np.asarray(r_cm, float).reshape(3), np.asarray(quaternions, float).reshape(-1)]
        )

    def unpack(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass (3,) and unit quaternions (N, 4) of a state vector."""
        q = y[3:].reshape(self.n_beads, 4)
        return y[:3], q / np.linalg.norm(q, axis=1, keepdims=True)

    def project(self, y: np.ndarray) -> np.ndarray:
        """Renormalise the quaternions (after each accepted step; compiled, the same
        arithmetic as ``pack(*unpack(y))``)."""
        return kernels.normalized_state(_c(y))

    def configuration(self, y: np.ndarray) -> Configuration:
        r_cm, q = self.unpack(y)
        e, u = body_axes(q)
        pos = bead_positions(r_cm, e, self.ball_arm, self.socket_arm)
        return Configuration(r_cm.copy(), q, e, u, pos)

    # Dynamics ---------------------------------------------------------------
    def velocities(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centre-of-mass velocity (3,), bead angular velocities (N, 3), bead velocities (N, 3)."""
        v, w, _ = self.mobility.velocities(y)
        return v.mean(axis=0), w, v

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``dy/dt`` at time ``t`` (the flow is steady, so ``t`` is unused)."""
        return self.mobility.rhs(y)

    # The stiff step (compiled) -------------------------------------------------
    def elastic_stiffness(self, y: np.ndarray) -> np.ndarray:
        """Block-tridiagonal ``dT_el/d(rotation)`` (N, 3, 3, 3), see ``_stiff``."""
        return _stiff.elastic_stiffness(_c(y), self._kargs)

    def implicit_euler_column(
        self, y: np.ndarray, stiffness: np.ndarray, h: float, order: int
    ) -> np.ndarray:
        """Linearly implicit Euler over ``h`` with ``1 .. order`` equal substeps (compiled).

        Row ``j`` of the ``(order, size)`` result is the state after ``j + 1`` substeps;
        each substep takes the elastic torque at its end, linearised with ``stiffness``
        (``elastic_stiffness``), and solves one banded ``O(N)`` balance (with RPY
        interactions: two dense solves, ``_rpy.implicit_velocities``). The integrator
        extrapolates the column (``fibersim.integrators.extrapolation``).
        """
        return self.mobility.implicit_euler_column(y, stiffness, h, order)

    def rosenbrock_stages(
        self,
        y: np.ndarray,
        stiffness: np.ndarray,
        h: float,
        gamma: float,
        stage_a: np.ndarray,
        stage_c: np.ndarray,
        weights: np.ndarray,
        error_weights: np.ndarray,
        rate0: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
        """One Rosenbrock-W step over ``h`` with the elastic W-matrix.

        Free-draining: the banded balance matrix with ``h gamma K`` is factorised once;
        each stage is one right-hand side and one banded back-substitution, ``O(N)``,
        compiled. RPY: the dense ``3N`` system ``I - h gamma C K``, inverted once, compiled
        (``_rpy.dense_w_factor``). ``rate0``: ``f(y)`` if
        known. Returns the new state, the error estimate, the number of right-hand sides,
        ``f(y)`` and ``f(y_new)`` (``fibersim.integrators.rosenbrock``).
        """
        return self.mobility.rosenbrock_stages(
            y,
            stiffness,
            h,
            gamma,
            stage_a,
            stage_c,
            weights,
            error_weights,
            _NO_RATE if rate0 is None else rate0,
        )

    @property
    def compiled_rosenbrock(self) -> bool:
        """Whether ``rosenbrock_step`` is available: no hard wall (the gap control near a
        wall stays in the integrators' Python loop, around the compiled
        ``rosenbrock_stages``); either mobility."""
        return not self.hard_wall

    @functools.cached_property
    def hard_wall(self) -> bool:
        """A wall the beads may not touch: rough, or with the diverging lubrication of wall
        hydrodynamics (not the paper's soft smooth wall, which beads may overlap)."""
        wall = self.params.wall
        return wall.enabled and (wall.roughness > 0 or wall.hydrodynamics)

    def rosenbrock_step(
        self,
        y: np.ndarray,
        t: float,
        t_stop: float,
        h: float,
        tableau,
        rate0: np.ndarray | None,
        control: tuple,
    ) -> tuple:
        """One accepted adaptive Rosenbrock-W step, the trials and controller compiled
        (``fibersim.model._stepping.rosenbrock_step``; ``control`` is ``(rtol, atol,
        dt_min, dt_max, max_turn, turn_ahead_safety, order, safety, min_factor, max_factor,
        h_accepted, err_accepted)``)."""
        return _stepping.rosenbrock_step(*self._step_args(y, t, t_stop, h, tableau, rate0, control))

    def _step_args(
        self,
        y: np.ndarray,
        t: float,
        t_stop: float,
        h: float,
        tableau,
        rate0: np.ndarray | None,
        control: tuple,
    ) -> tuple:
        """The arguments ``_stepping.rosenbrock_step`` takes (``rosenbrock_advance`` too,
        before its own)."""
        return (
            _c(y),
            float(t),
            float(t_stop),
            float(h),
            self._kargs,
            tableau.gamma,
            tableau.stage_a,
            tableau.stage_c,
            tableau.weights,
            tableau.error_weights,
            _NO_RATE if rate0 is None else rate0,
            *control,
            self.mobility.interacting,  # the mobility's stages (_stiff)
        )

    def rosenbrock_advance(
        self,
        y: np.ndarray,
        t: float,
        t_stop: float,
        h: float,
        tableau,
        rate0: np.ndarray | None,
        control: tuple,
        max_steps: int,
        frames: tuple[float, float, float],
    ) -> tuple:
        """Up to ``max_steps`` accepted steps of ``rosenbrock_step`` in one compiled call, with
        the frames they pass (``frames = (next_save, save_every, done)``) interpolated
        (``fibersim.model._stepping.rosenbrock_advance``, which lists what it returns)."""
        next_save, save_every, done = frames
        return _stepping.rosenbrock_advance(  # type: ignore[call-arg]
            *self._step_args(y, t, t_stop, h, tableau, rate0, control),
            int(max_steps),
            float(next_save),
            float(save_every),
            float(done),
        )

    def w_matrix(self, y: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        """The dense elastic W-matrix ``dy/dt ~ W dy`` (size x size) of the RPY mobility
        (``_rpy.w_matrix``: quaternion increment to rotation vector, elastic stiffness,
        the constrained torque response, angular velocity to quaternion rate). The
        free-draining mobility never forms it (``NotImplementedError``)."""
        return self.mobility.w_matrix(y, stiffness)

    def largest_turn(self, y0: np.ndarray, y1: np.ndarray) -> float:
        """Largest rotation angle of any bead between two states [rad]; inf if non-finite."""
        return kernels.largest_turn(_c(y0), _c(y1))

    def implicit_velocities(
        self, y: np.ndarray, stiffness: np.ndarray, h: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``V_cm`` (3,) and ``w`` (N, 3) with the elastic torque at the end of a step ``h``."""
        vcm, w, _ = self.mobility.implicit_velocities(y, stiffness, h)
        return vcm, w

    def end_to_end(self, y: np.ndarray) -> np.ndarray:
        """End-to-end unit vector ``p`` of a state (3,)."""
        return kernels.end_to_end(_c(y), self.n_beads, self.ball_arm, self.socket_arm)

    def energy(self, y: np.ndarray) -> float:
        """Elastic energy (torque-scale units)."""
        conf = self.configuration(y)
        fib = self.params.fiber
        return elastic_energy(
            conf.quaternions,
            conf.axes,
            conf.twist_refs,
            fib.bending_stiffness,
            fib.twisting_stiffness,
            fib.bend_eq,
            fib.twist_eq,
            fib.twist_definition,
            fib.intrinsic_curvature,
            fib.curvature_azimuth,
        )

    def bend_angles(self, y: np.ndarray) -> np.ndarray:
        return bend_angles(self.configuration(y).axes)[0]

    def twist_angles(self, y: np.ndarray) -> np.ndarray:
        conf = self.configuration(y)
        return twist_angles(
            conf.quaternions, conf.axes, conf.twist_refs, self.params.fiber.twist_definition
        )

    def max_joint_gap(self, y: np.ndarray) -> float:
        conf = self.configuration(y)
        return float(
            np.max(
                joint_gaps(conf.positions, conf.axes, self.ball_arm, self.socket_arm), initial=0.0
            )
        )

    def wall_gaps(self, y: np.ndarray) -> np.ndarray:
        """Surface-to-wall gap ``h - a`` of every bead (N,), measured from the wall, when the
        wall is hard (rough, or with the diverging lubrication of wall hydrodynamics); empty
        otherwise (no wall, or the paper's soft smooth wall, which beads may overlap). The
        adaptive methods control their error on these gaps and reject a step that closes
        one (``integrators.base.GapSystem``)."""
        if not self.hard_wall:
            return np.empty(0)
        h = kernels.bead_heights(_c(y), self.n_beads, self.ball_arm, self.socket_arm)
        return h + (0.5 * self.params.flow.channel_height - BEAD_RADIUS)

    def wall_clearance(self, y: np.ndarray) -> float:
        """Smallest surface-to-wall gap of any bead (``h - a``); inf without a wall."""
        if not self.params.wall.enabled:
            return float("inf")
        # compiled: the Stepper asks once per step, a numpy Configuration costs ~90 us
        low = kernels.lowest_bead_height(_c(y), self.n_beads, self.ball_arm, self.socket_arm)
        return float(low + 0.5 * self.params.flow.channel_height - BEAD_RADIUS)
