#!/usr/bin/env python3
"""Check EXT_mesh_thickness_lut in baked glTF files (.glb or .gltf).

Usage:
    check_extension.py [--schemas DIR] FILE.glb|FILE.gltf...
    check_extension.py [--schemas DIR] --self-test

For every file it validates the root extension object against
glTF.EXT_mesh_thickness_lut.schema.json and every primitive's extension object
against mesh.primitive.EXT_mesh_thickness_lut.schema.json (JSON Schema draft
2020-12), then checks what a schema cannot see: the extension lists, the
table's bytes (bufferView or sidecar file) against its byteLength and against
the .tlut header (identifier, formatVersion, cellCount, channelCount,
fileBytes), the materials of each channel, and for each primitive its table,
its EXT_mesh_features feature ID set, the _FEATURE_ID_n accessor and, when the
accessor's bytes can be read, every vertex's cell ID. The .tlut payload itself
is not decoded: `lucent validate FILE.tlut` does that.

A file without EXT_mesh_thickness_lut fails: the checker is for baked output.
It prints `FILE: ok (N tables, P primitives)` or `FILE: FAIL` followed by one
line per problem. Exit status: 0 when every file passes (or the self-test
behaves), 1 when one does not, 2 on usage errors (also unreadable schemas).

"$ref"s are resolved here by inlining the schema files by name, because the
jsonschema versions in use (4.10 on Debian bookworm, 4.2x elsewhere) resolve
references through different, incompatible APIs. The core glTF base schemas
(glTFProperty, glTFChildOfRootProperty) come from schema-base/ beside this
script unless --schemas holds them.
"""

import argparse
import base64
import copy
import json
import math
import os
import struct
import sys
import tempfile
import urllib.parse

import jsonschema

EXT = "EXT_mesh_thickness_lut"
FEATURES = "EXT_mesh_features"
ROOT_SCHEMA = "glTF.EXT_mesh_thickness_lut.schema.json"
PRIMITIVE_SCHEMA = "mesh.primitive.EXT_mesh_thickness_lut.schema.json"
DRAFT_2020_12 = "https://json-schema.org/draft/2020-12/schema"

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SCHEMAS = os.path.normpath(os.path.join(HERE, "..", "..", "schemas", EXT, "schema"))
BASE_SCHEMAS = os.path.join(HERE, "schema-base")

# format/SPEC.md 3.1 and 3.2.
TLUT_IDENTIFIER = bytes([0xAB, 0x54, 0x4C, 0x55, 0x54, 0x20, 0x31, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A])
TLUT_HEADER_BYTES = 96
TLUT_FORMAT_VERSION = 1

GLB_MAGIC = 0x46546C67  # "glTF"
GLB_JSON = 0x4E4F534A
GLB_BIN = 0x004E4942

UNSIGNED_SHORT = 5123
UNSIGNED_INT = 5125
FLOAT = 5126
NULL_LIMITS = {UNSIGNED_SHORT: 65535, FLOAT: 1 << 24}  # FLOAT holds every integer up to 2^24 exactly
COMPONENT_NAMES = {5120: "BYTE", 5121: "UNSIGNED_BYTE", 5122: "SHORT", 5123: "UNSIGNED_SHORT",
                   5125: "UNSIGNED_INT", 5126: "FLOAT"}


class SetupError(Exception):
    """The schemas cannot be loaded: a usage error, not a file's failure."""


# ---------------------------------------------------------------------------
# Schemas.

def load_schemas(schema_dir):
    """Every *.schema.json of schema_dir, then of schema-base/ for names not yet found."""
    schemas = {}
    for folder in (schema_dir, BASE_SCHEMAS):
        if not os.path.isdir(folder):
            if folder == schema_dir:
                raise SetupError("schema folder not found: %s" % folder)
            continue
        for name in sorted(os.listdir(folder)):
            if not name.endswith(".schema.json") or name in schemas:
                continue
            path = os.path.join(folder, name)
            try:
                with open(path, "r", encoding="utf-8") as f:
                    schemas[name] = json.load(f)
            except (OSError, ValueError) as e:
                raise SetupError("cannot read schema %s: %s" % (path, e))
    for name in (ROOT_SCHEMA, PRIMITIVE_SCHEMA):
        if name not in schemas:
            raise SetupError("%s not found in %s" % (name, schema_dir))
    return schemas


def inline_refs(node, schemas, stack=()):
    """A copy of node with every {"$ref": "NAME"} replaced by the schema file NAME.

    A $ref with sibling keywords becomes an allOf of the referenced schema and the
    siblings, which is what draft 2020-12 means by it. The inlined copies lose
    $id and $schema so that no validator sees a nested resource to resolve.
    """
    if isinstance(node, list):
        return [inline_refs(v, schemas, stack) for v in node]
    if not isinstance(node, dict):
        return node
    out = {k: inline_refs(v, schemas, stack) for k, v in node.items() if k != "$ref"}
    ref = node.get("$ref")
    if ref is None:
        return out
    if ref not in schemas:
        raise SetupError("unresolved $ref %r (only schema file names are supported)" % ref)
    if ref in stack:
        raise SetupError("circular $ref: %s" % " -> ".join(stack + (ref,)))
    target = inline_refs(schemas[ref], schemas, stack + (ref,))
    target.pop("$id", None)
    target.pop("$schema", None)
    if not out:
        return target
    out["allOf"] = [target] + out.get("allOf", [])
    return out


