#!/usr/bin/python3
"""Black-box test of disktuned's Prometheus endpoint (--metrics-address): known calls through
grpcio, then a scrape over HTTP (urllib) whose figures must match them exactly.

    /usr/bin/python3 run_metrics.py --server build/server/service/disktuned \
        --stubs build/proto/gen_py [unittest options]

Registered in ctest as `blackbox_metrics` (label blackbox).
"""

import os
import re
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_blackbox as bb  # noqa: E402

PACKING = "disktune.v1.PackingService"
BUDGET = 256 << 20

SAMPLE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(?:\{(.*)\})? (\S+)$')
LABEL = re.compile(r'([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"')


def parse(text):
    """Prometheus text format -> {(name, frozenset of (label, value)): float}, and the set of
    families that have a # TYPE line."""
    samples, families = {}, set()
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            families.add(line.split()[2])
            continue
        if not line or line.startswith("#"):
            continue
        m = SAMPLE.match(line)
        if m is None:
            raise AssertionError(f"not a sample line: {line!r}")
        labels = frozenset(LABEL.findall(m.group(2) or ""))
        samples[(m.group(1), labels)] = float(m.group(3))
    return samples, families


def key(name, **labels):
    return (name, frozenset(labels.items()))


class MetricsServer(bb.Server):
    """A bb.Server with the metrics endpoint on a free loopback port."""

    def __init__(self, *extra):
        self.metrics_dir = tempfile.TemporaryDirectory(prefix="disktune-metrics-")
        port_file = os.path.join(self.metrics_dir.name, "metrics-port")
        super().__init__("--metrics-address", "127.0.0.1:0", "--metrics-port-file", port_file,
                         "--max-memory-bytes", str(BUDGET), *extra)
        with open(port_file) as f:  # written before the gRPC port file
            self.metrics_url = f"http://127.0.0.1:{int(f.read())}/metrics"

    def scrape(self):
        with urllib.request.urlopen(self.metrics_url, timeout=bb.SHORT) as response:
            self.last_content_type = response.headers.get("Content-Type", "")
            return parse(response.read().decode())


