#!/usr/bin/python3
"""Fault tests of disktuned's durable store (issue 12): the real server with --data-dir, killed
with SIGKILL at random moments during Tune and Create calls and restarted on the same folder; a
corrupted database page, a foreign file, a full and a read-only data folder.

    /usr/bin/python3 run_durability.py --server build/server/service/disktuned \
        --stubs build/proto/gen_py [unittest options, e.g. -v or a test name]

Registered in ctest as `blackbox_durability` (ctest -L blackbox). DISKTUNE_KILL_SEED fixes the
random kill moments (printed at the start otherwise). The full and read-only cases need a private
mount namespace (`unshare -m`, root); they are skipped where that is not allowed.
"""

import math
import os
import random
import shutil
import signal
import sqlite3
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_blackbox as bb  # noqa: E402

ARGS = None
RNG = random.Random()
SHORT = 10.0
LONG = 60.0
SUITE_LIMIT = 420.0


class Server:
    """disktuned on a free loopback port with --data-dir `data_dir`; `prefix` runs it inside
    another command (nsenter into a mount namespace)."""

    def __init__(self, data_dir, *extra_args, prefix=(), expect_start=True):
        self.tmp = tempfile.TemporaryDirectory(prefix="disktune-durable-")
        port_file = os.path.join(self.tmp.name, "port")
        self.log_path = os.path.join(self.tmp.name, "server.log")
        self.log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            bb.guarded([*prefix, ARGS.server, "--address", "127.0.0.1:0", "--port-file",
                        port_file, "--data-dir", data_dir, *extra_args]),
            stdout=self.log, stderr=subprocess.STDOUT)
        bb.SERVERS.append(self)
        self.address = None
        if not expect_start:
            return
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"disktuned exited with {self.proc.returncode}: "
                                   f"{self.output()}")
            try:
                with open(port_file) as f:
                    text = f.read().strip()
                if text:
                    self.address = f"127.0.0.1:{int(text)}"
                    break
            except (FileNotFoundError, ValueError):
                pass
            time.sleep(0.02)
        if self.address is None:
            self.kill()
            raise RuntimeError("disktuned wrote no port within 60 s: " + self.output())
        self.channel = bb.grpc.insecure_channel(self.address)
        self.stub = bb.svc_grpc.PackingServiceStub(self.channel)

    def output(self):
        if not self.log.closed:
            self.log.flush()
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def wait_exit(self, timeout=30):
        """For a server expected to refuse to start: its exit status and output."""
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise
        return self.proc.returncode, self.output()

    def close_channel(self):
        if self.address is not None:
            self.channel.close()

    def stop(self, close_channel=True):
        """SIGTERM; SIGKILL after 15 s. `close_channel=False` when other threads may still use
        the channel: grpcio can crash if a channel is closed under a call in another thread
        (grpc/grpc#19235), so the caller joins them first and then calls close_channel()."""
        if close_channel:
            self.close_channel()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.kill()
        return self.proc.returncode

    def kill(self, close_channel=True):
        """SIGKILL; `close_channel` as for stop()."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        if close_channel:
            self.close_channel()


def points_of(stub, name, metadata=None):
    """(revision, xyr as a tuple) of one StreamPoints call (with `metadata`: a tenant's token)."""
    revision, xyr = None, []
    for chunk in stub.StreamPoints(bb.svc.StreamPointsRequest(name=name), metadata=metadata,
                                   timeout=LONG):
        if revision is None:
            revision = chunk.revision
        assert chunk.revision == revision
        xyr.extend(chunk.xyr)
    return revision, tuple(xyr)


def xyr_bytes(xyr):
    """Bit for bit: the doubles' bytes, so that -0.0 and 0.0 or NaNs are not confused."""
    return struct.pack(f"<{len(xyr)}d", *xyr)


class Observer:
    """What clients were told while a Tune ran: the newest revision any of TuneProgress,
    GetStats, StreamPoints or GetSession reported, and the points of every revision streamed."""

    def __init__(self):
        self.lock = threading.Lock()
        self.told = 0
        self.seen_points = {}

    def tell(self, revision):
        with self.lock:
            self.told = max(self.told, revision)

    def saw_points(self, revision, xyr):
        with self.lock:
            self.told = max(self.told, revision)
            self.seen_points[revision] = xyr_bytes(xyr)


class DurabilityTestCase(bb.ServiceTestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="disktune-data-")
        self.data = os.path.join(self.dir, "data")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def assertRestored(self, stub, name, told, seen_points=None, msg="", metadata=None):
        """The session is served again at or after `told`, stored, verified, and its points are
        those streamed before at that revision (when one was streamed). Returns (revision,
        points). `metadata`: the owner's token, on a server with tenants."""
        got = stub.GetSession(bb.svc.GetSessionRequest(name=name), metadata=metadata,
                              timeout=LONG)
        self.assertEqual(got.storage_state, bb.pb.STORAGE_STATE_STORED, f"{msg} {got}")
        self.assertGreaterEqual(got.revision, told, msg)
        self.assertVerified(got.stats, msg)
        stats = stub.GetStats(bb.svc.GetStatsRequest(name=name), metadata=metadata, timeout=LONG)
        self.assertEqual(stats.revision, got.revision, msg)
        revision, xyr = points_of(stub, name, metadata)
        self.assertEqual(revision, got.revision, msg)
        if seen_points is not None and revision in seen_points:
            self.assertEqual(xyr_bytes(xyr), seen_points[revision],
                             f"{msg}: points at revision {revision} differ after the restart")
        return revision, xyr


class TuneKillTest(DurabilityTestCase):
    """20 times: a Tune (with readers) is killed with SIGKILL at a random moment, the server is
    restarted on the same folder, and every session must come back at or after the last revision
    a client was told of, verified, and bit for bit equal to what was streamed at that revision."""

    KILLS = 20

    def test_kill_during_tune(self):
        server = Server(self.data)
        stub = server.stub
        sessions = {}
        # A torus of about 7000 disks, a radial-sizing torus, a boundary-conforming polygon:
        # small enough that a reader streams most revisions (a slice is 50 ms), large enough that
        # a Tune to 0.85 or 0.4 takes seconds.
        requests = [
            bb.create_req(bb.torus(), bb.uniform(0.01), "uniform", seed=3),
            bb.create_req(bb.torus(), bb.pb.Sizing(radial=bb.pb.RadialSizing(
                center_x=0.5, center_y=0.5, r_center=0.008, slope=0.02, r_min=0.008,
                r_max=0.016)), "radial", seed=4),
            bb.create_req(bb.polygon(bb.SQUARE), bb.uniform(0.01), "conforming", seed=5,
                          conforming=True),
        ]
        for req in requests:
            s = stub.CreateSession(req, timeout=LONG)
            self.assertEqual(s.storage_state, bb.pb.STORAGE_STATE_STORED)
            sessions[s.name] = {"told": s.revision, "points": {}}
            revision, xyr = points_of(stub, s.name)
            sessions[s.name]["points"][revision] = xyr_bytes(xyr)
        names = list(sessions)
        exact = 0
        ahead = []  # restored revision minus the last one told, per kill
        try:
            # The last round stops the server with SIGTERM instead (it drains the Tune).
            for kill in range(self.KILLS + 1):
                sigterm = kill == self.KILLS
                name = names[kill % len(names)]
                target = 0.85 if (kill // len(names)) % 2 == 0 else 0.4
                observer = Observer()
                stop = threading.Event()

                def tune():
                    try:
                        for message in stub.Tune(bb.svc.TuneRequest(name=name,
                                                                   target_density=target),
                                                 timeout=LONG):
                            observer.tell(message.revision)
                            if message.done:
                                observer.tell(message.stats.revision)
                    except (bb.grpc.RpcError, ValueError):
                        pass

                def stream():
                    reader = bb.svc_grpc.PackingServiceStub(server.channel)
                    while not stop.is_set():
                        try:
                            revision, xyr = points_of(reader, name)
                            observer.saw_points(revision, xyr)
                        except (bb.grpc.RpcError, ValueError):
                            return

                def stats():
                    reader = bb.svc_grpc.PackingServiceStub(server.channel)
                    while not stop.is_set():
                        try:
                            observer.tell(reader.GetStats(bb.svc.GetStatsRequest(name=name),
                                                          timeout=SHORT).revision)
                            observer.tell(reader.GetSession(bb.svc.GetSessionRequest(name=name),
                                                            timeout=SHORT).revision)
                        except (bb.grpc.RpcError, ValueError):
                            return

                threads = [threading.Thread(target=f) for f in (tune, stream, stats)]
                for t in threads:
                    t.start()
                delay = RNG.uniform(0.05, 2.5)
                time.sleep(delay)
                # The channel is closed only once the readers are done with it.
                if sigterm:
                    self.assertEqual(server.stop(close_channel=False), 0, server.output())
                else:
                    server.kill(close_channel=False)  # SIGKILL
                stop.set()
                for t in threads:
                    t.join(timeout=LONG)
                server.close_channel()
                state = sessions[name]
                state["told"] = max(state["told"], observer.told)
                state["points"].update(observer.seen_points)

                server = Server(self.data)
                stub = server.stub
                for other, st in sessions.items():
                    how = "SIGTERM" if sigterm else f"kill {kill + 1}"
                    msg = f"{how} after {delay:.2f} s tuning {name}: {other}"
                    revision, xyr = self.assertRestored(stub, other, st["told"], st["points"],
                                                        msg)
                    if other == name and not sigterm:
                        ahead.append(revision - st["told"])
                        exact += revision in st["points"]
                    st["told"] = revision
                    st["points"] = {revision: xyr_bytes(xyr)}
                listed = stub.ListSessions(bb.svc.ListSessionsRequest(), timeout=SHORT)
                self.assertEqual(sorted(s.name for s in listed.sessions), sorted(names))
            print(f"\n  {self.KILLS} kills: restored revision minus the last one told {ahead}; "
                  f"{exact} of them had been streamed before the kill and compared bit for bit "
                  "(the others were committed after the last revision a client saw)",
                  file=sys.stderr)
        finally:
            self.assertEqual(server.stop(), 0, server.output())


class CreateKillTest(DurabilityTestCase):
    """SIGKILL during a Create: after the restart the session is either absent or whole
    (verified, stored), and the database holds no part of a session."""

    def test_kill_during_create(self):
        outcomes = []
        server = Server(self.data)
        for kill in range(5):
            name = f"sessions/big{kill}"
            req = bb.create_req(bb.torus(), bb.uniform(bb.radius_for(200000)), f"big{kill}",
                                seed=kill)
            call = server.stub.CreateSession.future(req, timeout=LONG)
            # From the start of sampling to past the store's commit (about 1 s unloaded, several
            # on a loaded machine): some kills find it absent, some whole.
            time.sleep(RNG.uniform(0.05, 1.0 + 1.5 * kill))
            finished = call.done()
            server.kill(close_channel=False)
            try:  # the call ends (UNAVAILABLE) before its channel is closed
                call.result(timeout=SHORT)
            except (bb.grpc.RpcError, bb.grpc.FutureTimeoutError):
                pass
            server.close_channel()
            server = Server(self.data)
            try:
                got = server.stub.GetSession(bb.svc.GetSessionRequest(name=name), timeout=LONG)
                self.assertEqual(got.storage_state, bb.pb.STORAGE_STATE_STORED)
                self.assertEqual(got.revision, 1)
                self.assertVerified(got.stats, name)
                outcomes.append("whole")
            except bb.grpc.RpcError as e:
                self.assertEqual(e.code(), bb.grpc.StatusCode.NOT_FOUND, e.details())
                self.assertFalse(finished and call.exception() is None,
                                 f"{name} was acknowledged and is gone")
                outcomes.append("absent")
        self.assertEqual(server.stop(), 0)
        db = sqlite3.connect(os.path.join(self.data, "sessions.db"))
        try:
            stored = {row[0] for row in db.execute("SELECT id FROM sessions")}
            states = {row[0] for row in db.execute("SELECT session_id FROM states WHERE kind = 0")}
            orphans = db.execute("SELECT count(*) FROM states WHERE session_id NOT IN "
                                 "(SELECT id FROM sessions)").fetchone()[0]
        finally:
            db.close()
        self.assertEqual(stored, states, "a session without its initial points")
        self.assertEqual(orphans, 0)
        print(f"\n  kills during Create: {outcomes}", file=sys.stderr)


def bearer(token):
    return (("authorization", f"Bearer {token}"),)


class TenantRestartTest(DurabilityTestCase):
    """Sessions are stored under their tenant: after a SIGKILL and a restart each tenant has its
    own sessions back (bit for bit, at their revisions) and no other's, even under the same id,
    and the restored sessions count against the tenant's quota."""

    ALICE = "alice-token-0123456789abcdef"
    BOB = "bob-token-fedcba9876543210"

    def test_sessions_come_back_under_their_tenant_only(self):
        tokens = os.path.join(self.dir, "tokens")
        with open(tokens, "w") as f:
            f.write(f"{self.ALICE} alice max_sessions=2\n{self.BOB} bob\n")
        alice, bob = bearer(self.ALICE), bearer(self.BOB)
        server = Server(self.data, "--auth-tokens", tokens)
        try:
            # Both tenants have a "shared" (different packings); alice also has "mine", tuned.
            for sid, seed, md in [("shared", 1, alice), ("mine", 2, alice), ("shared", 3, bob)]:
                server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.02), sid,
                                                        seed=seed), metadata=md, timeout=LONG)
            list(server.stub.Tune(bb.svc.TuneRequest(name="sessions/mine", target_density=0.6),
                                  metadata=alice, timeout=LONG))
            before = {(who, name): points_of(server.stub, name, md)
                      for who, md, names in [("alice", alice, ["sessions/shared", "sessions/mine"]),
                                             ("bob", bob, ["sessions/shared"])]
                      for name in names}
            self.assertNotEqual(before[("alice", "sessions/shared")][1],
                                before[("bob", "sessions/shared")][1])
        finally:
            server.kill()  # SIGKILL

        server = Server(self.data, "--auth-tokens", tokens)
        try:
            self.assertIn("restored sessions/mine of tenant alice", server.output())
            for (who, name), (revision, xyr) in before.items():
                md = alice if who == "alice" else bob
                got, points = self.assertRestored(server.stub, name, revision,
                                                  {revision: xyr_bytes(xyr)}, f"{who} {name}", md)
                self.assertEqual(got, revision, f"{who} {name}")
            listed = {who: sorted(s.name for s in server.stub.ListSessions(
                bb.svc.ListSessionsRequest(), metadata=md, timeout=SHORT).sessions)
                for who, md in [("alice", alice), ("bob", bob)]}
            self.assertEqual(listed, {"alice": ["sessions/mine", "sessions/shared"],
                                      "bob": ["sessions/shared"]})
            # Another tenant's restored session does not exist for bob, whatever the call.
            for call in [
                    lambda: server.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/mine"),
                                                   metadata=bob, timeout=SHORT),
                    lambda: points_of(server.stub, "sessions/mine", bob),
                    lambda: list(server.stub.Tune(bb.svc.TuneRequest(name="sessions/mine",
                                                                     target_density=0.7),
                                                  metadata=bob, timeout=SHORT)),
                    lambda: server.stub.DeleteSession(
                        bb.svc.DeleteSessionRequest(name="sessions/mine"), metadata=bob,
                        timeout=SHORT)]:
                self.assertStatus(call, bb.grpc.StatusCode.NOT_FOUND, "sessions/mine",
                                  forbid=["alice"])
            self.assertStatus(lambda: server.stub.ListSessions(bb.svc.ListSessionsRequest(),
                                                               timeout=SHORT),
                              bb.grpc.StatusCode.UNAUTHENTICATED)
            # alice's two restored sessions fill her max_sessions=2; bob may still create.
            self.assertStatus(lambda: server.stub.CreateSession(
                bb.create_req(bb.torus(), bb.uniform(0.05), "third"), metadata=alice,
                timeout=LONG), bb.grpc.StatusCode.RESOURCE_EXHAUSTED, "max_sessions 2")
            server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.05), "third"),
                                      metadata=bob, timeout=LONG)
            # The unchanged session of alice is still hers alone after bob deletes his "shared".
            server.stub.DeleteSession(bb.svc.DeleteSessionRequest(name="sessions/shared"),
                                      metadata=bob, timeout=SHORT)
        finally:
            self.assertEqual(server.stop(), 0, server.output())
        server = Server(self.data, "--auth-tokens", tokens)
        try:
            revision, xyr = before[("alice", "sessions/shared")]
            self.assertRestored(server.stub, "sessions/shared", revision,
                                {revision: xyr_bytes(xyr)}, "alice's shared", alice)
            self.assertStatus(lambda: server.stub.GetSession(
                bb.svc.GetSessionRequest(name="sessions/shared"), metadata=bob, timeout=SHORT),
                bb.grpc.StatusCode.NOT_FOUND)
        finally:
            self.assertEqual(server.stop(), 0, server.output())


