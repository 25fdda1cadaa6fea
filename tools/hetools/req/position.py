"""tools/handeye position: see hetools.req.SKILLS."""
from hetools.req import skill_main


def main(argv):
    return skill_main("position", argv)
