#!/usr/bin/env python3
"""The engine's folders follow the data flow: a folder includes only itself and the folders
before it (server/engine/CMakeLists.txt gives the order), never gRPC, protobuf or the service,
and CGAL only from the files that are allowed to pay for its headers."""
import os
import re
import sys

ORDER = ["base", "geometry", "domain", "packing", "sampling", "phases", "tuning", "mesh",
         "analysis", "nonobtuse"]
CGAL_FILES = {"packing/packing_verifier.cc", "mesh/delaunay_mesh.cc",
              "nonobtuse/live_triangulation.cc"}
# Internal headers that include CGAL: only the CGAL_FILES may include them.
CGAL_HEADERS = {"geometry/cgal_triangulations.h"}
FORBIDDEN = re.compile(r'#include [<"](grpc|grpcpp|google/protobuf|disktune/v1|server/service)/')


def main(root):
    engine = os.path.join(root, "server", "engine")
    errors = []
    for entry in sorted(os.listdir(engine)):
        path = os.path.join(engine, entry)
        if os.path.isfile(path) and entry.endswith((".h", ".cc")):
            errors.append(f"{entry}: engine sources live in a folder")
    for folder in ORDER:
        for dirpath, _, files in os.walk(os.path.join(engine, folder)):
            for name in sorted(files):
                if not name.endswith((".h", ".cc")):
                    continue
                rel = os.path.relpath(os.path.join(dirpath, name), engine)
                text = open(os.path.join(dirpath, name), encoding="utf-8").read()
                for m in re.finditer(r'#include "server/engine/([a-z_]+)/', text):
                    target = m.group(1)
                    if target not in ORDER:
                        errors.append(f"{rel}: includes unknown folder {target}")
                    elif ORDER.index(target) > ORDER.index(folder):
                        errors.append(f"{rel}: {folder} includes the later folder {target}")
                if FORBIDDEN.search(text):
                    errors.append(f"{rel}: the engine includes gRPC, protobuf or the service")
                for header in CGAL_HEADERS:
                    if f'#include "server/engine/{header}"' in text and rel not in CGAL_FILES:
                        errors.append(f"{rel}: includes {header} outside {sorted(CGAL_FILES)}")
                if "#include <CGAL/" in text and rel not in CGAL_FILES | CGAL_HEADERS:
                    errors.append(f"{rel}: CGAL outside {sorted(CGAL_FILES)}")
    for e in errors:
        print(e)
    print(f"{len(errors)} layering errors")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
