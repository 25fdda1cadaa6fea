"""Where things are: the repo, the build tree, the generated Python types, the types jar."""
import os
import sys

ROOT = os.environ.get("HANDEYE_ROOT") or os.path.abspath(
    os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("HANDEYE_BUILD") or os.path.join(ROOT, "build")
BIN = os.path.join(BUILD, "bin")
TYPES_PY = os.path.join(BUILD, "lcmtypes", "python")
TYPES_JAR = os.path.join(BUILD, "share", "java", "handeye_lcmtypes.jar")
LCM_JAR = "/usr/share/java/lcm.jar"
JCHART_JAR = "/usr/share/java/jchart2d.jar"
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
DEFAULT_CAMERAS = os.path.join(ROOT, "config", "cameras.ini")


def use_types():
    """Makes the generated 'handeye' Python package importable; fails clearly if not built."""
    if not os.path.isdir(os.path.join(TYPES_PY, "handeye")):
        sys.exit(f"handeye: generated Python types not found in {TYPES_PY}: run 'make' first")
    if TYPES_PY not in sys.path:
        sys.path.insert(0, TYPES_PY)
