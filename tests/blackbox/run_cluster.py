#!/usr/bin/python3
"""The local cluster (issue 15 item 6): PostgreSQL in a temporary folder, three disktuned replicas
on `--store postgresql://...` and HAProxy with deploy/proxy/haproxy.cfg on loopback. 16 clients
work on 32 sessions through the proxy (Tune, GetSession, GetStats, each call carrying
x-disktune-session); the replica holding the most sessions is killed with SIGKILL while it tunes,
and restarted after a few seconds. Every session must stay readable and verified, no acknowledged
revision may be lost (each session's revision never goes below the highest one a client was told
of), and the killed replica's sessions must continue on the others before it comes back.
Printed: calls, errors by code, sessions moved, seconds of unavailability per session after the
kill.

    /usr/bin/python3 run_cluster.py --server build/server/service/disktuned \
        --haproxy /usr/sbin/haproxy --config deploy/proxy/haproxy.cfg --stubs build/proto/gen_py

Registered in ctest as `blackbox_cluster` (label blackbox) when haproxy and PostgreSQL are there.
"""

import collections
import os
import sys
import threading
import time
import unittest

# HAProxy answers calls to a replica it has not yet taken out with an HTML 503, which grpcio logs
# once a call; the test counts those calls (UNAVAILABLE) itself.
os.environ.setdefault("GRPC_VERBOSITY", "NONE")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_blackbox as bb  # noqa: E402
import run_proxy  # noqa: E402
import local_cluster  # noqa: E402

CLIENTS = 16
SESSIONS = 32
LEASE_SECONDS = 2.0
BEFORE_KILL = 6.0  # seconds of work before the kill
DOWN = 6.0  # seconds the killed replica stays down (HAProxy takes it out in about 3 s)
AFTER_RESTART = 6.0


class Session:
    def __init__(self, index):
        self.id = f"cluster-{index:02d}"
        self.name = f"sessions/{self.id}"
        self.metadata = [("x-disktune-session", self.id)]
        self.acked = 0  # the highest revision a client was told of
        self.lock = threading.Lock()
        self.failures_after_kill = []  # (start, end) of failed calls after the kill
        self.first_ok_after_kill = None  # end time of the first call after the kill that worked
        self.ok_calls_while_down = 0
        self.fail_since = None  # start of the failing calls since the last that worked
        self.unavailable = 0.0  # seconds from a failing call to the next that worked, summed

    def outcome(self, start, ok, counting):
        with self.lock:
            if not ok and self.fail_since is None:
                self.fail_since = start
            elif ok and self.fail_since is not None:
                if counting:
                    self.unavailable += time.monotonic() - self.fail_since
                self.fail_since = None

    def ack(self, revision):
        with self.lock:
            self.acked = max(self.acked, revision)


class Stats:
    def __init__(self):
        self.lock = threading.Lock()
        self.calls = 0
        self.codes = collections.Counter()

    def count(self, code):
        with self.lock:
            self.calls += 1
            self.codes[code] += 1


