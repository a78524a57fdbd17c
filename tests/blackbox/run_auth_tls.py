#!/usr/bin/python3
"""Black-box tests of tenants, tokens and TLS: a Python grpcio client and the disktune CLI against
the real disktuned, with a CA, server and client certificates made here by the `openssl` command
(in a temporary folder; no key is checked in).

    /usr/bin/python3 run_auth_tls.py --server build/server/service/disktuned \
        --client build/client/disktune --stubs build/proto/gen_py [-v or a test name]

Registered in ctest as `blackbox_auth_tls` (ctest -L blackbox). Reuses run_blackbox's Server.
"""

import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_blackbox as bb  # noqa: E402

SHORT = bb.SHORT
LONG = bb.LONG
CLIENT = None  # the CLI's path, from main()

ALICE = "alice-token-0123456789abcdef"
BOB = "bob-token-0123456789abcdef01"
CAROL = "carol-token-0123456789abcdef"
WRONG = "not-a-known-token-0123456789"


def openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.PIPE)


class Pki:
    """A CA with a server certificate for 127.0.0.1 / localhost and a client certificate, and a
    second CA with a client certificate of its own (which the server must refuse)."""

    def __init__(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="disktune-pki-")
        d = self.tmp.name
        for ca in ["ca", "rogue-ca"]:
            openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                    "-subj", f"/CN=disktune test {ca}", "-keyout", f"{ca}.key",
                    "-out", f"{ca}.pem", cwd=d)
        with open(os.path.join(d, "server.ext"), "w") as f:
            f.write("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
        with open(os.path.join(d, "client.ext"), "w") as f:
            f.write("extendedKeyUsage=clientAuth\n")
        for name, ca, ext in [("server", "ca", "server.ext"), ("client", "ca", "client.ext"),
                              ("rogue-client", "rogue-ca", "client.ext")]:
            openssl("req", "-newkey", "rsa:2048", "-nodes", "-subj", f"/CN={name}",
                    "-keyout", f"{name}.key", "-out", f"{name}.csr", cwd=d)
            openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey",
                    f"{ca}.key", "-CAcreateserial", "-days", "2", "-extfile", ext,
                    "-out", f"{name}.pem", cwd=d)

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def read(self, name):
        with open(self.path(name), "rb") as f:
            return f.read()

    def credentials(self, client="client"):
        if client is None:
            return bb.grpc.ssl_channel_credentials(root_certificates=self.read("ca.pem"))
        return bb.grpc.ssl_channel_credentials(
            root_certificates=self.read("ca.pem"), private_key=self.read(f"{client}.key"),
            certificate_chain=self.read(f"{client}.pem"))


PKI = None  # made once in main()


def write_tokens(path, lines):
    with open(path, "w") as f:
        f.write("# token tenant [quotas]\n" + "\n".join(lines) + "\n")


def bearer(token):
    return (("authorization", f"Bearer {token}"),)


def small_create(session_id=""):
    return bb.create_req(bb.torus(), bb.uniform(0.05), session_id=session_id, seed=3)


