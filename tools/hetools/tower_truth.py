"""The corners of the blocks' and the gripper's faces that face the cameras, from the
simulator's TRUE poses (SIM_TRUTH block_p_mm / block_q, gripper_p_mm / gripper_q,
gripper_width_mm) and their sizes (the scene's [block.NAME] size_mm, config/plant.ini's
[gripper] finger_mm): for 'tools/handeye init-tracker --from-truth --scene FILE', which places
the tracker's corners where the images show them when the acquisition from images cannot (the
blocks' faces are shaded, not plates on a background: docs/tracker.md), and for its --score.
Placement and scoring only: the tracker then follows the corners in the images, and nothing on
a control path reads SIM_TRUTH.

Names, as the scene's plates are named (bl = (-y, -z), br = (+y, -z), tr = (+y, +z),
tl = (-y, +z) of the face): a block's face is its +x face (towards the cameras of
config/cameras.ini, which look back along -x), "NAME.bl" the corner at its bottom on the -y
side; the fingers' faces are their +x faces, "gl.*" the finger on G's -y side (the image's
left), "gr.*" the one on +y.
"""
import os

from hetools import geom, ini, paths, score_tower

FINGER_MM = (20.0, 8.0, 50.0)   # the built-in gripper's fingers (plant_sim/sim_blocks.h)


def finger_size(plant_sets=(), plant_ini=None):
    """[gripper] finger_mm (x across, y thickness, z length), mm, the plant runs with: a
    'gripper.finger_mm=X,Y,Z' of plant_sets (its --set settings), else its config's."""
    for kv in plant_sets:
        key, _, val = kv.partition("=")
        if key.strip() == "gripper.finger_mm":
            v = [float(x) for x in val.replace(",", " ").split()]
            if len(v) == 3:
                return tuple(v)
    path = plant_ini or os.path.join(paths.ROOT, "config", "plant.ini")
    try:
        sec = ini.load(path).get("gripper")
    except ini.IniError:
        return FINGER_MM
    if sec is None or "finger_mm" not in sec.items:
        return FINGER_MM
    v = [float(x) for x in str(sec.items["finger_mm"]).replace(",", " ").split()]
    return tuple(v) if len(v) == 3 else FINGER_MM


def _face(p, q, x, y0, y1, z0, z1):
    """{bl, br, tr, tl}: the corners (x, y, z) of a face at x, y in [y0, y1], z in [z0, z1] of
    the frame (p mm, q), in W."""
    R = geom.quat_matrix(q)
    local = {"bl": (x, y0, z0), "br": (x, y1, z0), "tr": (x, y1, z1), "tl": (x, y0, z1)}
    return {k: tuple(float(p[i] + R[i] @ v) for i in range(3)) for k, v in local.items()}


def points(truth, scene_path, plant_sets=(), plant_ini=None):
    """{"NAME.bl": (x, y, z) mm, ...} for every block of truth with a size in scene_path and,
    with a gripper, both fingers (finger_size(plant_sets, plant_ini))."""
    sizes = score_tower.scene_sizes(scene_path) if scene_path else {}
    out = {}
    for i in range(truth.nblocks):
        name = truth.block_names[i]
        if name not in sizes:
            continue
        sx, sy, sz = sizes[name]
        face = _face(truth.block_p_mm[i], truth.block_q[i], sx / 2, -sy / 2, sy / 2, 0.0, sz)
        out.update({f"{name}.{k}": v for k, v in face.items()})
    if truth.gripper_present:
        fx, fy, fz = finger_size(plant_sets, plant_ini)
        for tag, side in (("gl", -1.0), ("gr", 1.0)):
            cy = side * (truth.gripper_width_mm + fy) / 2
            face = _face(truth.gripper_p_mm, truth.gripper_q, fx / 2, cy - fy / 2, cy + fy / 2,
                         0.0, fz)
            out.update({f"{tag}.{k}": v for k, v in face.items()})
    return out
