"""A throw-away PostgreSQL 15 cluster on a free loopback port, for the tests: `initdb` into a
temporary directory, `pg_ctl start`, trust authentication on 127.0.0.1 only, stopped and removed at
the end. PostgreSQL refuses to run as root, so as root the server runs as the `postgres` user
(Debian's postgresql-15 creates it; tools/setup.sh installs it for the test command).

As a module:
    with Cluster() as pg:          # pg.uri: postgresql://uwbfuse@127.0.0.1:PORT/uwbfuse
        pg.stop(); pg.start()      # the database restarted on the same port
As a command (ctest fixtures):
    pg_cluster.py start DIR        # a cluster in a temp folder; writes DIR/uri (and DIR/cluster); prints the URI
    pg_cluster.py stop DIR         # stops and removes it
"""
import glob
import os
import pwd
import shutil
import socket
import subprocess
import sys
import tempfile
import time


def _bin(tool):
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{tool}"))
    if found:
        return found[-1]
    path = shutil.which(tool)
    if path:
        return path
    raise RuntimeError(f"{tool} is missing: install Debian's postgresql-15 (bash tools/setup.sh does, as root)")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _as_server_user(cmd):
    """The command as the user PostgreSQL may run as: ourselves, or `postgres` when we are root."""
    if os.geteuid() != 0:
        return cmd
    return ["runuser", "-u", "postgres", "--"] + cmd


class Cluster:
    def __init__(self):
        # Always under the temp folder: the server's user must reach it, and a checkout under
        # /root (mode 700) is out of reach of `postgres`.
        self.dir = tempfile.mkdtemp(prefix="uwbfuse-pg-")
        self.data = os.path.join(self.dir, "data")
        self.sock = os.path.join(self.dir, "sock")
        os.makedirs(self.sock, exist_ok=True)
        if os.geteuid() == 0:
            pw = pwd.getpwnam("postgres")
            os.chmod(self.dir, 0o755)
            for d in (self.dir, self.sock):
                os.chown(d, pw.pw_uid, pw.pw_gid)
        self.port = _free_port()
        self.uri = f"postgresql://uwbfuse@127.0.0.1:{self.port}/uwbfuse"
        self._run([_bin("initdb"), "-D", self.data, "-U", "uwbfuse", "-A", "trust", "-E", "UTF8",
                   "--locale=C.UTF-8", "--no-sync"], "initdb")
        with open(os.path.join(self.data, "postgresql.conf"), "a") as f:
            f.write("listen_addresses = '127.0.0.1'\nfsync = off\nsynchronous_commit = off\n"
                    "full_page_writes = off\nmax_connections = 100\n")
        self.start()
        self._run([_bin("createdb"), "-h", "127.0.0.1", "-p", str(self.port), "-U", "uwbfuse", "uwbfuse"], "createdb")

    def _run(self, cmd, what):
        # In the cluster's own folder: the server's user may not enter the caller's (a private
        # temp folder), and psql would say so on the output that is parsed.
        r = subprocess.run(_as_server_user(cmd), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           cwd=self.dir)
        if r.returncode != 0:
            raise RuntimeError(f"{what} failed ({r.returncode}): {r.stdout[-2000:]}")
        return r.stdout

    def start(self):
        log = os.path.join(self.dir, "server.log")
        self._run([_bin("pg_ctl"), "-D", self.data, "-l", log, "-w", "-t", "60",
                   "-o", f"-p {self.port} -k {self.sock}", "start"], "pg_ctl start")

    def stop(self, mode="fast"):
        if os.path.exists(os.path.join(self.data, "postmaster.pid")):
            self._run([_bin("pg_ctl"), "-D", self.data, "-m", mode, "-w", "stop"], "pg_ctl stop")

    def psql(self, sql):
        """Runs SQL with psql; returns its unaligned, tuples-only output."""
        return self._run([_bin("psql"), "-X", "-A", "-t", "-v", "ON_ERROR_STOP=1", "-d", self.uri, "-c", sql], "psql")

    def close(self):
        try:
            self.stop("immediate")
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def main(argv):
    if len(argv) != 3 or argv[1] not in ("start", "stop"):
        print("usage: pg_cluster.py start|stop DIR", file=sys.stderr)
        return 2
    directory = os.path.abspath(argv[2])
    if argv[1] == "start":
        main(["", "stop", directory])  # a cluster a killed run left behind
        os.makedirs(directory, exist_ok=True)
        c = Cluster()
        with open(os.path.join(directory, "cluster"), "w") as f:
            f.write(c.dir + "\n")
        with open(os.path.join(directory, "uri"), "w") as f:
            f.write(c.uri + "\n")
        print(c.uri)
        return 0
    try:
        cluster_dir = open(os.path.join(directory, "cluster")).read().strip()
    except OSError:
        cluster_dir = None
    if cluster_dir:
        data = os.path.join(cluster_dir, "data")
        if os.path.exists(os.path.join(data, "postmaster.pid")):
            subprocess.run(_as_server_user([_bin("pg_ctl"), "-D", data, "-m", "immediate", "-w", "stop"]),
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        shutil.rmtree(cluster_dir, ignore_errors=True)
    shutil.rmtree(directory, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