def check_schema_files(schemas):
    """Problems with the schema files themselves (meta-schema, $schema, $id)."""
    problems = []
    for name, schema in sorted(schemas.items()):
        try:
            jsonschema.Draft202012Validator.check_schema(schema)
        except jsonschema.exceptions.SchemaError as e:
            problems.append("%s: not a valid draft 2020-12 schema: %s" % (name, e.message))
        if schema.get("$schema") != DRAFT_2020_12:
            problems.append("%s: $schema is %r, expected %r" % (name, schema.get("$schema"), DRAFT_2020_12))
        if schema.get("$id") != name:
            problems.append("%s: $id is %r, expected the file name" % (name, schema.get("$id")))
    return problems


class Validators:
    def __init__(self, schemas):
        self.root = self._make(schemas, ROOT_SCHEMA)
        self.primitive = self._make(schemas, PRIMITIVE_SCHEMA)

    @staticmethod
    def _make(schemas, name):
        schema = inline_refs(schemas[name], schemas, (name,))
        schema.pop("$id", None)
        try:
            jsonschema.Draft202012Validator.check_schema(schema)
        except jsonschema.exceptions.SchemaError as e:
            raise SetupError("%s (with its $refs inlined) is not a valid draft 2020-12 schema: %s"
                             % (name, e.message))
        return jsonschema.Draft202012Validator(schema)


def json_path(prefix, parts):
    out = prefix
    for p in parts:
        out += "[%d]" % p if isinstance(p, int) else ".%s" % p
    return out


def schema_problems(validator, instance, prefix):
    problems = []
    for error in sorted(validator.iter_errors(instance), key=lambda e: [str(p) for p in e.absolute_path]):
        where = json_path(prefix, error.absolute_path)
        if error.validator == "oneOf" and isinstance(error.instance, dict) and \
                ("bufferView" in error.instance or "uri" in error.instance or "byteLength" in error.instance):
            message = "exactly one of bufferView and uri must be defined"
        else:
            message = error.message
            if len(message) > 120:  # messages quote the instance, which can be a whole table
                message = "fails %s %s" % (error.validator, json.dumps(error.validator_value)[:80])
        problems.append("%s: schema: %s" % (where, message))
    return problems


# ---------------------------------------------------------------------------
# Reading files.

def parse_glb(data):
    """(JSON object, BIN chunk or None) of a GLB file; raises ValueError."""
    if len(data) < 20:
        raise ValueError("GLB: %d bytes, shorter than a header and a chunk header" % len(data))
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != GLB_MAGIC:
        raise ValueError("GLB: bad magic 0x%08X" % magic)
    if version != 2:
        raise ValueError("GLB: container version %d, expected 2" % version)
    if length != len(data):
        raise ValueError("GLB: header length %d, file has %d bytes" % (length, len(data)))
    chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
    if chunk_type != GLB_JSON:
        raise ValueError("GLB: first chunk is not JSON")
    if chunk_length > len(data) - 20:
        raise ValueError("GLB: JSON chunk runs past the end of the file")
    doc = json.loads(data[20:20 + chunk_length].decode("utf-8"))
    binary = None
    offset = 20 + chunk_length
    if len(data) - offset >= 8:
        chunk_length, chunk_type = struct.unpack_from("<II", data, offset)
        if chunk_type == GLB_BIN:
            if chunk_length > len(data) - offset - 8:
                raise ValueError("GLB: BIN chunk runs past the end of the file")
            binary = data[offset + 8:offset + 8 + chunk_length]
    return doc, binary


def make_glb(doc, binary):
    """GLB bytes of doc and binary (used by the self-test)."""
    text = json.dumps(doc).encode("utf-8")
    text += b" " * (-len(text) % 4)
    out = struct.pack("<II", len(text), GLB_JSON) + text
    if binary is not None:
        binary = binary + b"\0" * (-len(binary) % 4)
        out += struct.pack("<II", len(binary), GLB_BIN) + binary
    return struct.pack("<III", GLB_MAGIC, 2, 12 + len(out)) + out


def is_index(v):
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def element(array, index):
    """array[index] when array is a list and index a valid index, else None."""
    if isinstance(array, list) and is_index(index) and index < len(array):
        return array[index]
    return None


def relative_uri_path(base_dir, uri):
    """The local path of a relative URI reference, or None when uri is not relative."""
    parts = urllib.parse.urlsplit(uri)
    if parts.scheme or parts.netloc or uri.startswith("/") or parts.query or parts.fragment:
        return None
    return os.path.join(base_dir, urllib.parse.unquote(parts.path))


