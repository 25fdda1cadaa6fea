"""The score of the disk-into-its-slot task (config/tasks/disk_slot.task) from SIM_TRUTH.

The scene's first [cavity.NAME] (docs/plant_sim.md, "Cavities") is the slot: its frame C has
its origin at the middle of the mouth, x across the slot (the gap), y along it, z out of it
(the disk goes in along -z). The disk is the cavity's tool plate; its leading edge runs from
its corner bl to br (SIM_TRUTH's named points tool.bl, tool.br on its front face). At the end
of the task, in C:

  lateral_error_mm  the distance, across and along the slot, from the middle of the mouth to
                    the middle of the disk's leading edge (at mid-thickness, half the plate's
                    thickness behind its front face);
  angle_error_deg   the angle of the rotation between the disk's axes (its face normal, its
                    leading edge) and the slot's (x, y of C): the edge's turn off the slot's
                    line and the disk's tilt about it together;
  inserted          the disk did not jam (SIM_TRUTH tool_jammed) and its edge is at least
                    INSERTED_MIN_MM past the mouth.

Only for scoring: nothing in the control path reads SIM_TRUTH.
"""
import math
import os

import numpy as np

from hetools import geom, ini, paths

INSERTED_MIN_MM = 5.0   # half of the task's 10 mm into the slot


def _rpy_matrix(rpy_deg):
    """Rz(yaw) Ry(pitch) Rx(roll) of rpy_deg = (roll, pitch, yaw), as sim_scene reads rpy_deg."""
    r, p, y = (math.radians(float(v)) for v in rpy_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _numbers(sec, key, default=None):
    text = ini.get_str(sec, key, default)
    return [float(v) for v in text.replace(",", " ").split()]


def slot_of(scene_path):
    """The scene's first cavity: {"name", "R_WC" (3x3), "mouth_mm", "tool", "thickness_mm"},
    or None when the file has none (or cannot be read)."""
    path = scene_path if os.path.isabs(scene_path) else os.path.join(paths.ROOT, scene_path)
    try:
        secs = ini.load(path)
    except (OSError, ini.IniError):
        return None
    cav = next((s for n, s in secs.items() if n.startswith("cavity.")), None)
    if cav is None:
        return None
    tool = ini.get_str(cav, "tool", "tool")
    plate = secs.get(f"object.{tool}")
    return {"name": cav.name[len("cavity."):], "tool": tool,
            "R_WC": _rpy_matrix(_numbers(cav, "rpy_deg", "0, 0, 0")),
            "mouth_mm": np.array(_numbers(cav, "mouth_mm")),
            "thickness_mm": float(ini.get_str(plate, "thickness_mm", "0")) if plate else 0.0}


def score(truth, slot):
    """{"final": {lateral_error_mm, angle_error_deg, inserted}, "disk": {the parts}} from a
    sim_truth_t, or None without the disk's corners in it."""
    pts = dict(zip(truth.point_names, truth.points_mm))
    bl, br, tl = (pts.get(f"{slot['tool']}.{c}") for c in ("bl", "br", "tl"))
    if bl is None or br is None or tl is None:
        return None
    bl, br, tl = np.array(bl), np.array(br), np.array(tl)
    e = (br - bl) / np.linalg.norm(br - bl)          # the leading edge, bl -> br
    n = np.cross(br - bl, tl - bl)                   # the front face's normal (plate x)
    n /= np.linalg.norm(n)
    mid = (bl + br) / 2 - n * slot["thickness_mm"] / 2
    R = slot["R_WC"]
    m_C = R.T @ (mid - slot["mouth_mm"])
    D = np.column_stack([n, e, np.cross(n, e)])      # the disk's axes as C's should be
    angle = geom.rotation_angle_deg(D, R)
    edge_deg = math.degrees(math.acos(min(1.0, abs(float(e @ R[:, 1])))))
    jammed = bool(getattr(truth, "tool_jammed", False))
    depth = -float(m_C[2])
    return {"final": {"lateral_error_mm": round(math.hypot(m_C[0], m_C[1]), 3),
                      "angle_error_deg": round(angle, 3),
                      "inserted": (not jammed) and depth >= INSERTED_MIN_MM},
            "disk": {"slot": slot["name"], "across_mm": round(float(m_C[0]), 3),
                     "along_mm": round(float(m_C[1]), 3), "depth_mm": round(depth, 3),
                     "edge_angle_deg": round(edge_deg, 3), "jammed": jammed,
                     "jam_wall": getattr(truth, "tool_jam_wall", "") if jammed else ""}}


def final(truth, scene_path, span_utime=None):
    """The demo's hook: score() of the last SIM_TRUTH in the task's scene, with the task's time
    ("disk": "seconds", from the (first, last) STATUS utime of its span), or None when the
    scene has no slot (another task) or there is no truth."""
    slot = slot_of(scene_path) if scene_path else None
    out = score(truth, slot) if slot is not None and truth is not None else None
    if out is not None and span_utime:
        out["disk"]["seconds"] = round((span_utime[1] - span_utime[0]) / 1e6, 2)
    return out
