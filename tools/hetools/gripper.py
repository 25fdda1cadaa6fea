"""tools/handeye gripper open|close: command the tool's gripper (HANDEYE_GRIPPER_COMMAND).

  gripper close    drive the fingers together (until they squeeze a block, or shut)
  gripper open     drive them fully open

The plant answers on HANDEYE_ACK: applied, or refused when its tool has no gripper ([sim]
gripper = none, the shipped lab). The gripper's state is in HANDEYE_ARM_STATE (gripper_*).
"""
import argparse

from hetools import channels, command, lcmutil, req


def build(h, what, rid=None):
    """The gripper_command_t for what ('open' or 'close')."""
    C = h.gripper_command_t
    m = C()
    m.utime = lcmutil.utime_now()
    m.id = rid or lcmutil.new_request_id()
    m.command = C.CMD_CLOSE if what == "close" else C.CMD_OPEN
    return m


def parser():
    ap = argparse.ArgumentParser(prog="tools/handeye gripper", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("open", "close"))
    ap.add_argument("--id", type=req._id, help="request id (default: a fresh one)")
    req.add_bus_args(ap)
    return ap


def main(argv):
    a = parser().parse_args(argv)
    m = build(lcmutil.types(), a.what, a.id)
    rc, ack, url, prefix = command.send_one(a, channels.GRIPPER_COMMAND, m, f"gripper {a.what}",
                                            "gripper")
    if rc:
        return rc
    print(f"gripper {a.what}: gripper_command_t id {m.id} {command.result_name(ack.result)} by "
          f"{ack.process} on {prefix}HANDEYE_GRIPPER_COMMAND ({url})")
    return 0
