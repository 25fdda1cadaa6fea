"""tools/handeye spy: lcm-spy with the project's types jar.

Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 17 refuses, so lcm.spy.Spy is run directly
with lcm.jar, jchart2d.jar (the channel viewers need it) and the types jar on the class path
(lcm-spy finds types through the class path and prints 'Found N LCM types' at start).

Images: Java's LCM cannot ask for a larger socket receive buffer, so lcm-spy sees a stereo image
(~600 KB at 640x480) only if net.core.rmem_default is large enough; as root:
  sysctl -w net.core.rmem_max=8388608 net.core.rmem_default=8388608

--probe SECONDS runs the same lcm-spy (same JVM, its own subscriber and type database) with
SpyProbe.java beside this file, which reports per channel what lcm-spy received and decoded
(lcm-spy prints nothing when it decodes) and exits 0 once --expect channels were decoded.
Needs an X display either way (DISPLAY; tests use Xvfb).
"""
import argparse
import os
import shutil
import sys

from hetools import paths

PROBE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "SpyProbe.java")
IMAGE_RMEM = 2 * 1024 * 1024


def classpath():
    for jar in (paths.LCM_JAR, paths.JCHART_JAR):
        if not os.path.exists(jar):
            sys.exit(f"handeye spy: {jar} is missing: run 'tools/deps'")
    if not os.path.exists(paths.TYPES_JAR):
        sys.exit(f"handeye spy: {paths.TYPES_JAR} is missing: run 'make' first")
    return ":".join([paths.LCM_JAR, paths.JCHART_JAR, paths.TYPES_JAR])


def command(lcm_url=None):
    """The argv that starts lcm-spy, and the environment for it."""
    cp = classpath()
    java = shutil.which("java")
    if not java:
        sys.exit("handeye spy: no 'java' on PATH: run 'tools/deps'")
    env = dict(os.environ)
    env["CLASSPATH"] = cp
    argv = [java, "-cp", cp, "lcm.spy.Spy"]
    if lcm_url:
        argv += ["--lcm-url=" + lcm_url]
    return argv, env


def warn_rmem():
    try:
        with open("/proc/sys/net/core/rmem_default") as f:
            rmem = int(f.read())
    except OSError:
        return
    if rmem < IMAGE_RMEM:
        print(f"handeye spy: note: net.core.rmem_default is {rmem} bytes: lcm-spy (Java) will miss "
              "stereo images; as root: sysctl -w net.core.rmem_max=8388608 "
              "net.core.rmem_default=8388608", file=sys.stderr)


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye spy", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", paths.DEFAULT_LCM_URL),
                    help="LCM URL to watch (default: $LCM_DEFAULT_URL or %(default)s)")
    ap.add_argument("--probe", type=float, metavar="SECONDS",
                    help="headless check: report what lcm-spy decoded, give up after SECONDS")
    ap.add_argument("--expect", type=int, default=0, metavar="N",
                    help="with --probe: succeed once N channels were decoded (default: any)")
    a = ap.parse_args(argv)
    if not os.environ.get("DISPLAY"):
        print("handeye spy: no DISPLAY: lcm-spy needs an X server (headless: xvfb-run -a "
              "tools/handeye spy ...)", file=sys.stderr)
        return 2
    warn_rmem()
    cmd, env = command(a.lcm_url)
    if a.probe is None:
        os.execvpe(cmd[0], cmd, env)
    if a.probe <= 0 or a.expect < 0:
        ap.error("--probe needs SECONDS > 0 and --expect N >= 0")
    probe = [cmd[0], "-cp", env["CLASSPATH"], PROBE, a.lcm_url, str(a.probe), str(a.expect)]
    # exec, so that whoever started us can stop the JVM by our pid
    os.execvpe(probe[0], probe, env)
