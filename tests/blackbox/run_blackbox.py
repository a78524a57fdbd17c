#!/usr/bin/python3
"""Black-box tests of disktuned: a Python grpcio client built from proto/disktune/v1 against the
real server binary, started here on a free loopback port and stopped at the end.

    /usr/bin/python3 run_blackbox.py --server build/server/service/disktuned \
        --stubs build/proto/gen_py [unittest options, e.g. -v or a test name]

Registered in ctest as `blackbox` (ctest -L blackbox). Plain unittest, no pytest. Every call has
a deadline; the whole suite takes about a minute or less.
"""

import argparse
import importlib.util
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

ARGS = None  # filled in by main()
SUITE_LIMIT = 90.0  # seconds: past this the watchdog kills the servers and fails the run
SERVERS = []  # every Server started, for the watchdog

# Deadlines (seconds). Small calls get SHORT, creates and tunes of the sizes used here LONG.
SHORT = 10.0
LONG = 30.0


def load_stubs(stub_dir):
    """Imports the generated modules. grpc/health/v1/health_pb2.py cannot be imported as
    grpc.health... (the installed grpc package shadows the generated folder), so it is loaded from
    its file and called through a generic stub."""
    if not os.path.isfile(os.path.join(stub_dir, "disktune", "v1", "packing_service_pb2.py")):
        sys.exit(f"run_blackbox: no generated stubs in {stub_dir}; build the CMake target "
                 "disktune_proto_python (cmake --build BUILD --target disktune_proto_python)")
    if not os.access(ARGS.server, os.X_OK):
        sys.exit(f"run_blackbox: {ARGS.server} is not an executable; build the target disktuned")
    sys.path.insert(0, stub_dir)
    global grpc, pb, svc, svc_grpc, health_pb2
    # No fork happens under gRPC here (see guarded): its fork handlers are not wanted.
    os.environ.setdefault("GRPC_ENABLE_FORK_SUPPORT", "false")
    import grpc  # noqa: F401
    from disktune.v1 import packing_pb2 as pb
    from disktune.v1 import packing_service_pb2 as svc
    from disktune.v1 import packing_service_pb2_grpc as svc_grpc
    path = os.path.join(stub_dir, "grpc", "health", "v1", "health_pb2.py")
    spec = importlib.util.spec_from_file_location("disktune_blackbox_health_pb2", path)
    health_pb2 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(health_pb2)


def guarded(command):
    """`command` run so that it gets SIGKILL when this runner dies (ctest's timeout included), and
    no disktuned outlives the suite: setpriv sets the death signal and execs it. Not a preexec_fn:
    that makes Python fork() where it would vfork(), and a fork runs gRPC's fork handlers, which
    wait for its thread pool to go idle (it may not while calls to a killed server are winding
    down: the suite hung there)."""
    return ["setpriv", "--pdeathsig", "KILL", "--", *command]


def start_watchdog():
    def fire():
        print(f"black-box suite: over {SUITE_LIMIT:.0f} s, killing the servers", file=sys.stderr)
        for server in SERVERS:
            server.kill()
        os._exit(1)

    timer = threading.Timer(SUITE_LIMIT, fire)
    timer.daemon = True
    timer.start()


class Server:
    """One disktuned process on 127.0.0.1, its port picked by the server itself (port 0, reported
    through --port-file: no race with other processes for the port)."""

    def __init__(self, *extra_args, address="127.0.0.1:0", credentials=None):
        """`credentials`: grpc channel credentials for a TLS server (None: plaintext)."""
        self.tmp = tempfile.TemporaryDirectory(prefix="disktune-blackbox-")
        port_file = os.path.join(self.tmp.name, "port")
        self.log_path = os.path.join(self.tmp.name, "server.log")
        self.log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            guarded([ARGS.server, "--address", address, "--port-file", port_file,
                     "--data-dir", os.path.join(self.tmp.name, "data"), *extra_args]),
            stdout=self.log, stderr=subprocess.STDOUT)
        SERVERS.append(self)
        deadline = time.monotonic() + 15
        port = None
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"disktuned exited with {self.proc.returncode}: {self.output()}")
            try:
                with open(port_file) as f:
                    text = f.read().strip()
                if text:
                    port = int(text)
                    break
            except (FileNotFoundError, ValueError):
                pass
            time.sleep(0.02)
        if port is None:
            self.kill()
            raise RuntimeError("disktuned wrote no port within 15 s")
        self.address = f"127.0.0.1:{port}"
        self.channel = (grpc.insecure_channel(self.address) if credentials is None
                        else grpc.secure_channel(self.address, credentials))
        self.stub = svc_grpc.PackingServiceStub(self.channel)
        self.health_check = self.channel.unary_unary(
            "/grpc.health.v1.Health/Check",
            request_serializer=health_pb2.HealthCheckRequest.SerializeToString,
            response_deserializer=health_pb2.HealthCheckResponse.FromString)
        # Wait for health: SERVING for "".
        while True:
            try:
                r = self.health_check(health_pb2.HealthCheckRequest(service=""), timeout=1)
                if r.status == health_pb2.HealthCheckResponse.SERVING:
                    break
            except grpc.RpcError:
                pass
            if time.monotonic() > deadline:
                self.kill()
                raise RuntimeError("disktuned not SERVING within 15 s")
            time.sleep(0.05)

    def output(self):
        self.log.flush()
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def stop(self):
        """SIGTERM (drains, should exit 0); SIGKILL after 12 s. Returns the exit status."""
        self.channel.close()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=12)
            except subprocess.TimeoutExpired:
                self.kill()
        self.log.close()
        code = self.proc.returncode
        self.tmp.cleanup()
        return code

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def torus(side=1.0):
    return pb.Domain(periodic_square=pb.PeriodicSquare(side=side))


def polygon(wkt):
    return pb.Domain(polygon=pb.PolygonWkt(wkt=wkt))


def uniform(r):
    return pb.Sizing(uniform=pb.UniformSizing(radius=r))


def session(domain, sizing, seed=None, conforming=False):
    s = pb.Session(domain=domain, sizing=sizing, boundary_conforming=conforming)
    if seed is not None:
        s.seed = seed
    return s


def create_req(domain, sizing, session_id="", seed=1, conforming=False):
    return svc.CreateSessionRequest(session=session(domain, sizing, seed, conforming),
                                    session_id=session_id)


def radius_for(n, area=1.0):
    """The radius at which MPS (density about 0.547) puts about n disks in the area."""
    return math.sqrt(0.547 * area * 4 / (math.pi * n))


SQUARE = "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))"


