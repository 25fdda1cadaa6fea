"""tools/handeye gamma: see hetools.req.SKILLS."""
from hetools.req import skill_main


def main(argv):
    return skill_main("gamma", argv)
