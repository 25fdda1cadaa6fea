"""The tools' geometry (numpy), the same conventions as libvs (libvs/include/vs.h) and
config/cameras.ini: rotation matrices row-major with rows x (image right), y (image down),
z (optical axis) for cameras; unit quaternions (w, x, y, z) as arm_state_t and sim_truth_t
carry them; rotation vectors in rad. It is common/include/he/geom.h in Python, the same
formulas: test/common/test_geom.py checks the two against each other on shared cases."""
import math

import numpy as np


def look_at(c, look, up):
    """Rows x, y, z of R (world -> camera) as config/cameras.ini builds them (eq. 1):
    z = unit(look - c), x = unit(z x up), y = z x x. ValueError if |look - c| <= 1e-9 mm,
    |z x up| <= 1e-9 |up| (the axis along up, or up = 0) or an input is not finite."""
    z = np.subtract(look, c).astype(float)
    up = np.asarray(up, float)
    nz, nu = float(np.linalg.norm(z)), float(np.linalg.norm(up))
    if not (nz > 1e-9 and math.isfinite(nz) and math.isfinite(nu)):
        raise ValueError("look_at: the target is at the camera centre, or not finite")
    z /= nz
    x = np.cross(z, up)
    nx = float(np.linalg.norm(x))
    if not nx > 1e-9 * nu:
        raise ValueError("look_at: the optical axis is along up (or up is zero)")
    x /= nx
    y = np.cross(z, x)
    return np.array([x, y, z])


def so3_exp(w):
    """Exp: the rotation by |w| rad about w (Rodrigues), with Taylor terms below 1e-4 rad."""
    w = np.asarray(w, float)
    t2 = float(w @ w)
    t = math.sqrt(t2)
    if t < 1e-4:
        a, b = 1 - t2 / 6 * (1 - t2 / 20), 0.5 - t2 / 24 * (1 - t2 / 30)
    else:
        h = math.sin(t / 2)
        a, b = math.sin(t) / t, 2 * h * h / t2
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    return np.eye(3) * (1 - b * t2) + a * K + b * np.outer(w, w)


def so3_log(R):
    """Log: the rotation vector (rad, angle in [0, pi]) of the rotation R. Beyond pi/2 the axis
    comes from the symmetric part (at exactly pi either sign is a valid answer)."""
    R = np.asarray(R, float)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = (R[0, 0] + R[1, 1] + R[2, 2] - 1) / 2
    nv = float(np.linalg.norm(v))
    t = math.atan2(nv / 2, c)
    if c > 0:
        return v * (t / nv if nv > 0 else 0.5)
    i = 0 if R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2] else (1 if R[1, 1] >= R[2, 2] else 2)
    d = 1 - c
    k = np.empty(3)
    k[i] = math.sqrt(max((R[i, i] - c) / d, 0.0))
    for j in range(3):
        if j != i:
            k[j] = (R[i, j] + R[j, i]) / (2 * d * k[i])
    s = t / float(np.linalg.norm(k))
    return -s * k if k @ v < 0 else s * k


def quat_matrix(q):
    """The rotation matrix of a quaternion (w, x, y, z), normalised here (not zero)."""
    w, x, y, z = (float(a) for a in q)
    s = 2 / (w * w + x * x + y * y + z * z)
    return np.array([[1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)],
                     [s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)],
                     [s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)]])


def matrix_quat(R):
    """The unit quaternion (w, x, y, z) of the rotation R, w >= 0 (Shepperd)."""
    R = np.asarray(R, float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1) * 2
        o = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        o = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        o = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        s = math.sqrt(1 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        o = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    n = math.sqrt(sum(a * a for a in o))
    return [a / (-n if o[0] < 0 else n) for a in o]


def camera_turn(R, w):
    """The camera R with its axes turned by the rotation vector w (W, rad) about its centre:
    R Exp(w)^T (config/cameras.ini's bump_rot_deg)."""
    return np.asarray(R, float) @ so3_exp(w).T


def q_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def q_conj(q):
    return (q[0], -q[1], -q[2], -q[3])


def q_rotvec(q):
    """The rotation vector (rad) of a unit quaternion, angle in [0, pi]."""
    return tuple(float(a) for a in so3_log(quat_matrix(q)))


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
    return math.degrees(float(np.linalg.norm(so3_log(np.asarray(Ra) @ np.asarray(Rb).T))))


def project(R, c, fx, fy, cx, cy, p):
    """Pixel (u, v) of world point p in a pinhole camera (R, c), or None behind it."""
    x, y, z = np.asarray(R) @ (np.asarray(p, float) - np.asarray(c, float))
    if z <= 1e-6:
        return None
    return (fx * x / z + cx, fy * y / z + cy)


def pixel_to_point(fx, fy, cx, cy, dist, u, v):
    """Appendix A as libvs's vs_camera_pixel_to_point: pixel (u, v) -> the undistorted
    unit-focal (x/z, y/z), dist = (k1, k2, p1, p2) of OpenCV's model (fixed-point iteration).
    ValueError if the undistortion does not converge."""
    k1, k2, p1, p2 = dist
    xd, yd = (u - cx) / fx, (v - cy) / fy
    if not (k1 or k2 or p1 or p2):
        return xd, yd

    def terms(x, y):           # radial factor and tangential offsets at (x, y)
        r2 = x * x + y * y
        return (1 + k1 * r2 + k2 * r2 * r2, 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)
    x, y = xd, yd
    for _ in range(50):
        rad, dx, dy = terms(x, y)
        if not abs(rad) > 1e-6:
            raise ValueError("pixel_to_point: the undistortion does not converge")
        x, y = (xd - dx) / rad, (yd - dy) / rad
    rad, dx, dy = terms(x, y)
    if not math.hypot(x * rad + dx - xd, y * rad + dy - yd) <= 1e-10 * (1 + math.hypot(xd, yd)):
        raise ValueError("pixel_to_point: the undistortion does not converge")
    return x, y


def triangulate(cams, xs):
    """Closed-form triangulation (eq. 14-16) as libvs's vs_point_triangulate: the point P (W,
    mm) whose images in the cameras cams = [(R, c)] (R rows x, y, z: world -> camera) are the
    unit-focal xs = [(x, y)], least squares A P = b. ValueError if the rays are parallel
    (cond(A) > 1e8) or the point is behind a camera."""
    A, b = [], []
    for (R, c), (x, y) in zip(cams, xs):
        R, c = np.asarray(R, float), np.asarray(c, float)
        for row in (R[2] * x - R[0], R[2] * y - R[1]):
            A.append(row)
            b.append(row @ c)
    U, s, Vt = np.linalg.svd(np.array(A), full_matrices=False)
    if not (s[-1] > 0 and s[0] / s[-1] < 1e8):
        raise ValueError("triangulate: the point is on the camera baseline")
    P = Vt.T @ ((U.T @ np.array(b)) / s)     # eq. 16: A# b
    for R, c in cams:
        if not (np.asarray(R)[2] @ (P - np.asarray(c, float))) > 1e-9:
            raise ValueError("triangulate: the point is behind a camera")
    return P