class ServiceTestCase(unittest.TestCase):
    """Helpers shared by the cases."""

    def assertStatus(self, call, code, *fragments, forbid=()):
        """call() must fail with `code`; the message must contain every fragment (and none of
        `forbid`). Returns the message."""
        with self.assertRaises(grpc.RpcError) as cm:
            result = call()
            # A streaming call fails when read.
            if hasattr(result, "__iter__") and not isinstance(result, (str, bytes)):
                for _ in result:
                    pass
        err = cm.exception
        message = err.details() or ""
        self.assertEqual(err.code(), code, f"message: {message!r}")
        for fragment in fragments:
            self.assertIn(fragment, message)
        for fragment in forbid:
            self.assertNotIn(fragment, message)
        return message

    def assertVerified(self, stats, msg=""):
        self.assertTrue(stats.conflict_free, f"{msg} not conflict-free: {stats}")
        self.assertTrue(stats.maximal, f"{msg} not maximal: {stats}")
        self.assertEqual(stats.conflict_count, 0, msg)
        self.assertGreaterEqual(stats.min_distance_ratio, 1 - 1e-9, msg)
        self.assertLessEqual(stats.max_gap_ratio, 1 + 1e-9, msg)
        self.assertGreater(stats.disk_count, 0, msg)
        self.assertGreater(stats.density, 0.25, msg)
        self.assertLess(stats.density, 0.91, msg)