class SchemaMigrationTest(DurabilityTestCase):
    """A database of schema 1 (sessions keyed by id alone, before tenants were stored) is
    migrated at start: its sessions come back whole, under the tenant they were stored with."""

    def test_schema_1_is_migrated(self):
        server = Server(self.data)
        try:
            s = server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.02), "old",
                                                        seed=8), timeout=LONG)
            list(server.stub.Tune(bb.svc.TuneRequest(name=s.name, target_density=0.6),
                                  timeout=LONG))
            before = points_of(server.stub, s.name)
        finally:
            self.assertEqual(server.stop(), 0, server.output())
        # The same rows in schema 1's tables.
        db = sqlite3.connect(os.path.join(self.data, "sessions.db"))
        db.executescript("""
            BEGIN;
            CREATE TABLE sessions1(id TEXT PRIMARY KEY, tenant TEXT NOT NULL DEFAULT '',
                                   spec BLOB NOT NULL, tunes_started INTEGER NOT NULL DEFAULT 0);
            INSERT INTO sessions1 SELECT id, tenant, spec, tunes_started FROM sessions;
            CREATE TABLE states1(session_id TEXT NOT NULL REFERENCES sessions(id),
                                 kind INTEGER NOT NULL, revision INTEGER NOT NULL,
                                 digest INTEGER NOT NULL, data BLOB NOT NULL,
                                 PRIMARY KEY(session_id, kind));
            INSERT INTO states1 SELECT session_id, kind, revision, digest, data FROM states;
            CREATE TABLE revisions1(session_id TEXT NOT NULL REFERENCES sessions(id),
                                    revision INTEGER NOT NULL, digest INTEGER NOT NULL,
                                    data BLOB NOT NULL, PRIMARY KEY(session_id, revision));
            INSERT INTO revisions1 SELECT session_id, revision, digest, data FROM revisions;
            DROP TABLE revisions; DROP TABLE states; DROP TABLE sessions;
            ALTER TABLE sessions1 RENAME TO sessions;
            ALTER TABLE states1 RENAME TO states;
            ALTER TABLE revisions1 RENAME TO revisions;
            PRAGMA user_version = 1;
            COMMIT;""")
        db.close()
        server = Server(self.data)
        try:
            self.assertRestored(server.stub, s.name, before[0], {before[0]: xyr_bytes(before[1])},
                                "migrated from schema 1")
        finally:
            self.assertEqual(server.stop(), 0, server.output())
        db = sqlite3.connect(os.path.join(self.data, "sessions.db"))
        try:
            self.assertEqual(db.execute("PRAGMA user_version").fetchone()[0], 2)
            self.assertEqual(db.execute("PRAGMA foreign_key_check").fetchall(), [])
        finally:
            db.close()


