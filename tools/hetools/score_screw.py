"""The screwdriver on the screw (config/tasks/screwdriver.task, config/scenes/screwdriver.ini)
scored from SIM_TRUTH: how far the screwdriver's tip is from the screw's axis, the angle between
the two axes, and whether the tip is on the screw's head.

The true geometry, from the scene's named corners (front faces, W, mm):
  the screw's axis     the line through the middles of the shaft's bottom edge (screw.bl,
                       screw.br) and top edge (screw.tl, screw.tr);
  the head             the middle of the head's top edge (head.tl, head.tr);
  the screwdriver      its axis through the middles of its bottom edge, the tip (tool.bl,
                       tool.br), and top edge (tool.tl, tool.tr).

final(truth) -> {"lateral_error_mm": the tip's distance from the screw's axis,
                 "angle_error_deg": the angle between the axes,
                 "tip_to_head_mm": the tip's distance from the head,
                 "inserted": the tip within INSERTED_MM of the head}
(the demo's summary "final"), or None for a scene without a screw. SIM_TRUTH is for scoring
only: nothing on a control path reads it."""
import math

INSERTED_MM = 1.0       # the tip at the screw's head within this
LATERAL_MM = 1.0        # targets: the tip on the screw's axis within 1 mm ...
ANGLE_DEG = 1.0         # ... and the axes within 1 degree

NEEDED = ("screw.bl", "screw.br", "screw.tl", "screw.tr", "head.tl", "head.tr",
          "tool.bl", "tool.br", "tool.tl", "tool.tr")


def _mid(p, a, b):
    return [0.5 * (x + y) for x, y in zip(p[a], p[b])]


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _norm(a):
    return math.sqrt(sum(x * x for x in a))


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def points(truth):
    """{name: [x, y, z]} of a decoded sim_truth_t's named points, W, mm."""
    return {truth.point_names[i]: list(truth.points_mm[i]) for i in range(truth.npoints)}


def score(p):
    """The scores of the named points p ({name: W mm}), or None when one of NEEDED is missing."""
    if any(n not in p for n in NEEDED):
        return None
    s0, s1 = _mid(p, "screw.bl", "screw.br"), _mid(p, "screw.tl", "screw.tr")
    tip, top = _mid(p, "tool.bl", "tool.br"), _mid(p, "tool.tl", "tool.tr")
    head = _mid(p, "head.tl", "head.tr")
    a, b = _sub(s1, s0), _sub(top, tip)
    a = [x / _norm(a) for x in a]
    b = [x / _norm(b) for x in b]
    r = _sub(tip, s0)
    along = _dot(r, a)
    lateral = _norm([x - along * y for x, y in zip(r, a)])
    angle = math.degrees(math.acos(max(-1.0, min(1.0, _dot(a, b)))))
    to_head = _norm(_sub(tip, head))
    return {"lateral_error_mm": round(lateral, 3), "angle_error_deg": round(angle, 3),
            "tip_to_head_mm": round(to_head, 3), "inserted": to_head <= INSERTED_MM}


def final(truth):
    """score() of a decoded sim_truth_t (None: no truth, or a scene without a screw)."""
    return None if truth is None else score(points(truth))


def describe(f):
    """One line for the demo's log."""
    ok = f["lateral_error_mm"] <= LATERAL_MM and f["angle_error_deg"] <= ANGLE_DEG
    return (f"screwdriver: tip {f['lateral_error_mm']:.3f} mm from the screw's axis, axes "
            f"{f['angle_error_deg']:.3f} deg apart ({'within' if ok else 'NOT within'} "
            f"{LATERAL_MM:g} mm / {ANGLE_DEG:g} deg), tip {f['tip_to_head_mm']:.3f} mm from the "
            f"head: {'inserted' if f['inserted'] else 'NOT inserted'}")