class PackingServiceTest(ServiceTestCase):
    """Against one server with default options. A base session is created first and must be
    intact (same revision, verified) after the malformed requests."""

    @classmethod
    def setUpClass(cls):
        cls.server = Server()
        cls.stub = cls.server.stub
        cls.base = cls.stub.CreateSession(
            create_req(torus(), uniform(0.01), session_id="base", seed=7), timeout=LONG)

    @classmethod
    def tearDownClass(cls):
        code = cls.server.stop()
        if code != 0:
            raise AssertionError(f"disktuned exited {code} on SIGTERM (expected 0)")

    def setUp(self):
        self.created = []

    def tearDown(self):
        for name in self.created:
            try:
                self.stub.DeleteSession(svc.DeleteSessionRequest(name=name), timeout=SHORT)
            except grpc.RpcError:
                pass

    def create(self, req, timeout=LONG):
        s = self.stub.CreateSession(req, timeout=timeout)
        self.created.append(s.name)
        return s

    def assertBaseIntact(self):
        got = self.stub.GetSession(svc.GetSessionRequest(name="sessions/base"), timeout=SHORT)
        self.assertEqual(got.revision, self.base.revision)
        stats = self.stub.GetStats(svc.GetStatsRequest(name="sessions/base"), timeout=SHORT)
        self.assertEqual(stats.revision, self.base.revision)
        self.assertEqual(stats.disk_count, self.base.stats.disk_count)
        self.assertEqual(stats.density, self.base.stats.density)
        self.assertVerified(stats, "base after malformed requests")

    # ---- malformed input -------------------------------------------------------------------

    def test_base_session(self):
        self.assertEqual(self.base.name, "sessions/base")
        self.assertEqual(self.base.revision, 1)
        self.assertEqual(self.base.seed, 7)
        self.assertVerified(self.base.stats, "base")

    # (A digit first is a well-formed id in a name: server-chosen ids are 16 hex digits.)
    BAD_NAMES = ["", "base", "sessions/", "sessions/Base", "sessions/-abc", "sessions/a/b",
                 "session/base", "sessions/" + "a" * 64, "sessions/a_b", "sessions/a b",
                 "sessions/a\x00z", "sessions/\x1b[2J"]

    def test_bad_names_every_rpc(self):
        INVALID = grpc.StatusCode.INVALID_ARGUMENT
        calls = {
            "GetSession": lambda n: self.stub.GetSession(svc.GetSessionRequest(name=n),
                                                         timeout=SHORT),
            "DeleteSession": lambda n: self.stub.DeleteSession(
                svc.DeleteSessionRequest(name=n), timeout=SHORT),
            "GetStats": lambda n: self.stub.GetStats(svc.GetStatsRequest(name=n), timeout=SHORT),
            "StreamPoints": lambda n: self.stub.StreamPoints(svc.StreamPointsRequest(name=n),
                                                             timeout=SHORT),
            "Tune": lambda n: self.stub.Tune(svc.TuneRequest(name=n, target_density=0.6),
                                             timeout=SHORT),
            "GetMesh": lambda n: self.stub.GetMesh(svc.GetMeshRequest(name=n), timeout=SHORT),
            "Analyze": lambda n: self.stub.Analyze(svc.AnalyzeRequest(name=n), timeout=SHORT),
        }
        for rpc, call in calls.items():
            for name in self.BAD_NAMES:
                with self.subTest(rpc=rpc, name=name):
                    message = self.assertStatus(lambda: call(name), INVALID,
                                                forbid=["\x00", "\x1b"])
                    self.assertIn('name must be "sessions/{id}"', message)
                    # The name is echoed, C-escaped (and cut when long).
                    echo = name[:40].replace("\x00", "\\x00").replace("\x1b", "\\x1b")
                    self.assertIn(f'got "{echo}', message)
            with self.subTest(rpc=rpc, name="sessions/nope"):
                self.assertStatus(lambda: call("sessions/nope"), grpc.StatusCode.NOT_FOUND,
                                  "sessions/nope")
        self.assertBaseIntact()

    def test_bad_session_ids(self):
        for sid in ["Base", "1abc", "a_b", "a" * 64, "-a", "a\x00b"]:
            with self.subTest(session_id=sid):
                message = self.assertStatus(
                    lambda: self.stub.CreateSession(create_req(torus(), uniform(0.05), sid),
                                                    timeout=SHORT),
                    grpc.StatusCode.INVALID_ARGUMENT, "session_id", "[a-z][a-z0-9-]{0,62}",
                    forbid=["\x00"])
                if "\x00" in sid:
                    # C-style hex escape; the b after \x00 is escaped too (\x62), as a hex
                    # digit there would read as part of the escape.
                    self.assertIn('"a\\x00\\x62"', message)
        self.assertStatus(
            lambda: self.stub.CreateSession(create_req(torus(), uniform(0.05), "base"),
                                            timeout=SHORT),
            grpc.StatusCode.ALREADY_EXISTS, "sessions/base")
        self.assertBaseIntact()

    def test_bad_radii_and_domains(self):
        INVALID = grpc.StatusCode.INVALID_ARGUMENT
        cases = [
            ("radius nan", torus(), uniform(float("nan")), ["radius", "nan"]),
            ("radius inf", torus(), uniform(float("inf")), ["radius", "inf"]),
            ("radius -inf", torus(), uniform(float("-inf")), ["radius"]),
            ("radius negative", torus(), uniform(-0.01), ["radius", "> 0", "-0.01"]),
            ("radius zero", torus(), uniform(0.0), ["radius", "> 0"]),
            ("side nan", torus(float("nan")), uniform(0.01), ["side", "nan"]),
            ("side negative", torus(-1.0), uniform(0.01), ["side", "> 0"]),
            ("side inf", torus(float("inf")), uniform(0.01), ["side", "inf"]),
            ("no domain", pb.Domain(), uniform(0.01), ["domain"]),
            ("no sizing", torus(), pb.Sizing(), ["sizing"]),
            ("linear steeper than 1-Lipschitz", torus(),
             pb.Sizing(linear=pb.LinearSizing(origin_x=0, origin_y=0, r0=0.02, gradient_x=1.5,
                                              gradient_y=0, r_min=0.01, r_max=0.05)),
             ["gradient", "1"]),
            ("radial steeper than 1-Lipschitz", torus(),
             pb.Sizing(radial=pb.RadialSizing(center_x=0.5, center_y=0.5, r_center=0.01,
                                              slope=2.0, r_min=0.01, r_max=0.05)),
             ["slope", "1"]),
            ("radial r_min > r_max", torus(),
             pb.Sizing(radial=pb.RadialSizing(center_x=0.5, center_y=0.5, r_center=0.01,
                                              slope=0.1, r_min=0.05, r_max=0.01)),
             ["r_min", "r_max"]),
            ("grid steeper than 1-Lipschitz", polygon(SQUARE),
             pb.Sizing(grid=pb.GridSizing(min_x=0, min_y=0, max_x=1, max_y=1, nx=2, ny=2,
                                          values=[0.01, 2.0, 0.01, 2.0])),
             ["1-Lipschitz"]),
            ("grid over 16,777,216 nodes", torus(),
             pb.Sizing(grid=pb.GridSizing(nx=100000, ny=100000, values=[0.01])),
             ["session.sizing.grid.nx * session.sizing.grid.ny must be <= 16777216",
              "10000000000"]),
            ("grid nx 0", torus(), pb.Sizing(grid=pb.GridSizing(nx=0, ny=1)),
             ["session.sizing.grid.nx and session.sizing.grid.ny must be >= 1"]),
            ("grid nan value", torus(),
             pb.Sizing(grid=pb.GridSizing(nx=1, ny=1, values=[float("nan")])),
             ["session.sizing.grid.values[0] must be a finite number, got nan"]),
            ("grid negative value", torus(),
             pb.Sizing(grid=pb.GridSizing(nx=1, ny=1, values=[-0.01])),
             ["session.sizing.grid.values[0] must be > 0, got -0.01"]),
            ("grid inverted extent", polygon(SQUARE),
             pb.Sizing(grid=pb.GridSizing(min_x=1, max_x=0, min_y=0, max_y=1, nx=2, ny=2,
                                          values=[0.01] * 4)),
             ["max_x > min_x", "[1, 0] x [0, 1]"]),
            ("linear r_min 0", torus(),
             pb.Sizing(linear=pb.LinearSizing(r0=0.02, gradient_x=0.1, r_min=0, r_max=0.05)),
             ["session.sizing.linear.r_min must be > 0, got 0"]),
            ("radial nan centre", torus(),
             pb.Sizing(radial=pb.RadialSizing(center_x=float("nan"), r_center=0.02, slope=0.1,
                                              r_min=0.01, r_max=0.05)),
             ["session.sizing.radial.center_x must be a finite number, got nan"]),
            ("torus radius over side / 4", torus(), uniform(0.3),
             ["largest radius 0.3 exceeds 0.25 * torus side"]),
            ("polygon radius over its diagonal", polygon(SQUARE), uniform(10.0),
             ["largest radius 10 exceeds the diagonal"]),
            ("over the disk cap", torus(), uniform(1e-5),
             ["about 69", "disks", "cap of 5000000"]),
            ("grid wrong value count", polygon(SQUARE),
             pb.Sizing(grid=pb.GridSizing(min_x=0, min_y=0, max_x=1, max_y=1, nx=2, ny=2,
                                          values=[0.01, 0.01, 0.01])),
             ["values", "4"]),
        ]
        for label, domain, sizing, fragments in cases:
            with self.subTest(label):
                code = (grpc.StatusCode.RESOURCE_EXHAUSTED if label == "over the disk cap"
                        else INVALID)
                self.assertStatus(
                    lambda: self.stub.CreateSession(
                        svc.CreateSessionRequest(session=session(domain, sizing, 1)),
                        timeout=SHORT),
                    code, *fragments)
        self.assertStatus(
            lambda: self.stub.CreateSession(svc.CreateSessionRequest(), timeout=SHORT),
            INVALID, "session is required")
        self.assertStatus(
            lambda: self.stub.CreateSession(
                create_req(torus(), uniform(0.02), conforming=True), timeout=SHORT),
            INVALID, "boundary_conforming", "torus")
        self.assertBaseIntact()

    def test_bad_wkt(self):
        INVALID = grpc.StatusCode.INVALID_ARGUMENT
        cases = [
            ("unterminated", "POLYGON ((0 0, 1 0, 1 1",
             ["session.domain.polygon.wkt", "position 23", "end of text"]),
            ("not a number", "POLYGON ((0 0, 1 x, 1 1, 0 1))",
             ["session.domain.polygon.wkt", "position 17", "'x'", "y coordinate"]),
            ("unknown keyword", "TRIANGLE ((0 0, 1 0, 1 1))", ["wkt", "POLYGON"]),
            ("empty", "", ["wkt"]),
            ("two vertices", "POLYGON ((0 0, 1 0, 0 0))", ["wkt", "ring", "3"]),
            ("self-intersecting bowtie", "POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))",
             ["wkt", "outer ring of polygon 0 intersects itself at (0.5, 0.5)",
              "edges 0 and 2"]),
            ("zero area", "POLYGON ((0 0, 1 0, 2 0, 0 0))",
             ["wkt", "outer ring of polygon 0 has zero area"]),
            ("hole outside", "POLYGON ((0 0, 1 0, 1 1, 0 1), (2 2, 3 2, 3 3, 2 3))",
             ["wkt", "hole 1 of polygon 0 lies outside its outer ring"]),
            ("crossing rings", "POLYGON ((0 0, 4 0, 4 4, 0 4), (1 1, 5 1, 5 2, 1 2))",
             ["wkt", "polygon 0"]),
            ("nan coordinate", "POLYGON ((0 0, 1 0, nan 1, 0 1))", ["wkt"]),
            ("trailing garbage", SQUARE + " xyz", ["wkt"]),
            ("inf coordinate", "POLYGON ((0 0, 1 0, inf 1, 0 1))",
             ["position 20", "finite number as x coordinate"]),
            ("overflowing coordinate", "POLYGON ((0 0, 1 0, 1e400 1, 0 1))",
             ["position 20", "'1e400' is not a finite double"]),
            ("NUL byte", "POLYGON ((0 0, 1 0,\x00 1 1, 0 1))", ["position 19", "byte 0x0"]),
            ("Z coordinates", "POLYGON Z ((0 0 0, 1 0 0, 1 1 0, 0 1 0))",
             ["position 8", "only 2D"]),
            ("EMPTY", "POLYGON EMPTY", ["position 8", "empty geometry"]),
            ("one distinct vertex", "POLYGON ((0 0, 0 0, 0 0, 0 0))",
             ["outer ring of polygon 0 has 1 distinct vertices; a ring needs at least 3"]),
            ("hole touching the outer ring", "POLYGON ((0 0, 4 0, 4 4, 0 4), (0 1, 1 1, 1 2))",
             ["outer ring of polygon 0 and hole 1 of polygon 0 meet at (0, 1)"]),
            ("overlapping polygons",
             "MULTIPOLYGON (((0 0, 2 0, 2 2, 0 2)), ((1 1, 3 1, 3 3, 1 3)))",
             ["polygons 0 and 1 meet at (2, 1)", "must be disjoint"]),
        ]
        for label, wkt, fragments in cases:
            with self.subTest(label):
                self.assertStatus(
                    lambda: self.stub.CreateSession(create_req(polygon(wkt), uniform(0.05)),
                                                    timeout=SHORT),
                    INVALID, *fragments, forbid=["\x00"])
        self.assertBaseIntact()

    def test_extreme_torus_scales(self):
        """Found by this suite: side 1e-300 with r 1e-301, or side 1e300 with r 1e299, made the
        disk estimate under- or overflow ("about -nan disks"). Now: created, or INVALID_ARGUMENT
        saying what is out of range, and never "nan" in a message."""
        for side in [1e-300, 1e300]:
            with self.subTest(side=side):
                try:
                    s = self.create(create_req(torus(side), uniform(side / 10)), timeout=SHORT)
                    self.assertVerified(s.stats)
                except grpc.RpcError as e:
                    self.assertEqual(e.code(), grpc.StatusCode.INVALID_ARGUMENT, e.details())
                    self.assertNotIn("nan", e.details())

    def test_bad_list_requests(self):
        INVALID = grpc.StatusCode.INVALID_ARGUMENT
        self.assertStatus(
            lambda: self.stub.ListSessions(svc.ListSessionsRequest(page_size=-1), timeout=SHORT),
            INVALID, "page_size", "-1")
        import base64
        forged = base64.urlsafe_b64encode(b"sessions/zzz").decode()
        for token in ["garbage", "!!!", forged, "a\x00b", "c2Vzc2lvbnM"]:
            with self.subTest(token=token):
                self.assertStatus(
                    lambda: self.stub.ListSessions(svc.ListSessionsRequest(page_token=token),
                                                   timeout=SHORT),
                    INVALID, "page_token is not a token this server issued",
                    "next_page_token", forbid=["\x00"])
        self.assertBaseIntact()

    def test_bad_tune_requests(self):
        INVALID = grpc.StatusCode.INVALID_ARGUMENT

        def tune(**kw):
            kw.setdefault("name", "sessions/base")
            kw.setdefault("target_density", 0.6)
            return lambda: self.stub.Tune(svc.TuneRequest(**kw), timeout=SHORT)

        # A value outside the enum (a newer client's, or a raw number on the wire).
        for phase in (7, 99):
            self.assertStatus(tune(phase=phase), INVALID, "phase", "TunePhase",
                              "got %d" % phase)
        for target in [float("nan"), float("inf"), -0.5, 0.0, 0.1, 0.3, 0.95, 1.0]:
            with self.subTest(target=target):
                self.assertStatus(tune(target_density=target), INVALID, "target_density",
                                  "0.3022", "0.9068")
        self.assertStatus(tune(max_attempts=-1), INVALID, "max_attempts")
        self.assertStatus(tune(max_changes=-5), INVALID, "max_changes")
        for secs in [-1.0, float("nan"), float("inf"), 4e7]:
            with self.subTest(max_seconds=secs):
                self.assertStatus(tune(max_seconds=secs), INVALID, "max_seconds")
        # A phase that moves the wrong way for the target (base is at ~0.547).
        self.assertStatus(tune(target_density=0.8, phase=svc.TUNE_PHASE_EJECT_VOID_DIAMETER), INVALID,
                          "eject_void_diameter")
        self.assertStatus(tune(target_density=0.35, phase=svc.TUNE_PHASE_INJECT_VOID_DIAMETER), INVALID,
                          "inject_void_diameter")
        self.assertBaseIntact()

    def test_bad_analyze_requests(self):
        INVALID = grpc.StatusCode.INVALID_ARGUMENT

        def analyze(**kw):
            return lambda: self.stub.Analyze(svc.AnalyzeRequest(name="sessions/base", **kw),
                                             timeout=SHORT)

        self.assertStatus(analyze(max_frequency=-1), INVALID, "max_frequency")
        self.assertStatus(analyze(rdf_bins=-1), INVALID, "rdf_bins")
        self.assertStatus(analyze(rdf_bins=100001), INVALID, "rdf_bins", "100000")
        for d in [float("nan"), -1.0, float("inf")]:
            with self.subTest(rdf_max_distance=d):
                self.assertStatus(analyze(rdf_max_distance=d), INVALID, "rdf_max_distance")
        self.assertStatus(analyze(rdf_max_distance=1000.0), grpc.StatusCode.FAILED_PRECONDITION,
                          "exceeds half the torus side", "at most")
        self.assertBaseIntact()

    # ---- round trip ------------------------------------------------------------------------

    def test_create_get_list_delete_round_trip_with_paging(self):
        ids = [f"rt-{i:02d}" for i in range(7)]
        made = {}
        for i, sid in enumerate(ids):
            s = self.create(create_req(torus(), uniform(0.05), sid, seed=100 + i))
            self.assertEqual(s.name, f"sessions/{sid}")
            self.assertEqual(s.revision, 1)
            self.assertEqual(s.seed, 100 + i)
            self.assertVerified(s.stats, sid)
            self.assertEqual(s.stats.revision, 1)
            self.assertTrue(s.HasField("create_time"))
            made[s.name] = s
        # A server-chosen id: 16 hex digits.
        auto = self.create(create_req(torus(), uniform(0.05)))
        self.assertRegex(auto.name, r"^sessions/[0-9a-f]{16}$")
        # Get: the same session.
        for name, s in made.items():
            got = self.stub.GetSession(svc.GetSessionRequest(name=name), timeout=SHORT)
            self.assertEqual(got.name, name)
            self.assertEqual(got.seed, s.seed)
            self.assertEqual(got.stats.disk_count, s.stats.disk_count)
            self.assertEqual(got.domain, s.domain)
            self.assertEqual(got.sizing, s.sizing)
        # Points: the count from stats, one consistent revision.
        chunks = list(self.stub.StreamPoints(svc.StreamPointsRequest(name="sessions/rt-00"),
                                             timeout=SHORT))
        total = sum(len(c.xyr) for c in chunks) // 3
        self.assertEqual(total, made["sessions/rt-00"].stats.disk_count)
        self.assertEqual({c.revision for c in chunks}, {1})
        # Same seed, same packing.
        again = self.create(create_req(torus(), uniform(0.05), "rt-copy", seed=100))
        chunks2 = list(self.stub.StreamPoints(svc.StreamPointsRequest(name=again.name),
                                              timeout=SHORT))
        self.assertEqual([list(c.xyr) for c in chunks], [list(c.xyr) for c in chunks2])
        # List with page_size 3: every session once, in id order, tokens chain to the end.
        names, token, pages = [], "", 0
        while True:
            page = self.stub.ListSessions(
                svc.ListSessionsRequest(page_size=3, page_token=token), timeout=SHORT)
            self.assertLessEqual(len(page.sessions), 3)
            names += [s.name for s in page.sessions]
            pages += 1
            token = page.next_page_token
            if not token:
                break
            self.assertLess(pages, 20, "paging does not end")
        self.assertEqual(names, sorted(names))
        self.assertEqual(len(names), len(set(names)))
        for name in list(made) + [auto.name, again.name, "sessions/base"]:
            self.assertIn(name, names)
        self.assertGreaterEqual(pages, 4)
        # Default page size holds all of them.
        everything = self.stub.ListSessions(svc.ListSessionsRequest(), timeout=SHORT)
        self.assertEqual([s.name for s in everything.sessions], names)
        self.assertEqual(everything.next_page_token, "")
        # The token of the page ending at rt-00, to be used after rt-00..rt-06 are deleted.
        token = ""
        while True:
            page = self.stub.ListSessions(svc.ListSessionsRequest(page_size=1, page_token=token),
                                          timeout=SHORT)
            token = page.next_page_token
            if page.sessions[0].name == "sessions/rt-00":
                break
        # Delete: gone from Get and List; a second delete is NOT_FOUND.
        for name in made:
            self.stub.DeleteSession(svc.DeleteSessionRequest(name=name), timeout=SHORT)
            self.assertStatus(
                lambda: self.stub.GetSession(svc.GetSessionRequest(name=name), timeout=SHORT),
                grpc.StatusCode.NOT_FOUND, name)
            self.assertStatus(
                lambda: self.stub.DeleteSession(svc.DeleteSessionRequest(name=name),
                                                timeout=SHORT),
                grpc.StatusCode.NOT_FOUND, name)
        left = self.stub.ListSessions(svc.ListSessionsRequest(page_size=1000), timeout=SHORT)
        left_names = {s.name for s in left.sessions}
        for name in made:
            self.assertNotIn(name, left_names)
        self.assertIn("sessions/base", left_names)
        # The token still leads on past the deleted sessions: next in id order is rt-copy.
        page = self.stub.ListSessions(svc.ListSessionsRequest(page_size=1, page_token=token),
                                      timeout=SHORT)
        self.assertEqual([x.name for x in page.sessions], ["sessions/rt-copy"])
        # The id is free again.
        self.create(create_req(torus(), uniform(0.05), "rt-00", seed=1))

    # ---- tuning ----------------------------------------------------------------------------

    def test_tune_streams_progress_and_final_verified_stats(self):
        # About 43,000 disks ejected down to 0.40: about a second, a dozen progress messages.
        s = self.create(create_req(torus(), uniform(0.004), "tune-down", seed=3))
        progress = list(self.stub.Tune(
            svc.TuneRequest(name=s.name, target_density=0.40, max_seconds=8), timeout=LONG))
        self.assertGreaterEqual(len(progress), 3, "too few progress messages")
        revisions = [p.revision for p in progress]
        self.assertEqual(revisions, sorted(revisions), "revisions must not decrease")
        self.assertGreaterEqual(revisions[0], 1)
        for p in progress[:-1]:
            self.assertFalse(p.done)
            self.assertEqual(p.stop_reason, svc.STOP_REASON_UNSPECIFIED)
        attempts = [p.attempts for p in progress]
        self.assertEqual(attempts, sorted(attempts))
        final = progress[-1]
        self.assertTrue(final.done)
        self.assertIn(final.stop_reason, (svc.STOP_REASON_TARGET_REACHED, svc.STOP_REASON_SATURATED,
                                          svc.STOP_REASON_BUDGET_EXHAUSTED))
        self.assertTrue(final.HasField("stats"))
        self.assertVerified(final.stats, "final tune stats")
        self.assertEqual(final.stats.revision, final.revision)
        self.assertEqual(final.stats.disk_count, final.disk_count)
        self.assertAlmostEqual(final.stats.density, final.density, places=12)
        self.assertLess(final.density, s.stats.density)
        self.assertGreater(final.ejected, 0)
        self.assertEqual(final.disk_count, s.stats.disk_count + final.injected - final.ejected)
        self.assertGreater(final.revision, 1)
        if final.stop_reason == svc.STOP_REASON_TARGET_REACHED:
            one_disk = math.pi * 0.004 ** 2 / 4
            self.assertLessEqual(abs(final.density - 0.40), one_disk + 1e-12)
        stats = self.stub.GetStats(svc.GetStatsRequest(name=s.name), timeout=SHORT)
        self.assertEqual(stats.revision, final.revision)
        self.assertEqual(stats.disk_count, final.disk_count)
        self.assertVerified(stats)

    def test_get_stats_from_8_threads_during_tune(self):
        s = self.create(create_req(torus(), uniform(0.004), "tune-readers", seed=5))
        stop = threading.Event()
        results = [[] for _ in range(8)]
        errors = []

        def reader(i):
            try:
                while not stop.is_set():
                    st = self.stub.GetStats(svc.GetStatsRequest(name=s.name), timeout=SHORT)
                    results[i].append(st)
            except Exception as e:  # noqa: BLE001 (reported below)
                errors.append(f"reader {i}: {e!r}")

        threads = [threading.Thread(target=reader, args=(i,)) for i in range(8)]
        for t in threads:
            t.start()
        try:
            progress = list(self.stub.Tune(
                svc.TuneRequest(name=s.name, target_density=0.40, max_seconds=5), timeout=LONG))
        finally:
            time.sleep(0.1)
            stop.set()
            for t in threads:
                t.join(timeout=SHORT + 2)
        self.assertEqual(errors, [])
        final = progress[-1]
        self.assertTrue(final.done)
        self.assertVerified(final.stats)
        self.assertGreater(final.revision, 1)
        seen = set()
        for i, answers in enumerate(results):
            self.assertGreater(len(answers), 0, f"reader {i} got no answer")
            revs = [a.revision for a in answers]
            self.assertEqual(revs, sorted(revs), f"reader {i}: revisions decreased")
            for a in answers:
                self.assertVerified(a, f"reader {i} revision {a.revision}")
                self.assertLessEqual(a.revision, final.revision)
                seen.add(a.revision)
        print(f"\n  8 readers: {[len(a) for a in results]} answers, {len(seen)} revisions seen "
              f"of {final.revision}; tune {final.elapsed_seconds:.2f} s", file=sys.stderr)
        # The readers saw the tune move (more than the initial revision).
        self.assertGreater(len(seen), 1, f"readers saw only revisions {sorted(seen)}")
        self.assertIn(final.revision, seen)

    def test_cancel_tune_midway(self):
        s = self.create(create_req(torus(), uniform(0.004), "tune-cancel", seed=11))
        call = self.stub.Tune(svc.TuneRequest(name=s.name, target_density=0.85, max_seconds=60),
                              timeout=LONG)
        got = []
        for p in call:
            got.append(p)
            if len(got) == 3:
                break
        self.assertEqual(len(got), 3, "the tune ended before three progress messages")
        self.assertFalse(got[-1].done)
        t0 = time.monotonic()
        call.cancel()
        with self.assertRaises(grpc.RpcError) as cm:
            for _ in call:
                pass
        self.assertEqual(cm.exception.code(), grpc.StatusCode.CANCELLED)
        self.assertLess(time.monotonic() - t0, 1.0)
        # The server stops within tens of milliseconds: another Tune is soon accepted (it is
        # ABORTED only while the first one runs).
        t0 = time.monotonic()
        while True:
            try:
                again = list(self.stub.Tune(
                    svc.TuneRequest(name=s.name, target_density=0.85, max_attempts=1),
                    timeout=SHORT))
                break
            except grpc.RpcError as e:
                self.assertEqual(e.code(), grpc.StatusCode.ABORTED, e.details())
                self.assertLess(time.monotonic() - t0, 1.0, "the cancelled tune still runs")
                time.sleep(0.02)
        stopped_after = time.monotonic() - t0
        self.assertLess(stopped_after, 1.0)
        self.assertTrue(again[-1].done)
        stats = self.stub.GetStats(svc.GetStatsRequest(name=s.name), timeout=SHORT)
        self.assertVerified(stats, "after cancel")
        self.assertGreaterEqual(stats.revision, got[-1].revision)
        self.assertGreaterEqual(stats.revision, 1)
        self.assertEqual(stats.revision, again[-1].revision)

    def test_tune_deadline(self):
        s = self.create(create_req(torus(), uniform(0.004), "tune-deadline", seed=12))
        t0 = time.monotonic()
        self.assertStatus(
            lambda: self.stub.Tune(svc.TuneRequest(name=s.name, target_density=0.85),
                                   timeout=0.8),
            grpc.StatusCode.DEADLINE_EXCEEDED)
        self.assertLess(time.monotonic() - t0, 1.5)
        stats = self.stub.GetStats(svc.GetStatsRequest(name=s.name), timeout=SHORT)
        self.assertVerified(stats, "after deadline")
        self.assertGreaterEqual(stats.revision, 1)

    def test_second_tune_aborted_and_delete_aborted(self):
        s = self.create(create_req(torus(), uniform(0.004), "tune-twice", seed=13))
        call = self.stub.Tune(svc.TuneRequest(name=s.name, target_density=0.85, max_seconds=20),
                              timeout=LONG)
        next(call)
        try:
            self.assertStatus(
                lambda: self.stub.Tune(svc.TuneRequest(name=s.name, target_density=0.85),
                                       timeout=SHORT),
                grpc.StatusCode.ABORTED, s.name)
            self.assertStatus(
                lambda: self.stub.DeleteSession(svc.DeleteSessionRequest(name=s.name),
                                                timeout=SHORT),
                grpc.StatusCode.ABORTED, s.name)
        finally:
            call.cancel()

    # ---- deadlines on create -------------------------------------------------------------

    def test_create_deadline_leaves_no_session(self):
        # About 7 * 10^5 disks: seconds of work, far over the 0.3 s deadline.
        r = radius_for(7e5)
        t0 = time.monotonic()
        self.assertStatus(
            lambda: self.stub.CreateSession(create_req(torus(), uniform(r), "too-slow"),
                                            timeout=0.3),
            grpc.StatusCode.DEADLINE_EXCEEDED)
        self.assertLess(time.monotonic() - t0, 1.0)

        def listed():
            page = self.stub.ListSessions(svc.ListSessionsRequest(page_size=1000), timeout=SHORT)
            return "sessions/too-slow" in {x.name for x in page.sessions}

        self.assertFalse(listed())
        self.assertStatus(
            lambda: self.stub.GetSession(svc.GetSessionRequest(name="sessions/too-slow"),
                                         timeout=SHORT),
            grpc.StatusCode.NOT_FOUND)
        # The server gives up the work and the id: a create with it succeeds soon.
        t0 = time.monotonic()
        while True:
            try:
                self.create(create_req(torus(), uniform(0.05), "too-slow"), timeout=SHORT)
                break
            except grpc.RpcError as e:
                self.assertEqual(e.code(), grpc.StatusCode.ALREADY_EXISTS, e.details())
                self.assertLess(time.monotonic() - t0, 2.0, "the timed-out create holds its id")
                time.sleep(0.05)
        # Only the small session holds the id now.
        got = self.stub.GetSession(svc.GetSessionRequest(name="sessions/too-slow"),
                                   timeout=SHORT)
        self.assertLess(got.stats.disk_count, 1000)

    # ---- health and reflection -----------------------------------------------------------

    def test_health(self):
        for service in ["", "disktune.v1.PackingService"]:
            with self.subTest(service=service):
                r = self.server.health_check(health_pb2.HealthCheckRequest(service=service),
                                             timeout=SHORT)
                self.assertEqual(r.status, health_pb2.HealthCheckResponse.SERVING)
        self.assertStatus(
            lambda: self.server.health_check(
                health_pb2.HealthCheckRequest(service="no.such.Service"), timeout=SHORT),
            grpc.StatusCode.NOT_FOUND)

    def test_reflection_lists_the_service(self):
        try:
            from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc
        except ImportError:
            self.skipTest("python3-grpcio (Debian) ships no grpc_reflection protos "
                          "(grpc_reflection.v1alpha) and none are built here")
        stub = reflection_pb2_grpc.ServerReflectionStub(self.server.channel)
        responses = stub.ServerReflectionInfo(
            iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=SHORT)
        names = [s.name for r in responses for s in r.list_services_response.service]
        self.assertIn("disktune.v1.PackingService", names)


    def test_reflection_lists_the_service_raw_wire(self):
        """The same question without reflection stubs: grpc.reflection.v1alpha's
        ServerReflectionRequest{list_services = ""} (field 7) encoded by hand, the answer's
        list_services_response (field 6) -> service (1) -> name (1) decoded by hand."""
        call = self.server.channel.stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        answers = list(call(iter([b"\x3a\x00"]), timeout=SHORT))
        self.assertEqual(len(answers), 1)
        services = [f[6] for f in wire_fields(answers[0]) if 6 in f]
        self.assertEqual(len(services), 1, f"no list_services_response in {answers[0]!r}")
        names = []
        for entry in wire_fields(services[0]):
            if 1 in entry:
                names += [f[1].decode() for f in wire_fields(entry[1]) if 1 in f]
        self.assertIn("disktune.v1.PackingService", names)
        self.assertIn("grpc.health.v1.Health", names)


