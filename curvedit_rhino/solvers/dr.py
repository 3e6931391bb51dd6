"""Dynamic relaxation with kinetic damping (Day 1965; Barnes 1977).

Springs of axial stiffness EA / L0 (EA = 1) pull the particles; a leapfrog
integration with time step 1 moves them, and the velocities are zeroed at
every peak of the kinetic energy. The fictitious masses follow Barnes's rule
m_i = (dt^2 / 2) * sum of the stiffness of the springs at particle i (with the
geometric stiffness T / L), which bounds the stiffest mode's frequency so the
step is stable by construction, whatever the drawing's size or stiffness.
"""
from __future__ import annotations

import numpy as np

from . import CONVERGED, Monitor


def solve(problem, *, tol_strain, max_iterations, max_seconds, mass_factor=1.0):
    """Relax by dynamic relaxation with kinetic damping.

    Parameters
    ----------
    problem : FoldProblem
    tol_strain : float
    max_iterations, max_seconds : caps.
    mass_factor : float
        Scales Barnes's stable masses (>= 1 keeps the step stable).

    Returns
    -------
    SolveResult
    """
    network = problem.network
    edges = network.edges_vertices
    rest = network.edges_restlength
    stiffness = 1.0 / rest
    n = len(problem.start)
    moving = np.ones(n, dtype=bool) if problem.fixed is None else ~problem.fixed
    x = problem.start.copy()
    v = np.zeros_like(x)
    previous_kinetic = 0.0
    monitor = Monitor(network, tol_strain=tol_strain, max_iterations=max_iterations,
                      max_seconds=max_seconds)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        while True:
            reason = monitor.check(x)
            if reason is not None:
                break
            vec = x[edges[:, 1]] - x[edges[:, 0]]
            length = np.linalg.norm(vec, axis=1)
            tension = stiffness * (length - rest)
            pull = (tension / length)[:, None] * vec
            force = np.zeros_like(x)
            np.add.at(force, edges[:, 0], pull)
            np.add.at(force, edges[:, 1], -pull)
            # Barnes: elastic plus geometric stiffness, dt = 1.
            k_edge = stiffness + np.abs(tension) / length
            mass = np.zeros(n)
            np.add.at(mass, edges[:, 0], k_edge)
            np.add.at(mass, edges[:, 1], k_edge)
            mass *= 0.5 * mass_factor
            # A 3-D particle couples its three directions: the bound on the
            # stiffness matrix row sum is twice the scalar one.
            mass *= 2.0
            v += force / mass[:, None]
            v[~moving] = 0.0
            kinetic = float(np.sum(mass[:, None] * v * v))
            if kinetic < previous_kinetic:
                # Past an energy peak: step back half a step and stop.
                x -= 0.5 * v
                v[:] = 0.0
                previous_kinetic = 0.0
                continue
            previous_kinetic = kinetic
            x += v
    return monitor.result(x, reason, converged=reason == CONVERGED)
