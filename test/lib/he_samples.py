"""One valid message of every top-level handeye type, with its channel (for integration tests).

samples(prefix="") -> list of (channel, message object); each message passes he_validate_<type>.
channels() -> {base name: channel string} of hetools.channels (lcmtypes/channels.txt, the list
the C names are generated from), so the tests use the same names as the C code. Needs the
generated Python types (hetools.paths.use_types).
"""
import os
import sys
import time

ROOT = os.environ.get("HANDEYE_ROOT") or os.path.abspath(
    os.path.join(os.path.dirname(__file__), "..", ".."))


def channels():
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    from hetools import channels as hc
    return {nm: ch for nm, ch, _, _ in hc.read()}


def samples(prefix=""):
    import handeye  # generated; the caller makes it importable
    now = int(time.time() * 1e6)
    ch = {k: prefix + v for k, v in channels().items()}
    out = []

    m = handeye.stereo_image_t()
    m.utime, m.seq, m.source = now, 1, "he_samples"
    for i, im in enumerate(m.images):
        im.camera, im.width, im.height, im.stride = i, 8, 6, 10
        im.pixelformat = handeye.camera_image_t.FORMAT_GRAY8
        im.size = im.stride * im.height
        im.data = bytes((k * 3 + i) & 0xFF for k in range(im.size))
    out.append((ch["IMAGES"], m))

    m = handeye.features_t()
    m.utime, m.seq, m.process_us = now, 1, 500
    for i, name in enumerate(["target.tl", "target.top"]):
        f = handeye.feature_t()
        f.name, f.kind = name, i
        f.status = [handeye.feature_t.STATUS_OK] * 2
        f.u_px, f.v_px = [300.5, 310.25], [200.0, 201.5]
        f.nx, f.ny, f.d_px, f.sigma_px = [0.0, 0.0], [1.0, 1.0], [200.0, 201.5], [0.05, 0.05]
        m.features.append(f)
    m.nfeatures = len(m.features)
    out.append((ch["FEATURES"], m))

    m = handeye.twist_t()
    m.utime, m.seq, m.image_utime = now, 1, now - 50000
    m.mode = handeye.twist_t.MODE_DYNAMIC
    m.v_mmps, m.w_radps, m.a_mm, m.granularity_s = [1.0, 2.0, 3.0], [0.0, 0.0, 0.01], [350.0, 0.0, 170.0], 0.3
    out.append((ch["TWIST"], m))

    m = handeye.arm_state_t()
    m.utime, m.seq, m.njoints = now, 1, 6
    m.q_rad, m.qd_radps = [0.1 * i for i in range(6)], [0.0] * 6
    m.tool_p_mm, m.tool_q = [400.0, 0.0, 300.0], [1.0, 0.0, 0.0, 0.0]
    m.mode, m.state = handeye.twist_t.MODE_DYNAMIC, handeye.arm_state_t.STATE_MOVING
    m.twists_accepted = 10
    out.append((ch["ARM_STATE"], m))

    m = handeye.skill_request_t()
    m.utime, m.id, m.sender, m.seq = now, 1, "he_samples", 1
    m.command, m.skill = handeye.skill_request_t.CMD_SKILL, handeye.skill_request_t.SKILL_POSITION
    m.p, m.s = "target.tl", "tool.bl"
    m.k1, m.tolerance_px, m.dwell_s, m.timeout_s = 0.5, 0.5, 1.0, 30.0
    out.append((ch["SKILL"], m))

    m = handeye.status_t()
    m.utime, m.seq, m.request_id = now, 1, 1
    m.state, m.skill, m.step = handeye.status_t.STATE_RUNNING, handeye.skill_request_t.SKILL_POSITION, -1
    m.nerror, m.error = 3, [0.01, -0.02, 0.005]
    m.npoints, m.point_names, m.points_mm = 1, ["target.tl"], [[350.0, 45.0, 144.0]]
    m.nlines, m.line_names, m.line_dirs = 1, ["target.top"], [[0.0, 1.0, 0.0]]
    m.missing = "tool.bl@cam0"
    m.message = "running"
    out.append((ch["STATUS"], m))

    m = handeye.heartbeat_t()
    m.utime, m.seq, m.process, m.pid = now, 1, "he_samples", os.getpid()
    m.health, m.detail = handeye.heartbeat_t.HEALTH_OK, "ok"
    m.ncounters, m.counter_names, m.counter_values = 2, ["sent", "dropped"], [1, 0]
    out.append((ch["HEARTBEAT"], m))

    m = handeye.sim_truth_t()
    m.utime, m.seq, m.image_seq = now, 1, 1
    m.tool_p_mm, m.tool_q = [400.0, 0.0, 300.0], [1.0, 0.0, 0.0, 0.0]
    m.npoints, m.point_names, m.points_mm = 1, ["target.tl"], [[350.0, 45.0, 144.0]]
    m.nlines, m.line_names, m.line_d_mm, m.line_v = 1, ["target.top"], [[350.0, 0.0, 144.0]], [[0.0, 1.0, 0.0]]
    m.cam_c_mm = [[1000.0, 125.0, 200.0], [1000.0, -125.0, 200.0]]
    m.cam_q = [[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
    m.cam_fx_px, m.cam_fy_px = [1136.4, 727.3], [1136.4, 727.3]
    m.cam_cx_px, m.cam_cy_px = [319.5, 319.5], [239.5, 239.5]
    out.append((ch["SIM_TRUTH"], m))

    m = handeye.sim_control_t()
    m.utime, m.id, m.sender, m.seq = now, 1, "he_samples", 2
    m.command, m.camera, m.value = handeye.sim_control_t.CMD_SET_NOISE, 0, 2.0
    out.append((ch["SIM_CONTROL"], m))

    m = handeye.tracker_command_t()
    m.utime, m.id, m.sender, m.seq = now, 1, "he_samples", 3
    m.command, m.name, m.camera = handeye.tracker_command_t.CMD_INIT_CORNER, "target.tl", 0
    m.x_px, m.y_px, m.angle_rad = [300.0, 0.0], [200.0, 0.0], [0.0, 1.5708]
    out.append((ch["TRACKER_COMMAND"], m))

    m = handeye.gripper_command_t()
    m.utime, m.id, m.sender, m.seq = now, 1, "he_samples", 4
    m.command = handeye.gripper_command_t.CMD_CLOSE
    out.append((ch["GRIPPER_COMMAND"], m))

    m = handeye.ack_t()
    m.utime, m.process, m.channel = now, "he_samples", channels()["TRACKER_COMMAND"]
    m.sender, m.seq, m.result, m.message = "he_samples", 3, handeye.ack_t.RESULT_APPLIED, "ok"
    out.append((ch["ACK"], m))

    m = handeye.calibration_t()
    m.utime, m.seq, m.online = now, 1, True
    m.width, m.height = [640, 640], [480, 480]
    m.fx_px, m.fy_px = [1136.4, 727.3], [1136.4, 727.3]
    m.cx_px, m.cy_px = [319.5, 319.5], [239.5, 239.5]
    m.c_mm = [[1000.0, -125.0, 200.0], [1000.0, 125.0, 200.0]]
    m.R = [[0.0, 1.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0]] * 2
    m.rms_px, m.cond, m.window = [0.1, 0.1], [30.0, 30.0], [40, 40]
    m.event = "camera 1: switch 1"
    out.append((ch["CALIBRATION"], m))
    return out
