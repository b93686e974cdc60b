"""A minimal gazeflow node SDK for Python: stdlib plus the `iceoryx2` PyPI package (0.10).

It keeps the wire contract of the Rust SDK (shared/node, shared/transport, shared/msg): each
output is a publish-subscribe service of `[u8]` slices `gazeflow/<node>/<output>` plus an event
service of the same name that wakes readers; all share the file prefix `gzf_<graph>.` and the
launcher's service settings; every sample starts with the 64-byte header; the control socket
carries JSON lines (hello -> connect -> connected -> go, stats, closed). Only shared-memory inputs (no timers).

    node = gazeflow_node.Node(MANIFEST)      # answers --describe, joins the graph
    for msg in node.messages():               # ends on SIGINT/SIGTERM or closed inputs
        node.outputs["frame"].send_copy(msg.payload, lineage=msg.header)
    node.close()                              # final stats; frees all shared memory
"""

import ctypes
import gc
import json
import os
import select
import signal
import socket
import struct
import sys
import time
from collections import namedtuple

import iceoryx2 as iox2

CONFIG_ENV = "GAZEFLOW_NODE_CONFIG"
MAGIC, WIRE_VERSION = b"GZFL", 1
# magic, version, kind, sequence, capture_ns, publish_ns, source_sequence, payload_len, flags,
# producer[16]: shared/msg/src/header.rs.
HEADER = struct.Struct("<4sHHQQQQII16s")
HEADER_LEN = HEADER.size  # 64
FRAME_INFO = struct.Struct("<IIII")  # width, height, stride, encoding: shared/msg/src/payload.rs
BYTES_PER_PIXEL = {0: 3, 1: 3, 2: 1, 3: 2, 4: 4}  # rgb8, bgr8, mono8, mono16, mono32f
KINDS = {"bytes": 0, "tick": 1, "frame": 2, "gaze_points": 3, "attention_map": 4,
         "detections": 5, "drive_command": 6}
STATS_PERIOD_S = 0.5
DRAIN_TIMEOUT_S = 10.0  # longest wait at exit for readers to take what was sent
# Rust uses `publish_subscribe::<[u8]>()` with user header `()`. Slice[c_uint8] gives the same
# type details: type name "u8", dynamic, size 1, align 1, and Python's default user header "()".
PAYLOAD_TYPE = iox2.Slice[ctypes.c_uint8]
# Samples one reader may hold at once: shared/transport/src/lib.rs MAX_BORROWED (a machine bridge
# lends frames to zenoh); every participant of a service must agree on it.
MAX_BORROWED = 5


class MalformedError(ValueError):
    """A sample or payload that is not what the gazeflow wire contract says."""


# `capture_ns` and `source_sequence` are the lineage: which source frame a message derives from.
Header = namedtuple("Header", "kind sequence capture_ns publish_ns source_sequence "
                              "payload_len flags producer")


def pack_header(buf, h):
    """Writes header `h` into the first 64 bytes of the writable buffer `buf`."""
    HEADER.pack_into(buf, 0, MAGIC, WIRE_VERSION, h.kind, h.sequence, h.capture_ns,
                     h.publish_ns, h.source_sequence, h.payload_len, h.flags,
                     h.producer.encode()[:16])


def unpack_header(buf):
    """Reads and validates a header like Rust's `Header::read_from`."""
    if len(buf) < HEADER_LEN:
        raise MalformedError(f"sample of {len(buf)} bytes is shorter than the header")
    magic, version, *fields, producer = HEADER.unpack_from(buf, 0)
    if magic != MAGIC:
        raise MalformedError("sample does not start with the gazeflow magic bytes")
    if version != WIRE_VERSION:
        raise MalformedError(f"wire version {version}, this reads {WIRE_VERSION}")
    h = Header(*fields, producer.split(b"\0", 1)[0].decode(errors="replace"))
    if h.payload_len > len(buf) - HEADER_LEN:
        raise MalformedError(f"header says {h.payload_len} payload bytes, "
                             f"the sample holds {len(buf) - HEADER_LEN}")
    return h


def unpack_frame_info(payload):
    """(width, height, stride, encoding) of an image payload, checked like `FrameInfo`."""
    if len(payload) < FRAME_INFO.size:
        raise MalformedError("image payload shorter than its FrameInfo")
    width, height, stride, enc = FRAME_INFO.unpack_from(payload, 0)
    if enc not in BYTES_PER_PIXEL or stride < width * BYTES_PER_PIXEL[enc]:
        raise MalformedError(f"bad pixel encoding {enc} or stride {stride}")
    if len(payload) < FRAME_INFO.size + stride * height:
        raise MalformedError("image payload shorter than its pixels")
    return width, height, stride, enc


