#!/usr/bin/env python3
"""Generates the Python stubs of proto/disktune/v1 into OUT (build time; never checked in).

The service stubs (*_pb2_grpc.py) come from grpc_tools.protoc. Debian's grpc_tools bundles
protoc 3.5.1, which predates proto3 `optional` (Session.seed), so it reads copies of the protos
with that label dropped (the stubs only name the message classes), and the messages themselves
(*_pb2.py) come from the system's protoc (protobuf-compiler), which keeps the field's presence.

  gen_stubs.py --protoc /usr/bin/protoc --proto-dir proto --out build/client/python/gen FILES...
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--protoc", required=True)
    parser.add_argument("--proto-dir", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("protos", nargs="+")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    subprocess.run([args.protoc, f"--proto_path={args.proto_dir}", f"--python_out={args.out}",
                    *args.protos], check=True)
    with tempfile.TemporaryDirectory() as copies:
        for proto in args.protos:
            with open(os.path.join(args.proto_dir, proto)) as f:
                text = re.sub(r"^(\s*)optional\s+", r"\1", f.read(), flags=re.M)
            os.makedirs(os.path.join(copies, os.path.dirname(proto)), exist_ok=True)
            with open(os.path.join(copies, proto), "w") as f:
                f.write(text)
        # grpc_tools writes the *_pb2.py too; into a scratch folder, so the system protoc's stay.
        scratch = os.path.join(copies, "_out")
        os.makedirs(scratch)
        subprocess.run([sys.executable, "-m", "grpc_tools.protoc", f"--proto_path={copies}",
                        f"--grpc_python_out={args.out}", f"--python_out={scratch}", *args.protos],
                       check=True)
    for proto in args.protos:
        package = os.path.join(args.out, os.path.dirname(proto))
        while package != os.path.normpath(args.out):
            open(os.path.join(package, "__init__.py"), "a").close()
            package = os.path.dirname(package)
    return 0


if __name__ == "__main__":
    sys.exit(main())