class Document:
    """A glTF document with lazy access to its buffers."""

    def __init__(self, doc, base_dir, binary):
        self.doc = doc
        self.base_dir = base_dir
        self.binary = binary
        self._buffers = {}

    def list(self, key):
        v = self.doc.get(key)
        return v if isinstance(v, list) else []

    def buffer_bytes(self, index, problems):
        """The bytes of buffer index, or None (with a problem) when they cannot be read."""
        if index in self._buffers:
            return self._buffers[index]
        data = None
        buffer = element(self.list("buffers"), index)
        if not isinstance(buffer, dict):
            problems.append("buffers[%s] does not exist" % index)
        elif "uri" not in buffer:
            if index == 0 and self.binary is not None:
                data = self.binary
            else:
                problems.append("buffers[%d] has no uri and there is no GLB BIN chunk" % index)
        elif not isinstance(buffer["uri"], str):
            problems.append("buffers[%d].uri is not a string" % index)
        elif buffer["uri"].startswith("data:"):
            head, _, payload = buffer["uri"].partition(",")
            try:
                if head.endswith(";base64"):
                    data = base64.b64decode(payload, validate=True)
                else:
                    data = urllib.parse.unquote_to_bytes(payload)
            except ValueError as e:
                problems.append("buffers[%d].uri: bad data URI: %s" % (index, e))
        else:
            path = relative_uri_path(self.base_dir, buffer["uri"])
            if path is None:
                problems.append("buffers[%d].uri is not a relative URI" % index)
            else:
                try:
                    with open(path, "rb") as f:
                        data = f.read()
                except OSError as e:
                    problems.append("buffers[%d]: cannot read %s: %s" % (index, buffer["uri"], e.strerror))
        self._buffers[index] = data
        return data

    def buffer_view_bytes(self, index, problems, where):
        """The bytes of bufferView index, or None (with a problem)."""
        view = element(self.list("bufferViews"), index)
        if not isinstance(view, dict):
            problems.append("%s: bufferViews[%s] does not exist" % (where, index))
            return None
        offset, length = view.get("byteOffset", 0), view.get("byteLength")
        if not is_index(offset) or not is_index(length):
            problems.append("%s: bufferViews[%d] has no valid byteOffset/byteLength" % (where, index))
            return None
        data = self.buffer_bytes(view.get("buffer"), problems)
        if data is None:
            return None
        if offset > len(data) or length > len(data) - offset:
            problems.append("%s: bufferViews[%d] (offset %d, %d bytes) lies outside its buffer (%d bytes)"
                            % (where, index, offset, length, len(data)))
            return None
        return data[offset:offset + length]


# ---------------------------------------------------------------------------
# The checks.

def check_tlut_bytes(data, table, where, problems):
    """The .tlut header against the table's byteLength, cellCount and channels."""
    byte_length = table.get("byteLength")
    if data[:12] != TLUT_IDENTIFIER:
        problems.append("%s: the bytes do not start with the .tlut identifier" % where)
        return
    if len(data) < TLUT_HEADER_BYTES:
        problems.append("%s: %d bytes, shorter than a .tlut header" % (where, len(data)))
        return
    version, cells, channels = struct.unpack_from("<IIH", data, 12)
    file_bytes = struct.unpack_from("<Q", data, 72)[0]
    if version != TLUT_FORMAT_VERSION:
        problems.append("%s: .tlut formatVersion %d, this extension carries format version %d"
                        % (where, version, TLUT_FORMAT_VERSION))
    if is_index(table.get("cellCount")) and cells != table["cellCount"]:
        problems.append("%s: cellCount %d, the .tlut header says %d" % (where, table["cellCount"], cells))
    if isinstance(table.get("channels"), list) and channels != len(table["channels"]):
        problems.append("%s: %d channels, the .tlut header says %d"
                        % (where, len(table["channels"]), channels))
    if is_index(byte_length) and file_bytes != byte_length:
        problems.append("%s: byteLength %d, the .tlut header's fileBytes is %d" % (where, byte_length, file_bytes))


def check_table(gltf, table, t, problems):
    where = "extensions.%s.tables[%d]" % (EXT, t)
    if not isinstance(table, dict):
        return
    byte_length = table.get("byteLength")
    has_view, has_uri = "bufferView" in table, "uri" in table
    data = None
    if has_view and not has_uri and is_index(table["bufferView"]):
        view = element(gltf.list("bufferViews"), table["bufferView"])
        if not isinstance(view, dict):
            problems.append("%s.bufferView: bufferViews[%d] does not exist" % (where, table["bufferView"]))
        else:
            if is_index(byte_length) and view.get("byteLength") != byte_length:
                problems.append("%s: byteLength %d, bufferViews[%d].byteLength is %s"
                                % (where, byte_length, table["bufferView"], view.get("byteLength")))
            if "byteStride" in view or "target" in view:
                problems.append("%s: bufferViews[%d] has a byteStride or target; a .tlut is not vertex data"
                                % (where, table["bufferView"]))
            data = gltf.buffer_view_bytes(table["bufferView"], problems, where)
    elif has_uri and not has_view and isinstance(table["uri"], str):
        uri = table["uri"]
        path = None if uri.startswith("data:") else relative_uri_path(gltf.base_dir, uri)
        if path is None:
            problems.append("%s.uri: %r is not a relative URI reference" % (where, uri))
        else:
            try:
                with open(path, "rb") as f:
                    data = f.read()
            except OSError as e:
                problems.append("%s.uri: cannot read %s: %s" % (where, uri, e.strerror))
            if data is not None and is_index(byte_length) and len(data) != byte_length:
                problems.append("%s: byteLength %d, %s has %d bytes" % (where, byte_length, uri, len(data)))
    if data is not None:
        check_tlut_bytes(data, table, where, problems)

    materials = gltf.list("materials")
    channels = table.get("channels")
    for c, channel in enumerate(channels if isinstance(channels, list) else []):
        if not isinstance(channel, dict):
            continue
        if is_index(channel.get("material")) and element(materials, channel["material"]) is None:
            problems.append("%s.channels[%d].material: materials[%d] does not exist"
                            % (where, c, channel["material"]))
        media = channel.get("media")
        for m, medium in enumerate(media if isinstance(media, list) else []):
            if is_index(medium) and element(materials, medium) is None:
                problems.append("%s.channels[%d].media[%d]: materials[%d] does not exist" % (where, c, m, medium))