class TenantsTest(bb.ServiceTestCase):
    """Two tenants and a wrong token over every RPC, against one server with a token file."""

    @classmethod
    def setUpClass(cls):
        cls.tokens = tempfile.NamedTemporaryFile("w", suffix=".tokens", delete=False)
        cls.tokens.close()
        write_tokens(cls.tokens.name, [f"{ALICE} alice", f"{BOB} bob"])
        cls.server = bb.Server("--auth-tokens", cls.tokens.name)
        cls.stub = cls.server.stub
        cls.a1 = cls.stub.CreateSession(small_create("a1"), metadata=bearer(ALICE), timeout=LONG)
        cls.bob_shared = cls.stub.CreateSession(small_create("shared"), metadata=bearer(BOB),
                                                timeout=LONG)

    @classmethod
    def tearDownClass(cls):
        code = cls.server.stop()
        os.unlink(cls.tokens.name)
        if code != 0:
            raise AssertionError(f"disktuned exited {code} on SIGTERM (expected 0)")

    def calls(self, name):
        """Every RPC on `name`, as metadata -> result (streams read whole)."""
        s = self.stub
        return {
            "CreateSession": lambda md: s.CreateSession(small_create(), metadata=md,
                                                        timeout=LONG),
            "GetSession": lambda md: s.GetSession(bb.svc.GetSessionRequest(name=name),
                                                  metadata=md, timeout=SHORT),
            "ListSessions": lambda md: s.ListSessions(bb.svc.ListSessionsRequest(), metadata=md,
                                                      timeout=SHORT),
            "DeleteSession": lambda md: s.DeleteSession(bb.svc.DeleteSessionRequest(name=name),
                                                        metadata=md, timeout=SHORT),
            "GetStats": lambda md: s.GetStats(bb.svc.GetStatsRequest(name=name), metadata=md,
                                              timeout=SHORT),
            "StreamPoints": lambda md: list(s.StreamPoints(
                bb.svc.StreamPointsRequest(name=name), metadata=md, timeout=SHORT)),
            "Tune": lambda md: list(s.Tune(bb.svc.TuneRequest(name=name, target_density=0.6),
                                           metadata=md, timeout=LONG)),
            "GetMesh": lambda md: list(s.GetMesh(bb.svc.GetMeshRequest(name=name), metadata=md,
                                                 timeout=SHORT)),
            "Analyze": lambda md: s.Analyze(bb.svc.AnalyzeRequest(name=name), metadata=md,
                                            timeout=LONG),
        }

    def assertA1Intact(self):
        got = self.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/a1"),
                                   metadata=bearer(ALICE), timeout=SHORT)
        self.assertEqual(got.revision, self.a1.revision)
        self.assertEqual(got.stats.disk_count, self.a1.stats.disk_count)

    def test_missing_malformed_and_wrong_tokens_are_unauthenticated_on_every_rpc(self):
        cases = {"no token": (), "wrong token": bearer(WRONG),
                 "no scheme": (("authorization", ALICE),),
                 "basic scheme": (("authorization", f"Basic {ALICE}"),)}
        for rpc, call in self.calls("sessions/a1").items():
            for label, md in cases.items():
                with self.subTest(rpc=rpc, case=label):
                    message = self.assertStatus(lambda: call(md),
                                                bb.grpc.StatusCode.UNAUTHENTICATED,
                                                forbid=[ALICE, WRONG, "a1"])
                    self.assertIn("earer", message)
        self.assertA1Intact()
        listed = self.stub.ListSessions(bb.svc.ListSessionsRequest(), metadata=bearer(ALICE),
                                        timeout=SHORT)
        self.assertEqual([s.name for s in listed.sessions], ["sessions/a1"])

    def test_another_tenants_session_is_not_found_like_an_unknown_one(self):
        """bob on alice's a1 gets exactly what bob gets for an id nobody has."""
        theirs = self.calls("sessions/a1")
        unknown = self.calls("sessions/a2")
        for rpc in theirs:
            if rpc in ("CreateSession", "ListSessions"):
                continue
            with self.subTest(rpc=rpc):
                m1 = self.assertStatus(lambda: theirs[rpc](bearer(BOB)),
                                       bb.grpc.StatusCode.NOT_FOUND)
                m2 = self.assertStatus(lambda: unknown[rpc](bearer(BOB)),
                                       bb.grpc.StatusCode.NOT_FOUND)
                self.assertEqual(m1.replace("a1", "ID"), m2.replace("a2", "ID"))
        self.assertA1Intact()

    def test_list_shows_only_the_callers_sessions_and_ids_are_per_tenant(self):
        # alice may create "shared" although bob has one: names are per tenant, and a taken id
        # would otherwise tell alice that bob's exists.
        mine = self.stub.CreateSession(small_create("shared"), metadata=bearer(ALICE),
                                       timeout=LONG)
        try:
            self.assertEqual(mine.name, "sessions/shared")
            for token, expected in [(ALICE, ["sessions/a1", "sessions/shared"]),
                                    (BOB, ["sessions/shared"])]:
                with self.subTest(token=token[:5]):
                    listed = self.stub.ListSessions(bb.svc.ListSessionsRequest(page_size=1),
                                                    metadata=bearer(token), timeout=SHORT)
                    names = [s.name for s in listed.sessions]
                    while listed.next_page_token:
                        listed = self.stub.ListSessions(
                            bb.svc.ListSessionsRequest(page_size=1,
                                                       page_token=listed.next_page_token),
                            metadata=bearer(token), timeout=SHORT)
                        names += [s.name for s in listed.sessions]
                    self.assertEqual(names, expected)
            got = self.stub.GetSession(bb.svc.GetSessionRequest(name="sessions/shared"),
                                       metadata=bearer(BOB), timeout=SHORT)
            self.assertEqual(got.seed, self.bob_shared.seed)
            self.assertEqual(got.create_time, self.bob_shared.create_time)
        finally:
            self.stub.DeleteSession(bb.svc.DeleteSessionRequest(name="sessions/shared"),
                                    metadata=bearer(ALICE), timeout=SHORT)
        # bob's is still there.
        self.stub.GetStats(bb.svc.GetStatsRequest(name="sessions/shared"), metadata=bearer(BOB),
                           timeout=SHORT)

    def test_health_is_open_and_reflection_needs_a_token(self):
        r = self.server.health_check(bb.health_pb2.HealthCheckRequest(service=""), timeout=SHORT)
        self.assertEqual(r.status, bb.health_pb2.HealthCheckResponse.SERVING)
        call = self.server.channel.stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        for label, md in [("no token", ()), ("wrong token", bearer(WRONG))]:
            with self.subTest(case=label):
                answers = []
                with self.assertRaises(bb.grpc.RpcError) as cm:
                    for a in call(iter([b"\x3a\x00"]), metadata=md, timeout=SHORT):
                        answers.append(a)
                self.assertEqual(cm.exception.code(), bb.grpc.StatusCode.UNAUTHENTICATED)
                # At most error_responses (field 7), naming no service.
                for a in answers:
                    self.assertEqual(a[:1], b":", a)
                    self.assertNotIn(b"disktune.v1", a)
                    self.assertNotIn(b"grpc.health", a)
        answers = list(call(iter([b"\x3a\x00"]), metadata=bearer(BOB), timeout=SHORT))
        self.assertEqual(len(answers), 1)
        self.assertIn(b"disktune.v1.PackingService", answers[0])

    def test_sighup_reloads_the_token_file(self):
        try:
            write_tokens(self.tokens.name, [f"{ALICE} alice", f"{CAROL} carol max_sessions=1"])
            self.server.proc.send_signal(signal.SIGHUP)
            deadline = time.monotonic() + 10
            while True:
                try:
                    self.stub.ListSessions(bb.svc.ListSessionsRequest(), metadata=bearer(CAROL),
                                           timeout=SHORT)
                    break
                except bb.grpc.RpcError as e:
                    if e.code() != bb.grpc.StatusCode.UNAUTHENTICATED or \
                            time.monotonic() > deadline:
                        raise
                    time.sleep(0.05)
            self.assertStatus(lambda: self.stub.ListSessions(
                bb.svc.ListSessionsRequest(), metadata=bearer(BOB), timeout=SHORT),
                bb.grpc.StatusCode.UNAUTHENTICATED)
            # carol's quota: one session.
            c1 = self.stub.CreateSession(small_create(), metadata=bearer(CAROL), timeout=LONG)
            self.assertStatus(lambda: self.stub.CreateSession(
                small_create(), metadata=bearer(CAROL), timeout=LONG),
                bb.grpc.StatusCode.RESOURCE_EXHAUSTED, "tenant carol", "max_sessions 1")
            self.stub.DeleteSession(bb.svc.DeleteSessionRequest(name=c1.name),
                                    metadata=bearer(CAROL), timeout=SHORT)
            # A broken file is refused and the tokens before it stay.
            with open(self.tokens.name, "w") as f:
                f.write("short alice\n")
            self.server.proc.send_signal(signal.SIGHUP)
            time.sleep(0.3)
            self.stub.ListSessions(bb.svc.ListSessionsRequest(), metadata=bearer(CAROL),
                                   timeout=SHORT)
            self.assertIn("token file", self.server.output())
        finally:
            write_tokens(self.tokens.name, [f"{ALICE} alice", f"{BOB} bob"])
            self.server.proc.send_signal(signal.SIGHUP)
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                try:
                    self.stub.ListSessions(bb.svc.ListSessionsRequest(), metadata=bearer(BOB),
                                           timeout=SHORT)
                    break
                except bb.grpc.RpcError:
                    time.sleep(0.05)


