"""tools/handeye record-video: record HANDEYE_IMAGES as two folders of PNGs and a frames file.

Writes every stereo pair losslessly, in the order received:

    DIR/cam0/NNNNNN.png    camera 0's image of pair NNNNNN (from 000000), PNG grey 8-bit
    DIR/cam1/NNNNNN.png    camera 1's
    DIR/frames.txt         one line per pair, in the same order: "seq utime" (the stereo_image_t's
                           seq and capture time, us since the epoch)

which the tracker reads back with `[tracker] source = video`, video0 = DIR/cam0, video1 =
DIR/cam1: each pair then carries its recorded seq and capture time (docs/tracker.md). A pair
is written (both PNGs, then its line) before the next is, so an interrupted recording stays
consistent. Pairs that are not GRAY8, not cameras 0 and 1 in order, of a bad size, or not
numbered after the last one are rejected (counted, each reason said once).

Default URL: the running supervisor's images URL (else config/system.ini's), with
recv_buf_size. Stops after --frames N pairs, after --duration S seconds of capture time from
the first pair, or on Ctrl-C / SIGTERM. Then it reports the pairs written, the pairs lost (seq
gaps: numbered by the source but never written) and the pairs rejected; exit 0. Exit 1: no
images within --timeout, images stopping for --timeout, DIR not writable or holding a
recording (without --force), nothing recorded.
"""
import argparse
import glob
import os
import queue
import select
import signal
import struct
import sys
import threading
import time
import zlib

from hetools import channels, lcmutil, rundir

FRAMES_FILE = "frames.txt"
CAMS = ("cam0", "cam1")
MAX_FRAMES = 1000000       # NNNNNN: names sort as the pairs were taken
QUEUE_FRAMES = 100         # pairs received but not yet written (~60 MB at 640x480)
ZLIB_LEVEL = 1             # the fastest level: higher ones shrink the files little for several times the time


class RecordError(Exception):
    pass


def log(text, err=False):
    print(f"record-video: {text}", file=sys.stderr if err else sys.stdout, flush=True)


def png_gray8(width, height, stride, data, level=ZLIB_LEVEL):
    """A PNG file (bytes) of a GRAY8 image: row-major, `stride` bytes per row, row 0 at the top.
    Colour type 0 (grey), bit depth 8, no interlace, filter 0 on every row."""
    rows = memoryview(data)
    raw = bytearray()
    for r in range(height):
        raw += b"\x00"
        raw += rows[r * stride:r * stride + width]

    def chunk(tag, body):
        return (struct.pack(">I", len(body)) + tag + body +
                struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" +
            chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(bytes(raw), level)) + chunk(b"IEND", b""))


def write_atomic(path, data):
    """Writes path through a temporary name (not an image name: the tracker never reads it)."""
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def frame_problem(m, gray8):
    """Why a decoded stereo_image_t cannot be written, or ''."""
    if len(m.images) != 2:
        return f"{len(m.images)} images"
    for k, im in enumerate(m.images):
        if im.camera != k:
            return f"images[{k}] is from camera {im.camera}"
        if im.pixelformat != gray8:
            return f"camera {k}: pixel format {im.pixelformat} is not GRAY8"
        if not (0 < im.width <= 4096 and 0 < im.height <= 4096 and im.stride >= im.width):
            return f"camera {k}: bad geometry {im.width}x{im.height} stride {im.stride}"
        if im.size != im.stride * im.height or len(im.data) != im.size:
            return f"camera {k}: {len(im.data)} bytes for {im.height} rows of stride {im.stride}"
    return ""


def prepare(out, force):
    """Creates DIR/cam0, DIR/cam1 and opens DIR/frames.txt for writing. Raises RecordError."""
    try:
        for cam in CAMS:
            os.makedirs(os.path.join(out, cam), exist_ok=True)
    except OSError as e:
        raise RecordError(f"cannot create {e.filename or out}: {e.strerror}") from None
    frames = os.path.join(out, FRAMES_FILE)
    old = [p for cam in CAMS for p in glob.glob(os.path.join(out, cam, "*.png*"))]
    if (old or os.path.exists(frames)) and not force:
        raise RecordError(f"{out} already holds a recording ({FRAMES_FILE} or images in "
                          f"{'/, '.join(CAMS)}/): --force replaces it")
    try:
        for p in old:
            os.remove(p)
        return open(frames, "w")
    except OSError as e:
        raise RecordError(f"cannot write {e.filename or frames}: {e.strerror}") from None


class Writer:
    """Writes queued pairs in a thread of its own (zlib works without the GIL), so that the
    receiving loop never waits on compression or the disk."""

    def __init__(self, out, frames_file):
        self.out, self.frames_file = out, frames_file
        self.q = queue.Queue(QUEUE_FRAMES)
        self.error = None
        self.written = []                 # (seq, utime) per pair written
        self.t = threading.Thread(target=self.run, daemon=True)
        self.t.start()

    def run(self):
        while True:
            item = self.q.get()
            if item is None:
                return
            if self.error:                # drained unwritten until finish()
                continue
            index, seq, utime, images = item
            try:
                for cam, im in zip(CAMS, images):
                    write_atomic(os.path.join(self.out, cam, f"{index:06d}.png"),
                                 png_gray8(im.width, im.height, im.stride, im.data))
                self.frames_file.write(f"{seq} {utime}\n")
                self.frames_file.flush()
                self.written.append((seq, utime))
            except OSError as e:
                self.error = f"cannot write {e.filename or self.out}: {e.strerror}"

    def put(self, item):
        """Queues a pair; False when the queue is full (the writer is behind)."""
        try:
            self.q.put_nowait(item)
            return True
        except queue.Full:
            return False

    def finish(self):
        self.q.put(None)
        self.t.join()


