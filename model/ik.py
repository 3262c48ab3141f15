"""Closed-form inverse kinematics of the UR-type arm, all 8 branches, written once for SX and numpy.

Target: the flange pose in the mount frame A, as a position p[3] and a rotation R (R[i][j]). Branch signs
(s_shoulder, s_wrist, s_elbow), each +1 or -1, pick the sign in front of the three acos terms. The expressions
are branch-free: acos/asin arguments are clamped and a validity flag says whether they needed it. Near the wrist
singularity (|sin q5| < ANGLE_EPS) q6 is not determined by the pose and is taken from a seed.

Derivation (standard DH, a2, a3 < 0 as on UR arms): the wrist point p05 = p - d6 z6 fixes q1 through the
offset d4 of joints 2-4's plane; the tool's y offset from that plane fixes q5; the orientation of frame 0's axes
in frame 6 fixes q6; removing T46 leaves a planar 2R problem for q2, q3 and the sum q2 + q3 + q4.
"""
import itertools
import math
from functools import lru_cache

import casadi as ca
import numpy as np

from .ops import CasadiOps, NumpyOps, rpy_rows, wrap

BRANCHES = tuple(itertools.product((1, -1), repeat=3))  # (s_shoulder, s_wrist, s_elbow), fixed order
ARG_TOL = 1e-12  # an acos argument this far past +-1 still counts as reachable (clamped)
ANGLE_EPS = 1e-9  # |sin q5| below this counts as wrist-singular: q6 comes from the seed


def _matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]


def _transpose(A):
    return [list(r) for r in zip(*A)]


def solve(ops, p, R, s_shoulder, s_wrist, s_elbow, q6_seed, robot):
    """One branch of the robot's arm. Returns (q[6], valid, wrist_singular), q wrapped to (-pi, pi]."""
    d1, d4, d5, d6 = robot.d[0], robot.d[3], robot.d[4], robot.d6
    a2, a3 = robot.a[1], robot.a[2]
    pi = math.pi

    # q1 from the wrist point
    p05x, p05y = p[0] - d6 * R[0][2], p[1] - d6 * R[1][2]
    r05 = ops.sqrt(p05x * p05x + p05y * p05y)
    arg1 = d4 / ops.fmax(r05, d4 * 1e-6)
    q1 = wrap(ops, ops.atan2(p05y, p05x) + s_shoulder * ops.acos(arg1) + pi / 2)
    s1, c1 = ops.sin(q1), ops.cos(q1)

    # q5 from the flange's offset normal to the arm plane
    arg5 = (p[0] * s1 - p[1] * c1 - d4) / d6
    q5 = s_wrist * ops.acos(arg5)
    s5, c5 = ops.sin(q5), ops.cos(q5)
    wrist_singular = ops.fabs(s5) < ANGLE_EPS

    # q6 from frame 0's x and y axes seen in frame 6; sign(s5) replaces the division by s5
    sg = ops.sign(s5)
    q6 = ops.if_else(wrist_singular, q6_seed,
                     ops.atan2(sg * (-R[0][1] * s1 + R[1][1] * c1), sg * (R[0][0] * s1 - R[1][0] * c1)))
    s6, c6 = ops.sin(q6), ops.cos(q6)

    # T46 = T45 T56 (rotation and translation), then T14 = T01^-1 T06 T46^-1
    R46 = [[c5 * c6, -c5 * s6, -s5], [s5 * c6, -s5 * s6, c5], [-s6, -c6, 0.0]]
    p46 = [-d6 * s5, d6 * c5, d5]
    R06_R64 = _matmul(R, _transpose(R46))
    # R04's second column is (s1, -c1, 0) on every UR-type arm (joints 2-4 turn about parallel axes, their z
    # normal to z1): the products it would take, and its z component (0 in exact arithmetic), are not computed
    r04_y = [s1, -c1, 0.0]
    p04 = [p[i] - (R06_R64[i][0] * p46[0] + R06_R64[i][2] * p46[2]) - r04_y[i] * p46[1] for i in range(2)]
    p04.append(p[2] - (R06_R64[2][0] * p46[0] + R06_R64[2][2] * p46[2]))
    p04[2] = p04[2] - d1
    # R01^T for Rz(q1) Rx(+pi/2): rows (c1, s1, 0), (0, 0, 1), (s1, -c1, 0)
    x14 = c1 * p04[0] + s1 * p04[1]
    y14 = p04[2]
    r14x = c1 * R06_R64[0][0] + s1 * R06_R64[1][0]
    r14y = R06_R64[2][0]

    # planar 2R: |p14|^2 = a2^2 + a3^2 + 2 a2 a3 cos q3
    arg3 = (x14 * x14 + y14 * y14 - a2 * a2 - a3 * a3) / (2 * a2 * a3)
    q3 = s_elbow * ops.acos(arg3)
    s3, c3 = ops.sin(q3), ops.cos(q3)
    # Angle differences as the angle of one complex product (no wrap, one atan2 fewer): with z1 = x14 + i y14
    # and z2 = (a2 + a3 c3) + i a3 s3, q2 = arg z1 - arg z2 = arg(z1 conj z2); with w = e^(i q3) conj z2 =
    # (a2 c3 + a3) + i a2 s3 (c3^2 + s3^2 = 1), q4 = arg r14 - q2 - q3 = arg(r14 conj(z1 w)).
    zx, zy = a2 + a3 * c3, a3 * s3
    q2 = ops.atan2(y14 * zx - x14 * zy, x14 * zx + y14 * zy)
    wx, wy = a2 * c3 + a3, a2 * s3
    ux, uy = x14 * wx - y14 * wy, x14 * wy + y14 * wx  # z1 w
    q4 = ops.atan2(r14y * ux - r14x * uy, r14x * ux + r14y * uy)

    valid = (r05 * (1 + ARG_TOL) >= d4) * (ops.fabs(arg5) <= 1 + ARG_TOL) * (ops.fabs(arg3) <= 1 + ARG_TOL)
    return [q1, q2, q3, q4, q5, q6], valid, wrist_singular


