"""Commands that arrive (DESIGN.md 2): every command a tool sends (skill_request_t,
tracker_command_t, sim_control_t) carries this tool's sender id and a sequence number; the tool
republishes the same message, with a doubling pause, until the process it addressed answers
on HANDEYE_ACK for that (sender, seq), and fails with a CommandError naming the command when no
answer comes in time. The receivers apply each command at most once and never an older one
after a newer one (common/include/he/cmdseq.h), so a copy that arrives late is harmless.

LCM messages of other subscriptions on the same lcm.LCM are handled while a command waits."""
import os
import random
import sys
import time

from hetools import channels, lcmutil


def result_name(result):
    """ack_t.RESULT_* by number, in lower case ('applied', 'refused'), from the generated type."""
    return lcmutil.const_names("ack_t", "RESULT_").get(result, f"result {result}").lower()


class CommandError(RuntimeError):
    """A command was refused, or no answer came within the timeout."""


class Commander:
    """One sender: sends commands on lc with the channel prefix and waits for their ACKs.

    copies[k] = the copies of command k it had to publish (1 = no loss); first_s, max_s: the
    first pause before a copy and its cap (doubling in between); timeout_s: the default time
    to wait for an answer."""

    def __init__(self, lc, prefix="", name="tool", timeout_s=3.0, first_s=0.05, max_s=0.4,
                 urgent_s=0.01):
        self.h = lcmutil.types()
        self.lc = lc
        self.prefix = prefix or ""
        self.sender = f"{name}:{os.getpid()}:{random.randrange(16 ** 4):04x}"[:63]
        self.seq = 0
        self.timeout_s = timeout_s
        self.first_s, self.max_s, self.urgent_s = first_s, max_s, urgent_s
        self.acks = {}              # seq -> ack_t received for this sender
        self.copies = []            # copies published per command, in order
        self.sub = lc.subscribe(channels.name(channels.ACK, self.prefix), self._on_ack)

    def close(self):
        self.lc.unsubscribe(self.sub)

    def _on_ack(self, channel, data):
        try:
            a = self.h.ack_t.decode(data)
        except Exception:
            return
        if a.sender == self.sender:
            self.acks.setdefault(a.seq, a)

    def stamp(self, msg):
        """Gives msg this sender's id and the next seq (and utime). Returns the seq."""
        self.seq += 1
        msg.sender = self.sender
        msg.seq = self.seq
        msg.utime = lcmutil.utime_now()
        return self.seq

    def send(self, channel, msg, what, timeout_s=None, process=None, urgent=False):
        """Publishes msg on channel (a base name; the prefix is added) until its ACK comes.
        Returns the ack_t (result applied, duplicate or superseded); raises CommandError when
        it is refused or unanswered after timeout_s. urgent (STOP): no backoff, a copy every
        urgent_s (10 ms), so that it lands within urgent_s of a link coming back, before the
        first frame after it can move the arm."""
        return self.send_all([(channel, msg, what)], timeout_s, process, urgent)[0]

    def send_all(self, items, timeout_s=None, process=None, urgent=False):
        """Several commands at once [(channel, msg, what)...]: all are published, then each is
        republished until answered. Returns their ack_t in order; raises CommandError naming
        the first one refused or unanswered."""
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        first, cap = (self.urgent_s, self.urgent_s) if urgent else (self.first_s, self.max_s)
        todo = []
        for ch, msg, what in items:
            seq = self.stamp(msg)
            todo.append({"ch": channels.name(ch, self.prefix), "data": msg.encode(), "seq": seq,
                         "what": what, "proc": process or channels.RECEIVER.get(ch),
                         "copies": 0, "next": 0.0, "pause": first})
        t0 = time.monotonic()
        while True:
            now = time.monotonic()
            open_ = [t for t in todo if self._answer(t) is None]
            if not open_:
                break
            if now - t0 > timeout_s:
                t = open_[0]
                self._record(todo)
                raise CommandError(f"{t['what']}: no answer from {t['proc'] or 'the receiver'} "
                                   f"on {t['ch']} within {timeout_s:g} s ({t['copies']} copies "
                                   f"sent, sender {self.sender} seq {t['seq']})")
            for t in open_:
                if now >= t["next"]:
                    self.lc.publish(t["ch"], t["data"])
                    t["copies"] += 1
                    t["next"] = now + t["pause"]
                    t["pause"] = min(2 * t["pause"], cap)
            wait = min(t["next"] for t in open_) - time.monotonic()
            self.lc.handle_timeout(max(1, int(wait * 1000) + 1))
        self._record(todo)
        out = []
        for t in todo:
            a = self._answer(t)
            if a.result == self.h.ack_t.RESULT_REFUSED:
                raise CommandError(f"{t['what']}: refused by {a.process}: {a.message}")
            out.append(a)
        return out

    def _answer(self, t):
        a = self.acks.get(t["seq"])
        if a is None or (t["proc"] and a.process != t["proc"]):
            return None
        return a

    def _record(self, todo):
        self.copies.extend(t["copies"] for t in todo)

    def retries(self):
        """Copies beyond the first, over every command sent so far."""
        return sum(max(0, c - 1) for c in self.copies)


def send_one(a, channel, msg, what, tool):
    """One command of a one-shot tool ('handeye-<tool>'): msg on channel (a base name) on the bus
    and prefix of the parsed arguments a (--lcm-url, --prefix; default the running system's),
    until its ACK. Returns (exit code, ack_t or None, url, prefix): 0 answered, 1 refused,
    3 unanswered (the reason printed to stderr)."""
    from hetools import rundir
    url = rundir.lcm_url(a.lcm_url)
    prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    cm = Commander(lcmutil.connect(url), prefix, name=f"handeye-{tool}")
    try:
        return 0, cm.send(channel, msg, what), url, prefix
    except CommandError as e:
        print(f"handeye {tool}: {e}", file=sys.stderr)
        return (3 if "no answer" in str(e) else 1), None, url, prefix
