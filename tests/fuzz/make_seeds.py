#!/usr/bin/python3
"""Writes the checked-in seed corpus of the libFuzzer targets (tests/fuzz/corpus/NAME/), from
the test shapes and a few requests of every kind. Re-run after changing the API:

    /usr/bin/python3 tests/fuzz/make_seeds.py --stubs build/proto/gen_py
"""

import argparse
import glob
import hashlib
import os
import struct
import sys
import zlib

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


def store_record(base_size, size, radius_square_sum, slots):
    """A packing record as server/service/stored_records.cc writes it: "DTPC", version 1, the
    sizes, the r^2 sum, the slots (index with bit 31 for pinned, x, y), then a CRC-32."""
    body = b"DTPC" + struct.pack("<Iqqd Q", 1, base_size, size, radius_square_sum, len(slots))
    for index, x, y, pinned in slots:
        body += struct.pack("<Idd", index | (1 << 31 if pinned else 0), x, y)
    return body + struct.pack("<I", zlib.crc32(body))


def surface_record(radius, centres):
    """A surface packing record (stored_records.cc, version 2): "DTPC", version 2, the radius,
    the count, per centre its triangle and x, y, z, then a CRC-32."""
    body = b"DTPC" + struct.pack("<IdQ", 2, radius, len(centres))
    for triangle, x, y, z in centres:
        body += struct.pack("<Iddd", triangle, x, y, z)
    return body + struct.pack("<I", zlib.crc32(body))


def store_seeds():
    """Records for the store decoder: the first byte is the target's mode (bit 0: fix the CRC,
    bit 1: apply to the packing of four disks instead of an empty one, bit 2: decode as a
    surface packing)."""
    folder = os.path.join(HERE, "corpus/store_decoder")
    r2 = 0.05 * 0.05
    grid = [(0.125, 0.125), (0.625, 0.125), (0.125, 0.625), (0.625, 0.625)]
    records = [
        (0, store_record(0, 0, 0.0, [])),
        (0, store_record(0, 4, 4 * r2, [(i, x, y, False) for i, (x, y) in enumerate(grid)])),
        (0, store_record(0, 2, 2 * r2, [(0, 0.5, 0.5, True), (1, 0.25, 0.75, False)])),
        (2, store_record(4, 4, 4 * r2, [(1, 0.375, 0.125, False)])),
        (2, store_record(4, 3, 3 * r2, [(0, 0.625, 0.625, False)])),
        (2, store_record(4, 6, 6 * r2, [(4, 0.375, 0.375, False), (5, 0.875, 0.875, False)])),
        (3, store_record(4, 5, 5 * r2, [(2, 0.25, 0.5, False), (4, 0.875, 0.375, False)])),
    ]
    for mode, record in records:
        write(folder, bytes([mode]) + record)
    write(folder, b"\x01" + records[1][1][:-4] + b"\0\0\0\0")  # a CRC to be fixed
    write(folder, b"\x00DTPC")
    for mode, record in [
        (4, surface_record(0.1, [])),
        (4, surface_record(0.1, [(0, 0.5, 0.25, 0.0), (3, -1.0, 2.0, 0.125)])),
        (5, surface_record(0.05, [(7, 0.0, 0.0, 1.0)])[:-4] + b"\0\0\0\0"),
        (4, store_record(0, 1, 0.0025, [(0, 0.5, 0.5, False)])),
    ]:
        write(folder, bytes([mode]) + record)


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
    store_seeds()


if __name__ == "__main__":
    main()
