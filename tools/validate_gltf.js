#!/usr/bin/env node
// Runs the Khronos glTF validator (npm gltf-validator, installed under
// tools/node_modules by `npm ci --prefix tools`) on each file given.
// Prints one summary line per file (errors, warnings, infos, first messages).
// Exit status: 0 = no errors in any file, 1 = errors found, 3 = the validator
// module is not installed (callers such as tests/shapes/gltf_io_test.cc skip).
'use strict';
const fs = require('fs');
const path = require('path');

let validator;
try {
  validator = require(path.join(__dirname, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.error('gltf-validator not installed under ' + path.join(__dirname, 'node_modules'));
  process.exit(3);
}

async function main(files) {
  if (files.length === 0) {
    console.error('usage: validate_gltf.js FILE.glb [FILE...]');
    process.exit(2);
  }
  let failed = false;
  for (const file of files) {
    const bytes = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(bytes, {uri: path.basename(file), maxIssues: 50});
    const issues = report.issues;
    const shown = issues.messages.slice(0, 5).map((m) => `${m.code}@${m.pointer || ''}(${m.severity})`);
    console.log(`${file}: errors=${issues.numErrors} warnings=${issues.numWarnings} ` +
                `infos=${issues.numInfos} hints=${issues.numHints} ${shown.join(' ')}`);
    if (issues.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
}

main(process.argv.slice(2)).catch((e) => {
  console.error('validation failed: ' + e);
  process.exit(1);
});