def shm_prefix(graph):
    """The graph's iceoryx2 file prefix, as `shm_prefix` in shared/transport/src/session.rs."""
    return "gzf_" + "".join(c if c.isascii() and (c.isalnum() or c == "-") else "_"
                            for c in graph)[:24] + "."


def load_config(manifest):
    """Answers `--describe` (prints the manifest, exits 0); else returns the config from
    GAZEFLOW_NODE_CONFIG (JSON, or `@file`) with the manifest's param defaults applied."""
    if "--describe" in sys.argv[1:]:
        print(json.dumps(manifest, indent=2))
        sys.exit(0)
    raw = os.environ.get(CONFIG_ENV)
    if raw is None:
        sys.exit(f"{CONFIG_ENV} is not set: start this node with `gazeflow run GRAPH`, or by "
                 f"hand with {CONFIG_ENV}=@settings.json (see `gazeflow env GRAPH --node ID`)")
    if raw.startswith("@"):
        with open(raw[1:], encoding="utf-8") as f:
            raw = f.read()
    config = json.loads(raw)
    for name, decl in manifest.get("params", {}).items():
        if name not in config["params"] and decl.get("default") is not None:
            config["params"][name] = decl["default"]
    return config


def open_services(node, service, settings, block):
    """Opens or creates both services of one output with the settings all sides share."""
    name = iox2.ServiceName.new(service)
    readers = max(settings["max_readers"], 1)
    data = (node.service_builder(name).publish_subscribe(PAYLOAD_TYPE)
            .max_publishers(2).max_subscribers(readers)
            .subscriber_max_buffer_size(max(settings["max_queue"], 1))
            .history_size(0).subscriber_max_borrowed_samples(MAX_BORROWED)
            .enable_safe_overflow(not block).open_or_create())
    event = (node.service_builder(name).event()
             .max_notifiers(2).max_listeners(readers).open_or_create())
    return data, event


class Output:
    """The writer of one output: loan, fill in place, write the header, send, notify."""

    def __init__(self, node, name, cfg, producer):
        s = cfg["service_settings"]
        self.name, self.kind, self.producer = name, KINDS[cfg["kind"]], producer
        self.sequence, self.stats = 0, {"sent": 0, "bytes": 0}
        self._services = open_services(node, cfg["service"], s, s["block"])
        self._pub = (self._services[0].publisher_builder()
                     .initial_max_slice_len(4096)
                     .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
                     .backpressure_strategy(iox2.BackpressureStrategy.RetryUntilDelivered
                                            if s["block"] else
                                            iox2.BackpressureStrategy.DiscardData)
                     .max_loaned_samples(2).create())
        self._notifier = self._services[1].notifier_builder().create()

    def send(self, payload_len, fill, lineage=None):
        """Loans header + `payload_len` bytes, lets `fill(view)` write the payload in place,
        then sends. `lineage` (the Header of the message this derives from) gives capture_ns
        and source_sequence; None means a new source frame captured now."""
        uninit = self._pub.loan_slice_uninit(HEADER_LEN + payload_len)
        # The memoryview has format "<B", which must be cast to "B" to be writable by slices.
        with uninit.payload().as_memory_view().cast("B") as view, view[HEADER_LEN:] as body:
            fill(body)
            now = time.time_ns()
            capture, source = now, self.sequence
            if lineage is not None and lineage.capture_ns != 0:
                capture, source = lineage.capture_ns, lineage.source_sequence
            pack_header(view, Header(self.kind, self.sequence, capture, now, source,
                                     payload_len, 0, self.producer))
        uninit.assume_init().send()
        self._notifier.notify()
        self.sequence += 1
        self.stats["sent"] += 1
        self.stats["bytes"] += HEADER_LEN + payload_len

    def send_copy(self, payload, lineage=None):
        """Sends `payload` (bytes-like): one memcpy into the loaned shared memory."""
        def fill(body):
            body[:] = payload
        self.send(len(payload), fill, lineage)

    def close(self):
        self._notifier.delete()
        self._pub.delete()
        self._services = None


# `payload` views shared memory without a copy; it is released when the loop of
# `Node.messages()` moves on, so copy what must outlive the iteration.
Message = namedtuple("Message", "input header payload")


