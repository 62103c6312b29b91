#!/usr/bin/env python3
"""Writes tests/data/gltf/preserve/: a glTF whose parts a bake must keep.

scene.gltf + scene.bin + checker.png: a translucent box (KHR_materials_volume)
instanced by two nodes, an opaque textured box, an animation of the opaque
box, extras, an unknown vendor extension on the root and on a material, and
a TEXCOORD_0 on the translucent box. The bake must keep all of it and add
only its table and cell IDs (tests/test_gltf_bake.cpp). Deterministic: run
it again and the files are the same bytes.
"""
import json
import os
import struct
import zlib

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "preserve")
os.makedirs(here, exist_ok=True)


def png(width, height, rgb):
    """A minimal RGB PNG (no filtering) of rows of (r, g, b) tuples."""
    raw = b"".join(b"\x00" + bytes(c for px in row for c in px) for row in rgb)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def box(lo, hi):
    """24 vertices (4 per face, so UVs can differ), 12 outward triangles."""
    faces = [  # (axis, side, u axis, v axis)
        (0, 0, 2, 1), (0, 1, 1, 2), (1, 0, 0, 2), (1, 1, 2, 0), (2, 0, 1, 0), (2, 1, 0, 1)]
    pos, uv, idx = [], [], []
    for axis, side, ua, va in faces:
        base = len(pos)
        for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
            p = [0.0, 0.0, 0.0]
            p[axis] = hi[axis] if side else lo[axis]
            p[ua] = hi[ua] if du else lo[ua]
            p[va] = hi[va] if dv else lo[va]
            pos.append(p)
            uv.append([float(du), float(dv)])
        # Orient outward: u x v points along +axis when (u, v, axis) is cyclic.
        cross_axis = 3 - ua - va
        sign = 1 if (ua, va) in ((0, 1), (1, 2), (2, 0)) else -1
        outward = sign if side else -sign
        tri = [(0, 1, 2), (0, 2, 3)] if outward > 0 and cross_axis == axis else [(0, 2, 1), (0, 3, 2)]
        for t in tri:
            idx.extend(base + k for k in t)
    return pos, uv, idx


buf = bytearray()
views, accessors = [], []


def add(data, target=None, stride=None):
    while len(buf) % 4:
        buf.append(0)
    view = {"buffer": 0, "byteOffset": len(buf), "byteLength": len(data)}
    if stride:
        view["byteStride"] = stride
    if target:
        view["target"] = target
    buf.extend(data)
    views.append(view)
    return len(views) - 1


def accessor(view, ctype, count, kind, **extra):
    a = {"bufferView": view, "componentType": ctype, "count": count, "type": kind}
    a.update(extra)
    accessors.append(a)
    return len(accessors) - 1


def mesh_accessors(lo, hi, with_uv):
    pos, uv, idx = box(lo, hi)
    p = accessor(add(b"".join(struct.pack("<3f", *v) for v in pos), 34962), 5126, len(pos), "VEC3",
                 min=[min(v[k] for v in pos) for k in range(3)], max=[max(v[k] for v in pos) for k in range(3)])
    attrs = {"POSITION": p}
    if with_uv:
        attrs["TEXCOORD_0"] = accessor(add(b"".join(struct.pack("<2f", *v) for v in uv), 34962), 5126, len(uv), "VEC2")
    i = accessor(add(struct.pack("<%dH" % len(idx), *idx), 34963), 5123, len(idx), "SCALAR")
    return attrs, i


glass_attrs, glass_idx = mesh_accessors([-0.5, -0.5, -0.5], [0.5, 0.5, 0.5], True)
opaque_attrs, opaque_idx = mesh_accessors([-0.2, -0.2, -0.2], [0.2, 0.2, 0.2], True)
times = accessor(add(struct.pack("<3f", 0.0, 1.0, 2.0)), 5126, 3, "SCALAR", min=[0.0], max=[2.0])
moves = accessor(add(struct.pack("<9f", 2, 0, 0, 2, 1, 0, 2, 0, 0)), 5126, 3, "VEC3")

image = png(4, 4, [[(255, 255, 255) if (x + y) % 2 else (40, 40, 200) for x in range(4)] for y in range(4)])
doc = {
    "asset": {"version": "2.0", "generator": "lucent tests/data/gltf/make-preserve.py",
              "copyright": "lucent test fixture", "extras": {"fixture": "preserve"}},
    "extensionsUsed": ["KHR_materials_volume", "KHR_materials_transmission", "VENDOR_custom_data"],
    "extensions": {"VENDOR_custom_data": {"note": "unknown to lucent; must survive", "values": [1, 2.5, "three"]}},
    "scene": 0,
    "scenes": [{"name": "preserve", "nodes": [0, 1, 2]}],
    "nodes": [
        {"name": "glass", "mesh": 0, "extras": {"keep": [1, 2, 3]}},
        {"name": "opaque", "mesh": 1, "translation": [2.0, 0.0, 0.0]},
        {"name": "glass again", "mesh": 0, "translation": [-2.0, 0.0, 0.0], "scale": [2.0, 2.0, 2.0]},
    ],
    "meshes": [
        {"name": "glass box", "primitives": [{"attributes": glass_attrs, "indices": glass_idx, "material": 0}]},
        {"name": "opaque box", "primitives": [{"attributes": opaque_attrs, "indices": opaque_idx, "material": 1}],
         "extras": {"layer": "props"}},
    ],
    "materials": [
        {"name": "glass", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.95, 1.0, 1.0], "metallicFactor": 0.0,
                                                  "roughnessFactor": 0.05},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                        "KHR_materials_volume": {"thicknessFactor": 1.0, "attenuationDistance": 0.5,
                                                 "attenuationColor": [0.9, 0.6, 0.3]}}},
        {"name": "painted", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0},
         "extensions": {"VENDOR_custom_data": {"paint": "matte"}}},
    ],
    "textures": [{"sampler": 0, "source": 0}],
    "samplers": [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}],
    "images": [{"uri": "checker.png", "name": "checker"}],
    "animations": [{"name": "slide", "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}],
                    "samplers": [{"input": times, "output": moves, "interpolation": "LINEAR"}]}],
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"uri": "scene.bin", "byteLength": len(buf)}],
}
with open(os.path.join(here, "scene.bin"), "wb") as f:
    f.write(buf)
with open(os.path.join(here, "checker.png"), "wb") as f:
    f.write(image)
with open(os.path.join(here, "scene.gltf"), "w") as f:
    json.dump(doc, f, indent=1)
    f.write("\n")
print("wrote", here)
