#!/usr/bin/python3
"""Writes the checked-in seed corpus of the libFuzzer targets (tests/fuzz/corpus/NAME/), from
the test shapes and a few requests of every kind. Re-run after changing the API:

    /usr/bin/python3 tests/fuzz/make_seeds.py --stubs build/proto/gen_py
"""

import argparse
import glob
import hashlib
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

WKT = [
    "POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))",
    "POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0), (2 2, 2 4, 4 4, 4 2, 2 2))",
    "MULTIPOLYGON (((0 0, 1 0, 1 1, 0 0)), ((2 2, 3 2, 3 3, 2 2)))",
    "POLYGON((0 0,1e-3 0,1e-3 1e-3,0 1e-3))",
    "POLYGON ((0 0, 2 0, 1 1e-12, 0 0))",
    "POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))",
    "POLYGON ((-1.5e+2 3.25E-1, 4 5, 6 -7, -1.5e+2 3.25E-1))",
    "polygon ((0 0, 1 0, 0 1))",
    "POLYGON EMPTY",
]


def write(folder, data):
    os.makedirs(folder, exist_ok=True)
    name = hashlib.sha1(data).hexdigest()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--stubs", required=True, help="build/proto/gen_py")
    args = parser.parse_args()
    sys.path.insert(0, args.stubs)
    from disktune.v1 import packing_pb2 as pb
    from disktune.v1 import packing_service_pb2 as svc

    shapes = WKT + [open(p).read() for p in sorted(glob.glob(os.path.join(ROOT, "tests/data/*.wkt")))]
    for text in shapes:
        write(os.path.join(HERE, "corpus/wkt_reader"), text.encode())

    torus = pb.Domain(periodic_square=pb.PeriodicSquare(side=1.0))
    square = pb.Domain(polygon=pb.PolygonWkt(wkt=WKT[1]))
    sizings = [
        pb.Sizing(uniform=pb.UniformSizing(radius=0.01)),
        pb.Sizing(linear=pb.LinearSizing(origin_x=0, origin_y=0, r0=0.01, gradient_x=0.05,
                                         gradient_y=0, r_min=0.005, r_max=0.05)),
        pb.Sizing(radial=pb.RadialSizing(center_x=0.5, center_y=0.5, r_center=0.005, slope=0.3,
                                         r_min=0.005, r_max=0.03)),
        pb.Sizing(grid=pb.GridSizing(min_x=0, min_y=0, max_x=10, max_y=10, nx=2, ny=2,
                                     values=[0.1, 0.2, 0.2, 0.3])),
    ]
    for domain in [torus, square]:
        for sizing in sizings:
            for conforming in [False, True]:
                s = pb.Session(domain=domain, sizing=sizing, boundary_conforming=conforming)
                write(os.path.join(HERE, "corpus/convert"), b"\x00" + s.SerializeToString())
    for target in [0.3023, 0.55, 0.75, 0.9069]:
        for phase in svc.TunePhase.values():
            r = svc.TuneRequest(name="sessions/x", target_density=target, phase=phase,
                                max_attempts=1000, max_changes=100, max_seconds=2.5)
            write(os.path.join(HERE, "corpus/convert"), b"\x01" + r.SerializeToString())


if __name__ == "__main__":
    main()