class Input:
    """The reader of one input: validates headers, counts gaps (dropped) and malformed."""

    def __init__(self, node, name, cfg):
        s = cfg["service_settings"]
        self.name, self.kind = name, KINDS[cfg["kind"]]
        self.stats = {"received": 0, "dropped": 0, "malformed": 0}
        self.closed = self.finished = False  # upstream ended / and the queue was drained
        self._last_sequence = None
        block = s["block"] or cfg["policy"] == "block"
        self._services = open_services(node, cfg["service"], s, block)
        queue = min(max(cfg["queue_size"], 1), max(s["max_queue"], 1))
        self._sub = self._services[0].subscriber_builder().buffer_size(queue).create()
        self.listener = self._services[1].listener_builder().create()

    def try_receive(self):
        """(Message, sample) of the next valid queued message, or None; never blocks."""
        while (sample := self._sub.receive()) is not None:
            view = sample.payload().as_memory_view().cast("B")
            try:
                h = unpack_header(view)
                if self.kind != KINDS["bytes"] and h.kind != self.kind:
                    raise MalformedError(f"kind {h.kind} where {self.kind} was expected")
            except MalformedError as e:
                self.stats["malformed"] += 1
                print(f"gazeflow: input `{self.name}`: rejected malformed message ({e}); "
                      f"{self.stats['malformed']} so far", file=sys.stderr)
                view.release()
                sample.delete()
                continue
            if self._last_sequence is not None and h.sequence > self._last_sequence + 1:
                self.stats["dropped"] += h.sequence - self._last_sequence - 1
            self._last_sequence = h.sequence
            self.stats["received"] += 1
            payload = view[HEADER_LEN:HEADER_LEN + h.payload_len]
            view.release()
            return Message(self.name, h, payload), sample
        return None

    def close(self):
        self.listener.delete()
        self._sub.delete()
        self._services = None