class MetricsTest(bb.ServiceTestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = MetricsServer()
        cls.stub = cls.server.stub

    @classmethod
    def tearDownClass(cls):
        cls.assert_stopped_cleanly(cls.server)

    @staticmethod
    def assert_stopped_cleanly(server):
        code = server.stop()
        if code != 0:
            raise AssertionError(f"disktuned exited with {code}")

    def delta(self, before, after, name, **labels):
        k = key(name, **labels)
        return after.get(k, 0.0) - before.get(k, 0.0)

    def test_counts_match_the_calls_made(self):
        before, _ = self.server.scrape()
        stub = self.stub
        r = bb.radius_for(2000)
        created = [stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(r), seed=s),
                                      timeout=bb.LONG) for s in (1, 2, 3)]
        self.assertStatus(lambda: stub.CreateSession(
            bb.create_req(bb.torus(), bb.uniform(-1.0)), timeout=bb.SHORT),
            bb.grpc.StatusCode.INVALID_ARGUMENT)
        for _ in range(2):
            self.assertStatus(lambda: stub.GetSession(bb.svc.GetSessionRequest(
                name="sessions/nosuch"), timeout=bb.SHORT), bb.grpc.StatusCode.NOT_FOUND)
        stub.GetStats(bb.svc.GetStatsRequest(name=created[0].name), timeout=bb.LONG)
        progress = list(stub.Tune(bb.svc.TuneRequest(name=created[0].name, target_density=0.6),
                                  timeout=bb.LONG))
        self.assertTrue(progress[-1].done)
        stub.DeleteSession(bb.svc.DeleteSessionRequest(name=created[2].name), timeout=bb.SHORT)
        stub.ListSessions(bb.svc.ListSessionsRequest(), timeout=bb.SHORT)
        self.server.health_check(bb.health_pb2.HealthCheckRequest(service=""), timeout=bb.SHORT)
        after, families = self.server.scrape()
        self.assertIn("text/plain", self.server.last_content_type)

        expected = {("CreateSession", "OK"): 3, ("CreateSession", "INVALID_ARGUMENT"): 1,
                    ("GetSession", "NOT_FOUND"): 2, ("GetStats", "OK"): 1, ("Tune", "OK"): 1,
                    ("DeleteSession", "OK"): 1, ("ListSessions", "OK"): 1}
        for (method, code), n in expected.items():
            labels = dict(service=PACKING, method=method, code=code)
            self.assertEqual(self.delta(before, after, "disktune_rpcs_total", **labels), n,
                             f"{method} {code}")
            self.assertEqual(
                self.delta(before, after, "disktune_rpc_errors_total", **labels),
                0 if code == "OK" else n, f"errors {method} {code}")
            self.assertEqual(
                self.delta(before, after, "disktune_rpc_duration_seconds_count", **labels), n,
                f"latency count {method} {code}")
            inf = dict(labels, le="+Inf")
            self.assertEqual(
                self.delta(before, after, "disktune_rpc_duration_seconds_bucket", **inf), n)
        # Nothing else of the service was counted in between.
        total = sum(v - before.get(k, 0.0) for k, v in after.items()
                    if k[0] == "disktune_rpcs_total" and ("service", PACKING) in k[1])
        self.assertEqual(total, sum(expected.values()))
        self.assertEqual(self.delta(before, after, "disktune_rpcs_total", service=
                                    "grpc.health.v1.Health", method="Check", code="OK"), 1)
        # The creates took time: their summed latency is positive, within the test's run.
        create_ok = dict(service=PACKING, method="CreateSession", code="OK")
        seconds = self.delta(before, after, "disktune_rpc_duration_seconds_sum", **create_ok)
        self.assertGreater(seconds, 0)
        self.assertLess(seconds, 60)
        for method in ("CreateSession", "Tune", "GetSession"):
            self.assertEqual(after[key("disktune_rpcs_in_flight", service=PACKING,
                                       method=method)], 0)

        # What the server holds: two sessions (three made, one deleted), their disks.
        sessions = [stub.GetSession(bb.svc.GetSessionRequest(name=s.name), timeout=bb.LONG)
                    for s in created[:2]]
        held, _ = self.server.scrape()
        self.assertEqual(held[key("disktune_sessions")], 2)
        self.assertEqual(held[key("disktune_disks")],
                         sum(s.stats.disk_count for s in sessions))
        self.assertEqual(held[key("disktune_memory_budget_bytes")], BUDGET)
        reserved = held[key("disktune_memory_reserved_bytes")]
        self.assertGreater(reserved, 0)
        self.assertLess(reserved, BUDGET)
        self.assertGreater(held[key("process_resident_memory_bytes")], 1 << 20)
        # Tune throughput: the changes the Tune reported, exactly.
        self.assertGreater(progress[-1].applied, 0)
        self.assertEqual(self.delta(before, after, "disktune_tune_changes_total"),
                         progress[-1].applied)

        # Store latency: the SQLite store's operations, one observation each, matching the calls
        # (the three creates, the one delete, the one restore at start, the Tune's revisions).
        def store_count(operation):
            return held.get(key("disktune_store_operation_duration_seconds_count", store="sqlite",
                                operation=operation), 0)
        self.assertEqual(store_count("create"), 3)
        self.assertEqual(store_count("delete"), 1)
        self.assertEqual(store_count("restore"), 1)
        self.assertGreaterEqual(store_count("commit"), 1)
        self.assertEqual(held[key("disktune_store_operation_duration_seconds_bucket", store="sqlite",
                                  operation="create", le="+Inf")], 3)
        self.assertIn("disktune_rpcs_total", families)

    def test_unknown_methods_share_one_label(self):
        before, _ = self.server.scrape()
        for name in ("/disktune.v1.PackingService/NoSuch", "/made.up.Service/Call"):
            call = self.server.channel.unary_unary(name)
            self.assertStatus(lambda: call(b"", timeout=bb.SHORT),
                              bb.grpc.StatusCode.UNIMPLEMENTED)
        after, _ = self.server.scrape()
        self.assertEqual(self.delta(before, after, "disktune_rpcs_total", service="unknown",
                                    method="unknown", code="UNIMPLEMENTED"), 2)
        self.assertFalse([k for k in after if "NoSuch" in str(k) or "made.up" in str(k)])

    def test_other_paths_are_not_found(self):
        url = self.server.metrics_url.replace("/metrics", "/sessions")
        with self.assertRaises(urllib.error.HTTPError) as cm:
            urllib.request.urlopen(url, timeout=bb.SHORT)
        self.assertEqual(cm.exception.code, 404)


class MetricsOptionsTest(unittest.TestCase):
    def test_a_malformed_address_is_refused_at_start(self):
        for address in ("nohost", "127.0.0.1:", "unix:/tmp/m"):
            proc = subprocess.run([bb.ARGS.server, "--address", "127.0.0.1:0", "--data-dir", "",
                                   "--metrics-address", address],
                                  capture_output=True, text=True, timeout=bb.SHORT)
            self.assertEqual(proc.returncode, 2, proc.stderr)
            self.assertIn("metrics address must be HOST:PORT", proc.stderr)

    def test_a_taken_port_is_refused_at_start(self):
        server = MetricsServer()
        try:
            port = server.metrics_url.split(":")[2].split("/")[0]
            t0 = time.monotonic()
            proc = subprocess.run([bb.ARGS.server, "--address", "127.0.0.1:0", "--data-dir", "",
                                   "--metrics-address", f"127.0.0.1:{port}"],
                                  capture_output=True, text=True, timeout=bb.SHORT)
            self.assertEqual(proc.returncode, 1, proc.stderr)
            self.assertIn("cannot serve metrics on 127.0.0.1:" + port, proc.stderr)
            self.assertLess(time.monotonic() - t0, bb.SHORT)
        finally:
            server.stop()


if __name__ == "__main__":
    bb.run_suite(__doc__, "metrics suite")
