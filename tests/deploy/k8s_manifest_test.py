#!/usr/bin/python3
"""Structural test of deploy/k8s/disktune.yaml, offline (no kubeconform in Debian bookworm, no
cluster): every object parses and has the fields the API needs, and the defects found on a real
cluster (issue 15, item 4) stay fixed: a local image never pulled, no RollingUpdate of the
replicas that hold sessions, the Pod Security "restricted" fields on every pod and container,
probe timeouts above the 1 s default and no liveness probe on a replica, resources consistent with
--max-memory-bytes (75% of the memory limit), disruption budgets, network policies, the proxy and
its replica list matching the StatefulSet.

    /usr/bin/python3 tests/deploy/k8s_manifest_test.py deploy/k8s/disktune.yaml
"""

import re
import sys
import unittest

import yaml

MANIFEST = None  # set by main()

UNITS = {"Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40, "k": 10**3, "M": 10**6, "G": 10**9}


def quantity(text):
    m = re.fullmatch(r"(\d+(?:\.\d+)?)([KMGT]i|[kMG])?", str(text))
    if m is None:
        raise AssertionError(f"not a memory quantity: {text!r}")
    return float(m.group(1)) * UNITS.get(m.group(2), 1)


def cpu(text):
    text = str(text)
    return float(text[:-1]) / 1000 if text.endswith("m") else float(text)


class ManifestTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(MANIFEST) as f:
            cls.docs = [d for d in yaml.safe_load_all(f) if d is not None]
        cls.by_kind = {}
        for d in cls.docs:
            cls.by_kind.setdefault(d["kind"], []).append(d)

    def one(self, kind, name):
        found = [d for d in self.by_kind.get(kind, []) if d["metadata"]["name"] == name]
        self.assertEqual(len(found), 1, f"{kind}/{name}")
        return found[0]

    def workloads(self):
        return [self.one("StatefulSet", "disktune"), self.one("Deployment", "disktune-proxy")]

    def test_objects_are_well_formed(self):
        api = {"Namespace": "v1", "Service": "v1", "StatefulSet": "apps/v1",
               "Deployment": "apps/v1", "PodDisruptionBudget": "policy/v1",
               "NetworkPolicy": "networking.k8s.io/v1"}
        for d in self.docs:
            self.assertIn(d["kind"], api, d["kind"])
            self.assertEqual(d["apiVersion"], api[d["kind"]], d["kind"])
            name = d["metadata"]["name"]
            self.assertRegex(name, r"^[a-z0-9]([-a-z0-9]*[a-z0-9])?$")
            if d["kind"] != "Namespace":
                self.assertEqual(d["metadata"].get("namespace"), "disktune", name)
        for w in self.workloads():
            spec = w["spec"]
            labels = spec["template"]["metadata"]["labels"]
            for k, v in spec["selector"]["matchLabels"].items():
                self.assertEqual(labels.get(k), v, "the selector must match the pod's labels")

    def test_namespace_enforces_restricted(self):
        ns = self.one("Namespace", "disktune")
        self.assertEqual(ns["metadata"]["labels"]["pod-security.kubernetes.io/enforce"],
                         "restricted")

    def test_images_are_local_and_never_pulled(self):
        for w in self.workloads():
            for c in w["spec"]["template"]["spec"]["containers"]:
                self.assertTrue(c["image"].startswith("localhost/"), c["image"])
                self.assertNotRegex(c["image"], r":latest$|^[^:]*$", "a pinned tag")
                self.assertEqual(c.get("imagePullPolicy"), "Never", c["name"])

    def test_pod_security_restricted_fields(self):
        for w in self.workloads():
            pod = w["spec"]["template"]["spec"]
            psc = pod.get("securityContext", {})
            self.assertTrue(psc.get("runAsNonRoot"), w["metadata"]["name"])
            self.assertGreater(psc.get("runAsUser", 0), 0)
            self.assertEqual(psc.get("seccompProfile", {}).get("type"), "RuntimeDefault")
            self.assertFalse(pod.get("hostNetwork") or pod.get("hostPID") or pod.get("hostIPC"))
            for v in pod.get("volumes", []):
                self.assertNotIn("hostPath", v)
            for c in pod["containers"] + pod.get("initContainers", []):
                sc = c.get("securityContext", {})
                self.assertIs(sc.get("allowPrivilegeEscalation"), False, c["name"])
                self.assertEqual(sc.get("capabilities", {}).get("drop"), ["ALL"], c["name"])
                self.assertFalse(sc.get("capabilities", {}).get("add"), c["name"])
                self.assertEqual(sc.get("seccompProfile", {}).get("type", "RuntimeDefault"),
                                 "RuntimeDefault")
                self.assertFalse(sc.get("privileged", False))
                self.assertTrue(sc.get("readOnlyRootFilesystem"), c["name"])
                for p in c.get("ports", []):
                    self.assertNotIn("hostPort", p)

    def test_replicas_are_never_rolled_over(self):
        sts = self.one("StatefulSet", "disktune")
        self.assertEqual(sts["spec"]["updateStrategy"]["type"], "OnDelete")
        self.assertEqual(sts["spec"]["serviceName"], "disktune-replicas")
        headless = self.one("Service", "disktune-replicas")
        self.assertEqual(headless["spec"]["clusterIP"], "None")
        self.assertEqual(headless["spec"]["selector"],
                         sts["spec"]["template"]["metadata"]["labels"])
        # No Deployment runs the server (its RollingUpdate would put two pods with different
        # in-memory sessions behind one Service).
        for d in self.by_kind.get("Deployment", []):
            for c in d["spec"]["template"]["spec"]["containers"]:
                self.assertNotIn("localhost/disktune:", c["image"])

    def test_probes(self):
        sts = self.one("StatefulSet", "disktune")
        (server,) = sts["spec"]["template"]["spec"]["containers"]
        self.assertNotIn("livenessProbe", server, "a liveness restart loses every session")
        ready = server["readinessProbe"]
        self.assertEqual(ready["grpc"], {"port": 50051, "service": "disktune.v1.PackingService"})
        self.assertGreaterEqual(ready["timeoutSeconds"], 5, "tuning keeps every core busy")
        for w in self.workloads():
            for c in w["spec"]["template"]["spec"]["containers"]:
                for kind in ("readinessProbe", "livenessProbe", "startupProbe"):
                    if kind in c:
                        self.assertGreaterEqual(c[kind].get("timeoutSeconds", 1), 5,
                                                f"{c['name']} {kind}")

    def test_resources_match_the_memory_budget(self):
        sts = self.one("StatefulSet", "disktune")
        pod = sts["spec"]["template"]["spec"]
        (server,) = pod["containers"]
        args = server["args"]
        budget = int(args[args.index("--max-memory-bytes") + 1])
        res = server["resources"]
        limit = quantity(res["limits"]["memory"])
        self.assertEqual(budget, 0.75 * limit, "the budget is 75% of the limit")
        # Guaranteed QoS: requests equal to limits, cpu and memory.
        self.assertEqual(quantity(res["requests"]["memory"]), limit)
        self.assertEqual(cpu(res["requests"]["cpu"]), cpu(res["limits"]["cpu"]))
        # The drain (5 s) ends well before the kubelet's SIGKILL.
        self.assertGreaterEqual(pod["terminationGracePeriodSeconds"], 10)
        for w in self.workloads():
            for c in w["spec"]["template"]["spec"]["containers"]:
                self.assertIn("memory", c["resources"]["limits"], c["name"])
                self.assertIn("cpu", c["resources"]["requests"], c["name"])

    def test_server_listens_where_probes_and_proxy_look(self):
        sts = self.one("StatefulSet", "disktune")
        (server,) = sts["spec"]["template"]["spec"]["containers"]
        args = server["args"]
        self.assertEqual(args[args.index("--address") + 1], "0.0.0.0:50051")
        self.assertEqual(args[args.index("--metrics-address") + 1], "0.0.0.0:9464")
        self.assertIn("--auth-tokens", args, "a non-loopback address needs tokens")
        ports = {p["name"]: p["containerPort"] for p in server["ports"]}
        self.assertEqual(ports, {"grpc": 50051, "metrics": 9464})

    def test_proxy_names_every_replica(self):
        sts = self.one("StatefulSet", "disktune")
        proxy = self.one("Deployment", "disktune-proxy")
        (c,) = proxy["spec"]["template"]["spec"]["containers"]
        env = {e["name"]: e["value"] for e in c["env"]}
        replicas = sorted(k for k in env if k.startswith("DISKTUNE_REPLICA_"))
        self.assertEqual(len(replicas), sts["spec"]["replicas"])
        for i, k in enumerate(replicas):
            self.assertEqual(env[k], f"disktune-{i}.disktune-replicas.disktune.svc.cluster.local"
                                     ":50051")
        self.assertIn("DISKTUNE_PROXY_DNS", env)
        front = self.one("Service", "disktune")
        self.assertEqual(front["spec"]["selector"], proxy["spec"]["template"]["metadata"]["labels"])

    def test_disruption_budgets(self):
        for name, workload in (("disktune", self.one("StatefulSet", "disktune")),
                               ("disktune-proxy", self.one("Deployment", "disktune-proxy"))):
            pdb = self.one("PodDisruptionBudget", name)
            self.assertEqual(pdb["spec"]["selector"]["matchLabels"],
                             workload["spec"]["selector"]["matchLabels"])
            self.assertTrue("maxUnavailable" in pdb["spec"] or "minAvailable" in pdb["spec"])
            self.assertNotEqual(pdb["spec"].get("maxUnavailable"), 0, "would block every drain")

    def test_network_policies(self):
        server = self.one("NetworkPolicy", "disktune")
        self.assertEqual(sorted(server["spec"]["policyTypes"]), ["Egress", "Ingress"])
        self.assertEqual(server["spec"]["egress"], [])
        grpc_rule, metrics_rule = server["spec"]["ingress"]
        self.assertEqual(grpc_rule["from"][0]["podSelector"]["matchLabels"],
                         {"app.kubernetes.io/name": "disktune-proxy"})
        self.assertEqual(grpc_rule["ports"], [{"protocol": "TCP", "port": 50051}])
        self.assertEqual(metrics_rule["ports"], [{"protocol": "TCP", "port": 9464}])
        proxy = self.one("NetworkPolicy", "disktune-proxy")
        egress_ports = [p["port"] for rule in proxy["spec"]["egress"] for p in rule["ports"]]
        self.assertIn(50051, egress_ports)
        self.assertIn(53, egress_ports)


def main():
    global MANIFEST
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    MANIFEST = sys.argv.pop(1)
    unittest.main(verbosity=2)


if __name__ == "__main__":
    main()
