#!/usr/bin/env python3
"""Generates lucent's bad-input corpus: tests/data/bad/ and tests/bad_inputs.json.

Every file under tests/data/bad/ is made here, from nothing but this script
(python3, standard library only, deterministic: running it twice gives the
same bytes). The files are small and committed; this script records how
they were made. Each case is one bad-input class, with the exit status
`lucent check` must give and a CMake regex that its stdout and stderr,
taken together, must match.

    scripts/gen-bad-inputs.py                 # (re)write the corpus and the JSON
    scripts/gen-bad-inputs.py --verify BIN    # also run BIN check on every case
    scripts/gen-bad-inputs.py --stress DIR    # write the big/unsafe reproducers to DIR

tests/CMakeLists.txt turns every case into a CTest test (bad_input.<name>,
through tests/run_cli_case.cmake). --verify prints one line per case
(expected and observed exit status, the time taken, the first error line),
running each under a 4 GiB address-space limit and a 10 s timeout, and
exits 1 when a case does not behave as expected. A case whose expectation is
the contract's (baker/include/lucent/baker/load.hpp) but not what the CLI
did when it was written may carry a known_failure note in build_cases() (none
does now: the loader bugs this corpus found were fixed); it
keeps the correct expectation, so its test goes green once the loader is
fixed.

--stress writes reproducers that do not belong in the committed corpus:
ones too big for it (a 16000-deep node chain, 50000-deep JSON nesting; both
overflow the stack) and ones that exhaust memory when run unguarded (2^40
node paths in 3 KB, a PLY vertex element with no properties and a count of
4e9). They are not in tests/bad_inputs.json.
"""

import base64
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT_DIR = os.path.join(ROOT, "tests", "data", "bad")
JSON_PATH = os.path.join(ROOT, "tests", "bad_inputs.json")

NAN = float("nan")
INF = float("inf")

# ---- A closed, outward-facing tetrahedron (the valid base of most cases) ----

TET_POSITIONS = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TET_TRIANGLES = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]  # zero-based, outward normals

VOLUME_MATERIAL = {
    "name": "glass",
    "extensions": {
        "KHR_materials_volume": {
            "thicknessFactor": 1.0,
            "attenuationDistance": 1.0,
            "attenuationColor": [0.8, 0.9, 1.0],
        }
    },
}


def f32(values):
    return b"".join(struct.pack("<f", v) for v in values)


def flat(rows):
    return [c for row in rows for c in row]


def pad4(data, fill=b"\0"):
    return data + fill * (-len(data) % 4)


def tet_buffer(positions=TET_POSITIONS, indices=None):
    """positions (float32 VEC3) then uint16 indices, padded to 4 bytes."""
    idx = flat(TET_TRIANGLES) if indices is None else indices
    return pad4(f32(flat(positions)) + b"".join(struct.pack("<H", i) for i in idx))


def min_max(positions):
    finite = [p for p in positions if all(math.isfinite(c) for c in p)]
    return ([min(p[k] for p in finite) for k in range(3)], [max(p[k] for p in finite) for k in range(3)])


