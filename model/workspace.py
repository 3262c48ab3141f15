"""The rule that chooses R_min, the line-of-sight radius (eq. 8), from an arm's dexterous workspace.

The resolution puts the flange target x_A = R_min - mount_x ahead of the arm mount, tool pointing down. The rule
takes the x_A that keeps the elbow farthest from its singularity (sin q3 = 0: fully stretched or folded) for
every target height of the task: the smallest |sin q3| over tool-down targets at heights TASK_HEIGHTS, on the
default IK branch, is maximised over x_A, among the x_A for which every such target is reachable. R_min is that
x_A plus mount_x, rounded to RESOLUTION. TASK_HEIGHTS are the heights of the four shapes of
model/trajectories.py (0.45-0.65 m) with 0.1 m either side. The rule knows nothing of the base's body: check that
R_min clears it.

For jr2 the rule gives 0.74 m (smallest |sin q3| 0.994 over the band) beside the 0.75 m docs/model.md argues
for (0.989: the optimum is flat); jr2 keeps 0.75 m, the presets take the rule's value (tests/test_robot.py checks).
"""
import numpy as np

from . import ik
from .ops import NumpyOps, rpy_rows
from .resolve import DEFAULT_BRANCH

TASK_HEIGHTS = (0.35, 0.75)  # m, world
RESOLUTION = 0.01            # m
N_HEIGHTS, N_REACH = 41, 400


def elbow_margin(robot, x_a, heights=TASK_HEIGHTS):
    """The smallest |sin q3| over tool-down targets x_a ahead of the mount at the heights (0 if one is out of
    reach), on the default branch."""
    zs = np.linspace(*heights, N_HEIGHTS) - robot.mount_z
    R = np.array(rpy_rows(NumpyOps, np.pi, 0.0, 0.0))
    p = np.stack([np.full_like(zs, x_a), np.zeros_like(zs), zs])
    with np.errstate(all="ignore"):
        Q, valid = ik.solve_all_np(p, np.repeat(R[:, :, None], len(zs), axis=2), robot)
    k = ik.BRANCHES.index(tuple(DEFAULT_BRANCH))
    if not valid[k].all():
        return 0.0
    return float(np.min(np.abs(np.sin(Q[k, 2]))))


def rule_r_min(robot, heights=TASK_HEIGHTS):
    """R_min by the rule of this module, or None when no x_A reaches every task height."""
    grid = np.linspace(RESOLUTION, robot.reach, N_REACH)
    margins = np.array([elbow_margin(robot, x, heights) for x in grid])
    if not margins.max() > 0:
        return None
    best = grid[int(np.argmax(margins))]
    return round(round((best + robot.mount_x) / RESOLUTION) * RESOLUTION, 6)