def solve_all_np(p, R, robot, q6_seed=0.0):
    """All 8 branches in plain numpy. p: (3,) or (3, N); R: (3, 3) or (3, 3, N).

    Returns q (8, 6[, N]), valid (8[, N]) bool, in BRANCHES order.
    """
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    qs, vs = [], []
    for b in BRANCHES:
        q, v, _ = solve(NumpyOps, p, R, *b, q6_seed, robot)
        qs.append(np.array(np.broadcast_arrays(*q)))
        vs.append(np.asarray(v, dtype=bool))
    return np.array(qs), np.array(vs)


def nearest_branch(qs, valid, seed):
    """Index of the valid solution nearest the seed configuration (wrapped joint distance), or None."""
    seed = np.asarray(seed, dtype=float)
    best, best_d = None, math.inf
    for k in range(len(qs)):
        if not valid[k]:
            continue
        d = float(np.sum(np.asarray((qs[k] - seed + np.pi) % (2 * np.pi) - np.pi) ** 2))
        if d < best_d:
            best, best_d = k, d
    return best


def pose_rotation(ops, pose):
    """Rotation rows of an (x, y, z, alpha, beta, gamma) pose, SPEC roll-pitch-yaw."""
    return rpy_rows(ops, pose[3], pose[4], pose[5])


@lru_cache(maxsize=None)
def ik_all_function(robot):
    """CasADi Function (pose_A[6], q6_seed) -> (Q[6x8], valid[1x8]): all branches in BRANCHES order."""
    pose, seed = ca.SX.sym("pose", 6), ca.SX.sym("q6_seed")
    R = pose_rotation(CasadiOps, pose)
    cols, flags = [], []
    for b in BRANCHES:
        q, valid, _ = solve(CasadiOps, pose[0:3], R, *b, seed, robot)
        cols.append(ca.vertcat(*q))
        flags.append(valid)
    return ca.Function("ik_all", [pose, seed], [ca.horzcat(*cols), ca.horzcat(*flags)],
                       ["pose", "q6_seed"], ["Q", "valid"], {"cse": True})
