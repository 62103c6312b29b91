#!/usr/bin/env python3
"""Checks a --draco bake against the plain bake of the same input.

usage: compare_draco.py PLAIN.glb DECODED.json

DECODED.json is what scripts/gltf-draco-ids.js printed for the Draco bake
(npm's draco3d decoder, independent of the Draco library lucent links).
Every Draco primitive must hold exactly the plain bake's per-vertex cell IDs,
in the same vertex order, and positions within the 14-bit quantization step
of the plain bake's. Exit 0 when all hold, 1 otherwise.
"""
import json
import struct
import sys


def glb(path):
    data = open(path, "rb").read()
    (json_len,) = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + json_len])
    at = 20 + json_len
    (bin_len,) = struct.unpack_from("<I", data, at)
    return doc, data[at + 8:at + 8 + bin_len]


def read_accessor(doc, binary, index):
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    fmt = {5121: "B", 5123: "H", 5125: "I", 5126: "f"}[acc["componentType"]]
    comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[acc["type"]]
    size = struct.calcsize("<" + fmt) * comps
    stride = view.get("byteStride", size)
    base = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    out = []
    for i in range(acc["count"]):
        out.extend(struct.unpack_from("<%d%s" % (comps, fmt), binary, base + i * stride))
    return out


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    doc, binary = glb(sys.argv[1])
    decoded = json.load(open(sys.argv[2]))["primitives"]
    problems = []
    if not decoded:
        problems.append("the Draco bake has no Draco primitive")
    for d in decoded:
        prim = doc["meshes"][d["mesh"]]["primitives"][d["primitive"]]
        where = "mesh %d primitive %d" % (d["mesh"], d["primitive"])
        ext = prim.get("extensions", {}).get("EXT_mesh_thickness_lut")
        if ext is None:
            problems.append(where + ": the plain bake has no cells here")
            continue
        attribute = prim["extensions"]["EXT_mesh_features"]["featureIds"][ext["featureId"]]["attribute"]
        name = "_FEATURE_ID_%d" % attribute
        want = read_accessor(doc, binary, prim["attributes"][name])
        got = d["attributes"].get(name)
        if got != want:
            mismatches = sum(1 for a, b in zip(got or [], want) if a != b)
            problems.append("%s: %s differs (%s values, %d of the first %d differ)" %
                            (where, name, len(got or []), mismatches, min(len(got or []), len(want))))
        pos = read_accessor(doc, binary, prim["attributes"]["POSITION"])
        got_pos = d["attributes"].get("POSITION", [])
        acc = doc["accessors"][prim["attributes"]["POSITION"]]
        step = max(hi - lo for lo, hi in zip(acc["min"], acc["max"])) / (2 ** 14 - 1)
        if len(got_pos) != len(pos):
            problems.append("%s: %d positions, the plain bake has %d" % (where, len(got_pos) // 3, len(pos) // 3))
        else:
            worst = max(abs(a - b) for a, b in zip(got_pos, pos))
            if worst > step:
                problems.append("%s: a position moved by %g, more than the quantization step %g" % (where, worst, step))
        print("%s: %d vertices, %s identical, positions within %g" % (where, len(want), name, step))
    for p in problems:
        print("FAIL " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