class NonObtuseKillTest(DurabilityTestCase):
    """Non-obtuse tuning goes through the same journal: a SIGKILL during it restores at or after
    the last revision told, and the result of one that finished is restored bit for bit."""

    def non_obtuse(self, name):
        return bb.svc.TuneRequest(name=name, objective=bb.svc.TUNE_OBJECTIVE_NON_OBTUSE)

    def test_kill_during_and_after_non_obtuse_tune(self):
        server = Server(self.data)
        try:
            big = server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.004), "big",
                                                          seed=6), timeout=LONG)
            small = server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.02),
                                                            "small", seed=7), timeout=LONG)
            # Killed as soon as a progress message said the big one moved on.
            told = big.revision
            for message in server.stub.Tune(self.non_obtuse(big.name), timeout=LONG):
                told = max(told, message.revision)
                if message.revision > big.revision:
                    break
            self.assertGreater(told, big.revision)
        finally:
            server.kill()  # SIGKILL
        server = Server(self.data)
        try:
            self.assertRestored(server.stub, big.name, told, msg="killed during non-obtuse")
            final = None
            for message in server.stub.Tune(self.non_obtuse(small.name), timeout=LONG):
                final = message
            self.assertTrue(final.done)
            self.assertIn(final.stop_reason, (bb.svc.STOP_REASON_NON_OBTUSE,
                                              bb.svc.STOP_REASON_OBTUSE_LEFT), str(final))
            self.assertGreater(final.revision, small.revision)
            tuned = points_of(server.stub, small.name)
            self.assertEqual(tuned[0], final.revision)
        finally:
            server.kill()  # SIGKILL, right after the Tune's final message
        server = Server(self.data)
        try:
            revision, _ = self.assertRestored(server.stub, small.name, final.revision,
                                              {tuned[0]: xyr_bytes(tuned[1])}, "non-obtuse result")
            self.assertEqual(revision, final.revision)
            # The restored packing's mesh is the tuned one (the final message's figures).
            chunks = list(server.stub.GetMesh(bb.svc.GetMeshRequest(name=small.name),
                                              timeout=LONG))
            self.assertEqual(chunks[0].revision, final.revision)
            self.assertEqual(chunks[0].quality.obtuse_count,
                             final.non_obtuse.quality.obtuse_count, str(chunks[0].quality))
            self.assertEqual(chunks[0].quality.max_angle_deg,
                             final.non_obtuse.quality.max_angle_deg)
        finally:
            self.assertEqual(server.stop(), 0, server.output())


