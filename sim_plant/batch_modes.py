"""
The stick/slip test of :meth:`sim_plant.models.Plant._modes` over runs (numpy arrays).

Given the motion signs, :func:`stick_slip` returns per joint and run the sliding direction
(0 for a joint that stays stuck), by the scalar test's passes run for every run at once: a
joint broken away that would accelerate against its direction is held again (and not
broken away in that direction again); otherwise the stuck joint whose held force exceeds
its static level the most breaks away in the direction of that force; a run is done when
no joint changes.  Runs that are done keep their result while the others go on.  Arrays
are ``(joints, runs)``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ['stick_slip']

#: accelerations(modes) -> (n, runs): the plant's, at the state being tested
Accelerations = Callable[[np.ndarray], np.ndarray]


def stick_slip(modes: np.ndarray, tau: np.ndarray, inertia: list[list[np.ndarray]],
               bias: list[np.ndarray], static: np.ndarray,
               accelerations: Accelerations) -> np.ndarray:
    """
    Return the modes after the stick/slip test (``modes``: sgn(w), (n, runs), updated).

    ``inertia[i][j]`` and ``bias[i]`` are (runs,) arrays of M and V + G, ``static`` the
    static levels (n, runs), ``tau`` the applied efforts (n, runs).
    """
    n, runs = modes.shape
    broke = np.zeros((n, runs), dtype=bool)
    order = np.zeros((n, runs))                      # when each joint broke away (pass)
    undone = np.zeros((n, 2, runs), dtype=bool)      # direction +1 -> 0, -1 -> 1
    active = np.ones(runs, dtype=bool)
    cols = np.arange(runs)
    for step in range(5 * n + 1):
        stuck = modes == 0.0
        active &= stuck.any(axis=0) | broke.any(axis=0)
        if not active.any():
            break
        acc = accelerations(modes)
        wrong = broke & (acc * modes < 0.0) & active[None, :]
        has_wrong = wrong.any(axis=0)
        if has_wrong.any():
            r = np.flatnonzero(has_wrong)
            # the wrong joint that broke away first (the scalar test's list order)
            j = np.argmin(np.where(wrong[:, r], order[:, r], np.inf), axis=0)
            undone[j, (modes[j, r] < 0.0).astype(int), r] = True
            modes[j, r] = 0.0
            broke[j, r] = False
        test = active & ~has_wrong
        if not test.any():
            continue
        worst = np.full(runs, -1)
        worst_excess = np.zeros(runs)
        worst_force = np.zeros(runs)
        for i in range(n):
            total = inertia[i][0] * acc[0]
            for j in range(1, n):
                total = total + inertia[i][j] * acc[j]
            held = tau[i] - bias[i] - total
            excess = np.abs(held) - static[i]
            direction = np.sign(held)
            blocked = undone[i, (direction < 0.0).astype(int), cols] & (direction != 0.0)
            better = test & stuck[i] & (excess > worst_excess) & ~blocked
            worst = np.where(better, i, worst)
            worst_excess = np.where(better, excess, worst_excess)
            worst_force = np.where(better, held, worst_force)
        found = worst >= 0
        active &= ~(test & ~found)                   # nothing breaks away: done
        if found.any():
            r = np.flatnonzero(found)
            modes[worst[r], r] = np.sign(worst_force[r])
            broke[worst[r], r] = True
            order[worst[r], r] = step
    return modes