def read_scalars(gltf, accessor, component_type, problems, where):
    """The values of a SCALAR accessor, or None when its bytes are not at hand."""
    if "sparse" in accessor or not is_index(accessor.get("bufferView")) or not is_index(accessor.get("count")):
        return None
    view = element(gltf.list("bufferViews"), accessor["bufferView"])
    if not isinstance(view, dict):
        problems.append("%s: bufferViews[%d] does not exist" % (where, accessor["bufferView"]))
        return None
    size, fmt = (2, "<H") if component_type == UNSIGNED_SHORT else (4, "<f")
    stride = view.get("byteStride", size)
    offset, count = accessor.get("byteOffset", 0), accessor["count"]
    if not is_index(stride) or stride < size or not is_index(offset):
        return None
    data = gltf.buffer_view_bytes(accessor["bufferView"], problems, where)
    if data is None or count == 0:
        return None
    if offset > len(data) or (count - 1) * stride + size > len(data) - offset:
        problems.append("%s: accessor does not fit in bufferViews[%d]" % (where, accessor["bufferView"]))
        return None
    return [struct.unpack_from(fmt, data, offset + i * stride)[0] for i in range(count)]


def check_primitive(gltf, prim, ext, base, tables, problems):
    where = "%s.extensions.%s" % (base, EXT)
    table = element(tables, ext.get("table"))
    if is_index(ext.get("table")) and table is None:
        problems.append("%s.table: extensions.%s.tables[%d] does not exist" % (where, EXT, ext["table"]))
    cell_count = table.get("cellCount") if isinstance(table, dict) else None
    if not is_index(cell_count):
        cell_count = None

    prim_ext = prim.get("extensions") if isinstance(prim.get("extensions"), dict) else {}
    features = prim_ext.get(FEATURES)
    if not isinstance(features, dict):
        problems.append("%s: the primitive has no %s" % (base, FEATURES))
        return
    feature_ids = features.get("featureIds")
    fid = element(feature_ids, ext.get("featureId"))
    if not is_index(ext.get("featureId")):
        return
    if not isinstance(fid, dict):
        count = len(feature_ids) if isinstance(feature_ids, list) else 0
        problems.append("%s.featureId: %d is out of range (%s.featureIds has %d entries)"
                        % (where, ext["featureId"], FEATURES, count))
        return
    fwhere = "%s.extensions.%s.featureIds[%d]" % (base, FEATURES, ext["featureId"])
    if not is_index(fid.get("attribute")):
        problems.append("%s has no attribute (cell IDs are per-vertex feature IDs)" % fwhere)
        return
    name = "_FEATURE_ID_%d" % fid["attribute"]
    attributes = prim.get("attributes") if isinstance(prim.get("attributes"), dict) else {}
    if name not in attributes:
        problems.append("%s: attribute %d, but the primitive has no %s" % (fwhere, fid["attribute"], name))
        return
    awhere = "%s.attributes.%s" % (base, name)
    accessor = element(gltf.list("accessors"), attributes[name])
    if not isinstance(accessor, dict):
        problems.append("%s: accessors[%s] does not exist" % (awhere, attributes[name]))
        return
    component_type = accessor.get("componentType")
    if accessor.get("type") != "SCALAR":
        problems.append("%s: accessor type %s, expected SCALAR" % (awhere, accessor.get("type")))
    if component_type not in (UNSIGNED_SHORT, FLOAT):
        problems.append("%s: componentType %s (%s), expected 5123 (UNSIGNED_SHORT) or 5126 (FLOAT)%s"
                        % (awhere, component_type, COMPONENT_NAMES.get(component_type, "unknown"),
                           "; UNSIGNED_INT is not allowed for vertex attributes"
                           if component_type == UNSIGNED_INT else ""))
    if accessor.get("normalized", False):
        problems.append("%s: accessor is normalized" % awhere)
    if component_type == UNSIGNED_SHORT and is_index(accessor.get("bufferView")):
        view = element(gltf.list("bufferViews"), accessor["bufferView"])
        # glTF aligns every vertex attribute element to 4 bytes, so 2-byte IDs need a stride.
        if isinstance(view, dict) and (not is_index(view.get("byteStride")) or view["byteStride"] % 4):
            problems.append("%s: bufferViews[%d] needs a byteStride that is a multiple of 4 for 2-byte IDs"
                            % (awhere, accessor["bufferView"]))

    null_id = fid.get("nullFeatureId")
    if null_id is not None and cell_count is not None and is_index(null_id) and null_id < cell_count:
        problems.append("%s: nullFeatureId %d is a cell ID (cellCount %d)" % (fwhere, null_id, cell_count))
    if null_id is not None and is_index(null_id) and null_id > NULL_LIMITS.get(component_type, null_id):
        problems.append("%s: nullFeatureId %d is not representable in %s"
                        % (fwhere, null_id, COMPONENT_NAMES[component_type]))
    if accessor.get("type") != "SCALAR" or component_type not in (UNSIGNED_SHORT, FLOAT) or cell_count is None:
        return
    values = read_scalars(gltf, accessor, component_type, problems, awhere)
    if values is None:
        return
    used, bad, first = set(), 0, None
    for i, v in enumerate(values):
        if null_id is not None and v == null_id:
            continue
        if not (math.isfinite(v) and v == int(v) and 0 <= v < cell_count):
            bad += 1
            first = (i, v) if first is None else first
        else:
            used.add(int(v))
    if bad:
        problems.append("%s: %d vertices hold neither a cell ID below %d nor nullFeatureId (first: vertex %d, %r)"
                        % (awhere, bad, cell_count, first[0], first[1]))
    elif fid.get("featureCount") != len(used):
        problems.append("%s: featureCount %s, the vertices use %d distinct cell IDs"
                        % (fwhere, fid.get("featureCount"), len(used)))


