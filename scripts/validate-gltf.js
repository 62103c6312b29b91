#!/usr/bin/env node
// Runs Khronos' glTF-Validator (the pinned npm package in tools/node)
// over the files given and fails when any has an error, or a warning that is
// not in the allow list. Used by the CTest case "gltf_validator.*".
//
// usage: node scripts/validate-gltf.js [--allow CODE]... FILE...
'use strict';
const fs = require('fs');
const path = require('path');

const validatorDir = path.join(__dirname, '..', 'tools', 'node', 'node_modules', 'gltf-validator');
let validator;
try {
  validator = require(validatorDir);
} catch (e) {
  console.error('validate-gltf: gltf-validator is not installed; run scripts/install-deps.sh');
  process.exit(2);
}

const allowed = new Set();
const files = [];
const args = process.argv.slice(2);
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--allow') allowed.add(args[++i]);
  else files.push(args[i]);
}
if (files.length === 0) {
  console.error('usage: validate-gltf.js [--allow CODE]... FILE...');
  process.exit(1);
}

async function validateOne(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 200,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
      // Same rule as lucent's loader: relative URIs inside the asset's folder only.
      const target = path.resolve(dir, decodeURIComponent(uri));
      if (!target.startsWith(path.resolve(dir) + path.sep)) return reject(new Error('URI leaves the asset folder'));
      fs.readFile(target, (err, data) => (err ? reject(err) : resolve(new Uint8Array(data))));
    }),
  });
  const messages = report.issues.messages || [];
  // severity: 0 error, 1 warning, 2 info, 3 hint
  const bad = messages.filter((m) => m.severity === 0 || (m.severity === 1 && !allowed.has(m.code)));
  const summary = `${file}: ${report.issues.numErrors} errors, ${report.issues.numWarnings} warnings, ` +
    `${report.issues.numInfos} infos, ${report.issues.numHints} hints`;
  console.log(summary);
  for (const m of messages) {
    const sev = ['error', 'warning', 'info', 'hint'][m.severity];
    console.log(`  ${sev} ${m.code} ${m.pointer || ''}: ${m.message}`);
  }
  return bad.length === 0;
}

(async () => {
  let ok = true;
  for (const f of files) {
    try {
      ok = (await validateOne(f)) && ok;
    } catch (e) {
      console.log(`${f}: validator failed: ${e.message || e}`);
      ok = false;
    }
  }
  process.exit(ok ? 0 : 1);
})();