def wire_fields(data):
    """The length-delimited and varint fields of a protobuf message, as one {number: value} a
    field (enough for the reflection check; other wire types end the scan)."""
    out, i = [], 0

    def varint():
        nonlocal i
        shift = value = 0
        while True:
            b = data[i]
            i += 1
            value |= (b & 0x7F) << shift
            shift += 7
            if b < 0x80:
                return value

    while i < len(data):
        key = varint()
        number, wire_type = key >> 3, key & 7
        if wire_type == 0:
            out.append({number: varint()})
        elif wire_type == 2:
            n = varint()
            out.append({number: data[i:i + n]})
            i += n
        else:
            break
    return out


class MaxSessionsTest(ServiceTestCase):
    """A server with --max-sessions 2: six concurrent creates of about 10^5 disks each."""

    def test_concurrent_creates_beyond_max_sessions(self):
        server = Server("--max-sessions", "2")
        try:
            r = radius_for(1e5)
            barrier = threading.Barrier(6)
            outcomes = [None] * 6

            def create(i):
                barrier.wait()
                t0 = time.monotonic()
                try:
                    s = server.stub.CreateSession(
                        create_req(torus(), uniform(r), f"c{i}", seed=i + 1), timeout=LONG)
                    outcomes[i] = ("OK", time.monotonic() - t0, s)
                except grpc.RpcError as e:
                    outcomes[i] = (e.code(), time.monotonic() - t0, e.details())

            threads = [threading.Thread(target=create, args=(i,)) for i in range(6)]
            for t in threads:
                t.start()
            for t in threads:
                t.join(timeout=LONG + 5)
            ok = [o for o in outcomes if o and o[0] == "OK"]
            refused = [o for o in outcomes if o and o[0] == grpc.StatusCode.RESOURCE_EXHAUSTED]
            summary = [(str(o[0]), round(o[1], 3), o[2] if isinstance(o[2], str) else o[2].name)
                       for o in outcomes]
            self.assertEqual(len(ok), 2, summary)
            self.assertEqual(len(refused), 4, summary)
            slowest_ok = min(o[1] for o in ok)
            print(f"\n  6 creates of {ok[0][2].stats.disk_count} disks, --max-sessions 2: "
                  f"{summary}", file=sys.stderr)
            for code, secs, message in refused:
                self.assertIn("its maximum being 2", message)
                self.assertIn("delete one first or retry later", message)
                # Refused at once, not after sampling: well under the time of a create.
                self.assertLess(secs, 0.25, summary)
                self.assertLess(secs, slowest_ok, summary)
            for _, _, s in ok:
                self.assertVerified(s.stats)
                self.assertGreater(s.stats.disk_count, 8e4)
            listed = server.stub.ListSessions(svc.ListSessionsRequest(), timeout=SHORT)
            self.assertEqual(sorted(x.name for x in listed.sessions),
                             sorted(s.name for _, _, s in ok))
            # A slot is freed by a delete.
            server.stub.DeleteSession(svc.DeleteSessionRequest(name=ok[0][2].name),
                                      timeout=SHORT)
            server.stub.CreateSession(create_req(torus(), uniform(0.05), "after"),
                                      timeout=SHORT)
        finally:
            code = server.stop()
        self.assertEqual(code, 0, "disktuned exit status on SIGTERM")