def check_document(doc, base_dir, binary, validators):
    """(problems, table count, primitive count) of one glTF document."""
    problems = []
    if not isinstance(doc, dict):
        return ["the JSON is not an object"], 0, 0
    gltf = Document(doc, base_dir, binary)
    used = doc.get("extensionsUsed") if isinstance(doc.get("extensionsUsed"), list) else []
    required = doc.get("extensionsRequired") if isinstance(doc.get("extensionsRequired"), list) else []
    root_exts = doc.get("extensions") if isinstance(doc.get("extensions"), dict) else {}
    root = root_exts.get(EXT)

    prims = []
    for m, mesh in enumerate(gltf.list("meshes")):
        plist = mesh.get("primitives") if isinstance(mesh, dict) else None
        for p, prim in enumerate(plist if isinstance(plist, list) else []):
            exts = prim.get("extensions") if isinstance(prim, dict) else None
            if isinstance(exts, dict) and EXT in exts:
                prims.append((m, p, prim, exts[EXT]))

    if root is None and not prims:
        return ["no %s in the file (expected a baked output)" % EXT], 0, 0
    for name in (EXT, FEATURES):
        if name not in used:
            problems.append("extensionsUsed does not list %s" % name)
    if EXT in required:
        problems.append("extensionsRequired lists %s; it MUST NOT (loaders without it still render)" % EXT)

    tables = []
    if root is None:
        problems.append("primitives use %s but the root extensions object has none" % EXT)
    else:
        problems += schema_problems(validators.root, root, "extensions.%s" % EXT)
        if isinstance(root, dict) and isinstance(root.get("tables"), list):
            tables = root["tables"]
        for t, table in enumerate(tables):
            check_table(gltf, table, t, problems)

    tables_of_mesh, meshes_of_table = {}, {}
    for m, p, prim, ext in prims:
        base = "meshes[%d].primitives[%d]" % (m, p)
        before = len(problems)
        problems += schema_problems(validators.primitive, ext, "%s.extensions.%s" % (base, EXT))
        if len(problems) > before or not isinstance(ext, dict):
            continue
        check_primitive(gltf, prim, ext, base, tables, problems)
        tables_of_mesh.setdefault(m, set()).add(ext["table"])
        meshes_of_table.setdefault(ext["table"], set()).add(m)
    for m, ts in sorted(tables_of_mesh.items()):
        if len(ts) > 1:
            problems.append("meshes[%d]: its primitives refer to different tables %s" % (m, sorted(ts)))
    for t, ms in sorted(meshes_of_table.items()):
        if len(ms) > 1:
            problems.append("extensions.%s.tables[%d] is referenced by several meshes %s "
                            "(a table is in one mesh's space)" % (EXT, t, sorted(ms)))
    meshes = gltf.list("meshes")
    for t, table in enumerate(tables):
        if t not in meshes_of_table:
            problems.append("extensions.%s.tables[%d] is not referenced by any primitive" % (EXT, t))
            continue
        # A medium is the volume bounded by the primitives of one material, so each must be in the mesh.
        mats = set()
        for m in meshes_of_table[t]:
            for prim in meshes[m].get("primitives", []):
                if isinstance(prim, dict):
                    mats.add(prim.get("material"))
        channels = table.get("channels") if isinstance(table, dict) else None
        for c, channel in enumerate(channels if isinstance(channels, list) else []):
            media = channel.get("media") if isinstance(channel, dict) else None
            for k, medium in enumerate(media if isinstance(media, list) else []):
                if is_index(medium) and medium not in mats and element(gltf.list("materials"), medium) is not None:
                    problems.append("extensions.%s.tables[%d].channels[%d].media[%d]: materials[%d] is not the "
                                    "material of any primitive of meshes %s"
                                    % (EXT, t, c, k, medium, sorted(meshes_of_table[t])))
    return problems, len(tables), len(prims)


