"""A real Mosquitto broker on a free loopback port, and its own command-line clients, for the
python integration tests (mqtt_serve.py). Standard library only; Debian's `mosquitto` and
`mosquitto-clients`, which tools/setup.sh installs for the test command.

    with Broker() as b:                       # a generated config in a temp dir; stopped on exit
        sub = Subscriber(b.port, "uwbfuse/#")  # mosquitto_sub -v in the background
        publish_lines(b.port, "site/T0/lines", lines)
        gw = Gateway(b.port); gw.publish("site/gw/lines", b"line\nline\n")   # one message, many lines
        b.stop(); b.start()                   # the broker restarted on the same port
"""
import os
import shutil
import socket
import struct
import subprocess
import tempfile
import threading
import time


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_port(port, seconds):
    deadline = time.time() + seconds
    while time.time() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return True
        except OSError:
            time.sleep(0.05)
    return False


class Broker:
    def __init__(self):
        for tool in ("mosquitto", "mosquitto_pub", "mosquitto_sub"):
            if not shutil.which(tool) and not os.path.exists("/usr/sbin/" + tool):
                raise RuntimeError(f"{tool} is missing: install Debian's mosquitto and mosquitto-clients "
                                   "(bash tools/setup.sh does, as root)")
        self.tmp = tempfile.mkdtemp(prefix="uwbfuse-mqtt-")
        self.port = free_port()
        self.conf = os.path.join(self.tmp, "mosquitto.conf")
        with open(self.conf, "w") as f:
            # set_tcp_nodelay: the broker forwards each small message at once instead of holding it
            # for the subscriber's delayed ACK (docs/scale-out.md, the broker's configuration).
            f.write(f"listener {self.port} 127.0.0.1\nallow_anonymous true\npersistence false\n"
                    "set_tcp_nodelay true\nlog_dest stderr\nlog_type error\n")
        self.p = None
        self.start()

    def start(self):
        exe = shutil.which("mosquitto") or "/usr/sbin/mosquitto"
        self.p = subprocess.Popen([exe, "-c", self.conf], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if not wait_port(self.port, 10):
            err = self.p.stderr.read() if self.p.poll() is not None else ""
            raise RuntimeError(f"mosquitto did not listen on {self.port} within 10 s: {err}")

    def stop(self):
        if self.p and self.p.poll() is None:
            self.p.terminate()
            self.p.wait(10)
        self.p = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        shutil.rmtree(self.tmp, ignore_errors=True)


class Subscriber:
    """mosquitto_sub -v on a filter; messages as (topic, payload text), in arrival order, and
    times[i]: when messages[i] arrived (time.time())."""

    def __init__(self, port, topic):
        self.p = subprocess.Popen(["mosquitto_sub", "-h", "127.0.0.1", "-p", str(port), "-t", topic, "-v"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.messages = []
        self.times = []
        self.cv = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.p.stdout:
            topic, _, payload = line.rstrip("\n").partition(" ")
            with self.cv:
                self.messages.append((topic, payload))
                self.times.append(time.time())
                self.cv.notify_all()

    def wait(self, pred, seconds):
        """Waits until pred(messages) holds; returns whether it did."""
        deadline = time.time() + seconds
        with self.cv:
            while not pred(self.messages):
                left = deadline - time.time()
                if left <= 0:
                    return False
                self.cv.wait(min(left, 0.2))
            return True

    def on(self, topic):
        with self.cv:
            return [p for t, p in self.messages if t == topic]

    def close(self):
        self.p.terminate()
        self.p.wait(5)


def publish_file(port, topic, path):
    """One message with the file's bytes as its payload."""
    subprocess.run(["mosquitto_pub", "-h", "127.0.0.1", "-p", str(port), "-t", topic, "-q", "1", "-f", path],
                   check=True, timeout=30)


def publish_paced(port, topic_of, lines, speed=1.0):
    """JSONL recording lines, one message each (mosquitto_pub -l, which strips the newline), at
    the pace of their own "t" (times `speed`); topic_of(line) picks each one's topic: one
    mosquitto_pub per topic. Returns the number of lines sent per topic."""
    import json
    pubs, sent = {}, {}
    start = time.time()
    try:
        for line in lines:
            t = json.loads(line).get("t", 0.0)
            due = start + t / speed
            now = time.time()
            if due > now:
                for p in pubs.values():
                    p.stdin.flush()
                time.sleep(due - now)
            topic = topic_of(line)
            if topic not in pubs:
                pubs[topic] = subprocess.Popen(
                    ["mosquitto_pub", "-h", "127.0.0.1", "-p", str(port), "-t", topic, "-l", "-q", "1"],
                    stdin=subprocess.PIPE, text=True)
            pubs[topic].stdin.write(line.rstrip("\n") + "\n")
            sent[topic] = sent.get(topic, 0) + 1
    finally:
        for p in pubs.values():
            p.stdin.close()
            p.wait(30)
    return sent


class Gateway:
    """A gateway's own MQTT connection (3.1.1, QoS 0): publishes payloads of any bytes, such as a
    batch of several lines in one message, which mosquitto_pub -l (a message per line) cannot."""

    def __init__(self, port, client_id="uwbfuse-test-gateway"):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=10)
        cid = client_id.encode()
        # Protocol "MQTT" level 4, clean session, 60 s keepalive; the payload is the client id.
        self._send(0x10, b"\x00\x04MQTT\x04\x02\x00\x3c" + struct.pack("!H", len(cid)) + cid)
        ack = b""
        while len(ack) < 4:
            chunk = self.s.recv(4 - len(ack))
            if not chunk:
                raise RuntimeError("the broker closed the connection before its CONNACK")
            ack += chunk
        if ack[0] != 0x20 or ack[3] != 0:
            raise RuntimeError(f"the broker refused the connection: {ack!r}")

    def _send(self, first, body):
        n, length = len(body), b""
        while True:  # the remaining length, 7 bits a byte
            n, digit = n >> 7, n & 0x7F
            length += bytes([digit | (0x80 if n else 0)])
            if not n:
                break
        self.s.sendall(bytes([first]) + length + body)

    def publish(self, topic, payload):
        t = topic.encode()
        self._send(0x30, struct.pack("!H", len(t)) + t + payload)

    def close(self):
        self._send(0xE0, b"")
        self.s.close()