def proc_status_kib(pid, field):
    """A field of /proc/PID/status in KiB (VmRSS, VmHWM), or None where unreadable."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


class MemoryBudgetRssTest(ServiceTestCase):
    """Issue 9: under a 64 MiB budget, the server process's own peak RSS grows by less than the
    budget while six clients create, mesh and analyze sessions of 10^5 disks at once (retrying
    what is refused), and a 5 x 10^6-disk create is refused at once, before it allocates. The
    clients run in this process, so only the server is measured."""

    BUDGET = 64 << 20

    def test_server_rss_stays_under_the_budget(self):
        server = Server("--max-memory-bytes", str(self.BUDGET))
        try:
            pid = server.proc.pid
            baseline = proc_status_kib(pid, "VmRSS")
            try:
                with open(f"/proc/{pid}/clear_refs", "w") as f:
                    f.write("5")  # resets VmHWM to the current RSS
            except OSError:
                self.skipTest("/proc/PID/clear_refs is not writable here")
            t0 = time.monotonic()
            with self.assertRaises(grpc.RpcError) as big:
                server.stub.CreateSession(create_req(torus(), uniform(radius_for(5e6))),
                                          timeout=LONG)
            self.assertEqual(big.exception.code(), grpc.StatusCode.RESOURCE_EXHAUSTED)
            self.assertIn("memory budget", big.exception.details())
            self.assertLess(time.monotonic() - t0, 0.5)
            refusals = [0]
            errors = []

            def retried(call):
                give_up = time.monotonic() + 40
                while True:
                    try:
                        return call()
                    except grpc.RpcError as e:
                        if (e.code() != grpc.StatusCode.RESOURCE_EXHAUSTED or
                                time.monotonic() > give_up):
                            raise
                        refusals[0] += 1
                        time.sleep(0.02)

            def client(i):
                try:
                    s = retried(lambda: server.stub.CreateSession(
                        create_req(torus(), uniform(radius_for(1e5)), seed=10 + i), timeout=LONG))
                    retried(lambda: sum(1 for _ in server.stub.GetMesh(
                        svc.GetMeshRequest(name=s.name), timeout=LONG)))
                    retried(lambda: server.stub.Analyze(
                        svc.AnalyzeRequest(name=s.name, max_frequency=32), timeout=LONG))
                    server.stub.DeleteSession(svc.DeleteSessionRequest(name=s.name),
                                              timeout=SHORT)
                except grpc.RpcError as e:
                    errors.append(f"{e.code()}: {e.details()}")

            threads = [threading.Thread(target=client, args=(i,)) for i in range(6)]
            for t in threads:
                t.start()
            for t in threads:
                t.join(timeout=120)
            self.assertEqual(errors, [])
            peak = proc_status_kib(pid, "VmHWM")
            growth = (peak - baseline) * 1024
            print(f"\n  64 MiB budget: server RSS {baseline / 1024:.1f} MB at start, peak growth "
                  f"{growth / 1e6:.1f} MB, {refusals[0]} refusals retried", file=sys.stderr)
            self.assertGreater(refusals[0], 0, "the budget never had to refuse: not a test of it")
            self.assertLess(growth, self.BUDGET)
        finally:
            code = server.stop()
        self.assertEqual(code, 0, "disktuned exit status on SIGTERM")


class DrainTest(ServiceTestCase):
    """SIGTERM: health turns NOT_SERVING, the call in flight finishes, the process exits 0."""

    def tune_in_flight(self, server, radius, session_id, seed, target, seconds):
        """A session on the torus and a Tune of it that has sent its first progress message."""
        s = server.stub.CreateSession(create_req(torus(), uniform(radius), session_id, seed=seed),
                                      timeout=LONG)
        call = server.stub.Tune(
            svc.TuneRequest(name=s.name, target_density=target, max_seconds=seconds),
            timeout=LONG + seconds)
        self.assertFalse(next(call).done)
        return call

    def test_sigterm_bounds_the_drain(self):
        """A call that would outlast the drain is stopped at --drain-seconds (default 5) with
        UNAVAILABLE, and the process exits 0 well inside a container's 10 s stop timeout."""
        server = Server()
        try:
            call = self.tune_in_flight(server, 0.002, "long", seed=3, target=0.89, seconds=60)
            t0 = time.monotonic()
            server.proc.send_signal(signal.SIGTERM)
            server.proc.wait(timeout=12)
            seconds = time.monotonic() - t0
            self.assertEqual(server.proc.returncode, 0, server.output())
            self.assertGreater(seconds, 4.5)
            self.assertLess(seconds, 7.0, "the drain must end well before a 10 s stop timeout")
            with self.assertRaises(grpc.RpcError) as cm:
                for _ in call:
                    pass
            self.assertEqual(cm.exception.code(), grpc.StatusCode.UNAVAILABLE,
                             cm.exception.details())
            self.assertIn("drain time is up", server.output())
        finally:
            server.stop()

    def test_sigterm_drains(self):
        server = Server()
        try:
            call = self.tune_in_flight(server, 0.004, "drain", seed=2, target=0.85, seconds=1.5)
            server.proc.send_signal(signal.SIGTERM)
            t0 = time.monotonic()
            statuses = {}
            while time.monotonic() - t0 < 1.0 and len(statuses) < 2:
                for name in ["", "disktune.v1.PackingService"]:
                    try:
                        r = server.health_check(health_pb2.HealthCheckRequest(service=name),
                                                timeout=1)
                        if r.status == health_pb2.HealthCheckResponse.NOT_SERVING:
                            statuses[name] = r.status
                    except grpc.RpcError as e:
                        statuses[name] = e.code()
                time.sleep(0.02)
            # The probes stop seeing SERVING within a second. NOT_SERVING shows for a few ms
            # only: Shutdown begins at once, and new calls on an open connection are then
            # CANCELLED by gRPC (not UNAVAILABLE as the proto says), later refused (UNAVAILABLE).
            for name in ["", "disktune.v1.PackingService"]:
                self.assertIn(statuses.get(name), (health_pb2.HealthCheckResponse.NOT_SERVING,
                                                   grpc.StatusCode.UNAVAILABLE,
                                                   grpc.StatusCode.CANCELLED), name)
            rest = list(call)
            self.assertTrue(rest and rest[-1].done, "the tune in flight did not finish")
            self.assertEqual(rest[-1].stop_reason, svc.STOP_REASON_BUDGET_EXHAUSTED)
            self.assertVerified(rest[-1].stats)
            server.proc.wait(timeout=12)
            self.assertEqual(server.proc.returncode, 0, server.output())
        finally:
            code = server.stop()
        self.assertEqual(code, 0)


def main():
    run_suite(__doc__, "black-box suite")


def run_suite(doc, label, add_arguments=None, before=None, module=None):
    """Parses --server and --stubs (and what add_arguments(parser) adds), loads the stubs, runs
    before() then the unittest cases of `module` (default: the caller's __main__) under the
    watchdog, and exits with their verdict."""
    global ARGS
    parser = argparse.ArgumentParser(description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", required=True, help="path to disktuned")
    parser.add_argument("--stubs", required=True, help="folder of the generated Python stubs")
    if add_arguments is not None:
        add_arguments(parser)
    ARGS, rest = parser.parse_known_args()
    ARGS.server = os.path.abspath(ARGS.server)
    load_stubs(ARGS.stubs)
    if before is not None:
        before()
    start_watchdog()
    t0 = time.monotonic()
    program = unittest.main(module=module or "__main__", argv=[sys.argv[0], *rest], exit=False,
                            verbosity=2)
    print(f"{label}: {time.monotonic() - t0:.1f} s", file=sys.stderr)
    sys.exit(0 if program.result.wasSuccessful() else 1)


if __name__ == "__main__":
    main()