def torus_surface(nu=48, nv=24, major=1.0, minor=0.4):
    """A closed triangulated torus in 3D (a surface domain, issue 13)."""
    mesh = bb.pb.SurfaceMesh()
    for i in range(nu):
        u = 2 * math.pi * i / nu
        for j in range(nv):
            v = 2 * math.pi * j / nv
            mesh.vertex_coordinates.extend([(major + minor * math.cos(v)) * math.cos(u),
                                            (major + minor * math.cos(v)) * math.sin(u),
                                            minor * math.sin(v)])
    for i in range(nu):
        for j in range(nv):
            a, b = i * nv + j, ((i + 1) % nu) * nv + j
            c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
            mesh.triangle_indices.extend([a, b, c, a, c, d])
    return bb.pb.Domain(surface_mesh=mesh)


def surface_points_of(stub, name):
    """(revision, x y z r of every centre as a tuple) of one StreamPoints call on a surface."""
    revision, xyzr = None, []
    for chunk in stub.StreamPoints(bb.svc.StreamPointsRequest(name=name), timeout=LONG):
        if revision is None:
            revision = chunk.revision
        assert len(chunk.z) * 3 == len(chunk.xyr)
        for i, z in enumerate(chunk.z):
            xyzr.extend([chunk.xyr[3 * i], chunk.xyr[3 * i + 1], z, chunk.xyr[3 * i + 2]])
    return revision, tuple(xyzr)


