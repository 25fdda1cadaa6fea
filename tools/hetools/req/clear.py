"""tools/handeye clear: see hetools.req.command_main."""
from hetools.req import command_main


def main(argv):
    return command_main("clear", argv)
