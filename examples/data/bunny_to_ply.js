// Converts the npm package `bunny` (1.0.1) into examples/data/bunny.ply, binary little endian
// with float32 coordinates and int32 indices, as a scanner would write it.
// Usage: npm pack bunny@1.0.1 && tar xzf bunny-1.0.1.tgz && node bunny_to_ply.js package/index.js
const fs = require("fs");
const path = require("path");
const bunny = require(path.resolve(process.argv[2]));
const { positions, cells } = bunny;
const header =
  "ply\nformat binary_little_endian 1.0\n" +
  "comment Stanford bunny (Stanford 3D Scanning Repository) via the npm package bunny 1.0.1\n" +
  `element vertex ${positions.length}\n` +
  "property float x\nproperty float y\nproperty float z\n" +
  `element face ${cells.length}\n` +
  "property list uchar int vertex_indices\nend_header\n";
const body = Buffer.alloc(positions.length * 12 + cells.length * 13);
let o = 0;
for (const p of positions) {
  for (const c of p) { body.writeFloatLE(c, o); o += 4; }
}
for (const f of cells) {
  body.writeUInt8(3, o); o += 1;
  for (const v of f) { body.writeInt32LE(v, o); o += 4; }
}
fs.writeFileSync(path.join(__dirname, "bunny.ply"), Buffer.concat([Buffer.from(header), body]));
console.log(`${positions.length} vertices, ${cells.length} faces`);