def check_path(path, validators):
    """(passed, report lines) of one file."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        return False, ["%s: FAIL" % path, "  - cannot read: %s" % e.strerror]
    try:
        if data[:4] == b"glTF":
            doc, binary = parse_glb(data)
        else:
            doc, binary = json.loads(data.decode("utf-8")), None
    except (ValueError, UnicodeDecodeError) as e:
        return False, ["%s: FAIL" % path, "  - %s" % e]
    problems, tables, prims = check_document(doc, os.path.dirname(os.path.abspath(path)), binary, validators)
    if problems:
        return False, ["%s: FAIL" % path] + ["  - %s" % p for p in problems]
    return True, ["%s: ok (%d tables, %d primitives)" % (path, tables, prims)]


# ---------------------------------------------------------------------------
# Self-test.

def fake_tlut(cells, channels, size=160):
    """A .tlut header with the fields this checker reads; the rest is zero (not a decodable file)."""
    data = bytearray(size)
    data[0:12] = TLUT_IDENTIFIER
    struct.pack_into("<IIHBB", data, 12, TLUT_FORMAT_VERSION, cells, channels, 8, 0)
    struct.pack_into("<Q", data, 72, size)
    return bytes(data)


def sample_document():
    """A small valid baked bottle: (doc, BIN bytes). Mesh 0 has a glass and a liquid primitive;
    the liquid has no cells (it lies inside the glass) and so no extension."""
    positions = struct.pack("<18f", *([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] * 2))
    cell_ids = [0, 1, 2, 3, 65535, 1]
    ids = b"".join(struct.pack("<HH", v, 0) for v in cell_ids)  # stride 4
    tlut = fake_tlut(4, 2)
    binary = positions + ids + tlut
    doc = {
        "asset": {"version": "2.0", "generator": "check_extension.py self-test"},
        "extensionsUsed": [EXT, FEATURES, "KHR_materials_volume", "KHR_materials_transmission"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "bottle"}],
        "materials": [
            {"name": "glass", "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_volume": {"attenuationColor": [0.92, 0.96, 0.94], "attenuationDistance": 2.0}}},
            {"name": "liquid", "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_volume": {"attenuationColor": [0.75, 0.2, 0.15], "attenuationDistance": 0.25}}},
        ],
        "meshes": [{"name": "bottle", "primitives": [
            {"attributes": {"POSITION": 0, "_FEATURE_ID_0": 1}, "material": 0,
             "extensions": {
                 FEATURES: {"featureIds": [{"featureCount": 4, "attribute": 0, "nullFeatureId": 65535,
                                            "label": "lucent_cells"}]},
                 EXT: {"table": 0, "featureId": 0}}},
            {"attributes": {"POSITION": 0}, "material": 1},
        ]}],
        "accessors": [
            {"bufferView": 0, "componentType": FLOAT, "count": 6, "type": "VEC3",
             "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]},
            {"bufferView": 1, "componentType": UNSIGNED_SHORT, "count": 6, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(positions), "target": 34962},
            {"buffer": 0, "byteOffset": len(positions), "byteLength": len(ids), "byteStride": 4, "target": 34962},
            {"buffer": 0, "byteOffset": len(positions) + len(ids), "byteLength": len(tlut)},
        ],
        "buffers": [{"byteLength": len(binary)}],
        "extensions": {EXT: {"tables": [{
            "name": "bottle", "bufferView": 2, "byteLength": len(tlut), "cellCount": 4,
            "channels": [{"material": 0, "media": [0]}, {"material": 1, "media": [1]}]}]}},
    }
    return doc, binary


def T(doc):
    return doc["extensions"][EXT]["tables"][0]


def P(doc):
    return doc["meshes"][0]["primitives"][0]


def FID(doc):
    return P(doc)["extensions"][FEATURES]["featureIds"][0]


def to_uri_table(doc, case):
    """Move the table's bytes into a sidecar file bottle.tlut."""
    table = T(doc)
    del table["bufferView"]
    table["uri"] = "bottle.tlut"
    case["files"]["bottle.tlut"] = fake_tlut(4, 2)


def to_float_ids(doc, case):
    values = [0, 1, 2, 3, 65535, 1]
    case["bin"] = case["bin"][:72] + struct.pack("<6f", *values) + case["bin"][96:]
    doc["accessors"][1]["componentType"] = FLOAT
    del doc["bufferViews"][1]["byteStride"]


def set_component(value):
    def f(doc, case):
        doc["accessors"][1]["componentType"] = value
    return f


def set_cell_id(vertex, value):
    def f(doc, case):
        b = bytearray(case["bin"])
        struct.pack_into("<H", b, 72 + 4 * vertex, value)
        case["bin"] = bytes(b)
    return f


def patch_tlut(offset, fmt, value):
    """Change a field of the embedded .tlut header."""
    def f(doc, case):
        b = bytearray(case["bin"])
        struct.pack_into(fmt, b, 96 + offset, value)
        case["bin"] = bytes(b)
    return f


def both(*fs):
    def f(doc, case):
        for g in fs:
            g(doc, case)
    return f


def add_second_table(doc, case):
    T(doc)["name"] = "first"
    doc["extensions"][EXT]["tables"].append(copy.deepcopy(T(doc)))


def second_table_in_one_mesh(doc, case):
    add_second_table(doc, case)
    prims = doc["meshes"][0]["primitives"]
    prims.append(copy.deepcopy(prims[0]))
    prims[-1]["extensions"][EXT]["table"] = 1


def second_mesh_on_table_0(doc, case):
    doc["meshes"].append(copy.deepcopy(doc["meshes"][0]))


VALID = [
    ("glb, table in a bufferView", lambda doc, case: None),
    ("gltf, table in a sidecar .tlut", to_uri_table),
    ("FLOAT feature IDs", to_float_ids),
    ("extras and extensions on every object", lambda doc, case: (
        T(doc).update(extras={"baker": "lucent"}, extensions={}),
        T(doc)["channels"][0].update(extras=[1, 2]),
        P(doc)["extensions"][EXT].update(extras={"a": 1}),
        doc["extensions"][EXT].update(extras="x"))),
    ("merged media in one channel", both(
        lambda doc, case: T(doc).update(channels=[{"material": 0, "media": [0, 1]}]),
        patch_tlut(20, "<H", 1))),
]