class SurfaceKillTest(DurabilityTestCase):
    """Surface sessions (issue 13) are stored too: after a SIGKILL and a restart each one is
    served again, STORED and verified, its centres bit for bit; a SIGKILL during a surface Create
    leaves it either absent or whole."""

    def test_surface_sessions_survive_sigkill(self):
        server = Server(self.data)
        try:
            made = {}
            for seed, r in ((1, 0.03), (2, 0.05)):
                s = server.stub.CreateSession(
                    bb.create_req(torus_surface(), bb.uniform(r), f"surface{seed}", seed=seed),
                    timeout=LONG)
                self.assertEqual(s.storage_state, bb.pb.STORAGE_STATE_STORED)
                self.assertVerified(s.stats, s.name)
                made[s.name] = (s.stats.disk_count, surface_points_of(server.stub, s.name))
            # A third one killed at a random moment of its Create.
            call = server.stub.CreateSession.future(
                bb.create_req(torus_surface(), bb.uniform(0.02), "surface3", seed=3),
                timeout=LONG)
            time.sleep(RNG.uniform(0.05, 2.0))
            finished = call.done()
        finally:
            server.kill()  # SIGKILL
        server = Server(self.data)
        try:
            for name, (count, (revision, xyzr)) in made.items():
                got = server.stub.GetSession(bb.svc.GetSessionRequest(name=name), timeout=LONG)
                self.assertEqual(got.storage_state, bb.pb.STORAGE_STATE_STORED, name)
                self.assertVerified(got.stats, name)
                self.assertEqual(got.stats.disk_count, count, name)
                self.assertEqual(got.revision, revision, name)
                again = surface_points_of(server.stub, name)
                self.assertEqual(again[0], revision, name)
                self.assertEqual(xyr_bytes(again[1]), xyr_bytes(xyzr),
                                 f"{name}: centres differ after the restart")
            try:
                got = server.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/surface3"),
                                             timeout=LONG)
                self.assertEqual(got.storage_state, bb.pb.STORAGE_STATE_STORED)
                self.assertVerified(got.stats, "surface3")
                outcome = "whole"
            except bb.grpc.RpcError as e:
                self.assertEqual(e.code(), bb.grpc.StatusCode.NOT_FOUND, e.details())
                self.assertFalse(finished and call.exception() is None,
                                 "surface3 was acknowledged and is gone")
                outcome = "absent"
            self.assertIn("disks on a surface", server.output())
            print(f"\n  surface sessions restored bit for bit: {len(made)}; "
                  f"killed during Create: {outcome}", file=sys.stderr)
        finally:
            self.assertEqual(server.stop(), 0, server.output())


