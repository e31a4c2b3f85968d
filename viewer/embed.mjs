// Writes the bundled viewer script as a C++ source (viewer/bundle.hpp declares it):
//   node embed.mjs BUNDLE.js OUT.cpp
import { readFileSync, writeFileSync, renameSync } from 'node:fs';

const [input, output] = process.argv.slice(2);
const text = readFileSync(input, 'utf8');
for (const bad of ['</script', '<!--', '<script']) {
  if (text.toLowerCase().includes(bad)) {
    console.error(`embed: the bundle contains '${bad}', which would break the page's <script> element`);
    process.exit(1);
  }
}
const delimiter = 'nsv(';
if (text.includes(')nsv"')) {
  console.error('embed: the bundle contains the raw string delimiter');
  process.exit(1);
}
// Raw string literals of at most 16 000 characters each, concatenated by the compiler.
const chunks = [];
for (let at = 0; at < text.length; at += 16000) chunks.push(`R"${delimiter}${text.slice(at, at + 16000)})nsv"`);
const source = `// Generated from viewer/src by esbuild and viewer/embed.mjs at build time; do not edit.
#include "viewer/bundle.hpp"

namespace nullspace::viewer {

namespace {
const char kBundle[] =
${chunks.join('\n')};
}  // namespace

std::string_view replay_bundle() { return {kBundle, sizeof(kBundle) - 1}; }

}  // namespace nullspace::viewer
`;
writeFileSync(`${output}.partial`, source);
renameSync(`${output}.partial`, output);
