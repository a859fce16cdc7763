// Runs the Khronos glTF validator (npm package gltf-validator) on one file and prints its
// report as JSON on stdout. Used by monocap-testkit (src/gltf_validator.rs); NODE_PATH must reach the package
// (the test sets it to `npm root -g`). Exit code 2 when the validator itself could not run.
const fs = require('fs');
const validator = require('gltf-validator');

const file = process.argv[2];
const bytes = new Uint8Array(fs.readFileSync(file));
validator
  .validateBytes(bytes, { uri: file, format: 'glb', maxIssues: 0, writeTimestamp: false })
  .then((report) => {
    console.log(JSON.stringify(report, null, 1));
  })
  .catch((error) => {
    console.error('gltf-validator failed: ' + error);
    process.exit(2);
  });
