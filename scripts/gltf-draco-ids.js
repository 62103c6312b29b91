#!/usr/bin/env node
// Decodes every glTF primitive that has KHR_draco_mesh_compression with the
// pinned draco3d decoder (tools/node) and prints its decoded attributes as
// JSON, so tests can check what a Draco-compressed asset really holds (for
// instance that _FEATURE_ID_n survived compression):
//
//   {"primitives":[{"mesh":0,"primitive":0,"points":N,"faces":F,
//                   "attributes":{"POSITION":[x,y,z,...],"_FEATURE_ID_0":[0,0,1,...]}}]}
//
// Attributes are the ones named in the extension's "attributes" map (name ->
// Draco unique id), in that order, flattened point by point. Values of an
// attribute whose accessor has an integer componentType (5120, 5121, 5122,
// 5123, 5125) print as the stored integers (normalized ones too, undivided);
// float ones print as the shortest decimal that reads back as the same
// float32.
//
// Reads .glb (buffer 0 without a uri is the BIN chunk) and .gltf; buffers with
// a uri are read from a relative path inside the asset's folder, or from a
// base64 data: URI.
//
// usage: node scripts/gltf-draco-ids.js FILE.glb|FILE.gltf
// exit: 0 printed; 1 no Draco primitive, bad file or decoding failed;
//       2 usage, or draco3d not installed.
'use strict';
const fs = require('fs');
const path = require('path');

const dracoDir = path.join(__dirname, '..', 'tools', 'node', 'node_modules', 'draco3d');
let draco3d;
try {
  draco3d = require(dracoDir);
} catch (e) {
  console.error('gltf-draco-ids: draco3d is not installed; run scripts/install-deps.sh');
  process.exit(2);
}

const INTEGER_TYPES = new Set([5120, 5121, 5122, 5123, 5125]);

function fail(msg) {
  console.error(`gltf-draco-ids: ${msg}`);
  process.exit(1);
}

// Returns {json, bin} where bin is the GLB BIN chunk (or null).
function readContainer(file) {
  const bytes = fs.readFileSync(file);
  if (bytes.length >= 12 && bytes.readUInt32LE(0) === 0x46546c67) { // "glTF"
    const version = bytes.readUInt32LE(4);
    if (version !== 2) throw new Error(`GLB version ${version}, expected 2`);
    const total = Math.min(bytes.readUInt32LE(8), bytes.length);
    let json = null;
    let bin = null;
    let off = 12;
    while (off + 8 <= total) {
      const len = bytes.readUInt32LE(off);
      const type = bytes.readUInt32LE(off + 4);
      const start = off + 8;
      if (start + len > total) throw new Error('GLB chunk runs past the end of the file');
      const data = bytes.subarray(start, start + len);
      if (type === 0x4e4f534a && json === null) json = JSON.parse(data.toString('utf8')); // "JSON"
      else if (type === 0x004e4942 && bin === null) bin = data; // "BIN\0"
      off = start + len + ((4 - (len % 4)) % 4);
    }
    if (json === null) throw new Error('GLB has no JSON chunk');
    return { json, bin };
  }
  return { json: JSON.parse(bytes.toString('utf8')), bin: null };
}

function loadBuffer(gltf, index, bin, dir, cache) {
  if (cache.has(index)) return cache.get(index);
  const buffer = (gltf.buffers || [])[index];
  if (!buffer) throw new Error(`buffer ${index} does not exist`);
  let data;
  if (buffer.uri === undefined) {
    if (index !== 0 || bin === null) throw new Error(`buffer ${index} has no uri and there is no GLB BIN chunk`);
    data = bin;
  } else if (buffer.uri.startsWith('data:')) {
    const comma = buffer.uri.indexOf(',');
    if (comma < 0 || !/;base64$/.test(buffer.uri.slice(0, comma))) throw new Error(`buffer ${index}: unsupported data URI`);
    data = Buffer.from(buffer.uri.slice(comma + 1), 'base64');
  } else {
    if (/^[a-zA-Z][a-zA-Z0-9+.-]*:/.test(buffer.uri) || buffer.uri.startsWith('/')) {
      throw new Error(`buffer ${index}: URI is not relative: ${buffer.uri}`);
    }
    // Same rule as lucent's loader: relative URIs inside the asset's folder only.
    const target = path.resolve(dir, decodeURIComponent(buffer.uri));
    if (!target.startsWith(path.resolve(dir) + path.sep)) throw new Error(`buffer ${index}: URI leaves the asset folder`);
    data = fs.readFileSync(target);
  }
  cache.set(index, data);
  return data;
}

function bufferViewBytes(gltf, viewIndex, bin, dir, cache) {
  const view = (gltf.bufferViews || [])[viewIndex];
  if (!view) throw new Error(`bufferView ${viewIndex} does not exist`);
  const data = loadBuffer(gltf, view.buffer, bin, dir, cache);
  const start = view.byteOffset || 0;
  const end = start + view.byteLength;
  if (end > data.length) throw new Error(`bufferView ${viewIndex} runs past the end of buffer ${view.buffer}`);
  return data.subarray(start, end);
}

