// The Khronos glTF validator (npm gltf-validator, from js/node_modules) on one .glb: its report's issues as JSON.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";

const require = createRequire(process.argv[2]);
const validator = require("gltf-validator");
const report = await validator.validateBytes(new Uint8Array(readFileSync(process.argv[3])), { maxIssues: 100000 });
console.log(JSON.stringify(report.issues));
