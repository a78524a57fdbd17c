#!/usr/bin/python3
"""Affinity routing through the real proxy: two disktuned replicas and HAProxy with
deploy/proxy/haproxy.cfg on loopback ports, the disktune CLI (which sends x-disktune-session on
every call naming a session) talking to the proxy only. Each session's calls must all reach the
replica that holds it (with in-memory sessions a call routed elsewhere would be NOT_FOUND; the
replicas' metrics must count each session's calls on its replica alone), each replica must answer
correctly for the sessions it holds, and a replica that stops moves only its own sessions.

    /usr/bin/python3 run_proxy.py --server build/server/service/disktuned \
        --client build/client/disktune --haproxy /usr/sbin/haproxy \
        --config deploy/proxy/haproxy.cfg --stubs build/proto/gen_py

Registered in ctest as `blackbox_proxy` (label blackbox) when haproxy is installed.
"""

import os
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_blackbox as bb  # noqa: E402
import run_metrics  # noqa: E402

PACKING = "disktune.v1.PackingService"
# Fixed ids: where they hash is fixed too, so the spread checked below cannot flake.
FIXED_IDS = [f"affinity-{i:02d}" for i in range(12)]
GENERATED = 4  # creates without --id: the CLI makes the id
# Calls the CLI makes for each session after its create, by method.
PER_SESSION = {"GetSession": 1, "GetStats": 1, "Tune": 1, "StreamPoints": 1}


