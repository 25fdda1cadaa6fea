"""One source for names: the channel list (lcmtypes/channels.txt) as C and Python see it, the
names of the generated types' constants, the tools' package (tools/pyproject.toml) and its
installation by tools/deps."""
import os
import re
import subprocess
import tempfile
import tomllib
import unittest

import helpers as H
from hetools import channels, command, lcmutil

DUMP = os.path.join(H.BUILD, "test", "channels_dump")


class Channels(unittest.TestCase):
    def c_side(self):
        out = subprocess.run([DUMP], capture_output=True, text=True, timeout=10, check=True).stdout
        return [tuple(line.split()) for line in out.splitlines()]

    def test_names__c_and_python_agree(self):
        """The generated C header and hetools.channels name the same channels, in the same
        order, with the same message types; each type's fingerprint in C equals the generated
        Python type's, so a name cannot point at different types in the two languages."""
        c = self.c_side()
        py = channels.read()
        self.assertEqual([(nm, ch, t) for nm, ch, t, _ in c], [(nm, ch, t) for nm, ch, t, _ in py])
        self.assertEqual(len(c), 13)
        h = lcmutil.types()
        for nm, ch, t, fp in c:
            self.assertEqual(getattr(channels, nm), ch)
            self.assertEqual(channels.TYPE[ch], t)
            self.assertIs(channels.message_type(ch), getattr(h, t))
            self.assertEqual(getattr(h, t)._get_packed_fingerprint().hex(), fp, ch)
        self.assertEqual(channels.ALL, tuple(ch for _, ch, _, _ in c))

    def test_names__receivers_are_the_command_channels(self):
        self.assertEqual(channels.RECEIVER, {channels.SKILL: "handeyed",
                                             channels.SIM_CONTROL: "handeye-plant",
                                             channels.TRACKER_COMMAND: "handeye-tracker",
                                             channels.GRIPPER_COMMAND: "handeye-plant"})

    def test_names__prefix_and_lookup(self):
        self.assertEqual(channels.name(channels.TWIST, "LAB2_"), "LAB2_" + channels.TWIST)
        self.assertEqual(channels.name(channels.TWIST), channels.TWIST)
        self.assertIs(channels.message_type("LAB2_HANDEYE_ACK", "LAB2_"), lcmutil.types().ack_t)
        with self.assertRaises(KeyError):
            channels.message_type("HANDEYE_NOPE")

    def test_names__a_bad_list_line_is_named(self):
        with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
            f.write("# comment\nTWIST HANDEYE_TWIST twist_t -\nTWIST HANDEYE_TWIST\n")
        try:
            with self.assertRaisesRegex(ValueError, re.escape(f.name) + r":3: expected NAME"):
                channels.read(f.name)
        finally:
            os.unlink(f.name)

    def test_names__no_channel_literal_in_python(self):
        """Every Python file of tools/ and test/ names channels through hetools.channels."""
        lit = re.compile(r"[\"'](%s)[\"']" % "|".join(channels.ALL))
        bad = []
        for top in ("tools", "test"):
            for d, dirs, files in os.walk(os.path.join(H.ROOT, top)):
                dirs[:] = [x for x in dirs if x not in ("data", "__pycache__")]
                for fn in files:
                    p = os.path.join(d, fn)
                    if not fn.endswith(".py") or p.endswith(os.path.join("hetools", "channels.py")):
                        continue
                    with open(p) as f:
                        bad += [f"{p}:{i}" for i, line in enumerate(f, 1) if lit.search(line)]
        self.assertEqual(bad, [])


class ConstantNames(unittest.TestCase):
    def test_names__ack_results_from_the_generated_type(self):
        a = lcmutil.types().ack_t
        self.assertEqual([command.result_name(r) for r in (a.RESULT_APPLIED, a.RESULT_DUPLICATE,
                                                           a.RESULT_SUPERSEDED, a.RESULT_REFUSED)],
                         ["applied", "duplicate", "superseded", "refused"])
        self.assertEqual(command.result_name(99), "result 99")

    def test_names__status_states_and_faults(self):
        st = lcmutil.types().status_t
        self.assertEqual(lcmutil.state_name(st.STATE_RUNNING), "RUNNING")
        self.assertEqual(lcmutil.fault_name(st.FAULT_STALE_FEATURES), "stale features")
        self.assertEqual(lcmutil.fault_name(0), "")
        self.assertEqual(lcmutil.state_name(99), "state 99")


class Packaging(unittest.TestCase):
    def test_names__requirements_in_pyproject_only(self):
        with open(os.path.join(H.ROOT, "tools", "pyproject.toml"), "rb") as f:
            proj = tomllib.load(f)["project"]
        self.assertEqual(proj["name"], "handeye-tools")
        self.assertEqual(sorted(proj["dependencies"]), ["lcm", "matplotlib", "numpy"])
        with open(os.path.join(H.ROOT, "tools", "deps")) as f:
            deps = f.read()
        self.assertIn('-e "$root/tools"', deps)
        self.assertNotRegex(deps, r"pip\S* install[^\n]*\b(lcm|numpy|matplotlib)\b")

    def test_names__the_venv_has_this_checkouts_package(self):
        """Without PYTHONPATH (-I) and outside the checkout, the venv imports hetools from this
        checkout (the editable install of tools/deps)."""
        r = subprocess.run([H.PY, "-I", "-c", "import hetools, lcm, numpy, matplotlib; "
                            "print(hetools.__file__)"], capture_output=True, text=True,
                           cwd=tempfile.gettempdir(), timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(os.path.realpath(r.stdout.strip()),
                         os.path.realpath(os.path.join(H.ROOT, "tools", "hetools", "__init__.py")))

    def test_names__no_inih(self):
        """The INI reader is the project's own (common/src/config.c, hetools/ini.py)."""
        files = [os.path.join(H.ROOT, "tools", "deps"), os.path.join(H.ROOT, "tools", "hetools", "ini.py")]
        for d, dirs, fs in os.walk(H.ROOT):
            dirs[:] = [x for x in dirs if not x.startswith((".", "build"))]
            files += [os.path.join(d, f) for f in fs
                      if f == "CMakeLists.txt" or f.endswith((".cmake", ".md"))]
        for p in files:
            with open(p) as f:
                self.assertNotRegex(f.read(), r"(?i)\binih\b|configparser", p)


if __name__ == "__main__":
    unittest.main(verbosity=2)
