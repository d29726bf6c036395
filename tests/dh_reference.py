"""An independent forward kinematics of the Kinova Gen3 from the classic DH table of Kinova's user guide.

NumPy only, and deliberately sharing nothing with the MJCF: the table below is typed from the user guide
(see /work/shared/reference.md), with the convention T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), a_i = 0.
The last frame is the tool interface (flange). The user guide rounds lengths to 0.1 mm, so agreement with the
URDF-derived model is expected to a few tenths of a millimetre, not exactly.
"""

from __future__ import annotations

import numpy as np

#: (alpha_i, d_i, theta offset, joint index or None), base -> frame 1 -> ... -> tool interface.
DH_TABLE: tuple[tuple[float, float, float, int | None], ...] = (
    (np.pi, 0.0, 0.0, None),
    (np.pi / 2, -(0.1564 + 0.1284), 0.0, 0),
    (np.pi / 2, -(0.0054 + 0.0064), np.pi, 1),
    (np.pi / 2, -(0.2104 + 0.2104), np.pi, 2),
    (np.pi / 2, -(0.0064 + 0.0064), np.pi, 3),
    (np.pi / 2, -(0.2084 + 0.1059), np.pi, 4),
    (np.pi / 2, 0.0, np.pi, 5),
    (np.pi, -(0.1059 + 0.0615), np.pi, 6),
)


def dh_transform(alpha: float, d: float, theta: float) -> np.ndarray:
    """Homogeneous transform Rz(theta) Tz(d) Rx(alpha) (classic DH with a = 0)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, 0.0],
            [st, ct * ca, -ct * sa, 0.0],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def gen3_flange_pose(q: np.ndarray) -> np.ndarray:
    """4x4 pose of the tool interface frame in the base frame for Kortex joint angles ``q`` (7,)."""
    q = np.asarray(q, dtype=float)
    if q.shape != (7,):
        raise ValueError(f"q must have shape (7,), got {q.shape}")
    pose = np.eye(4)
    for alpha, d, offset, joint in DH_TABLE:
        theta = offset + (q[joint] if joint is not None else 0.0)
        pose = pose @ dh_transform(alpha, d, theta)
    return pose