# (name, expected problem fragments (every one must occur in one problem line), change)
BROKEN = [
    ("no extension at all", ["no EXT_mesh_thickness_lut in the file"],
     lambda doc, case: (doc.pop("extensions"), P(doc)["extensions"].pop(EXT))),
    ("root without tables", ["schema", "'tables' is a required property"],
     lambda doc, case: doc["extensions"][EXT].pop("tables")),
    ("empty tables", ["tables: schema"], lambda doc, case: doc["extensions"][EXT].update(tables=[])),
    ("primitive refers to a missing table", ["tables[1] does not exist"],
     lambda doc, case: P(doc)["extensions"][EXT].update(table=1)),
    ("primitive without table", ["schema", "'table' is a required property"],
     lambda doc, case: P(doc)["extensions"][EXT].pop("table")),
    ("both bufferView and uri", ["tables[0]: schema: exactly one of bufferView and uri"],
     lambda doc, case: T(doc).update(uri="bottle.tlut")),
    ("neither bufferView nor uri", ["tables[0]: schema: exactly one of bufferView and uri"],
     lambda doc, case: T(doc).pop("bufferView")),
    ("cellCount 0", ["tables[0].cellCount: schema"], lambda doc, case: T(doc).update(cellCount=0)),
    ("cellCount 65536", ["tables[0].cellCount: schema"], lambda doc, case: T(doc).update(cellCount=65536)),
    ("cellCount not the header's", ["cellCount 5, the .tlut header says 4"],
     lambda doc, case: T(doc).update(cellCount=5)),
    ("byteLength below a header", ["tables[0].byteLength: schema"], lambda doc, case: T(doc).update(byteLength=95)),
    ("byteLength not the bufferView's", ["bufferViews[2].byteLength is 160"],
     lambda doc, case: T(doc).update(byteLength=161)),
    ("fileBytes not the byteLength", ["fileBytes is 200"], patch_tlut(72, "<Q", 200)),
    ("bad .tlut identifier", ["do not start with the .tlut identifier"], patch_tlut(0, "<B", 0x41)),
    ("unknown .tlut format version", ["formatVersion 2"], patch_tlut(12, "<I", 2)),
    ("bufferView of the table missing", ["bufferViews[9] does not exist"],
     lambda doc, case: T(doc).update(bufferView=9)),
    ("table bufferView with a byteStride", ["not vertex data"],
     lambda doc, case: doc["bufferViews"][2].update(byteStride=4)),
    ("sidecar missing", ["cannot read bottle.tlut"],
     both(to_uri_table, lambda doc, case: case["files"].pop("bottle.tlut"))),
    ("sidecar of another size", ["bottle.tlut has 161 bytes"],
     both(to_uri_table, lambda doc, case: case["files"].update({"bottle.tlut": fake_tlut(4, 2) + b"\0"}))),
    ("sidecar not a .tlut", ["do not start with the .tlut identifier"],
     both(to_uri_table, lambda doc, case: case["files"].update({"bottle.tlut": b"x" * 160}))),
    ("absolute uri", ["is not a relative URI reference"],
     both(to_uri_table, lambda doc, case: T(doc).update(uri="file:///tmp/bottle.tlut"))),
    ("table name not a string", ["tables[0].name: schema"], lambda doc, case: T(doc).update(name=7)),
    ("table extensions not an object", ["tables[0].extensions: schema"],
     lambda doc, case: T(doc).update(extensions=5)),
    ("no channels", ["schema", "'channels' is a required property"], lambda doc, case: T(doc).pop("channels")),
    ("17 channels", ["tables[0].channels: schema"],
     lambda doc, case: T(doc).update(channels=[{"material": 0, "media": [0]}] * 17)),
    ("channel without media", ["channels[1]: schema", "'media' is a required property"],
     lambda doc, case: T(doc)["channels"][1].pop("media")),
    ("channel with empty media", ["channels[1].media: schema"],
     lambda doc, case: T(doc)["channels"][1].update(media=[])),
    ("channel with repeated media", ["channels[1].media: schema"],
     lambda doc, case: T(doc)["channels"][1].update(media=[1, 1])),
    ("channel without material", ["channels[0]: schema", "'material' is a required property"],
     lambda doc, case: T(doc)["channels"][0].pop("material")),
    ("channel material missing", ["channels[0].material: materials[2] does not exist"],
     lambda doc, case: T(doc)["channels"][0].update(material=2)),
    ("channel medium missing", ["channels[1].media[0]: materials[5] does not exist"],
     lambda doc, case: T(doc)["channels"][1].update(media=[5])),
    ("medium not in the mesh", ["media[0]: materials[1] is not the material of any primitive of meshes [0]"],
     lambda doc, case: doc["meshes"][0]["primitives"][1].update(material=0)),
    ("nullFeatureId past FLOAT's integers", ["nullFeatureId 16777217 is not representable in FLOAT"],
     both(to_float_ids, lambda doc, case: FID(doc).update(nullFeatureId=(1 << 24) + 1))),
    ("channel count not the header's", ["1 channels, the .tlut header says 2"],
     lambda doc, case: T(doc)["channels"].pop()),
    ("featureId negative", ["featureId: schema"], lambda doc, case: P(doc)["extensions"][EXT].update(featureId=-1)),
    ("featureId out of range", ["featureId: 1 is out of range"],
     lambda doc, case: P(doc)["extensions"][EXT].update(featureId=1)),
    ("no EXT_mesh_features on the primitive", ["has no EXT_mesh_features"],
     lambda doc, case: P(doc)["extensions"].pop(FEATURES)),
    ("feature ID set without attribute", ["has no attribute"], lambda doc, case: FID(doc).pop("attribute")),
    ("_FEATURE_ID_n missing", ["the primitive has no _FEATURE_ID_1"], lambda doc, case: FID(doc).update(attribute=1)),
    ("UNSIGNED_INT attribute", ["UNSIGNED_INT is not allowed"], set_component(UNSIGNED_INT)),
    ("UNSIGNED_BYTE attribute", ["componentType 5121"], set_component(5121)),
    ("VEC2 attribute", ["accessor type VEC2"], lambda doc, case: doc["accessors"][1].update(type="VEC2")),
    ("normalized attribute", ["is normalized"], lambda doc, case: doc["accessors"][1].update(normalized=True)),
    ("2-byte IDs without a stride", ["needs a byteStride"], lambda doc, case: doc["bufferViews"][1].pop("byteStride")),
    ("nullFeatureId is a cell ID", ["nullFeatureId 2 is a cell ID"],
     lambda doc, case: FID(doc).update(nullFeatureId=2)),
    ("vertex with a cell ID past cellCount", ["1 vertices hold neither", "vertex 2, 7"], set_cell_id(2, 7)),
    ("vertex without cell and no nullFeatureId", ["1 vertices hold neither", "65535"],
     lambda doc, case: FID(doc).pop("nullFeatureId")),
    ("featureCount not the distinct cells", ["featureCount 3, the vertices use 4"],
     lambda doc, case: FID(doc).update(featureCount=3)),
    ("extension in extensionsRequired", ["extensionsRequired lists EXT_mesh_thickness_lut"],
     lambda doc, case: doc.update(extensionsRequired=[EXT])),
    ("extensionsUsed without the extension", ["extensionsUsed does not list EXT_mesh_thickness_lut"],
     lambda doc, case: doc["extensionsUsed"].remove(EXT)),
    ("extensionsUsed without EXT_mesh_features", ["extensionsUsed does not list EXT_mesh_features"],
     lambda doc, case: doc["extensionsUsed"].remove(FEATURES)),
    ("primitive extension without root", ["the root extensions object has none"],
     lambda doc, case: doc.pop("extensions")),
    ("unreferenced table", ["tables[1] is not referenced"], add_second_table),
    ("one table for two meshes", ["referenced by several meshes"], second_mesh_on_table_0),
    ("two tables for one mesh", ["meshes[0]: its primitives refer to different tables [0, 1]"],
     second_table_in_one_mesh),
    ("root extras ok but extensions wrong", ["extensions.EXT_mesh_thickness_lut.extensions: schema"],
     lambda doc, case: doc["extensions"][EXT].update(extensions=[])),
]


