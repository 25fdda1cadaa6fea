"""LCM channel names and their message types for the Python tools, read from lcmtypes/channels.txt:
the one list, from which CMake generates the C names of common/include/he/channels.h
(test_system_names checks that C and Python agree). channels.IMAGES == "HANDEYE_IMAGES", one
name per line of the list; TYPE[IMAGES] == "stereo_image_t" (handeye.stereo_image_t). A
system's channel prefix goes in front: channels.name(IMAGES, prefix)."""
import os
import re

from hetools import paths

LIST = os.path.join(paths.ROOT, "lcmtypes", "channels.txt")
_LINE = re.compile(r"^([A-Z_]+)\s+([A-Z_]+)\s+([a-z0-9_]+)\s+([a-z-]+|-)\s*$")


def read(path=LIST):
    """The list's channels as (NAME, channel, type, ACK-from or None), in file order. Raises
    ValueError naming the file and line of a line that is not NAME CHANNEL TYPE ACK-FROM."""
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip() or line.startswith("#"):
                continue
            m = _LINE.match(line)
            if not m:
                raise ValueError(f"{path}:{n}: expected NAME CHANNEL TYPE ACK-FROM: {line.strip()}")
            rows.append((m[1], m[2], m[3], None if m[4] == "-" else m[4]))
    return rows


_ROWS = read()
globals().update({nm: ch for nm, ch, _, _ in _ROWS})   # IMAGES = "HANDEYE_IMAGES", ...

ALL = tuple(ch for _, ch, _, _ in _ROWS)
# The message type of each channel: the name of its class in the generated 'handeye' package.
TYPE = {ch: t for _, ch, t, _ in _ROWS}
# The process names that answer commands on ACK (ack_t.process), by the channel they take.
RECEIVER = {ch: r for _, ch, _, r in _ROWS if r}


def name(base, prefix=""):
    """prefix + base (he_channel_name)."""
    return (prefix or "") + base


def message_type(channel, prefix=""):
    """The generated class of a channel's messages (handeye.stereo_image_t for IMAGES), by its
    name with or without prefix. KeyError for a channel not in the list."""
    from hetools import lcmutil
    base = channel[len(prefix):] if prefix and channel.startswith(prefix) else channel
    return getattr(lcmutil.types(), TYPE[base])