class Node:
    """A running node: config, iceoryx2 node, ports, control channel and the event loop."""

    def __init__(self, manifest):
        self.config = load_config(manifest)
        self.id, self.params = self.config["node_id"], self.config["params"]
        self.stop_requested = False
        # SIGINT/SIGTERM set a flag; the wake-up pipe interrupts any wait at once.
        self._sig_r, sig_w = os.pipe()
        for fd in (self._sig_r, sig_w):
            os.set_blocking(fd, False)
        signal.set_wakeup_fd(sig_w)
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, self._on_signal)
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        cfg = iox2.config.default()
        cfg.global_cfg.prefix = iox2.FileName.new(shm_prefix(self.config["graph"]))
        self._node = (iox2.NodeBuilder.new().name(iox2.NodeName.new(self.id)).config(cfg)
                      .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                      .create(iox2.ServiceType.Ipc))
        self.outputs = {n: Output(self._node, n, c, self.id)
                        for n, c in self.config["outputs"].items()}
        self.inputs = {n: Input(self._node, n, c)
                       for n, c in self.config["inputs"].items() if c.get("service")}
        # One WaitSet sleeps on every input's listener, the signal pipe and the control socket.
        self._waitset = (iox2.WaitSetBuilder.new()
                         .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                         .create(iox2.ServiceType.Ipc))
        self._guards = [self._waitset.attach_notification(i.listener)
                        for i in self.inputs.values()]
        self._guards.append(self._waitset.attach_notification_fd(
            iox2.FileDescriptor.non_owning_new(self._sig_r)))
        self._control, self._control_guard, self._buf, self._go = None, None, b"", False
        self._drained = False
        self._next_stats = time.monotonic()
        if self.config.get("control"):
            self._join(self.config["control"])

    def _on_signal(self, *_):
        self.stop_requested = True

    def _join(self, path):
        """Says hello (every port exists now), then sleeps until `go` or a signal."""
        self._control = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._control.connect(path)
        self._control.settimeout(2.0)  # bounds a send to a stuck launcher; reads wait for data
        self._control_guard = self._waitset.attach_notification_fd(
            iox2.FileDescriptor.non_owning_new(self._control.fileno()))
        self._send({"t": "hello", "node": self.id, "pid": os.getpid()})
        while not self._go:
            if self.stop_requested:
                return self._close_control()  # stopped before start: nothing to report
            if self._control is None:
                raise RuntimeError("the launcher closed the control socket before start")
            self._wait(3600.0)

    def _send(self, msg):
        try:
            self._control.sendall((json.dumps(msg) + "\n").encode())
        except OSError:
            self._close_control()

    def _close_control(self):
        """Stops talking to the launcher (at exit, or when it is gone: that never stops a node)."""
        if self._control is not None:
            self._control_guard = None  # detaches the socket from the WaitSet
            self._control.close()
            self._control = None

    def _read_control(self):
        """Handles the lines of one recv, called when the socket is readable."""
        try:
            chunk = self._control.recv(65536)
        except (BlockingIOError, socket.timeout):
            return
        except OSError:
            chunk = b""
        if not chunk:
            return self._close_control()
        *lines, self._buf = (self._buf + chunk).split(b"\n")
        for line in lines:
            try:
                m = json.loads(line)
            except ValueError:
                print(f"gazeflow: ignoring bad control message {line!r}", file=sys.stderr)
                continue
            if m.get("t") == "connect":
                # Attach every input to its writers now, so `block` holds from the first
                # message (has_samples attaches first), then confirm.
                for i in self.inputs.values():
                    i._sub.has_samples()
                self._send({"t": "connected", "node": self.id})
            self._go |= m.get("t") == "go"
            self._drained |= m.get("t") == "drained"
            if m.get("t") == "closed" and m.get("input") in self.inputs:
                self.inputs[m["input"]].closed = True

    def report(self, force=False):
        """Sends the counters to the launcher every 0.5 s (or now, if forced)."""
        now = time.monotonic()
        if self._control is None or (not force and now < self._next_stats):
            return
        self._next_stats = now + STATS_PERIOD_S
        self._send({"t": "stats", "node": self.id,
                    "outputs": {n: o.stats for n, o in self.outputs.items()},
                    "inputs": {n: i.stats for n, i in self.inputs.items()}})

    def messages(self):
        """Yields Messages from all inputs, round robin, until a stop is requested or every
        input was closed upstream and drained. Sleeps in the WaitSet; never polls."""
        inputs = list(self.inputs.values())
        while not self.stop_requested:
            self.report()
            got = None
            for attempt in range(2):  # poll, consume wake-ups, poll again: no lost wake-up
                got = next((g for i in inputs if (g := i.try_receive()) is not None), None)
                if got is not None or attempt == 1:
                    break
                for inp in inputs:
                    inp.listener.try_wait()
            if got is not None:
                msg, sample = got
                inputs.append(inputs.pop(inputs.index(self.inputs[msg.input])))
                try:
                    yield msg
                finally:
                    msg.payload.release()
                    sample.delete()
                continue
            for inp in inputs:  # `closed` came before this empty poll: the input has ended
                inp.finished = inp.finished or inp.closed
            if inputs and all(i.finished for i in inputs):
                return
            self._wait(self._next_stats - time.monotonic() if self._control else 3600.0)

    def _wait(self, timeout_s):
        """Sleeps until data, a control message, a signal or the timeout, then consumes the
        control message and the signal bytes (a WaitSet reports, it does not consume)."""
        ids, _ = self._waitset.wait_and_process_with_timeout(
            iox2.Duration.from_secs_f64(max(timeout_s, 0.0)))
        if self._control_guard is not None and any(
                i.has_event_from(self._control_guard) for i in ids):
            self._read_control()
        try:
            while os.read(self._sig_r, 512):
                pass
        except BlockingIOError:
            pass

    def _drain(self):
        """Keeps the outputs alive until the launcher says every reader has what they sent:
        iceoryx2 discards the queued samples of a writer that goes away."""
        sent = {n: o.stats["sent"] for n, o in self.outputs.items() if o.stats["sent"]}
        if self._control is None or self.stop_requested or not sent:
            return
        self._drained = False
        self._send({"t": "finishing", "node": self.id, "outputs": sent})
        deadline = time.monotonic() + DRAIN_TIMEOUT_S
        while self._control is not None and not self._drained and time.monotonic() < deadline:
            if select.select([self._control], [], [], deadline - time.monotonic())[0]:
                self._read_control()

    def close(self):
        """Sends the final stats, waits until readers drained the outputs, then deletes every
        iceoryx2 object (ports first, the node last), so nothing stays in /dev/shm."""
        self.report(force=True)
        self._drain()
        for port in [*self.outputs.values(), *self.inputs.values()]:
            port.close()
        self._control_guard, self._guards, self._waitset = None, [], None
        self.outputs, self.inputs, self._node = {}, {}, None
        gc.collect()
        self._close_control()