class QuotaTest(bb.ServiceTestCase):
    """Per-tenant disks and memory share, from the token file."""

    def test_disk_and_memory_quotas(self):
        with tempfile.NamedTemporaryFile("w", suffix=".tokens", delete=False) as f:
            path = f.name
        write_tokens(path, [f"{ALICE} alice max_disks=1000", f"{BOB} bob memory_share=0.05"])
        server = bb.Server("--auth-tokens", path, "--max-memory-bytes", str(256 << 20))
        try:
            # About 70 disks: fits alice's 1000; about 7000 does not.
            server.stub.CreateSession(small_create(), metadata=bearer(ALICE), timeout=LONG)
            self.assertStatus(lambda: server.stub.CreateSession(
                bb.create_req(bb.torus(), bb.uniform(0.01)), metadata=bearer(ALICE),
                timeout=LONG), bb.grpc.StatusCode.RESOURCE_EXHAUSTED, "tenant alice",
                "max_disks 1000")
            # 10^5 disks need more than bob's 5% of 256 MiB (13 MB) but fit the server's budget.
            big = bb.create_req(bb.torus(), bb.uniform(bb.radius_for(1e5)))
            self.assertStatus(lambda: server.stub.CreateSession(
                big, metadata=bearer(BOB), timeout=LONG),
                bb.grpc.StatusCode.RESOURCE_EXHAUSTED, "tenant bob", "memory_share 0.05")
        finally:
            code = server.stop()
            os.unlink(path)
        self.assertEqual(code, 0)


