#!/usr/bin/env python3
"""The multicast-route check of FIELD-NOTES in a fresh network namespace (unshare -n: lo down,
no route at all): as root the supervisor adds the route and the stub comes up; without root it
refuses with a message that says what to run when it cannot add it (no CAP_NET_ADMIN).
Port 7789 (inside private namespaces)."""
import subprocess
import unittest

import helpers as H

PORT = 7789


class Netns(unittest.TestCase):
    def config(self, d, rbs=4194304):
        """A one-process config (the handeyed stub) with recv_buf_size = rbs."""
        procs = [("handeyed", {"command": "{bin}/handeyed", "args": "--lcm-url {lcm_url}",
                               "images": "true"})]
        cfg = H.write_config(d, PORT, procs)
        with open(cfg) as f:
            text = f.read()
        with open(cfg, "w") as f:
            f.write(text.replace("[lcm]\n", f"[lcm]\nrecv_buf_size = {rbs}\n", 1))
        return cfg

    def test_system__root_adds_the_multicast_route_in_a_fresh_netns(self):
        d = H.tmpdir("netns")
        cfg = self.config(d)
        r = subprocess.run(["unshare", "-n", "--", H.HANDEYE, "up", "--config", cfg,
                            "--run-dir", d, "--headless", "--duration", "2"],
                           capture_output=True, text=True, env=H.env(), timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("added the multicast route 224.0.0.0/4 dev lo", r.stdout)
        self.assertIn("handeyed pid", r.stdout)
        self.assertRegex(r.stdout, r"handeyed pid \d+ ready")
        st = H.status(d)
        self.assertEqual(H.proc(st, "handeyed")["restarts"], 0)
        self.assertEqual(H.proc(st, "handeyed")["last_exit"], "exit 0")

    def test_system__no_route_and_no_right_to_add_it_is_a_clear_error(self):
        # root, but without CAP_NET_ADMIN: the route cannot be added
        d = H.tmpdir("netns-nocap")
        cfg = self.config(d, rbs=0)       # no rmem_max check: it would need CAP_NET_ADMIN too
        r = subprocess.run(["unshare", "-n", "--", "setpriv", "--bounding-set=-net_admin",
                            H.HANDEYE, "up", "--config", cfg, "--run-dir", d, "--headless"],
                           capture_output=True, text=True, env=H.env(), timeout=60)
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("host check failed: no route for the LCM multicast group 239.255.76.67",
                      r.stdout)
        self.assertIn("'ip route add 224.0.0.0/4 dev lo'", r.stdout)
        self.assertIn("Operation not permitted", r.stdout)
        self.assertIsNone(H.status(d), "nothing was started")


if __name__ == "__main__":
    unittest.main(verbosity=2)
