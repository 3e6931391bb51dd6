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
#: seconds on an ordinary drawing. ``newton`` and ``dr`` (with its panel
#: hinges, about a second at 20 divisions) go to what a fabricator needs.
DEFAULT_TOLERANCE = {"newton": 1e-9, "paper": 1e-4, "dr": 1e-9}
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
    from_flat : bool
        Whether the network's own positions are the unfolded sheet, so that
        a solver may follow the fold from them (continuation). Not so for a
        strip folded on an earlier result's edge, drawn in space.
    """

    network: object
    start: np.ndarray
    angles: np.ndarray
    fixed: np.ndarray | None = None
    from_flat: bool = True


#: Strain levels whose first crossing time every solve records.
MILESTONES = (1e-3, 1e-6, 1e-9)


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
    history : (k, 2) float
        One row per iteration, the first for the start: seconds since the
        solve began, max relative strain of every spring.
    detail : (d, 5) float
        At log-spaced iterations (and the last): iteration, seconds, max
        strain, rms strain, largest residual force (the strain-weighted spring
        forces summed at a particle).
    time_to : dict
        {strain level: seconds when the max strain first fell below it} for
        the levels of MILESTONES that were reached.
    message : str
        A sentence on why it stopped.
    """

    positions: np.ndarray
    converged: bool
    stop_reason: str
    iterations: int
    history: np.ndarray
    detail: np.ndarray
    time_to: dict
    message: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def seconds(self) -> float:
        return float(self.history[-1, 0]) if len(self.history) else 0.0

    @property
    def max_strain(self) -> float:
        return float(self.history[-1, 1])

    @property
    def rms_strain(self) -> float:
        return float(self.detail[-1, 3])


def _log_spaced(iteration):
    """Whether to keep full detail of this iteration: all of the first 100, then ~100 a decade."""
    return iteration < 100 or iteration % max(1, 10 ** (len(str(iteration)) - 2)) == 0


class Monitor:
    """Records error against time and decides when a solver stops.

    Every solver calls :meth:`check` once per iteration with its positions;
    the monitor owns the caps, so no solver can hang or run on after NaN.
    """

    def __init__(self, network, *, tol_strain, max_iterations, max_seconds):
        self.network = network
        self.tol_strain = tol_strain
        self.max_iterations = max_iterations
        self.max_seconds = max_seconds
        self.history = []
        self.detail = []
        self.time_to = {}
        self.iteration = 0
        self.best = np.inf
        self.last = None
        #: Whether the positions checked are candidates for the answer; a
        #: continuation's intermediate stages are not, and their strain
        #: levels do not count for ``time_to``.
        self.on_target = True
        self.t0 = time.perf_counter()

    def new_stage(self):
        """A continuation step begins: the strain may rise again, that is no divergence."""
        self.best = np.inf

    def max_strain(self, positions):
        strain = self.network.strains(positions)
        return float(np.abs(strain).max()) if np.all(np.isfinite(strain)) else np.inf

    def measure(self, positions):
        """(max strain, rms strain, largest residual force) of these positions."""
        net = self.network
        vec = positions[net.edges_vertices[:, 1]] - positions[net.edges_vertices[:, 0]]
        length = np.linalg.norm(vec, axis=1)
        strain = length / net.edges_restlength - 1.0
        if not np.all(np.isfinite(strain)):
            return np.inf, np.inf, np.inf
        pull = (strain / length)[:, None] * vec
        force = np.zeros_like(positions)
        np.add.at(force, net.edges_vertices[:, 0], pull)
        np.add.at(force, net.edges_vertices[:, 1], -pull)
        return (
            float(np.abs(strain).max()),
            float(np.sqrt(np.mean(strain**2))),
            float(np.linalg.norm(force, axis=1).max()),
        )

    def _keep_detail(self, positions, seconds):
        max_s, rms_s, force = self.measure(positions)
        self.detail.append((self.iteration, seconds, max_s, rms_s, force))

    def check(self, positions, *, final=True):
        """Record this iteration; return a stop reason, or None to go on.

        ``final=False`` lets a solver record intermediate stages (a step of a
        continuation) without stopping on convergence.
        """
        seconds = time.perf_counter() - self.t0
        with np.errstate(invalid="ignore", over="ignore"):
            max_s = self.max_strain(positions)
        self.history.append((seconds, max_s))
        if _log_spaced(self.iteration):
            with np.errstate(invalid="ignore", over="ignore"):
                self._keep_detail(positions, seconds)
        for level in MILESTONES if self.on_target else ():
            if max_s <= level and level not in self.time_to:
                self.time_to[level] = seconds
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
        if reason is not None and (not self.detail or self.detail[-1][0] != self.iteration):
            with np.errstate(invalid="ignore", over="ignore"):
                self._keep_detail(positions, seconds)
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
            history=np.array(self.history, dtype=float).reshape(-1, 2),
            detail=np.array(self.detail, dtype=float).reshape(-1, 5),
            time_to=dict(self.time_to),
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