// Shortest decimal that reads back as the same float32.
function float32Number(v) {
  if (!Number.isFinite(v)) return v;
  for (let p = 1; p < 9; ++p) {
    const n = Number(v.toPrecision(p));
    if (Math.fround(n) === v) return n;
  }
  return Number(v.toPrecision(9));
}

function decodePrimitive(M, decoder, bytes, prim, gltf, where) {
  const ext = prim.extensions.KHR_draco_mesh_compression;
  const buffer = new M.DecoderBuffer();
  const array = new Int8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  buffer.Init(array, array.byteLength);
  const type = decoder.GetEncodedGeometryType(buffer);
  M.destroy(buffer);
  let geometry;
  let status;
  if (type === M.TRIANGULAR_MESH) {
    geometry = new M.Mesh();
    status = decoder.DecodeArrayToMesh(array, array.byteLength, geometry);
  } else if (type === M.POINT_CLOUD) {
    geometry = new M.PointCloud();
    status = decoder.DecodeArrayToPointCloud(array, array.byteLength, geometry);
  } else {
    throw new Error(`${where}: not a Draco mesh or point cloud`);
  }
  try {
    if (!status.ok() || geometry.ptr === 0) throw new Error(`${where}: Draco decoding failed: ${status.error_msg()}`);
    const points = geometry.num_points();
    const faces = type === M.TRIANGULAR_MESH ? geometry.num_faces() : 0;
    const attributes = {};
    for (const [name, uniqueId] of Object.entries(ext.attributes || {})) {
      const attr = decoder.GetAttributeByUniqueId(geometry, uniqueId);
      if (!attr || attr.ptr === 0) throw new Error(`${where}: ${name}: no Draco attribute with unique id ${uniqueId}`);
      const accessorIndex = (prim.attributes || {})[name];
      const accessor = accessorIndex === undefined ? undefined : (gltf.accessors || [])[accessorIndex];
      const componentType = accessor ? accessor.componentType : 5126;
      const integer = INTEGER_TYPES.has(componentType);
      let out;
      let ok;
      if (integer && componentType === 5125) {
        out = new M.DracoUInt32Array();
        ok = decoder.GetAttributeUInt32ForAllPoints(geometry, attr, out);
      } else if (integer) {
        out = new M.DracoInt32Array();
        ok = decoder.GetAttributeInt32ForAllPoints(geometry, attr, out);
      } else {
        out = new M.DracoFloat32Array();
        ok = decoder.GetAttributeFloatForAllPoints(geometry, attr, out);
      }
      try {
        if (!ok) throw new Error(`${where}: ${name}: could not read the decoded values`);
        const n = out.size();
        if (n !== points * attr.num_components()) {
          throw new Error(`${where}: ${name}: ${n} values for ${points} points of ${attr.num_components()} components`);
        }
        const values = new Array(n);
        for (let i = 0; i < n; ++i) values[i] = integer ? out.GetValue(i) : float32Number(out.GetValue(i));
        attributes[name] = values;
      } finally {
        M.destroy(out);
      }
      if (accessor && accessor.count !== points) {
        console.error(`gltf-draco-ids: warning: ${where}: ${name}: accessor count ${accessor.count}, decoded ${points} points`);
      }
    }
    return { points, faces, attributes };
  } finally {
    M.destroy(geometry);
  }
}

async function main() {
  const args = process.argv.slice(2);
  if (args.length !== 1 || args[0].startsWith('-')) {
    console.error('usage: gltf-draco-ids.js FILE.glb|FILE.gltf');
    process.exit(2);
  }
  const file = args[0];
  let container;
  try {
    container = readContainer(file);
  } catch (e) {
    fail(`${file}: ${e.message || e}`);
  }
  const gltf = container.json;
  const dir = path.dirname(file);
  const jobs = [];
  (gltf.meshes || []).forEach((mesh, m) => {
    (mesh.primitives || []).forEach((prim, p) => {
      if (prim.extensions && prim.extensions.KHR_draco_mesh_compression) jobs.push({ m, p, prim });
    });
  });
  if (jobs.length === 0) fail(`${file}: no primitive has KHR_draco_mesh_compression`);

  const M = await draco3d.createDecoderModule({});
  const decoder = new M.Decoder();
  const cache = new Map();
  const primitives = [];
  try {
    for (const { m, p, prim } of jobs) {
      const where = `${file}: mesh ${m} primitive ${p}`;
      const ext = prim.extensions.KHR_draco_mesh_compression;
      const bytes = bufferViewBytes(gltf, ext.bufferView, container.bin, dir, cache);
      const decoded = decodePrimitive(M, decoder, bytes, prim, gltf, where);
      primitives.push({ mesh: m, primitive: p, ...decoded });
    }
  } catch (e) {
    fail(e.message || String(e));
  } finally {
    M.destroy(decoder);
  }
  process.stdout.write(JSON.stringify({ primitives }) + '\n');
}

main().catch((e) => fail(e.message || String(e)));
