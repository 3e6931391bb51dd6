"""Pluggable relaxation solvers, all on the same network and numbering.

Every solver is a module with ``solve(problem, *, tol_strain, max_iterations,
max_seconds, **options) -> SolveResult`` and is imported only when it runs.

- ``paper``: the paper's damped length-defect method (3.3.5-3.3.6), the reference.
- ``dr``: dynamic relaxation with kinetic damping (Day 1965, Barnes 1977).
- ``newton``: damped Gauss-Newton projection on a full-rank set of conditions
  (the default): it reaches a strain of 1e-9 in a handful of iterations.
"""
from __future__ import annotations

import importlib
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

SOLVERS = ("newton", "paper", "dr")
DEFAULT_SOLVER = "newton"

#: Default strain tolerance of each solver: the precision it can reach in a few
#: seconds on an ordinary drawing. ``newton`` goes to what a fabricator needs.
DEFAULT_TOLERANCE = {"newton": 1e-9, "paper": 1e-4, "dr": 1e-4}
DEFAULT_MAX_SECONDS = {"newton": 60.0, "paper": 60.0, "dr": 60.0}
DEFAULT_MAX_ITERATIONS = {"newton": 2000, "paper": 2_000_000, "dr": 2_000_000}

#: Stop reasons.
CONVERGED = "converged"
MAX_ITERATIONS = "max_iterations"
MAX_SECONDS = "max_seconds"
DIVERGED = "diverged"
STALLED = "stalled"


def get_solver(name):
    """The solver module called ``name``, imported on first use."""
    if name not in SOLVERS:
        raise InputError(f"unknown solver {name!r}: choose one of {', '.join(SOLVERS)}")
    return importlib.import_module(f"{__name__}.{name}")


@dataclass
class FoldProblem:
    """What a solver needs: the network, where to start, which points are held.

    Attributes
    ----------
    network : Network
    start : (n, 3) float
        The folded start positions (paper, 3.3.4).
    angles : (f,) float
        The requested fold angle of each fold row, degrees.
    fixed : (n,) bool, optional
        Points that do not move.
    """

    network: object
    start: np.ndarray
    angles: np.ndarray
    fixed: np.ndarray | None = None


@dataclass
class SolveResult:
    """What a relaxation reached.

    Attributes
    ----------
    positions : (n, 3) float
    converged : bool
    stop_reason : str
        ``converged``, ``max_iterations``, ``max_seconds``, ``diverged`` or ``stalled``.
    iterations : int
    history_full : (k, 4) float
        Per iteration (the first row is the start): seconds since the solve
        began, max relative strain, rms relative strain, largest residual
        force (strain-weighted spring forces summed at a particle).
    message : str
        A sentence on why it stopped.
    """

    positions: np.ndarray
    converged: bool
    stop_reason: str
    iterations: int
    history_full: np.ndarray
    message: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def history(self):
        """(k, 2) float: seconds, max relative strain."""
        return self.history_full[:, :2]

    @property
    def seconds(self) -> float:
        return float(self.history_full[-1, 0]) if len(self.history_full) else 0.0

    @property
    def max_strain(self) -> float:
        return float(self.history_full[-1, 1])

    @property
    def rms_strain(self) -> float:
        return float(self.history_full[-1, 2])


class Monitor:
    """Records error against time and decides when a solver stops.

    Every solver calls :meth:`check` once per iteration with its positions;
    the monitor owns the caps, so no solver can hang or run on after NaN.
    """

    def __init__(self, network, *, tol_strain, max_iterations, max_seconds, record_every=1):
        self.network = network
        self.tol_strain = tol_strain
        self.max_iterations = max_iterations
        self.max_seconds = max_seconds
        self.record_every = record_every
        self.rows = []
        self.iteration = 0
        self.best = np.inf
        self.t0 = time.perf_counter()
        self.last = None

    def new_stage(self):
        """A continuation step begins: the strain may rise again, that is no divergence."""
        self.best = np.inf

    def measure(self, positions):
        """(max strain, rms strain, largest residual force) of these positions."""
        net = self.network
        vec = positions[net.edges_vertices[:, 1]] - positions[net.edges_vertices[:, 0]]
        length = np.linalg.norm(vec, axis=1)
        strain = length / net.edges_restlength - 1.0
        with np.errstate(invalid="ignore", divide="ignore"):
            pull = (strain / length)[:, None] * vec
        force = np.zeros_like(positions)
        np.add.at(force, net.edges_vertices[:, 0], pull)
        np.add.at(force, net.edges_vertices[:, 1], -pull)
        if not np.all(np.isfinite(strain)):
            return np.inf, np.inf, np.inf
        return (
            float(np.abs(strain).max()),
            float(np.sqrt(np.mean(strain**2))),
            float(np.linalg.norm(force, axis=1).max()),
        )

    def max_strain(self, positions):
        net = self.network
        vec = positions[net.edges_vertices[:, 1]] - positions[net.edges_vertices[:, 0]]
        strain = np.linalg.norm(vec, axis=1) / net.edges_restlength - 1.0
        return float(np.abs(strain).max()) if np.all(np.isfinite(strain)) else np.inf

    def check(self, positions, *, final=True):
        """Record this iteration; return a stop reason, or None to go on.

        ``final=False`` lets a solver record intermediate stages (a step of a
        continuation) without stopping on convergence.
        """
        seconds = time.perf_counter() - self.t0
        if self.iteration % self.record_every == 0 or self.iteration == 0:
            max_s, rms_s, force = self.measure(positions)
            self.rows.append((seconds, max_s, rms_s, force))
        else:
            max_s = self.max_strain(positions)
        self.last = max_s
        self.best = min(self.best, max_s)
        reason = None
        if not np.isfinite(max_s):
            reason = DIVERGED
        elif final and max_s <= self.tol_strain:
            reason = CONVERGED
        elif max_s > 1e3 * max(self.best, 1e-3):
            reason = DIVERGED
        elif self.iteration >= self.max_iterations:
            reason = MAX_ITERATIONS
        elif seconds >= self.max_seconds:
            reason = MAX_SECONDS
        if reason is not None and self.rows and self.rows[-1][1] != max_s:
            max_s, rms_s, force = self.measure(positions)
            self.rows.append((seconds, max_s, rms_s, force))
        self.iteration += 1
        return reason

    def result(self, positions, reason, message="", **extra):
        iterations = max(self.iteration - 1, 0)
        if not message:
            message = describe(reason, self.last, self.tol_strain, iterations, self)
        return SolveResult(
            positions=positions,
            converged=reason == CONVERGED,
            stop_reason=reason,
            iterations=iterations,
            history_full=np.array(self.rows, dtype=float).reshape(-1, 4),
            message=message,
            extra=extra,
        )


def describe(reason, strain, tol, iterations, monitor):
    """A sentence on why a solver stopped."""
    reached = f"max strain {strain:.3g} after {iterations} iterations"
    if reason == CONVERGED:
        return f"converged: {reached} (tolerance {tol:.3g})"
    if reason == MAX_ITERATIONS:
        return f"not converged: reached the cap of {monitor.max_iterations} iterations with {reached}, tolerance {tol:.3g}"
    if reason == MAX_SECONDS:
        return f"not converged: reached the cap of {monitor.max_seconds:g} s with {reached}, tolerance {tol:.3g}"
    if reason == DIVERGED:
        return f"diverged: the strain grew (best {monitor.best:.3g}, last {strain:.3g}) after {iterations} iterations"
    return f"stalled: no further progress, {reached}, tolerance {tol:.3g}"
