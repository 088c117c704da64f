// Validates one .glb or .gltf with the Khronos glTF validator and prints its report as JSON.
// usage: node tests/validate_gltf.js FILE   (the package is looked up in .npm-tools/ first,
// where `make test` installs it). Exit status 3: the package is not installed.
"use strict";
const fs = require("fs");
const path = require("path");

function loadValidator() {
  const local = path.join(__dirname, "..", ".npm-tools", "node_modules", "gltf-validator");
  for (const name of [local, "gltf-validator"]) {
    try {
      return require(name);
    } catch (e) {
      if (e.code !== "MODULE_NOT_FOUND") throw e;
    }
  }
  process.stderr.write("npm package gltf-validator is not installed (make test installs it into .npm-tools/)\n");
  process.exit(3);
}

const file = process.argv[2];
if (!file) {
  process.stderr.write("usage: node validate_gltf.js FILE\n");
  process.exit(2);
}
loadValidator()
  .validateBytes(new Uint8Array(fs.readFileSync(file)), { uri: path.basename(file), maxIssues: 0 })
  .then((report) => process.stdout.write(JSON.stringify(report) + "\n"))
  .catch((error) => {
    process.stderr.write(String(error) + "\n");
    process.exit(1);
  });