class Recorder:
    """The HANDEYE_IMAGES handler: checks, numbers and queues the pairs."""

    def __init__(self, h, writer, frames, duration_s):
        self.h, self.writer = h, writer
        self.frames, self.duration_us = frames, duration_s * 1e6 if duration_s else None
        self.gray8 = h.camera_image_t.FORMAT_GRAY8
        self.queued = 0
        self.rejected = self.behind = 0
        self.reasons = set()
        self.first_utime = self.last_seq = None
        self.last_arrival = None
        self.done = False

    def reject(self, why):
        self.rejected += 1
        if why not in self.reasons:
            self.reasons.add(why)
            log(f"pair rejected: {why}", err=True)

    def on_images(self, channel, data):
        self.last_arrival = time.monotonic()
        if self.done:
            return
        try:
            m = self.h.stereo_image_t.decode(data)
        except Exception as e:            # the generated decoder raises ValueError and others
            self.reject(f"undecodable message ({type(e).__name__})")
            return
        why = frame_problem(m, self.gray8)
        if not why and self.last_seq is not None and m.seq <= self.last_seq:
            why = f"seq {m.seq} is not after the last pair's {self.last_seq}"
        if why:
            self.reject(why)
            return
        if self.first_utime is None:
            self.first_utime = m.utime
        if self.duration_us is not None and m.utime - self.first_utime >= self.duration_us:
            self.done = True
            return
        self.last_seq = m.seq
        if not self.writer.put((self.queued, m.seq, m.utime, m.images)):
            self.behind += 1              # not written: a seq gap in the recording
            return
        self.queued += 1
        if self.queued >= (self.frames or MAX_FRAMES):
            self.done = True


def record(lc, channel, url, rec, writer, timeout_s, stop):
    """Receives until done, stopped, or --timeout without images. Raises RecordError."""
    lc.subscribe(channel, rec.on_images)
    start = time.monotonic()
    while not rec.done and not stop and not writer.error:
        r, _, _ = select.select([lc.fileno()], [], [], 0.1)
        if r:
            lc.handle()
        now = time.monotonic()
        if rec.last_arrival is None and now - start > timeout_s:
            raise RecordError(f"no {channel} within {timeout_s:g} s on {url} (is the system "
                              "running? --images-url, --prefix)")
        if rec.last_arrival is not None and now - rec.last_arrival > timeout_s:
            raise RecordError(f"no {channel} for {timeout_s:g} s after {rec.queued} pairs: "
                              "stopped")


def report(out, rec, writer):
    """The closing line: pairs written, lost (seq gaps), rejected."""
    w = writer.written
    lost = (w[-1][0] - w[0][0] + 1 - len(w)) if w else 0
    span = (w[-1][1] - w[0][1]) / 1e6 if w else 0.0
    seqs = f" (seq {w[0][0]}..{w[-1][0]}, {span:.2f} s)" if w else ""
    log(f"wrote {len(w)} frames{seqs} to {out}: {lost} lost (seq gaps), {rec.rejected} "
        f"rejected" + (f", {rec.behind} not written (the writer fell behind)" if rec.behind
                       else ""))


def main(argv):
    ap = argparse.ArgumentParser(prog="tools/handeye record-video", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, metavar="DIR", help="folder to write (created)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--frames", type=int, metavar="N", help="stop after N pairs")
    g.add_argument("--duration", type=float, metavar="S",
                   help="stop after S seconds of capture time")
    ap.add_argument("--images-url", help="LCM URL of HANDEYE_IMAGES (default: see above)")
    ap.add_argument("--prefix", help="channel prefix (default: the system's)")
    ap.add_argument("--timeout", type=float, default=10.0, metavar="S",
                    help="give up after S seconds without images (default 10)")
    ap.add_argument("--force", action="store_true", help="replace a recording in DIR")
    a = ap.parse_args(argv)
    if a.frames is not None and not 0 < a.frames <= MAX_FRAMES:
        ap.error(f"--frames must be in 1..{MAX_FRAMES}")
    if a.duration is not None and not a.duration > 0:
        ap.error("--duration must be > 0")
    if not a.timeout > 0:
        ap.error("--timeout must be > 0")
    out = os.path.abspath(a.out)
    url = rundir.images_url(a.images_url)
    prefix = a.prefix if a.prefix is not None else rundir.channel_prefix()
    channel = channels.name(channels.IMAGES, prefix)
    h = lcmutil.types()
    try:
        frames_file = prepare(out, a.force)
    except RecordError as e:
        log(str(e), err=True)
        return 1
    lc = lcmutil.connect(url)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    until = (f"{a.frames} frames" if a.frames else f"{a.duration:g} s" if a.duration
             else "Ctrl-C stops")
    log(f"{channel} on {url} -> {out} ({until})")
    writer = Writer(out, frames_file)
    rec = Recorder(h, writer, a.frames, a.duration)
    rc = 0
    try:
        record(lc, channel, url, rec, writer, a.timeout, stop)
    except RecordError as e:
        log(str(e), err=True)
        rc = 1
    writer.finish()
    frames_file.close()
    if writer.error:
        log(writer.error, err=True)
        rc = 1
    if writer.written:
        report(out, rec, writer)
    else:
        os.remove(frames_file.name)       # DIR holds no recording
        if rc == 0:
            log("nothing recorded", err=True)
        rc = 1
    return rc