class LoopbackRuleTest(unittest.TestCase):
    """Without a token file the server serves only on loopback unless told otherwise."""

    def run_server(self, *args):
        return subprocess.run([bb.ARGS.server, *args], capture_output=True, text=True, timeout=20)

    def test_non_loopback_address_without_tokens_is_refused(self):
        r = self.run_server("--address", "0.0.0.0:0")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("--allow-unauthenticated", r.stderr)
        self.assertIn("--auth-tokens", r.stderr)

    def test_allow_unauthenticated_serves_on_every_interface(self):
        server = bb.Server("--allow-unauthenticated", address="0.0.0.0:0")
        try:
            self.assertIn("without authentication", server.output())
        finally:
            self.assertEqual(server.stop(), 0)


class TlsTest(bb.ServiceTestCase):
    """TLS and mutual TLS with grpcio and with the CLI."""

    def tls_server(self, *extra):
        return bb.Server("--tls-cert", PKI.path("server.pem"), "--tls-key", PKI.path("server.key"),
                         *extra, credentials=PKI.credentials(client="client"))

    def secure_stub(self, server, credentials):
        channel = bb.grpc.secure_channel(server.address, credentials)
        return channel, bb.svc_grpc.PackingServiceStub(channel)

    def test_tls_with_grpcio(self):
        server = self.tls_server()
        try:
            channel, stub = self.secure_stub(server, PKI.credentials(client=None))
            s = stub.CreateSession(small_create("over-tls"), timeout=LONG)
            self.assertVerified(s.stats)
            channel.close()
            # Plaintext to a TLS port fails.
            plain = bb.grpc.insecure_channel(server.address)
            self.assertStatus(lambda: bb.svc_grpc.PackingServiceStub(plain).ListSessions(
                bb.svc.ListSessionsRequest(), timeout=3), bb.grpc.StatusCode.UNAVAILABLE)
            plain.close()
        finally:
            self.assertEqual(server.stop(), 0)

    def test_mutual_tls_with_grpcio_and_tokens(self):
        with tempfile.NamedTemporaryFile("w", suffix=".tokens", delete=False) as f:
            path = f.name
        write_tokens(path, [f"{ALICE} alice"])
        server = self.tls_server("--tls-client-ca", PKI.path("ca.pem"), "--auth-tokens", path)
        try:
            channel, stub = self.secure_stub(server, PKI.credentials(client="client"))
            s = stub.CreateSession(small_create("over-mtls"), metadata=bearer(ALICE),
                                   timeout=LONG)
            self.assertVerified(s.stats)
            self.assertStatus(lambda: stub.GetSession(
                bb.svc.GetSessionRequest(name=s.name), timeout=SHORT),
                bb.grpc.StatusCode.UNAUTHENTICATED)
            channel.close()
            for label, client in [("no client certificate", None),
                                  ("certificate of another CA", "rogue-client")]:
                with self.subTest(case=label):
                    channel, stub = self.secure_stub(server, PKI.credentials(client=client))
                    self.assertStatus(lambda: stub.ListSessions(
                        bb.svc.ListSessionsRequest(), metadata=bearer(ALICE), timeout=3),
                        bb.grpc.StatusCode.UNAVAILABLE)
                    channel.close()
        finally:
            code = server.stop()
            os.unlink(path)
        self.assertEqual(code, 0)

    def cli(self, server, *args, env_token=None, tls=("--tls-ca", "ca.pem")):
        env = dict(os.environ)
        env.pop("DISKTUNE_TOKEN", None)
        if env_token is not None:
            env["DISKTUNE_TOKEN"] = env_token
        tls_args = [a if a.startswith("--") else PKI.path(a) for a in tls]
        return subprocess.run([CLIENT, "--server", server.address, "--timeout", "30", *tls_args,
                               *args], capture_output=True, text=True, env=env, timeout=60)

    def test_cli_over_tls_and_mutual_tls_with_tokens(self):
        with tempfile.TemporaryDirectory() as d:
            tokens = os.path.join(d, "tokens")
            write_tokens(tokens, [f"{ALICE} alice", f"{BOB} bob"])
            token_file = os.path.join(d, "alice.token")
            with open(token_file, "w") as f:
                f.write(ALICE + "\n")
            mtls = ("--tls-ca", "ca.pem", "--tls-cert", "client.pem", "--tls-key", "client.key")
            for label, extra, tls in [("tls", (), ("--tls-ca", "ca.pem")),
                                      ("mtls", ("--tls-client-ca", PKI.path("ca.pem")), mtls)]:
                with self.subTest(transport=label):
                    server = self.tls_server("--auth-tokens", tokens, *extra)
                    try:
                        r = self.cli(server, "health", tls=tls)
                        self.assertEqual((r.returncode, r.stdout.strip()), (0, "SERVING"),
                                         r.stderr)
                        r = self.cli(server, "--token-file", token_file, "create", "--domain",
                                     "torus", "--side", "1", "--radius", "0.05", "--seed", "3",
                                     "--id", "cli", tls=tls)
                        self.assertEqual(r.returncode, 0, r.stderr)
                        self.assertEqual(r.stdout.strip(), "sessions/cli")
                        r = self.cli(server, "stats", "cli", env_token=ALICE, tls=tls)
                        self.assertEqual(r.returncode, 0, r.stderr)
                        self.assertIn("conflict-free:       yes", r.stdout)
                        r = self.cli(server, "stats", "cli", env_token=BOB, tls=tls)
                        self.assertEqual(r.returncode, 1)
                        self.assertIn("error: NOT_FOUND", r.stderr)
                        r = self.cli(server, "list", env_token=WRONG, tls=tls)
                        self.assertEqual(r.returncode, 1)
                        self.assertIn("error: UNAUTHENTICATED", r.stderr)
                        r = self.cli(server, "list", tls=tls)
                        self.assertIn("error: UNAUTHENTICATED", r.stderr)
                        if label == "mtls":
                            r = self.cli(server, "--token-file", token_file, "list")
                            self.assertEqual(r.returncode, 1)
                            self.assertIn("error: UNAVAILABLE", r.stderr)
                    finally:
                        self.assertEqual(server.stop(), 0)


def main():
    def before():
        global CLIENT, PKI
        CLIENT = bb.ARGS.client
        PKI = Pki()

    bb.run_suite(__doc__, "auth/TLS suite",
                 add_arguments=lambda p: p.add_argument("--client", required=True,
                                                        help="path to the disktune CLI"),
                 before=before)


if __name__ == "__main__":
    main()
