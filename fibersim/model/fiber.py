"""The fiber model: state layout, configuration rebuild and the right-hand side.

State vector ``y`` (length ``3 + 4N``): the centre of mass ``r_cm`` followed by
the ``N`` bead quaternions ``(w, x, y, z)`` (body to world). Bead positions are
rebuilt from these on every evaluation, so the joints hold to round-off.

``FiberModel.rhs(t, y)`` returns ``dy/dt``: ``dr_cm/dt = V_cm`` and
``dq/dt = (1/2) (0, w) * q`` with the world-frame angular velocities ``w`` from
the inertialess balance (``mobility.solve_bead_velocities``).

The model evaluates only the terms the parameters switch on ("model no more
than a scene needs"): no wall functions without wall hydrodynamics, no wall
repulsion without a wall, no pair search when ``F0 = 0``, no flow field for a
quiescent fluid.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from fibersim.model import _kernels as kernels
from fibersim.model import _rpy, _stepping, flows, rpy, walls
from fibersim.model.elastic import bend_angles, elastic_energy, elastic_torques, twist_angles
from fibersim.model.geometry import bead_positions, body_axes, joint_gaps, quat_multiply
from fibersim.model.mobility import generalised_resistance, solve_bead_velocities
from fibersim.params import BEAD_RADIUS, ModelParams

BACKENDS = ("numba", "numpy")
_NO_RATE = np.empty(0)
FREE_TRANSLATION_RESISTANCE = 3.0
FREE_ROTATION_RESISTANCE = 1.0


@dataclass(frozen=True)
class Configuration:
    """Everything derived from one state: positions, body axes, quaternions."""

    r_cm: np.ndarray
    quaternions: np.ndarray
    axes: np.ndarray
    twist_refs: np.ndarray
    positions: np.ndarray


class FiberModel:
    """Right-hand side and derived quantities for one parameter set.

    Parameters
    ----------
    params : ModelParams
        Validated fiber, flow and wall parameters.

    Evaluations are counted by the integrators (``Integrator.stats``), not here.
    """

    def __init__(self, params: ModelParams, backend: str = "numba") -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self.backend = backend
        self.params = params
        fib = params.fiber
        self.n_beads = fib.beads
        self.size = 3 + 4 * fib.beads
        self.ball_arm = fib.ball_arm
        self.socket_arm = fib.socket_arm
        self.use_wall_hydro = params.wall.hydrodynamics_on
        self.use_wall_repulsion = params.wall.enabled and fib.repulsion_strength > 0
        self.use_wall_contact = params.wall.enabled and params.wall.roughness > 0
        self.use_pairs = fib.repulsion_strength > 0 and fib.beads >= 3
        min_sep = 1 if fib.neighbour_repulsion else 2
        self.use_flow = params.flow.kind != "none"
        # bead-bead hydrodynamic interactions (RPY, dense): fibersim.model.rpy / _rpy
        self.interacting = params.hydrodynamics == "rpy"
        self._kargs = kernels.KernelParams(
            n_beads=fib.beads, ball_arm=fib.ball_arm, socket_arm=fib.socket_arm,
            bending_stiffness=np.ascontiguousarray(fib.bending_stiffness, dtype=float),
            twisting_stiffness=np.ascontiguousarray(fib.twisting_stiffness, dtype=float),
            bend_eq=np.ascontiguousarray(fib.bend_eq, dtype=float),
            twist_eq=np.ascontiguousarray(fib.twist_eq, dtype=float),
            twist_code=kernels.TWIST_CODES[fib.twist_definition],
            curved=fib.curved,
            curvature_cos=np.cos(np.asarray(fib.intrinsic_curvature, dtype=float)),
            curvature_sin=np.sin(np.asarray(fib.intrinsic_curvature, dtype=float)),
            azimuth_cos=np.cos(np.asarray(fib.curvature_azimuth, dtype=float)),
            azimuth_sin=np.sin(np.asarray(fib.curvature_azimuth, dtype=float)),
            repulsion_strength=float(fib.repulsion_strength), min_separation=int(min_sep),
            use_pairs=bool(self.use_pairs), wall_repulsion=bool(self.use_wall_repulsion),
            wall_hydrodynamics=bool(self.use_wall_hydro),
            channel_height=float(params.flow.channel_height),
            wall_shift=float(params.wall.shift), flow_code=kernels.FLOW_CODES[params.flow.kind],
            shear_rate=float(params.flow.shear_rate),
            wall_contact=bool(self.use_wall_contact),
            wall_roughness=float(params.wall.roughness if params.wall.enabled else 0.0),
            velocity_gradient=np.ascontiguousarray(params.flow.gradient, dtype=float))

    # State ------------------------------------------------------------------
    def pack(self, r_cm: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(r_cm, float).reshape(3),
                               np.asarray(quaternions, float).reshape(-1)])

    def unpack(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass (3,) and unit quaternions (N, 4) of a state vector."""
        q = y[3:].reshape(self.n_beads, 4)
        return y[:3], q / np.linalg.norm(q, axis=1, keepdims=True)

    def project(self, y: np.ndarray) -> np.ndarray:
        """Renormalise the quaternions (after each accepted step; compiled, the same
        arithmetic as ``pack(*unpack(y))``)."""
        return kernels.normalized_state(np.ascontiguousarray(y, dtype=float))

    def configuration(self, y: np.ndarray) -> Configuration:
        r_cm, q = self.unpack(y)
        e, u = body_axes(q)
        pos = bead_positions(r_cm, e, self.ball_arm, self.socket_arm)
        return Configuration(r_cm.copy(), q, e, u, pos)

    # Forces -----------------------------------------------------------------
    @functools.cached_property
    def _pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Index pairs of the repelling beads (numpy path only: built on first use, since an
        N x N index table is 32 MB at N = 2000 and the compiled path never needs it)."""
        fib = self.params.fiber
        return np.triu_indices(fib.beads, k=1 if fib.neighbour_repulsion else 2)

    def interparticle_forces(self, pos: np.ndarray) -> np.ndarray:
        """Bead-bead and bead-wall repulsion on each bead (N, 3)."""
        fib, force = self.params.fiber, np.zeros_like(pos)
        if self.use_pairs:
            pair_i, pair_j = self._pairs
            d = pos[pair_i] - pos[pair_j]
            dist = np.linalg.norm(d, axis=1)
            near = dist < kernels.PAIR_CUTOFF_DISTANCE
            if np.any(near):
                dn, rn = d[near], dist[near]
                f = (fib.repulsion_strength * np.exp(-10.0 * (rn - 1.0)) / rn)[:, None] * dn
                np.add.at(force, pair_i[near], f)
                np.add.at(force, pair_j[near], -f)
        if self.use_wall_repulsion:
            force += walls.repulsion(pos[:, 1], self.params.flow.channel_height,
                                     fib.repulsion_strength, self.params.wall.shift)
        if self.use_wall_contact:
            force += walls.contact(pos[:, 1], self.params.flow.channel_height,
                                   self.params.wall.roughness)
        return force

    def elastic_torques(self, conf: Configuration) -> np.ndarray:
        fib = self.params.fiber
        return elastic_torques(conf.quaternions, conf.axes, conf.twist_refs,
                               fib.bending_stiffness, fib.twisting_stiffness, fib.bend_eq,
                               fib.twist_eq, fib.twist_definition, fib.intrinsic_curvature,
                               fib.curvature_azimuth)

    def resistances(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Diagonal translational and rotational resistances per bead (N, 3)."""
        n = pos.shape[0]
        if self.use_wall_hydro:
            ft, fr = walls.resistance_factors(pos[:, 1], self.params.flow.channel_height,
                                              self.params.wall.roughness)
            return FREE_TRANSLATION_RESISTANCE * ft, FREE_ROTATION_RESISTANCE * fr
        return (np.full((n, 3), FREE_TRANSLATION_RESISTANCE),
                np.full((n, 3), FREE_ROTATION_RESISTANCE))

    def flow_at(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not self.use_flow:
            return np.zeros_like(pos), np.zeros_like(pos)
        return (flows.velocity(self.params.flow, pos),
                flows.angular_velocity(self.params.flow, pos))

    # Dynamics ---------------------------------------------------------------
    def velocities(self, y: np.ndarray, conf: Configuration | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centre-of-mass velocity (3,), bead angular velocities (N, 3), bead velocities (N, 3)."""
        conf = self.configuration(y) if conf is None else conf
        pos = conf.positions
        res_t, res_r = self.resistances(pos)
        flow_v, flow_w = self.flow_at(pos)
        force = self.interparticle_forces(pos)
        torque = self.elastic_torques(conf)
        if self.interacting:
            v, w, _ = rpy.solve_velocities(conf.axes, pos, flow_v, flow_w, force, torque,
                                           self.ball_arm, self.socket_arm)
            return v.mean(axis=0), w, v
        mob_t, mob_r = 1.0 / res_t, 1.0 / res_r
        v, w, _ = solve_bead_velocities(conf.axes, flow_v + mob_t * force,
                                        flow_w + mob_r * torque, mob_t, mob_r,
                                        self.ball_arm, self.socket_arm)
        return v.mean(axis=0), w, v

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``dy/dt`` at time ``t`` (the flow is steady, so ``t`` is unused)."""
        if self.backend == "numba":
            if self.interacting:
                return _rpy.rhs(np.ascontiguousarray(y, dtype=float), self._kargs)
            return kernels.rhs(np.ascontiguousarray(y, dtype=float), self._kargs)
        return self.rhs_numpy(y)

    def rhs_numpy(self, y: np.ndarray) -> np.ndarray:
        """The pure-numpy right-hand side (reference path for the compiled kernel)."""
        conf = self.configuration(y)
        v_cm, w, _ = self.velocities(y, conf)
        zero = np.zeros((self.n_beads, 1))
        dq = 0.5 * quat_multiply(np.concatenate([zero, w], axis=1), conf.quaternions)
        return np.concatenate([v_cm, dq.reshape(-1)])

    # The stiff step (compiled) -------------------------------------------------
    def elastic_stiffness(self, y: np.ndarray) -> np.ndarray:
        """Block-tridiagonal ``dT_el/d(rotation)`` (N, 3, 3, 3), see ``kernels``."""
        return kernels.elastic_stiffness(np.ascontiguousarray(y, dtype=float), self._kargs)

    def implicit_euler_column(self, y: np.ndarray, stiffness: np.ndarray, h: float, order: int
                              ) -> np.ndarray:
        """Linearly implicit Euler over ``h`` with ``1 .. order`` equal substeps (compiled).

        Row ``j`` of the ``(order, size)`` result is the state after ``j + 1`` substeps;
        each substep takes the elastic torque at its end, linearised with ``stiffness``
        (``elastic_stiffness``), and solves one banded ``O(N)`` balance (with RPY
        interactions: two dense solves, ``_rpy.implicit_velocities``). The integrator
        extrapolates the column (``fibersim.integrators.extrapolation``).
        """
        if self.interacting:
            return _rpy.implicit_euler_column(np.ascontiguousarray(y, dtype=float),
                                              self._kargs, stiffness, h, order)
        return kernels.implicit_euler_column(np.ascontiguousarray(y, dtype=float),
                                             self._kargs, stiffness, h, order)

    def rosenbrock_stages(self, y: np.ndarray, stiffness: np.ndarray, h: float, gamma: float,
                          stage_a: np.ndarray, stage_c: np.ndarray, weights: np.ndarray,
                          error_weights: np.ndarray, rate0: np.ndarray | None = None
                          ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
        """One Rosenbrock-W step over ``h`` with the elastic W-matrix (compiled).

        The banded balance matrix with ``h gamma K`` is factorised once; each stage is one
        right-hand side and one banded back-substitution, ``O(N)``. ``rate0``: ``f(y)`` if
        known. Returns the new state, the error estimate, the number of right-hand sides,
        ``f(y)`` and ``f(y_new)`` (``fibersim.integrators.rosenbrock``).
        """
        rate0 = _NO_RATE if rate0 is None else rate0
        if self.interacting:  # dense W from the RPY balance, compiled or numpy rhs
            return self._rosenbrock_stages_numpy(y, stiffness, h, gamma, stage_a, stage_c,
                                                 weights, error_weights, rate0,
                                                 rhs=self._rate_function())
        if self.backend == "numpy":
            return self._rosenbrock_stages_numpy(y, stiffness, h, gamma, stage_a, stage_c,
                                                 weights, error_weights, rate0)
        return kernels.rosenbrock_stages(np.ascontiguousarray(y, dtype=float), self._kargs,
                                         stiffness, h, gamma, stage_a, stage_c, weights,
                                         error_weights, rate0)

    @property
    def compiled_rosenbrock(self) -> bool:
        """Whether ``rosenbrock_step`` is available: the compiled free-draining backend and
        no hard wall (the gap control near a wall stays in the integrators' Python loop; the
        dense RPY stages run through ``rosenbrock_stages``)."""
        return self.backend == "numba" and not self.hard_wall and not self.interacting

    @functools.cached_property
    def hard_wall(self) -> bool:
        """A wall the beads may not touch: rough, or with the diverging lubrication of wall
        hydrodynamics (not the paper's soft smooth wall, which beads may overlap)."""
        wall = self.params.wall
        return wall.enabled and (wall.roughness > 0 or wall.hydrodynamics)

    def rosenbrock_step(self, y: np.ndarray, t: float, t_stop: float, h: float, tableau,
                        rate0: np.ndarray | None, control: tuple) -> tuple:
        """One accepted adaptive Rosenbrock-W step, the trials and controller compiled
        (``fibersim.model._stepping.rosenbrock_step``; ``control`` is ``(rtol, atol,
        dt_min, dt_max, max_turn, turn_ahead_safety, order, safety, min_factor, max_factor,
        h_accepted, err_accepted)``)."""
        return _stepping.rosenbrock_step(
            np.ascontiguousarray(y, dtype=float), float(t), float(t_stop), float(h),
            self._kargs, tableau.gamma, tableau.stage_a, tableau.stage_c, tableau.weights,
            tableau.error_weights, _NO_RATE if rate0 is None else rate0, *control)

    def w_matrix(self, y: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        """The elastic W-matrix ``dy/dt ~ W dy`` (size x size), dense, in numpy: the
        reference for the compiled Rosenbrock stages (``P A K R``: quaternion increment to
        rotation vector, elastic stiffness, the balance's torque-to-velocity map from the
        dense generalised resistance, angular velocity to quaternion rate)."""
        if self.interacting and self.backend == "numba":  # the same, compiled
            return _rpy.w_matrix(np.ascontiguousarray(y, dtype=float), self._kargs, stiffness)
        conf = self.configuration(y)
        n, q = self.n_beads, conf.quaternions
        if self.interacting:  # the dense RPY balance (fibersim.model._rpy)
            response = _rpy.torque_response(np.ascontiguousarray(y, dtype=float), self._kargs)
        else:
            res_t, res_r = self.resistances(conf.positions)
            lhs, _ = generalised_resistance(conf.axes, res_t, res_r, self.ball_arm,
                                            self.socket_arm)
            response = np.linalg.inv(lhs)[:, 3:]  # (V_cm, w) per unit torque, (3 + 3N, 3N)
        stiff = rpy.dense_stiffness(stiffness)
        to_rotation = np.zeros((3 * n, 4 * n))
        to_rate = np.zeros((4 * n, 3 * n))
        for i in range(n):
            qw, qv = q[i, 0], q[i, 1:]
            qx = np.array([[0.0, -qv[2], qv[1]], [qv[2], 0.0, -qv[0]], [-qv[1], qv[0], 0.0]])
            # rotation vector 2 vec(dq conj(q)) = 2 (qw dv - dw qv + [qv]_x dv)
            to_rotation[3 * i:3 * i + 3, 4 * i] = -2.0 * qv
            to_rotation[3 * i:3 * i + 3, 4 * i + 1:4 * i + 4] = 2.0 * (qw * np.eye(3) + qx)
            # quaternion rate (1/2) (0, w) q = (1/2) (-w.qv, qw w + w x qv)
            to_rate[4 * i, 3 * i:3 * i + 3] = -0.5 * qv
            to_rate[4 * i + 1:4 * i + 4, 3 * i:3 * i + 3] = 0.5 * (qw * np.eye(3) - qx)
        w_mat = np.zeros((self.size, self.size))
        rotated = stiff @ to_rotation
        w_mat[:3, 3:] = response[:3] @ rotated
        w_mat[3:, 3:] = to_rate @ response[3:] @ rotated
        return w_mat

    def _rate_function(self):
        """``y -> dy/dt`` of this model's backend (with RPY: compiled or numpy)."""
        if self.backend == "numba":
            return lambda y: self.rhs(0.0, y)
        return self.rhs_numpy

    def _rosenbrock_stages_numpy(self, y, stiffness, h, gamma, stage_a, stage_c, weights,
                                 error_weights, rate0, rhs=None):
        """``rosenbrock_stages`` with a dense numpy solve (the reference path; with RPY
        interactions the path itself, ``rhs`` the backend's right-hand side)."""
        if rhs is not None:
            return self._rosenbrock_stages_dense(y, stiffness, h, gamma, stage_a, stage_c,
                                                 weights, error_weights, rate0, rhs)
        y = np.asarray(y, dtype=float)
        lhs = np.eye(self.size) - gamma * h * self.w_matrix(y, stiffness)
        stages = np.zeros((len(weights), self.size))
        known = rate0.shape[0] == self.size
        rate_start = rate0 if known else self.rhs_numpy(y)
        for i in range(len(weights)):
            f = rate_start if i == 0 else self.rhs_numpy(y + stage_a[i, :i] @ stages[:i])
            f = f + (stage_c[i, :i] / h) @ stages[:i]
            stages[i] = np.linalg.solve(lhs, gamma * h * f)
        y_new = y + weights @ stages
        err = np.linalg.solve(lhs, error_weights @ stages)  # filtered, as compiled
        return (y_new, err, len(weights) + (0 if known else 1), rate_start,
                self.rhs_numpy(y_new))

    def _rosenbrock_stages_dense(self, y, stiffness, h, gamma, stage_a, stage_c, weights,
                                 error_weights, rate0, rhs):
        """Rosenbrock stages with the dense W-matrix factorised once (LU), any ``rhs``."""
        from scipy.linalg import lu_factor, lu_solve

        y = np.asarray(y, dtype=float)
        lu = lu_factor(np.eye(self.size) - gamma * h * self.w_matrix(y, stiffness),
                       check_finite=False)
        stages = np.zeros((len(weights), self.size))
        known = rate0.shape[0] == self.size
        rate_start = rate0 if known else rhs(y)
        for i in range(len(weights)):
            f = rate_start if i == 0 else rhs(y + stage_a[i, :i] @ stages[:i])
            f = f + (stage_c[i, :i] / h) @ stages[:i]
            stages[i] = lu_solve(lu, gamma * h * f, check_finite=False)
        y_new = y + weights @ stages
        err = lu_solve(lu, error_weights @ stages, check_finite=False)
        return y_new, err, len(weights) + (0 if known else 1), rate_start, rhs(y_new)

    def largest_turn(self, y0: np.ndarray, y1: np.ndarray) -> float:
        """Largest rotation angle of any bead between two states [rad]; inf if non-finite."""
        return kernels.largest_turn(np.ascontiguousarray(y0, dtype=float),
                                    np.ascontiguousarray(y1, dtype=float))

    def implicit_velocities(self, y: np.ndarray, stiffness: np.ndarray, h: float
                            ) -> tuple[np.ndarray, np.ndarray]:
        if self.interacting:
            vcm, w, _ = _rpy.implicit_velocities(np.ascontiguousarray(y, dtype=float),
                                                 self._kargs, stiffness, h)
            return vcm, w
        vcm, w, _ = kernels.implicit_velocities(np.ascontiguousarray(y, dtype=float),
                                                self._kargs, stiffness, h)
        return vcm, w

    def end_to_end(self, y: np.ndarray) -> np.ndarray:
        """End-to-end unit vector ``p`` of a state (3,)."""
        return kernels.end_to_end(np.ascontiguousarray(y, dtype=float), self.n_beads,
                                  self.ball_arm, self.socket_arm)

    def energy(self, y: np.ndarray) -> float:
        """Elastic energy (torque-scale units)."""
        conf = self.configuration(y)
        fib = self.params.fiber
        return elastic_energy(conf.quaternions, conf.axes, conf.twist_refs,
                              fib.bending_stiffness, fib.twisting_stiffness, fib.bend_eq,
                              fib.twist_eq, fib.twist_definition, fib.intrinsic_curvature,
                              fib.curvature_azimuth)

    def bend_angles(self, y: np.ndarray) -> np.ndarray:
        return bend_angles(self.configuration(y).axes)[0]

    def twist_angles(self, y: np.ndarray) -> np.ndarray:
        conf = self.configuration(y)
        return twist_angles(conf.quaternions, conf.axes, conf.twist_refs,
                            self.params.fiber.twist_definition)

    def max_joint_gap(self, y: np.ndarray) -> float:
        conf = self.configuration(y)
        return float(np.max(joint_gaps(conf.positions, conf.axes, self.ball_arm,
                                       self.socket_arm), initial=0.0))

    def wall_gaps(self, y: np.ndarray) -> np.ndarray:
        """Surface-to-wall gap ``h - a`` of every bead (N,), measured from the wall, when the
        wall is hard (rough, or with the diverging lubrication of wall hydrodynamics); empty
        otherwise (no wall, or the paper's soft smooth wall, which beads may overlap). The
        adaptive methods control their error on these gaps and reject a step that closes
        one (``integrators.base.GapSystem``)."""
        if not self.hard_wall:
            return np.empty(0)
        h = kernels.bead_heights(np.ascontiguousarray(y, dtype=float), self.n_beads,
                                 self.ball_arm, self.socket_arm)
        return h + (0.5 * self.params.flow.channel_height - BEAD_RADIUS)

    def wall_clearance(self, y: np.ndarray) -> float:
        """Smallest surface-to-wall gap of any bead (``h - a``); inf without a wall."""
        if not self.params.wall.enabled:
            return float("inf")
        # compiled: the Stepper asks once per step, a numpy Configuration costs ~90 us
        low = kernels.lowest_bead_height(np.ascontiguousarray(y, dtype=float), self.n_beads,
                                         self.ball_arm, self.socket_arm)
        return float(low + 0.5 * self.params.flow.channel_height - BEAD_RADIUS)
