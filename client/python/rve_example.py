#!/usr/bin/env python3
"""A fibre-composite RVE workflow against a running disktuned (issue 14, paper section 6.2):
create a periodic RVE of fibres of radius R with a minimum gap, tune it to Vf 0.60 and then to the
material's 0.67, print its verified figures and fibre descriptors, and write the Abaqus .inp
(meshed by Gmsh through `disktune export`).

  /usr/bin/python3 client/python/rve_example.py --server 127.0.0.1:50051 \\
      --stubs build/client/python/gen --disktune build/client/disktune --out rve.inp

The stubs are generated from proto/disktune/v1 by grpc_tools at build time (CMake target
disktune_python_stubs); nothing generated is checked in.
"""
import argparse
import math
import os
import subprocess
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--stubs", required=True, help="folder of the generated *_pb2 modules")
    parser.add_argument("--disktune", default="disktune", help="the disktune CLI, for the export")
    parser.add_argument("--out", default="rve.inp", help="the Abaqus file to write")
    parser.add_argument("--fibres", type=int, default=500, help="about this many fibres at 0.67")
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()

    sys.path.insert(0, args.stubs)
    import grpc
    from disktune.v1 import packing_pb2 as pb
    from disktune.v1 import packing_service_pb2 as svc
    from disktune.v1 import packing_service_pb2_grpc as svc_grpc

    stub = svc_grpc.PackingServiceStub(grpc.insecure_channel(args.server))
    # R for the fibre count at Vf 0.67 on the unit square, and a gap of 5 % of R (a mesh needs
    # one: touching fibres leave the matrix no width).
    radius = math.sqrt(0.67 / (args.fibres * math.pi))
    session = stub.CreateSession(svc.CreateSessionRequest(session=pb.Session(
        domain=pb.Domain(periodic_square=pb.PeriodicSquare(side=1.0)),
        fibre=pb.FibreParameters(fibre_radius=radius, min_gap=0.05 * radius),
        seed=args.seed)), timeout=60)
    print(f"created {session.name}: {session.stats.disk_count} fibres of radius {radius:.6g}, "
          f"Vf {session.stats.fibre_volume_fraction:.4f} (MPS)")
    one_fibre = math.pi * radius * radius

    for target in (0.60, 0.67):
        last = None
        for progress in stub.Tune(svc.TuneRequest(name=session.name,
                                                  target_fibre_volume_fraction=target),
                                  timeout=300):
            last = progress
        stats = last.stats
        ok = (last.stop_reason == svc.STOP_REASON_TARGET_REACHED and stats.conflict_free
              and stats.maximal and abs(stats.fibre_volume_fraction - target) <= one_fibre * 1.000001)
        print(f"tuned to Vf {stats.fibre_volume_fraction:.6f} (target {target}, within one fibre "
              f"{one_fibre:.2e}): {stats.disk_count} fibres, conflict-free {stats.conflict_free}, "
              f"maximal {stats.maximal}")
        if not ok:
            sys.exit(f"rve_example: the tune to {target} did not end as it should: {last}")

    analysis = stub.Analyze(svc.AnalyzeRequest(name=session.name, max_frequency=40,
                                               include_fibre_descriptors=True), timeout=120)
    d = analysis.fibre_descriptors
    print(f"|psi6| global {analysis.psi6_global:.4f}, low-frequency power "
          f"{analysis.low_frequency_power:.4f}")
    for n in d.nearest:
        print(f"neighbour {n.k}: mean {n.mean / radius:.3f} R, sd {n.sd / radius:.3f} R")
    low = min(range(len(d.ripley_l_minus_r)), key=lambda k: d.ripley_l_minus_r[k])
    print(f"Ripley L(r) - r: min {d.ripley_l_minus_r[low] / radius:.3f} R at "
          f"{d.ripley_distance[low] / radius:.2f} R")
    print(f"nearest-neighbour direction: order {d.orientation_order:.4f}, chi-square "
          f"{d.orientation_chi_square:.1f} over {len(d.orientation.counts)} bins")
    print(f"Voronoi cell area CV: {d.voronoi_area_cv:.4f}")
    for w in d.local_volume_fraction:
        print(f"local Vf over {w.window_diameters:g} fibre diameters: sd {w.sd:.4f} "
              f"({w.min:.3f} to {w.max:.3f})")

    # The mesh: disktune export writes the .geo, meshes it with gmsh and writes the .inp.
    done = subprocess.run([args.disktune, "--server", args.server, "export", session.name,
                           "--out", args.out], capture_output=True, text=True)
    if done.returncode != 0 or not os.path.exists(args.out):
        sys.exit(f"rve_example: disktune export failed: {done.stderr.strip()}")
    with open(args.out) as f:
        text = f.read()
    for needed in ("*Element, type=CPE3, elset=MATRIX", "elset=FIBRES", "*Elset, elset=FIBRE_1\n",
                   "*Nset, nset=PBC_LEFT, unsorted", "*Nset, nset=PBC_TOP, unsorted"):
        if needed not in text:
            sys.exit(f"rve_example: {args.out} lacks {needed!r}")
    print(f"wrote {args.out} ({len(text) // 1024} KiB): {done.stderr.strip()}")
    stub.DeleteSession(svc.DeleteSessionRequest(name=session.name), timeout=30)


if __name__ == "__main__":
    main()
