#!/usr/bin/env python3
"""ctest's run of rve_example.py against the real disktuned: starts the server on a free loopback
port (--port-file), runs the example in a temporary folder and stops the server with SIGTERM."""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--server", required=True, help="the disktuned binary")
    parser.add_argument("--disktune", required=True, help="the disktune CLI")
    parser.add_argument("--stubs", required=True)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="disktune-rve-") as tmp:
        port_file = os.path.join(tmp, "port")
        log = open(os.path.join(tmp, "server.log"), "wb")
        # A data folder of its own: the default one is the user's.
        server = subprocess.Popen([args.server, "--address", "127.0.0.1:0", "--port-file",
                                   port_file, "--data-dir", os.path.join(tmp, "data")],
                                  stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 15
            port = ""
            while not port and time.monotonic() < deadline:
                if server.poll() is not None:
                    sys.exit(f"disktuned exited with {server.returncode}")
                if os.path.exists(port_file):
                    port = open(port_file).read().strip()
                time.sleep(0.02)
            if not port:
                sys.exit("disktuned wrote no port within 15 s")
            example = os.path.join(os.path.dirname(os.path.abspath(__file__)), "rve_example.py")
            done = subprocess.run([sys.executable, example, "--server", f"127.0.0.1:{port}",
                                   "--stubs", args.stubs, "--disktune", args.disktune,
                                   "--out", os.path.join(tmp, "rve.inp")])
            return done.returncode
        finally:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(timeout=15)
            except subprocess.TimeoutExpired:
                server.kill()


if __name__ == "__main__":
    sys.exit(main())