class DamagedDatabaseTest(DurabilityTestCase):
    """A corrupted page, a changed record, a foreign file: clear errors, never a crash, and never
    a damaged session served as if it were whole."""

    def make_sessions(self):
        server = Server(self.data)
        for sid, seed in [("first", 1), ("second", 2)]:
            server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.01), sid, seed=seed),
                                      timeout=LONG)
        list(server.stub.Tune(bb.svc.TuneRequest(name="sessions/first", target_density=0.6),
                              timeout=LONG))
        self.assertEqual(server.stop(), 0)
        # Everything into the database file itself (the server leaves it in the WAL).
        db = sqlite3.connect(os.path.join(self.data, "sessions.db"))
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        blob = db.execute("SELECT data FROM states WHERE session_id = 'second'").fetchone()[0]
        page_size = db.execute("PRAGMA page_size").fetchone()[0]
        root = db.execute("SELECT rootpage FROM sqlite_schema WHERE name = 'sessions'").fetchone()[0]
        db.close()
        return blob, page_size, root

    def assertRefusesToStart(self, *fragments):
        code, output = Server(self.data, expect_start=False).wait_exit()
        self.assertEqual(code, 1, output)  # an error exit, not a signal
        for fragment in fragments:
            self.assertIn(fragment, output)
        return output

    def test_corrupted_page_detected_at_start(self):
        _, page_size, root = self.make_sessions()
        path = os.path.join(self.data, "sessions.db")
        with open(path, "r+b") as f:
            f.seek((root - 1) * page_size)
            f.write(b"\xa5" * page_size)  # the sessions table's root page
        self.assertRefusesToStart("damaged", path)

    def test_changed_record_reported_not_served(self):
        blob, _, _ = self.make_sessions()
        path = os.path.join(self.data, "sessions.db")
        with open(path, "rb") as f:
            content = f.read()
        probe = blob[len(blob) // 2:len(blob) // 2 + 64]
        at = content.find(probe)
        self.assertGreater(at, 0)
        with open(path, "r+b") as f:
            f.seek(at + 10)
            f.write(bytes([content[at + 10] ^ 0x01]))  # one bit of one centre
        server = Server(self.data)
        try:
            got = server.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/second"),
                                         timeout=SHORT)
            self.assertEqual(got.storage_state, bb.pb.STORAGE_STATE_DAMAGED)
            self.assertIn("checksum", got.storage_error)
            for call in [
                lambda: server.stub.GetStats(bb.svc.GetStatsRequest(name="sessions/second"),
                                             timeout=SHORT),
                lambda: server.stub.StreamPoints(
                    bb.svc.StreamPointsRequest(name="sessions/second"), timeout=SHORT),
                lambda: server.stub.Tune(bb.svc.TuneRequest(name="sessions/second",
                                                           target_density=0.6), timeout=SHORT),
            ]:
                self.assertStatus(call, bb.grpc.StatusCode.DATA_LOSS, "sessions/second")
            self.assertIn("sessions/second", server.output())
            self.assertIn("DAMAGED", server.output())
            first = server.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/first"),
                                           timeout=SHORT)
            self.assertEqual(first.storage_state, bb.pb.STORAGE_STATE_STORED)
            self.assertVerified(first.stats)
            listed = server.stub.ListSessions(bb.svc.ListSessionsRequest(), timeout=SHORT)
            self.assertEqual(len(listed.sessions), 2)
            server.stub.DeleteSession(bb.svc.DeleteSessionRequest(name="sessions/second"),
                                      timeout=SHORT)
        finally:
            self.assertEqual(server.stop(), 0)

    def test_garbage_file(self):
        os.makedirs(self.data)
        with open(os.path.join(self.data, "sessions.db"), "wb") as f:
            f.write(os.urandom(20000))
        self.assertRefusesToStart("not a SQLite database")

    def test_foreign_database(self):
        os.makedirs(self.data)
        db = sqlite3.connect(os.path.join(self.data, "sessions.db"))
        db.execute("CREATE TABLE accounts(id INTEGER PRIMARY KEY, owner TEXT)")
        db.commit()
        db.close()
        self.assertRefusesToStart("another program's")

    def test_second_server_on_the_same_folder(self):
        server = Server(self.data)
        try:
            self.assertRefusesToStart("in use by another disktuned")
        finally:
            self.assertEqual(server.stop(), 0)


