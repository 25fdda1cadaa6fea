"""tools/handeye spy: lcm-spy with the project's types jar.

Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 17 refuses, so lcm.spy.Spy is run directly
with lcm.jar, jchart2d.jar (the channel viewers need it) and the types jar on the class path.
"""
import argparse
import os
import shutil
import sys

from hetools import paths


def command(lcm_url=None):
    """The argv that starts lcm-spy, and the environment for it."""
    for jar in (paths.LCM_JAR, paths.JCHART_JAR):
        if not os.path.exists(jar):
            sys.exit(f"handeye spy: {jar} is missing: run 'tools/deps'")
    if not os.path.exists(paths.TYPES_JAR):
        sys.exit(f"handeye spy: {paths.TYPES_JAR} is missing: run 'make' first")
    java = shutil.which("java")
    if not java:
        sys.exit("handeye spy: no 'java' on PATH: run 'tools/deps'")
    cp = ":".join([paths.LCM_JAR, paths.JCHART_JAR, paths.TYPES_JAR])
    env = dict(os.environ)
    env["CLASSPATH"] = cp
    argv = [java, "-cp", cp, "lcm.spy.Spy"]
    if lcm_url:
        argv += ["--lcm-url=" + lcm_url]
    return argv, env


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye spy", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", paths.DEFAULT_LCM_URL),
                    help="LCM URL to watch (default: $LCM_DEFAULT_URL or %(default)s)")
    a = ap.parse_args(argv)
    cmd, env = command(a.lcm_url)
    os.execvpe(cmd[0], cmd, env)
