"""tools/handeye align: see hetools.req.SKILLS."""
from hetools.req import skill_main


def main(argv):
    return skill_main("align", argv)