class MountNamespace:
    """A private mount namespace held by a sleeping process, with a small tmpfs at `path`."""

    def __init__(self, path, size):
        self.path = path
        self.holder = subprocess.Popen(bb.guarded(["unshare", "-m", "--propagation", "private",
                                                   "sleep", "600"]), stderr=subprocess.DEVNULL)
        time.sleep(0.2)
        ok = self.holder.poll() is None and self.run("mount", "-t", "tmpfs", "-o",
                                                     f"size={size}", "tmpfs", path) == 0
        if not ok:
            self.close()
            raise unittest.SkipTest("no private mount namespace here (unshare -m needs root)")

    def prefix(self):
        return ["nsenter", "-t", str(self.holder.pid), "-m", "--"]

    def run(self, *command):
        return subprocess.call([*self.prefix(), *command], stderr=subprocess.DEVNULL)

    def close(self):
        if self.holder.poll() is None:
            self.holder.kill()
            self.holder.wait()


class FullAndReadOnlyFolderTest(DurabilityTestCase):
    def setUp(self):
        super().setUp()
        os.makedirs(self.data)
        self.ns = MountNamespace(self.data, "8m")

    def tearDown(self):
        self.ns.close()
        super().tearDown()

    def test_full_folder(self):
        ns = self.ns
        server = Server(self.data, prefix=ns.prefix())
        try:
            s = server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.004), "full",
                                                        seed=1), timeout=LONG)
            # Fill the folder to a few hundred kB of free space.
            ns.run("sh", "-c", f"dd if=/dev/zero of={self.data}/filler bs=64k 2>/dev/null; "
                               f"rm -f {self.data}/filler; "
                               f"dd if=/dev/zero of={self.data}/filler bs=64k count=$(( "
                               f"$(stat -f -c %a {self.data}) * $(stat -f -c %S {self.data}) "
                               f"/ 65536 - 4 )) 2>/dev/null")
            told = s.revision
            error = None
            try:
                for message in server.stub.Tune(bb.svc.TuneRequest(name=s.name,
                                                                   target_density=0.85),
                                                timeout=LONG):
                    told = max(told, message.revision)
            except bb.grpc.RpcError as e:
                error = e
            self.assertIsNotNone(error, "the Tune did not fill the folder")
            self.assertEqual(error.code(), bb.grpc.StatusCode.RESOURCE_EXHAUSTED, error.details())
            self.assertIn("full", error.details())
            got = server.stub.GetSession(bb.svc.GetSessionRequest(name=s.name), timeout=LONG)
            self.assertGreaterEqual(got.revision, told)
            self.assertVerified(got.stats)
            before = points_of(server.stub, s.name)
            # Creates are refused clearly too.
            self.assertStatus(lambda: server.stub.CreateSession(
                bb.create_req(bb.torus(), bb.uniform(0.004), "more", seed=2), timeout=LONG),
                bb.grpc.StatusCode.RESOURCE_EXHAUSTED, "full")
            server.kill()
            ns.run("rm", "-f", f"{self.data}/filler")
            server = Server(self.data, prefix=ns.prefix())
            revision, xyr = self.assertRestored(server.stub, s.name, got.revision,
                                                {before[0]: xyr_bytes(before[1])})
            self.assertEqual(revision, got.revision)
            with self.assertRaises(bb.grpc.RpcError):
                server.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/more"),
                                       timeout=SHORT)
        finally:
            server.stop()

    def test_read_only_folder(self):
        """A folder that cannot be written is refused at start (a read-only remount needs the
        files closed, so it happens between two runs); the sessions in it are intact after."""
        ns = self.ns
        server = Server(self.data, prefix=ns.prefix())
        s = server.stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(0.01), "ro", seed=1),
                                      timeout=LONG)
        before = points_of(server.stub, s.name)
        self.assertEqual(server.stop(), 0)
        self.assertEqual(ns.run("mount", "-o", "remount,ro", self.data), 0)
        code, output = Server(self.data, prefix=ns.prefix(), expect_start=False).wait_exit()
        self.assertEqual(code, 1, output)
        self.assertIn("cannot be written", output)
        self.assertIn("Read-only file system", output)
        self.assertEqual(ns.run("mount", "-o", "remount,rw", self.data), 0)
        server = Server(self.data, prefix=ns.prefix())
        try:
            self.assertRestored(server.stub, s.name, s.revision,
                                {before[0]: xyr_bytes(before[1])})
        finally:
            self.assertEqual(server.stop(), 0)


def setup():
    global ARGS
    ARGS = bb.ARGS
    seed = int(os.environ.get("DISKTUNE_KILL_SEED", str(random.randrange(1 << 30))))
    RNG.seed(seed)
    print(f"durability suite: kill moments from DISKTUNE_KILL_SEED={seed}", file=sys.stderr)


if __name__ == "__main__":
    bb.SUITE_LIMIT = SUITE_LIMIT
    bb.run_suite(__doc__, "durability suite", before=setup, module=sys.modules[__name__])