def free_port():
    """A port free now (HAProxy cannot report a port it picked itself); bound again at once."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Proxy:
    def __init__(self, replicas):
        self.tmp = tempfile.TemporaryDirectory(prefix="disktune-proxy-")
        self.log_path = os.path.join(self.tmp.name, "haproxy.log")
        for _ in range(5):  # the port may be taken between free_port() and HAProxy's bind
            port = free_port()
            env = dict(os.environ, DISKTUNE_PROXY_BIND=f"127.0.0.1:{port}")
            for i, replica in enumerate(replicas):
                env[f"DISKTUNE_REPLICA_{i}"] = replica.address
            with open(self.log_path, "wb") as log:
                self.proc = subprocess.Popen(bb.guarded([ARGS.haproxy, "-db", "-f", ARGS.config]),
                                             env=env, stdout=log, stderr=subprocess.STDOUT)
            self.address = f"127.0.0.1:{port}"
            bb.SERVERS.append(self)  # the suite's watchdog kills it too
            if self.wait_listening(port) and self.serves_health():
                return
            self.stop()
        raise RuntimeError(f"haproxy did not start: {self.output()}")

    def wait_listening(self, port):
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                return False
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                return True
            except OSError:
                time.sleep(0.05)
        return False

    def serves_health(self):
        """Whether what listens on the port is this HAProxy in front of the replicas (another
        process may have taken the port first)."""
        channel = bb.grpc.insecure_channel(self.address)
        try:
            check = channel.unary_unary(
                "/grpc.health.v1.Health/Check",
                request_serializer=bb.health_pb2.HealthCheckRequest.SerializeToString,
                response_deserializer=bb.health_pb2.HealthCheckResponse.FromString)
            r = check(bb.health_pb2.HealthCheckRequest(service=""), timeout=5)
            return r.status == bb.health_pb2.HealthCheckResponse.SERVING and self.proc.poll() is None
        except bb.grpc.RpcError:
            return False
        finally:
            channel.close()

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def output(self):
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


class ProxyTest(bb.ServiceTestCase):
    @classmethod
    def setUpClass(cls):
        cls.replicas = [run_metrics.MetricsServer(), run_metrics.MetricsServer()]
        cls.proxy = Proxy(cls.replicas)

    @classmethod
    def tearDownClass(cls):
        cls.proxy.stop()
        for replica in cls.replicas:
            replica.stop()  # again for the one the test stopped: a no-op

    def cli(self, *args):
        proc = subprocess.run([ARGS.client, "--server", self.proxy.address, "--timeout", "20",
                               *args], capture_output=True, text=True, timeout=30)
        self.assertEqual(proc.returncode, 0, f"disktune {' '.join(args)}: {proc.stderr}"
                         f"\nhaproxy: {self.proxy.output()}")
        return proc.stdout

    def holder(self, name):
        """The replicas that hold session `name`, asked directly; each answer is checked."""
        holders = []
        for i, replica in enumerate(self.replicas):
            try:
                s = replica.stub.GetSession(bb.svc.GetSessionRequest(name=name), timeout=bb.LONG)
            except bb.grpc.RpcError as e:
                self.assertEqual(e.code(), bb.grpc.StatusCode.NOT_FOUND, e.details())
                continue
            self.assertEqual(s.name, name)
            self.assertVerified(s.stats, name)
            holders.append(i)
        return holders

    def test_a_session_stays_on_one_replica(self):
        before = [r.scrape()[0] for r in self.replicas]
        names = []
        tmp = tempfile.TemporaryDirectory(prefix="disktune-proxy-points-")
        for i in range(len(FIXED_IDS) + GENERATED):
            id_args = ["--id", FIXED_IDS[i]] if i < len(FIXED_IDS) else []
            out = self.cli("create", "--domain", "torus", "--side", "1", "--radius", "0.02",
                           "--seed", str(i + 1), *id_args)
            names.append(out.strip())
        self.assertEqual(names[:len(FIXED_IDS)], [f"sessions/{i}" for i in FIXED_IDS])
        for name in names[len(FIXED_IDS):]:
            self.assertRegex(name, r"^sessions/s-[0-9a-f]{16}$")
        for name in names:
            self.cli("get", name)
            self.cli("stats", name)
            self.cli("tune", name, "--target", "0.6", "--max-seconds", "5")
            self.cli("points", name, "--out", os.path.join(tmp.name, "p.csv"))

        tmp.cleanup()
        holders = {name: self.holder(name) for name in names}
        for name, h in holders.items():
            self.assertEqual(len(h), 1, f"{name} held by replicas {h}")
        held = [[n for n in names if holders[n] == [i]] for i in range(2)]
        fixed = set(f"sessions/{i}" for i in FIXED_IDS)
        self.assertTrue(all(fixed & set(h) for h in held),
                        f"the fixed ids all hashed to one replica: {held}")
        print(f"sessions per replica: {[len(h) for h in held]}", file=sys.stderr)

        # Each replica counted exactly the calls of the sessions it holds, and no NOT_FOUND.
        after = [r.scrape()[0] for r in self.replicas]
        for i in range(2):
            def delta(method, code="OK"):
                k = run_metrics.key("disktune_rpcs_total", service=PACKING, method=method,
                                    code=code)
                return after[i].get(k, 0.0) - before[i].get(k, 0.0)
            self.assertEqual(delta("CreateSession"), len(held[i]))
            for method, n in PER_SESSION.items():
                # GetSession: the CLI's, and the one of holder() above on each replica.
                extra = len(names) if method == "GetSession" else 0
                got = delta(method) + (delta(method, "NOT_FOUND") if method == "GetSession" else 0)
                self.assertEqual(got, n * len(held[i]) + extra, f"replica {i} {method}")
            errors = sum(v - before[i].get(k, 0.0) for k, v in after[i].items()
                         if k[0] == "disktune_rpc_errors_total" and ("service", PACKING) in k[1])
            self.assertEqual(errors, len(names) - len(held[i]), f"replica {i}: errors")
            self.assertEqual(after[i][run_metrics.key("disktune_sessions")], len(held[i]))

        # A replica stops: its sessions are gone with it (in memory), the other's stay where
        # they are, and new sessions all go to the one left.
        self.replicas[1].stop()
        deadline = time.monotonic() + 15
        while True:
            # Until HAProxy's checks take r1 out (about 3 s), its share fails; then none does.
            proc = subprocess.run([ARGS.client, "--server", self.proxy.address, "--timeout", "5",
                                   "create", "--domain", "torus", "--side", "1", "--radius",
                                   "0.05", "--id", "after-stop"],
                                  capture_output=True, text=True, timeout=30)
            if proc.returncode == 0:
                break
            self.assertLess(time.monotonic(), deadline, proc.stderr)
            time.sleep(0.5)
        for name in held[0]:
            self.cli("stats", name)
        self.cli("stats", "after-stop")
        s = self.replicas[0].stub.GetSession(bb.svc.GetSessionRequest(name="sessions/after-stop"),
                                             timeout=bb.LONG)
        self.assertVerified(s.stats)


ARGS = None


def main():
    def add(parser):
        parser.add_argument("--client", required=True, help="path to the disktune CLI")
        parser.add_argument("--haproxy", required=True, help="path to haproxy")
        parser.add_argument("--config", required=True, help="deploy/proxy/haproxy.cfg")

    def before():
        global ARGS
        ARGS = bb.ARGS

    bb.run_suite(__doc__, "proxy suite", add_arguments=add, before=before)


if __name__ == "__main__":
    main()
