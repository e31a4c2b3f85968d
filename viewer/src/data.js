// Reading the replay data a page embeds (docs/replay.md): a JSON document whose numeric series are
// typed arrays written as {dtype, shape, base64}, little-endian.

const kTypes = {
  float64: Float64Array,
  float32: Float32Array,
  int32: Int32Array,
};

function decodeBase64(text) {
  const binary = atob(text);
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

/// An embedded array {dtype, shape, base64} as a typed array (row-major) with its shape.
export function decodeArray(a) {
  const Type = kTypes[a.dtype];
  if (!Type) throw new Error(`replay data: unknown dtype '${a.dtype}'`);
  const bytes = decodeBase64(a.base64);
  const count = a.shape.reduce((x, y) => x * y, 1);
  if (bytes.length !== count * Type.BYTES_PER_ELEMENT) {
    throw new Error(`replay data: ${bytes.length} bytes for shape [${a.shape}] of ${a.dtype}`);
  }
  // Copy into an aligned buffer (the decoded bytes start at offset 0, so a view is aligned).
  return { values: new Type(bytes.buffer, 0, count), shape: a.shape };
}

/// Mesh file bytes as embedded ({base64}) for the mesh loaders.
export function decodeBytes(text) {
  return decodeBase64(text);
}

/// The page's replay document, its arrays decoded in place (`arrays` of each run).
export function readReplay(doc) {
  if (doc.format !== 'nullspace-replay') throw new Error('replay data: not a nullspace replay');
  if (doc.version !== 1) throw new Error(`replay data: version ${doc.version}, this viewer reads 1`);
  for (const run of doc.runs) {
    const a = {};
    for (const [key, value] of Object.entries(run.series)) a[key] = decodeArray(value);
    run.arrays = a;
    run.count = a.t.values.length;
    if (run.planned_path) run.plannedPath = decodeArray(run.planned_path);
  }
  for (const o of doc.obstacles) {
    if (o.voxels) {
      o.voxelCentres = decodeArray(o.voxels.centres);
      o.voxelSizes = decodeArray(o.voxels.sizes);
    }
  }
  return doc;
}

/// The index of the sample a time shows: the last one at or before t (the first before it).
export function sampleAt(times, t) {
  let lo = 0;
  let hi = times.length - 1;
  if (hi < 0 || t <= times[0]) return 0;
  if (t >= times[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

/// A moving obstacle's position at t: linear between waypoints, held before the first and after
/// the last (as the scene format defines it).
export function positionAt(motion, fallback, t) {
  if (!motion || motion.length === 0) return fallback;
  if (t <= motion[0].t) return motion[0].xyz;
  const last = motion[motion.length - 1];
  if (t >= last.t) return last.xyz;
  for (let i = 0; i + 1 < motion.length; ++i) {
    const a = motion[i];
    const b = motion[i + 1];
    if (t <= b.t) {
      const s = (t - a.t) / (b.t - a.t);
      return [0, 1, 2].map((k) => a.xyz[k] + s * (b.xyz[k] - a.xyz[k]));
    }
  }
  return last.xyz;
}
