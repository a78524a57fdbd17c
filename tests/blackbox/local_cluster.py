#!/usr/bin/python3
"""A local cluster on loopback for the cluster test (run_cluster.py) and the scale-out benchmark
(tests/bench/cluster_throughput.py): PostgreSQL started in a temporary folder (initdb, pg_ctl, a
free port; as `nobody` when run as root, since initdb refuses root), disktuned replicas on
`--store postgresql://...`, and HAProxy with deploy/proxy/haproxy.cfg in front of them."""

import os
import shutil
import subprocess
import tempfile
import time

import run_blackbox as bb
from run_proxy import free_port

PG_BIN = "/usr/lib/postgresql/15/bin"


class Postgres:
    def __init__(self):
        if not os.path.exists(os.path.join(PG_BIN, "initdb")):
            raise RuntimeError(f"no PostgreSQL 15 in {PG_BIN} (deploy/install-deps.sh)")
        self.dir = tempfile.mkdtemp(prefix="disktune-cluster-pg-")
        self.as_user = []
        if os.geteuid() == 0:
            runuser = shutil.which("runuser") or "/usr/sbin/runuser"
            self.as_user = [runuser, "-u", "nobody", "--"]
            os.chown(self.dir, 65534, 65534)
        self.port = free_port()
        log = os.path.join(self.dir, "setup.log")
        with open(log, "ab") as out:
            subprocess.run([*self.as_user, f"{PG_BIN}/initdb", "-D", f"{self.dir}/data",
                            "-U", "disktune", "--auth=trust", "-E", "UTF8", "--no-sync"],
                           stdout=out, stderr=subprocess.STDOUT, check=True, timeout=60)
            # fsync off: the test is about replicas and leases, not about this disk.
            subprocess.run([*self.as_user, f"{PG_BIN}/pg_ctl", "-D", f"{self.dir}/data",
                            "-l", f"{self.dir}/server.log", "-w", "-o",
                            f"-p {self.port} -k {self.dir} -c listen_addresses=127.0.0.1 "
                            "-c fsync=off -c max_connections=50",
                            "start"], stdout=out, stderr=subprocess.STDOUT, check=True,
                           timeout=60)
        self.url = f"postgresql://disktune@127.0.0.1:{self.port}/postgres"

    def sql(self, query):
        """Rows of `query` (psql, unaligned, |-separated)."""
        out = subprocess.run(["psql", "-At", "-F", "|", self.url, "-c", query],
                             capture_output=True, text=True, timeout=30, check=True).stdout
        return [line.split("|") for line in out.splitlines() if line]

    def lease_owners(self):
        """{session id: owner} of the lease rows."""
        return {row[0]: row[1] for row in self.sql("SELECT session_id, owner FROM disktune_leases")}

    def stop(self):
        subprocess.run([*self.as_user, f"{PG_BIN}/pg_ctl", "-D", f"{self.dir}/data", "-m",
                        "immediate", "stop"], capture_output=True, timeout=60)
        shutil.rmtree(self.dir, ignore_errors=True)


class Replica:
    """disktuned on `--store URL`, restartable on the same port (the proxy's config names it)."""

    def __init__(self, url, *extra):
        self.url = url
        self.extra = extra
        self.server = bb.Server("--store", url, *extra)
        self.address = self.server.address

    @property
    def pid(self):
        return self.server.proc.pid

    def kill(self):
        self.server.kill()

    def restart(self):
        deadline = time.monotonic() + 15
        while True:  # the port may linger a moment after the kill
            try:
                self.server = bb.Server("--store", self.url, *self.extra, address=self.address)
                return
            except RuntimeError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)

    def stop(self):
        """SIGTERM, once; its exit status (again: the first one)."""
        if not hasattr(self, "exit_code"):
            self.exit_code = self.server.stop()
        return self.exit_code


def owner_pid(owner):
    """The pid in a lease owner's name (HOSTNAME-PID-RANDOM)."""
    try:
        return int(owner.rsplit("-", 2)[-2])
    except (IndexError, ValueError):
        return None