def tet_gltf(buffer_uri=None, buffer_len=None, positions=TET_POSITIONS, index_count=12, material=True,
             mode=None, with_minmax=True):
    """A glTF document for tet_buffer(): accessor 0 POSITION, accessor 1 indices."""
    pos_bytes = 12 * len(positions)
    pos_acc = {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"}
    if with_minmax:
        lo, hi = min_max(positions)
        pos_acc["min"], pos_acc["max"] = lo, hi
    prim = {"attributes": {"POSITION": 0}, "indices": 1}
    if material:
        prim["material"] = 0
    if mode is not None:
        prim["mode"] = mode
    buffer = {"byteLength": buffer_len if buffer_len is not None else pos_bytes + 2 * index_count}
    if buffer_uri is not None:
        buffer["uri"] = buffer_uri
    doc = {
        "asset": {"version": "2.0", "generator": "lucent scripts/gen-bad-inputs.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [prim]}],
        "accessors": [pos_acc, {"bufferView": 1, "componentType": 5123, "count": index_count, "type": "SCALAR"}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_bytes, "target": 34962},
            {"buffer": 0, "byteOffset": pos_bytes, "byteLength": 2 * index_count, "target": 34963},
        ],
        "buffers": [buffer],
    }
    if material:
        doc["extensionsUsed"] = ["KHR_materials_volume"]
        doc["materials"] = [VOLUME_MATERIAL]
    return doc


def data_uri(data):
    return "data:application/octet-stream;base64," + base64.b64encode(data).decode("ascii")


def gltf_text(doc):
    return (json.dumps(doc, indent=1) + "\n").encode("ascii")


def glb(doc, bin_chunk):
    js = pad4(json.dumps(doc, separators=(",", ":")).encode("ascii"), b" ")
    body = struct.pack("<II", len(js), 0x4E4F534A) + js
    if bin_chunk is not None:
        b = pad4(bin_chunk)
        body += struct.pack("<II", len(b), 0x004E4942) + b
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


def valid_tet_glb():
    buf = tet_buffer()
    return glb(tet_gltf(buffer_len=len(buf)), buf)


def embedded_tet_gltf(**kw):
    buf = tet_buffer(**{k: kw.pop(k) for k in ("positions", "indices") if k in kw})
    doc = tet_gltf(buffer_uri=data_uri(buf), buffer_len=len(buf), **kw)
    return doc


# ---- OBJ / OFF / PLY / STL text builders -------------------------------------

def obj_text(positions, triangles_one_based, vertex_lines=None):
    lines = ["# lucent bad-input corpus (scripts/gen-bad-inputs.py)"]
    lines += vertex_lines if vertex_lines is not None else ["v %g %g %g" % p for p in positions]
    lines += ["f %d %d %d" % t for t in triangles_one_based]
    return ("\n".join(lines) + "\n").encode("ascii")


TET_OBJ_FACES = [tuple(i + 1 for i in t) for t in TET_TRIANGLES]


def tet_off(header="OFF", counts=None, face_lines=None, vertex_lines=None):
    nv, nf = (len(TET_POSITIONS), len(TET_TRIANGLES)) if counts is None else counts
    lines = [header, "%d %d 0" % (nv, nf)]
    lines += vertex_lines if vertex_lines is not None else ["%g %g %g" % p for p in TET_POSITIONS]
    lines += face_lines if face_lines is not None else ["3 %d %d %d" % t for t in TET_TRIANGLES]
    return ("\n".join(lines) + "\n").encode("ascii")


def ply_header(fmt, nv, nf, list_count="uchar", list_index="int"):
    return ("ply\nformat %s 1.0\ncomment lucent bad-input corpus\n"
            "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "element face %d\nproperty list %s %s vertex_indices\nend_header\n"
            % (fmt, nv, nf, list_count, list_index)).encode("ascii")


def tet_ply_ascii(nv=None, nf=None, vertex_lines=None, face_lines=None):
    vl = vertex_lines if vertex_lines is not None else ["%g %g %g" % p for p in TET_POSITIONS]
    fl = face_lines if face_lines is not None else ["3 %d %d %d" % t for t in TET_TRIANGLES]
    head = ply_header("ascii", len(vl) if nv is None else nv, len(fl) if nf is None else nf)
    return head + ("\n".join(vl + fl) + "\n").encode("ascii")


def tet_ply_binary(positions=TET_POSITIONS):
    body = f32(flat(positions))
    for t in TET_TRIANGLES:
        body += struct.pack("<B3i", 3, *t)
    return ply_header("binary_little_endian", len(positions), len(TET_TRIANGLES)) + body


def normal(a, b, c):
    u = [b[k] - a[k] for k in range(3)]
    v = [c[k] - a[k] for k in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    if not all(math.isfinite(x) for x in n):
        return [0.0, 0.0, 0.0]
    length = math.sqrt(sum(x * x for x in n)) or 1.0
    return [x / length for x in n]


def tet_stl_binary(positions=TET_POSITIONS, declared=None):
    header = b"binary STL, lucent bad-input corpus".ljust(80, b" ")
    tris = [[positions[i] for i in t] for t in TET_TRIANGLES]
    body = b""
    for a, b, c in tris:
        body += f32(normal(a, b, c) + list(a) + list(b) + list(c)) + b"\0\0"
    return header + struct.pack("<I", len(tris) if declared is None else declared) + body


# ---- The cases -------------------------------------------------------------

# Each case: name, file (relative to tests/data/bad/), args, exit, stderr regex,
# and the bytes of every file it needs ({relative path: bytes}; a path ending in
# "/" is a directory). `known_failure` notes current CLI behaviour that breaks
# the contract; such cases keep the contract's expectation.
CASES = []


def case(name, file, exit, regex, files=None, args=(), known_failure=None):
    CASES.append({"name": name, "file": file, "args": list(args), "exit": exit, "stderr": regex,
                  "files": files if files is not None else {}, "known_failure": known_failure})


def build_cases():
    tet = valid_tet_glb()

    # 1. Truncated GLB.
    bin_start = 12 + 8 + struct.unpack_from("<I", tet, 12)[0] + 8
    cut = bin_start + 30  # inside the BIN chunk's 72 bytes
    case("truncated_glb_bin", "truncated-bin.glb", 3, "truncated GLB", {"truncated-bin.glb": tet[:cut]})
    case("truncated_glb_header", "truncated-header.glb", 3, "truncated GLB: 7 bytes",
         {"truncated-header.glb": tet[:7]})
    # Cut inside the BIN chunk but with the header's total length patched to
    # match, so only the BIN chunk's own length is wrong (tinygltf must notice).
    patched = bytearray(tet[:cut])
    struct.pack_into("<I", patched, 8, len(patched))
    case("truncated_glb_bin_chunk_length", "truncated-bin-chunk.glb", 3, "exceeds the GLB size|truncated",
         {"truncated-bin-chunk.glb": bytes(patched)})

    # 2. Corrupt JSON.
    good = gltf_text(embedded_tet_gltf())
    case("corrupt_json_gltf", "corrupt-json.gltf", 3, "JSON does not parse",
         {"corrupt-json.gltf": good[: len(good) // 2]})

    # 3. Wrong magic.
    case("wrong_magic_glb", "wrong-magic.glb", 3, "not a GLB file.*wrong magic",
         {"wrong-magic.glb": b"glTX" + tet[4:]})
    case("wrong_magic_ply", "wrong-magic.ply", 3, "not a PLY file.*wrong magic",
         {"wrong-magic.ply": b"plx" + tet_ply_ascii()[3:]})
    case("wrong_magic_off", "wrong-magic.off", 3, "not an OFF file.*wrong magic",
         {"wrong-magic.off": tet_off(header="MESH")})

    # 4. Declared counts larger than the file could hold.
    stl = tet_stl_binary(declared=1000000000)[:200]
    case("huge_count_stl", "huge-count.stl", 3, "declares 1000000000 triangles", {"huge-count.stl": stl})
    case("huge_count_ply", "huge-count.ply", 3, "declares 4000000000",
         {"huge-count.ply": tet_ply_ascii(nv=4000000000)})
    case("huge_count_off", "huge-count.off", 3, "declares 2000000000 vertices",
         {"huge-count.off": tet_off(counts=(2000000000, 4))})
    three = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    buf = f32(flat(three))  # 36 bytes
    doc = tet_gltf(buffer_uri=data_uri(buf), buffer_len=len(buf), positions=three, material=True)
    doc["accessors"] = [dict(doc["accessors"][0], count=1000000000)]
    doc["bufferViews"] = [{"buffer": 0, "byteOffset": 0, "byteLength": 36}]
    del doc["meshes"][0]["primitives"][0]["indices"]
    case("huge_count_gltf_accessor", "huge-count.gltf", 3, "1000000000 elements do not fit",
         {"huge-count.gltf": gltf_text(doc)})
    # An accessor with no bufferView is all zeros: no bytes bound its count, so
    # it must be refused before count * 3 doubles (96 GiB here) are allocated.
    # 2^32 is the largest count the reader's own cap let through; at 19caaa9
    # this gave exit 4 'out of memory' (or, with that much RAM, the OOM killer).
    doc2 = json.loads(json.dumps(doc))
    doc2["accessors"][0]["count"] = 4294967296
    del doc2["accessors"][0]["bufferView"]
    del doc2["bufferViews"]
    del doc2["buffers"]
    case("huge_count_gltf_no_bufferview", "huge-count-no-bufferview.gltf", 3, "count.*too large|more than",
         {"huge-count-no-bufferview.gltf": gltf_text(doc2)})

    # 5. NaN / Inf positions.
    nan_tet = [(NAN, 0.0, 0.0)] + TET_POSITIONS[1:]
    case("nan_position_obj", "nan-position.obj", 3, "non-finite",
         {"nan-position.obj": obj_text(None, TET_OBJ_FACES,
                                       ["v nan 0 0", "v 1 0 0", "v 0 1 0", "v 0 0 1"])})
    case("nan_position_obj_unreferenced", "nan-unreferenced.obj", 3, "non-finite",
         {"nan-unreferenced.obj": obj_text(None, TET_OBJ_FACES,
                                           ["v 0 0 0", "v 1 0 0", "v 0 1 0", "v 0 0 1", "v nan inf 0"])})
    case("nan_position_stl", "nan-position.stl", 3, "non-finite",
         {"nan-position.stl": tet_stl_binary(positions=nan_tet)})
    case("nan_position_ply", "nan-position.ply", 3, "non-finite",
         {"nan-position.ply": tet_ply_binary(positions=nan_tet)})
    buf = tet_buffer(positions=nan_tet)
    case("nan_position_glb", "nan-position.glb", 3, "non-finite",
         {"nan-position.glb": glb(tet_gltf(buffer_len=len(buf), positions=nan_tet), buf)})
    inf_tet = TET_POSITIONS[:3] + [(0.0, 0.0, INF)]
    case("inf_position_gltf", "inf-position.gltf", 3, "non-finite",
         {"inf-position.gltf": gltf_text(embedded_tet_gltf(positions=inf_tet))})

    # 6. Out-of-range indices.
    case("index_out_of_range_obj", "index-out-of-range.obj", 3, "out.of.range",
         {"index-out-of-range.obj": obj_text(TET_POSITIONS[:3], [(1, 2, 99)])})
    idx = flat(TET_TRIANGLES)
    idx[11] = 7
    case("index_out_of_range_gltf", "index-out-of-range.gltf", 3, "index 11 is 7, out of range for 4 vertices",
         {"index-out-of-range.gltf": gltf_text(embedded_tet_gltf(indices=idx))})

    # 7. Empty meshes.
    case("empty_obj", "empty.obj", 3, "the file is empty", {"empty.obj": b""})
    case("vertices_only_obj", "vertices-only.obj", 3, "no triangles",
         {"vertices-only.obj": obj_text(TET_POSITIONS, [])})
    nomesh = {"asset": {"version": "2.0", "generator": "lucent scripts/gen-bad-inputs.py"},
              "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"name": "empty"}]}
    case("no_meshes_gltf", "no-meshes.gltf", 3, "no triangles", {"no-meshes.gltf": gltf_text(nomesh)})

    # 8. URIs.
    def uri_case(name, file, uri, exit, regex, extra=None, known_failure=None):
        doc = tet_gltf(buffer_uri=uri, buffer_len=72)
        files = {file: gltf_text(doc)}
        files.update(extra or {})
        case(name, file, exit, regex, files, known_failure=known_failure)

    uri_case("uri_absolute", "uri-absolute.gltf", "/etc/passwd", 3, "is absolute")
    uri_case("uri_file_scheme", "uri-file-scheme.gltf", "file:///etc/passwd", 3, "is absolute")
    # No outside.bin exists anywhere: the URI is refused before anything is opened.
    uri_case("uri_climbs_out", "uri-climbs-out.gltf", "../outside.bin", 3, "climbs out")
    uri_case("uri_climbs_out_percent", "uri-climbs-out-percent.gltf", "sub/%2E%2E/%2e%2e/outside.bin", 3,
             "climbs out")
    uri_case("uri_climbs_out_backslash", "uri-climbs-out-backslash.gltf", "..\\outside.bin", 3, "climbs out")
    uri_case("uri_missing_bin", "uri-missing.gltf", "missing.bin", 2, "missing.bin")
    # A sidecar .bin shorter than the buffer's byteLength: corrupt, not I/O.
    uri_case("uri_sidecar_too_short", "sidecar-short.gltf", "sidecar-short.bin", 3, "sidecar-short.bin",
             extra={"sidecar-short.bin": tet_buffer()[:36]})

    # 9. Non-triangle primitives.
    doc = tet_gltf(buffer_uri=data_uri(tet_buffer()), buffer_len=72)
    doc["meshes"][0]["primitives"].insert(0, {"attributes": {"POSITION": 0}, "mode": 0})
    case("points_and_triangles", "points-and-triangles.gltf", 0,
         "warning: mesh 0 primitive 0: mode POINTS is not triangles; skipped.*bakeable: yes",
         {"points-and-triangles.gltf": gltf_text(doc)})
    lines_idx = [0, 1, 1, 2, 2, 0, 0, 3, 1, 3, 2, 3]
    doc = embedded_tet_gltf(indices=lines_idx, mode=1)
    case("lines_only", "lines-only.gltf", 3, "no triangles",
         {"lines-only.gltf": gltf_text(doc)})

    # 10. Unsupported things and I/O.
    doc = embedded_tet_gltf()
    doc["extensionsUsed"] = doc["extensionsUsed"] + ["EXT_meshopt_compression"]
    doc["extensionsRequired"] = ["EXT_meshopt_compression"]
    case("required_extension_meshopt", "required-meshopt.gltf", 5,
         "required glTF extension .EXT_meshopt_compression. is not supported",
         {"required-meshopt.gltf": gltf_text(doc)})
    case("unknown_extension_xyz", "mesh.xyz", 5, "unsupported input format",
         {"mesh.xyz": obj_text(TET_POSITIONS, TET_OBJ_FACES)})
    case("directory_input", "directory.gltf", 2, "is a directory",
         {"directory.gltf/": None,
          "directory.gltf/README": b"This directory stands in for an input path that is a directory.\n"})
    case("nonexistent_input", "does-not-exist.obj", 2, "cannot open")

    # 11. Node cycles and bufferViews past their buffer.
    doc = embedded_tet_gltf()
    doc["nodes"] = [{"children": [1]}, {"children": [2], "mesh": 0}, {"children": [1]}]
    case("node_cycle", "node-cycle.gltf", 3, "more than one parent|cycle", {"node-cycle.gltf": gltf_text(doc)})
    doc = embedded_tet_gltf()
    doc["bufferViews"][1]["byteLength"] = 64  # 48 + 64 > 72
    case("bufferview_past_buffer", "bufferview-past-buffer.gltf", 3, "exceeds its buffer of 72 bytes",
         {"bufferview-past-buffer.gltf": gltf_text(doc)})

    # 12. Lying per-face / per-list counts, and element counts a header can
    # declare without any bytes behind them.
    case("off_face_count_lie", "off-face-count-lie.off", 3, "truncated|corrupt",
         {"off-face-count-lie.off": tet_off(face_lines=["3 0 2 1", "3 0 1 3", "3 0 3 2",
                                                        "2000000000 1 2 3"])})
    case("ply_face_count_lie", "ply-face-count-lie.ply", 3, "truncated|corrupt",
         {"ply-face-count-lie.ply": tet_ply_ascii(face_lines=["3 0 2 1", "3 0 1 3", "3 0 3 2",
                                                              "2000000000 1 2 3"])})
    ply = ply_header("binary_little_endian", 4, 1, list_count="uint") + f32(flat(TET_POSITIONS)) + \
        struct.pack("<I3i", 4000000000, 1, 2, 3)
    case("ply_binary_list_count_lie", "ply-binary-list-lie.ply", 3, "truncated|corrupt|could not parse",
         {"ply-binary-list-lie.ply": ply})
    # An element without properties takes no bytes, so no size rule bounds
    # its count; OpenMesh's binary reader loops over every entry.
    ply = (b"ply\nformat binary_little_endian 1.0\nelement junk 4000000000\n"
           b"element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
           b"element face 4\nproperty list uchar int vertex_indices\nend_header\n")
    ply += f32(flat(TET_POSITIONS)) + b"".join(struct.pack("<B3i", 3, *t) for t in TET_TRIANGLES)
    case("ply_binary_empty_element_huge_count", "ply-binary-empty-element.ply", 3, "truncated|corrupt|declares",
         {"ply-binary-empty-element.ply": ply})
    # Found by fuzz_ply: a face element with no vertex element made OpenMesh's
    # reader spin forever.
    no_vertex = (b"ply\nformat binary_little_endian 1.0\nelement junex 4\nproperty float x\n"
                 b"property float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\n"
                 b"end_header\n" + struct.pack("<12f", 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1)
                 + b"".join(struct.pack("<B3i", 3, *f) for f in [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]))
    case("ply_face_without_vertex_element", "ply-face-without-vertex.ply", 3, "without a vertex element",
         {"ply-face-without-vertex.ply": no_vertex})
    # Found by fuzz_off: counts on the magic line and a face index far out of
    # range made OpenMesh's reader spin.
    case("off_face_index_out_of_range", "off-face-index-out-of-range.off", 3, "out-of-range index",
         {"off-face-index-out-of-range.off": b"OFF 0 1\n3 02645763793045060 3 2\n"})
    # Found by fuzz_ply: "end_header" with trailing bytes; OpenMesh read on as
    # header forever.
    case("ply_end_header_with_junk", "ply-end-header-junk.ply", 3, "no end_header line",
         {"ply-end-header-junk.ply": b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                     b"property float y\nproperty float z\nend_header125\n0.5 0 0\n"})
    off_bin = b"OFF BINARY\n" + struct.pack(">iii", 2000000000, 2000000000, 0) + struct.pack(">3f", 0, 0, 0)
    case("off_binary_huge_count", "huge-count-binary.off", 5, "binary OFF is not supported",
         {"huge-count-binary.off": off_bin})

    # 13. OBJ face tokens OpenMesh's reader does not expect (it asserted,
    # aborting the process, on "f /1 /2 /3") and indices that overflow int.
    case("obj_face_token_without_index", "face-no-index.obj", 3, "corrupt OBJ",
         {"face-no-index.obj": obj_text(None, [], ["v 0 0 0", "v 1 0 0", "v 0 1 0", "v 0 0 1",
                                                   "f 1 3 2", "f 1 2 4", "f 1 4 3", "f /2 /3 /4"])})
    case("obj_index_overflow", "index-overflow.obj", 3, "out.of.range",
         {"index-overflow.obj": obj_text(TET_POSITIONS, TET_OBJ_FACES[:3] + [(2, 3, 4294967300)])})

    # 14. More NaN: ASCII PLY, OFF and STL spell NaN as text; their readers
    # must not turn it into a dropped line, a short face or garbage numbers.
    case("nan_position_ply_ascii", "nan-position-ascii.ply", 3, "non-finite",
         {"nan-position-ascii.ply": tet_ply_ascii(vertex_lines=["nan 0 0", "1 0 0", "0 1 0", "0 0 1"])})
    case("nan_position_off", "nan-position.off", 3, "non-finite",
         {"nan-position.off": tet_off(vertex_lines=["nan 0 0", "1 0 0", "0 1 0", "0 0 1"])})
    stl = "solid nan\n"
    for t in TET_TRIANGLES:
        stl += " facet normal 0 0 0\n  outer loop\n"
        stl += "".join("   vertex %s\n" % ("nan 0 0" if i == 0 else "%g %g %g" % TET_POSITIONS[i]) for i in t)
        stl += "  endloop\n endfacet\n"
    case("nan_position_stl_ascii", "nan-position-ascii.stl", 3, "non-finite",
         {"nan-position-ascii.stl": (stl + "endsolid nan\n").encode("ascii")})

    # 15. glTF structure: counts without bytes, hierarchies that are not trees,
    # a buffer without data.
    doc = embedded_tet_gltf()
    doc["accessors"][0] = {"componentType": 5126, "count": 4294967296, "type": "VEC3",
                           "sparse": {"count": 1, "indices": {"bufferView": 1, "componentType": 5123},
                                      "values": {"bufferView": 0}}}
    case("huge_count_gltf_sparse", "huge-count-sparse.gltf", 3, "count.*too large|more than",
         {"huge-count-sparse.gltf": gltf_text(doc)})
    doc = embedded_tet_gltf()
    del doc["scene"]
    del doc["scenes"]
    doc["nodes"] = [{"children": [1], "mesh": 0}, {"children": [0]}]
    case("node_cycle_without_scene", "node-cycle-no-scene.gltf", 3, "cycle",
         {"node-cycle-no-scene.gltf": gltf_text(doc)})
    # Every node lists the next one twice: 2^16 paths to the mesh. glTF wants
    # strict trees (one parent, unique children); 40 levels of this (the same
    # 1 KB) exhaust memory, see --stress.
    doc = embedded_tet_gltf()
    doc["nodes"] = [{"children": [i + 1, i + 1]} for i in range(16)] + [{"mesh": 0}]
    case("node_shared_child", "node-shared-child.gltf", 3, "parent|tree",
         {"node-shared-child.gltf": gltf_text(doc)})
    doc = embedded_tet_gltf()
    del doc["buffers"][0]["uri"]
    case("gltf_buffer_without_uri", "buffer-no-uri.gltf", 3, "uri.*missing",
         {"buffer-no-uri.gltf": gltf_text(doc)})


def stress_files():
    """Reproducers too big for the committed corpus, or unsafe to run unguarded
    (they exhaust memory): written only with --stress DIR."""
    files = {}
    doc = embedded_tet_gltf()
    doc["nodes"] = [{"children": [i + 1]} for i in range(15999)] + [{"mesh": 0}]
    files["node-chain-16000.gltf"] = json.dumps(doc, separators=(",", ":")).encode("ascii")
    text = json.dumps(embedded_tet_gltf(), separators=(",", ":"))
    files["deep-extras-50000.gltf"] = (text[:-1] + ',"extras":' + "[" * 50000 + "]" * 50000 + "}").encode("ascii")
    doc = embedded_tet_gltf()
    doc["nodes"] = [{"children": [i + 1, i + 1]} for i in range(40)] + [{"mesh": 0}]
    files["node-shared-child-40.gltf"] = gltf_text(doc)
    files["ply-binary-vertex-no-properties.ply"] = (
        b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
        b"element face 0\nproperty list uchar int vertex_indices\nend_header\n" + b"\0" * 8)
    return files


def write_corpus():
    if os.path.isdir(OUT_DIR):
        shutil.rmtree(OUT_DIR)
    os.makedirs(OUT_DIR)
    for c in CASES:
        for rel, data in sorted(c["files"].items()):
            path = os.path.join(OUT_DIR, rel)
            if rel.endswith("/"):
                os.makedirs(path, exist_ok=True)
                continue
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
    out = {"cases": [{k: c[k] for k in ("name", "file", "args", "exit", "stderr")} for c in CASES]}
    lines = ",\n".join("  " + json.dumps(c) for c in out["cases"])
    with open(JSON_PATH, "w") as f:
        f.write('{"cases": [\n' + lines + "\n]}\n")


def limit_memory():
    # A case that allocates without bound must not take the machine down.
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


MEMORY_LIMIT = 4 << 30


def verify(binary, timeout=10.0):
    failed = 0
    for c in CASES:
        cmd = [binary, "check", os.path.join(OUT_DIR, c["file"])] + c["args"]
        t0 = time.monotonic()
        try:
            p = subprocess.run(cmd, capture_output=True, timeout=timeout, preexec_fn=limit_memory)
            rc, text = p.returncode, (p.stdout + p.stderr).decode("utf-8", "replace")
        except subprocess.TimeoutExpired:
            rc, text = "timeout", ""
        dt = time.monotonic() - t0
        ok = rc == c["exit"] and re.search(c["stderr"], text, re.S) is not None
        failed += not ok
        first = next((l for l in text.splitlines() if "error" in l or "warning" in l), text.splitlines()[0] if text else "")
        print("%-4s %-34s want %d got %-4s %6.2fs  %s" % ("ok" if ok else "FAIL", c["name"], c["exit"], rc, dt,
                                                        first[:150]))
        if not ok and c["known_failure"]:
            print("     known failure: " + c["known_failure"])
    return failed


def main(argv):
    build_cases()
    args = argv[1:]
    if args[:1] == ["--stress"] and len(args) == 2:
        os.makedirs(args[1], exist_ok=True)
        for name, data in sorted(stress_files().items()):
            with open(os.path.join(args[1], name), "wb") as f:
                f.write(data)
        return 0
    write_corpus()
    if args[:1] == ["--verify"] and len(args) == 2:
        return 1 if verify(args[1]) else 0
    if args:
        sys.stderr.write(__doc__)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
