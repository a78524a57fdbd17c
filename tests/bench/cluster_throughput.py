#!/usr/bin/python3
"""Scale-out benchmark (issue 15): tune throughput (changes/s) of one disktuned replica against
two, each with one tuning thread (--tune-threads 1), on the same session load through HAProxy
(deploy/proxy/haproxy.cfg) on loopback, the replicas sharing one PostgreSQL store started in a
temporary folder. The load: 8 sessions of about 40,000 disks, 8 clients, each tuning
its own sessions back and forth between densities 0.46 and 0.66 in Tunes of at most 1 s; the
figure is the sum of the changes the Tunes report (TuneProgress.applied) over the wall time.
Not a test: the ratio depends on the cores the machine gives (two replicas need two free cores),
so each run also prints the CPU time each replica got (/proc/PID/stat) and the ratio per CPU
second.

    /usr/bin/python3 tests/bench/cluster_throughput.py --server build/server/service/disktuned \
        --haproxy /usr/sbin/haproxy --config deploy/proxy/haproxy.cfg --stubs build/proto/gen_py
"""

import argparse
import os
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "blackbox"))
import run_blackbox as bb  # noqa: E402
import run_proxy  # noqa: E402
import local_cluster  # noqa: E402


def cpu_seconds(pid):
    """User and system time of process `pid` so far (/proc/PID/stat, fields 14 and 15)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def measure(pg, replicas_count, args, run):
    replicas = [local_cluster.Replica(pg.url, "--tune-threads", "1", "--lease-seconds", "10")
                for _ in range(replicas_count)]
    proxy = run_proxy.Proxy(replicas)
    channel = bb.grpc.insecure_channel(proxy.address)
    stub = bb.svc_grpc.PackingServiceStub(channel)
    ids = [f"bench-{run}-{i:02d}" for i in range(args.sessions)]
    for i, sid in enumerate(ids):
        stub.CreateSession(bb.create_req(bb.torus(), bb.uniform(args.radius), sid, seed=i + 1),
                           timeout=120, metadata=[("x-disktune-session", sid)])
    per_replica = {}
    owners = pg.lease_owners()
    for sid in ids:
        pid = local_cluster.owner_pid(owners.get(sid, ""))
        per_replica[pid] = per_replica.get(pid, 0) + 1
    totals = {"changes": 0, "tunes": 0, "errors": 0}
    lock = threading.Lock()
    stop_at = time.monotonic() + args.seconds

    def client(c):
        mine = ids[c::args.clients]
        step = 0
        while time.monotonic() < stop_at:
            sid = mine[step % len(mine)]
            target = (0.66, 0.46)[(step // len(mine)) % 2]
            step += 1
            try:
                last = None
                for message in stub.Tune(bb.svc.TuneRequest(name=f"sessions/{sid}",
                                                            target_density=target,
                                                            max_seconds=1.0),
                                         timeout=120, metadata=[("x-disktune-session", sid)]):
                    last = message
                with lock:
                    totals["changes"] += last.applied
                    totals["tunes"] += 1
            except bb.grpc.RpcError:
                with lock:
                    totals["errors"] += 1
                time.sleep(0.1)

    cpu0 = [cpu_seconds(r.pid) for r in replicas]
    t0 = time.monotonic()
    threads = [threading.Thread(target=client, args=(c,)) for c in range(args.clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.monotonic() - t0
    cores = [(cpu_seconds(r.pid) - c) / elapsed for r, c in zip(replicas, cpu0)]
    channel.close()
    proxy.stop()
    for r in replicas:
        r.stop()
    rate = totals["changes"] / elapsed
    print(f"{replicas_count} replica(s), sessions per replica {sorted(per_replica.values())}: "
          f"{totals['changes']} changes in {totals['tunes']} Tunes over {elapsed:.1f} s = "
          f"{rate:,.0f} changes/s ({totals['errors']} failed calls); cores the replicas got: "
          f"{' + '.join(f'{c:.2f}' for c in cores)}", flush=True)
    return rate, sum(cores)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", required=True)
    parser.add_argument("--stubs", required=True)
    parser.add_argument("--haproxy", required=True)
    parser.add_argument("--config", required=True)
    parser.add_argument("--sessions", type=int, default=8)
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--radius", type=float, default=0.004)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--rounds", type=int, default=2, help="1-then-2 measurements")
    args = parser.parse_args()
    bb.ARGS = argparse.Namespace(server=os.path.abspath(args.server))
    bb.load_stubs(args.stubs)
    run_proxy.ARGS = args
    pg = local_cluster.Postgres()
    try:
        ratios = []
        for round_ in range(args.rounds):
            one, one_cores = measure(pg, 1, args, f"r{round_}a")
            two, two_cores = measure(pg, 2, args, f"r{round_}b")
            ratios.append(two / one)
            # The second figure says how much of the ratio the machine allowed: two replicas
            # given only 1.2 cores between them cannot serve 1.7x one replica's core.
            print(f"round {round_ + 1}: two replicas / one = {two / one:.2f}x (cores given "
                  f"{two_cores / one_cores:.2f}x; changes per CPU second "
                  f"{(two / two_cores) / (one / one_cores):.2f}x)", flush=True)
        print(f"ratios: {' '.join(f'{r:.2f}' for r in ratios)} (acceptance: >= 1.7); "
              f"{os.cpu_count()} hardware threads, load average {os.getloadavg()[0]:.2f} at the end",
              flush=True)
    finally:
        pg.stop()


if __name__ == "__main__":
    main()