class ClusterTest(bb.ServiceTestCase):
    def test_kill_a_replica_mid_tune(self):
        t_start = time.monotonic()
        pg = local_cluster.Postgres()
        replicas = []
        proxy = None
        try:
            replicas = [local_cluster.Replica(pg.url, "--lease-seconds", str(LEASE_SECONDS),
                                              "--drain-seconds", "1") for _ in range(3)]
            proxy = run_proxy.Proxy(replicas)
            self.run_cluster(pg, replicas, proxy)
        finally:
            if proxy is not None:
                proxy.stop()
            for replica in replicas:
                replica.stop()
            pg.stop()
            print(f"cluster test: {time.monotonic() - t_start:.1f} s in all", file=sys.stderr)

    def run_cluster(self, pg, replicas, proxy):
        channel = bb.grpc.insecure_channel(proxy.address)
        stub = bb.svc_grpc.PackingServiceStub(channel)
        sessions = [Session(i) for i in range(SESSIONS)]
        for i, s in enumerate(sessions):
            created = self.retry(lambda: stub.CreateSession(
                bb.create_req(bb.torus(), bb.uniform(0.03), s.id, seed=i + 1), timeout=bb.LONG,
                metadata=s.metadata))
            s.ack(created.revision)
        stats = Stats()
        stop = threading.Event()
        phase = {"killed_at": None, "down": False}
        problems = []

        def work(client):
            mine = sessions[client::CLIENTS]
            step = 0
            while not stop.is_set():
                s = mine[step % len(mine)]
                target = (0.66, 0.46)[(step // len(mine)) % 2]
                step += 1
                start = time.monotonic()
                try:
                    seen = 0
                    for message in stub.Tune(bb.svc.TuneRequest(
                            name=s.name, target_density=target, max_seconds=1.0),
                            timeout=bb.LONG, metadata=s.metadata):
                        seen = max(seen, message.revision)  # each one stored before it is sent
                        s.ack(message.revision)
                    got = stub.GetSession(bb.svc.GetSessionRequest(name=s.name),
                                          timeout=bb.LONG, metadata=s.metadata)
                    stats.count("OK")
                    s.outcome(start, True, phase["killed_at"] is not None)
                    if got.revision < seen:
                        problems.append(f"{s.name}: revision {got.revision} read after a Tune "
                                        f"acknowledged {seen}")
                    if not (got.stats.conflict_free and got.stats.maximal):
                        problems.append(f"{s.name}: not verified at {got.revision}")
                    killed = phase["killed_at"]
                    if killed is not None and start >= killed:
                        with s.lock:
                            if s.first_ok_after_kill is None:
                                s.first_ok_after_kill = time.monotonic()
                            if phase["down"]:
                                s.ok_calls_while_down += 1
                except bb.grpc.RpcError as e:
                    stats.count(e.code().name)
                    s.outcome(start, False, True)
                    killed = phase["killed_at"]
                    if killed is not None and time.monotonic() >= killed:
                        with s.lock:
                            s.failures_after_kill.append((start, time.monotonic()))
                    # Calls cut by the kill may end any way the proxy reports a lost stream.
                    cut = killed is not None and start < killed + 1.0 <= time.monotonic() + 1.0
                    if e.code() not in (bb.grpc.StatusCode.UNAVAILABLE,
                                        bb.grpc.StatusCode.ABORTED) and not (
                            cut and e.code() in (bb.grpc.StatusCode.INTERNAL,
                                                 bb.grpc.StatusCode.UNKNOWN,
                                                 bb.grpc.StatusCode.CANCELLED)):
                        problems.append(f"{s.name}: {e.code().name}: {e.details()}")
                    time.sleep(0.1)

        threads = [threading.Thread(target=work, args=(c,), daemon=True) for c in range(CLIENTS)]
        for t in threads:
            t.start()
        time.sleep(BEFORE_KILL)

        # The replica leasing the most sessions dies while it tunes them.
        owners = pg.lease_owners()
        by_pid = collections.Counter(local_cluster.owner_pid(o) for o in owners.values())
        victim = max(replicas, key=lambda r: by_pid.get(r.pid, 0))
        victim_sessions = [s for s in sessions
                           if local_cluster.owner_pid(owners.get(s.id, "")) == victim.pid]
        dead_pid = victim.pid
        print(f"sessions leased per replica before the kill: "
              f"{[by_pid.get(r.pid, 0) for r in replicas]}", file=sys.stderr)
        self.assertGreater(len(victim_sessions), 0, f"no session leased by any replica: {owners}")
        phase["down"] = True
        phase["killed_at"] = time.monotonic()
        victim.kill()
        time.sleep(DOWN)
        # Before it comes back: its sessions were taken over by the others and worked there.
        owners_down = pg.lease_owners()
        phase["down"] = False
        victim.restart()
        time.sleep(AFTER_RESTART)
        stop.set()
        for t in threads:
            t.join(timeout=60)
        killed_at = phase["killed_at"]

        # Every session readable, verified, at or past its acknowledged revision.
        for s in sessions:
            got = self.retry(lambda: stub.GetSession(bb.svc.GetSessionRequest(name=s.name),
                                                     timeout=bb.LONG, metadata=s.metadata))
            self.assertVerified(got.stats, s.name)
            self.assertGreaterEqual(got.revision, s.acked, f"{s.name}: acknowledged revision lost")
            stored = self.retry(lambda: stub.GetStats(bb.svc.GetStatsRequest(name=s.name),
                                                      timeout=bb.LONG, metadata=s.metadata))
            self.assertVerified(stored, s.name)
        channel.close()

        # A replica stopped cleanly (SIGTERM) lets go of its leases: another serves its sessions
        # at once, not after the expiry.
        owners = pg.lease_owners()
        stopping = max(replicas, key=lambda r: sum(
            1 for o in owners.values() if local_cluster.owner_pid(o) == r.pid))
        handed = [s for s in sessions
                  if local_cluster.owner_pid(owners.get(s.id, "")) == stopping.pid]
        self.assertEqual(stopping.stop(), 0, "a replica did not drain and exit 0")
        other = next(r for r in replicas if r is not stopping)
        t0 = time.monotonic()
        for s in handed:
            got = other.server.stub.GetSession(bb.svc.GetSessionRequest(name=s.name),
                                               timeout=bb.LONG)
            self.assertVerified(got.stats, s.name)
            self.assertGreaterEqual(got.revision, s.acked, f"{s.name}: acknowledged revision lost")
        print(f"after a clean stop: its {len(handed)} sessions served by another replica at once "
              f"({time.monotonic() - t0:.2f} s for all, leases of {LEASE_SECONDS} s)",
              file=sys.stderr)

        moved = [s for s in victim_sessions
                 if local_cluster.owner_pid(owners_down.get(s.id, "")) not in (None, dead_pid)]
        # From the kill to the end of the first call after it that worked (0: no call failed).
        unavailable = {s.id: (s.first_ok_after_kill - killed_at if s.failures_after_kill else 0.0)
                       for s in sessions if s.first_ok_after_kill is not None}
        victim_gaps = sorted(unavailable.get(s.id, float("inf")) for s in victim_sessions)
        other_gaps = sorted(unavailable.get(s.id, float("inf")) for s in sessions
                            if s not in victim_sessions)
        totals = sorted(s.unavailable + (time.monotonic() - s.fail_since if s.fail_since else 0)
                        for s in sessions)
        print(f"calls: {stats.calls} (Tune then GetSession), errors by code: "
              f"{dict((k, v) for k, v in stats.codes.items() if k != 'OK')}", file=sys.stderr)
        print(f"sessions on the killed replica: {len(victim_sessions)}, moved to another while it "
              f"was down: {len(moved)}", file=sys.stderr)
        print("seconds of unavailability after the kill, killed replica's sessions: "
              f"{' '.join(f'{g:.1f}' for g in victim_gaps)}", file=sys.stderr)
        print("seconds of unavailability after the kill, other sessions: "
              f"max {max(other_gaps):.1f}, sessions with any: "
              f"{sum(1 for g in other_gaps if g > 0)}", file=sys.stderr)
        print("seconds unavailable in all after the kill (the move away and, after the restart, "
              f"the move back), per session: {' '.join(f'{t:.1f}' for t in totals)}",
              file=sys.stderr)
        self.assertEqual(problems, [], "\n".join(problems[:20]))
        self.assertEqual(len(moved), len(victim_sessions),
                         f"not all of the killed replica's sessions moved: {owners_down}")
        for s in victim_sessions:
            self.assertGreater(s.ok_calls_while_down, 0,
                               f"{s.name} did not continue while its replica was down")
        self.assertGreater(stats.codes["OK"], SESSIONS)

    def retry(self, call, seconds=20):
        deadline = time.monotonic() + seconds
        while True:
            try:
                return call()
            except bb.grpc.RpcError as e:
                if (e.code() not in (bb.grpc.StatusCode.UNAVAILABLE, bb.grpc.StatusCode.ABORTED)
                        or time.monotonic() > deadline):
                    raise
                time.sleep(0.2)


def main():
    def add(parser):
        parser.add_argument("--haproxy", required=True, help="path to haproxy")
        parser.add_argument("--config", required=True, help="deploy/proxy/haproxy.cfg")

    def before():
        run_proxy.ARGS = bb.ARGS
        bb.SUITE_LIMIT = 170.0

    bb.run_suite(__doc__, "cluster suite", add_arguments=add, before=before)


if __name__ == "__main__":
    main()