def run_case(validators, change, as_gltf, tmp):
    doc, binary = sample_document()
    case = {"bin": binary, "files": {}}
    change(doc, case)
    for name in os.listdir(tmp):
        os.remove(os.path.join(tmp, name))
    for name, data in case["files"].items():
        with open(os.path.join(tmp, name), "wb") as f:
            f.write(data)
    if as_gltf:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + \
            base64.b64encode(case["bin"]).decode("ascii")
        path = os.path.join(tmp, "case.gltf")
        with open(path, "w", encoding="utf-8") as f:
            json.dump(doc, f)
    else:
        path = os.path.join(tmp, "case.glb")
        with open(path, "wb") as f:
            f.write(make_glb(doc, case["bin"]))
    return check_path(path, validators)


def self_test(schema_dir):
    schemas = load_schemas(schema_dir)
    failures = check_schema_files(schemas)
    for f in failures:
        print("FAIL schema file: %s" % f)
    validators = Validators(schemas)
    count = 0
    with tempfile.TemporaryDirectory(prefix="check_extension.") as tmp:
        for name, change in VALID:
            for as_gltf in (False, True):
                passed, lines = run_case(validators, change, as_gltf, tmp)
                count += 1
                label = "valid (%s): %s" % ("gltf" if as_gltf else "glb", name)
                if passed:
                    print("ok   %s" % label)
                else:
                    failures.append(label)
                    print("FAIL %s, but it was rejected:" % label)
                    print("\n".join("       " + line for line in lines[1:]))
        for name, expected, change in BROKEN:
            passed, lines = run_case(validators, change, False, tmp)
            count += 1
            label = "broken: %s" % name
            problems = lines[1:]
            matched = any(all(e in line for e in expected) for line in problems)
            if not passed and matched:
                print("ok   %s -> %s" % (label, next(line.strip()[2:] for line in problems
                                                      if all(e in line for e in expected))))
            else:
                failures.append(label)
                why = "it passed" if passed else "no problem matches %r" % (expected,)
                print("FAIL %s: %s" % (label, why))
                print("\n".join("       " + line for line in problems))
    print("self-test: %d cases, %d schema files, %s" % (count, len(schemas),
                                                         "all behave" if not failures else
                                                         "%d misbehave" % len(failures)))
    return not failures


def main(argv):
    parser = argparse.ArgumentParser(
        description="Check EXT_mesh_thickness_lut in baked .glb/.gltf files.",
        epilog="Exit status: 0 all files pass, 1 a file fails, 2 usage error.")
    parser.add_argument("--schemas", default=DEFAULT_SCHEMAS, metavar="DIR",
                        help="folder of the extension's schema files (default: %(default)s)")
    parser.add_argument("--self-test", action="store_true",
                        help="check valid and broken documents built in memory against the schemas")
    parser.add_argument("files", nargs="*", metavar="FILE", help=".glb or .gltf files")
    args = parser.parse_args(argv)
    if not args.files and not args.self_test:
        parser.error("no FILE given (or use --self-test)")
    try:
        ok = True
        if args.self_test:
            ok = self_test(args.schemas)
        if args.files:
            validators = Validators(load_schemas(args.schemas))
            for path in args.files:
                passed, lines = check_path(path, validators)
                print("\n".join(lines))
                ok = ok and passed
    except SetupError as e:
        print("check_extension.py: error: %s" % e, file=sys.stderr)
        return 2
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
