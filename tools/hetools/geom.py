"""The tools' geometry (numpy), the same conventions as libvs (libvs/include/vs.h) and
config/cameras.ini: rotation matrices row-major with rows x (image right), y (image down),
z (optical axis) for cameras; unit quaternions (w, x, y, z) as arm_state_t and sim_truth_t
carry them; rotation vectors in rad. test_system_config checks these against libvs's results
on shared cases."""
import math

import numpy as np


def look_at(c, look, up):
    """Rows x, y, z of R (world -> camera) as config/cameras.ini builds them (eq. 1):
    z = unit(look - c), x = unit(z x up), y = z x x."""
    z = np.subtract(look, c).astype(float)
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.array([x, y, z])


def rotvec_matrix(rv):
    """Rodrigues: the rotation by |rv| rad about rv."""
    rv = np.asarray(rv, float)
    th = float(np.linalg.norm(rv))
    if th < 1e-15:
        return np.eye(3)
    k = rv / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def quat_matrix(q):
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def q_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def q_conj(q):
    return (q[0], -q[1], -q[2], -q[3])


def q_rotvec(q):
    """The rotation vector (rad) of a unit quaternion, angle in [0, pi]."""
    w, x, y, z = q if q[0] >= 0 else (-q[0], -q[1], -q[2], -q[3])
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-15:
        return (2 * x, 2 * y, 2 * z)
    ang = 2 * math.atan2(s, w)
    return (x / s * ang, y / s * ang, z / s * ang)


def q_slerp(a, b, t):
    """Spherical interpolation of unit quaternions, t in [0, 1]."""
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = tuple(-x for x in b), -d
    if d > 0.9995:
        q = tuple(x + t * (y - x) for x, y in zip(a, b))
    else:
        th = math.acos(d)
        sa, sb = math.sin((1 - t) * th) / math.sin(th), math.sin(t * th) / math.sin(th)
        q = tuple(sa * x + sb * y for x, y in zip(a, b))
    n = math.sqrt(sum(x * x for x in q))
    return tuple(x / n for x in q)


def rotation_angle_deg(Ra, Rb):
    """The angle (deg) of the rotation between two rotation matrices."""
    c = (np.trace(np.asarray(Ra) @ np.asarray(Rb).T) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def project(R, c, fx, fy, cx, cy, p):
    """Pixel (u, v) of world point p in a pinhole camera (R, c), or None behind it."""
    x, y, z = np.asarray(R) @ (np.asarray(p, float) - np.asarray(c, float))
    if z <= 1e-6:
        return None
    return (fx * x / z + cx, fy * y / z + cy)
