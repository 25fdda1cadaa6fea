"""LCM channel names (DESIGN.md 2) for the Python tools: the same names as the C header
common/include/he/channels.h (test_system_config checks that they agree). A system's channel
prefix goes in front: channels.name(IMAGES, prefix)."""

IMAGES = "HANDEYE_IMAGES"                    # handeye.stereo_image_t
FEATURES = "HANDEYE_FEATURES"                # handeye.features_t
TWIST = "HANDEYE_TWIST"                      # handeye.twist_t
ARM_STATE = "HANDEYE_ARM_STATE"              # handeye.arm_state_t
SKILL = "HANDEYE_SKILL"                      # handeye.skill_request_t
STATUS = "HANDEYE_STATUS"                    # handeye.status_t
HEARTBEAT = "HANDEYE_HEARTBEAT"              # handeye.heartbeat_t
SIM_TRUTH = "HANDEYE_SIM_TRUTH"              # handeye.sim_truth_t
SIM_CONTROL = "HANDEYE_SIM_CONTROL"          # handeye.sim_control_t
TRACKER_COMMAND = "HANDEYE_TRACKER_COMMAND"  # handeye.tracker_command_t
ACK = "HANDEYE_ACK"                          # handeye.ack_t

ALL = (IMAGES, FEATURES, TWIST, ARM_STATE, SKILL, STATUS, HEARTBEAT, SIM_TRUTH, SIM_CONTROL,
       TRACKER_COMMAND, ACK)

# The process names that answer commands on ACK (ack_t.process), by the channel they take.
RECEIVER = {SKILL: "handeyed", TRACKER_COMMAND: "handeye-tracker", SIM_CONTROL: "handeye-plant"}


def name(base, prefix=""):
    """prefix + base (he_channel_name)."""
    return (prefix or "") + base
