// The scene's obstacles: known ones (in the planner's map) solid grey-blue, unknown ones (only
// the reactive layer senses them) orange and translucent with their edges drawn; moving ones
// follow their waypoints.
import * as THREE from 'three';

import { positionAt } from './data.js';

const kKnown = { color: 0x5b6b82, opacity: 1.0 };
const kUnknown = { color: 0xf28e2b, opacity: 0.55 };

function geometryOf(o) {
  switch (o.shape) {
    case 'box':
      return new THREE.BoxGeometry(o.size[0], o.size[1], o.size[2]);
    case 'sphere':
      return new THREE.SphereGeometry(o.radius, 32, 16);
    case 'cylinder':
      // three.js builds it along y; the scene's axis is local z.
      return new THREE.CylinderGeometry(o.radius, o.radius, o.length, 32).rotateX(Math.PI / 2);
    case 'capsule':
      return new THREE.CapsuleGeometry(o.radius, o.length, 8, 24).rotateX(Math.PI / 2);
    default:
      return null;
  }
}

function voxelMesh(o, material) {
  const centres = o.voxelCentres.values;
  const sizes = o.voxelSizes.values;
  const n = sizes.length;
  const mesh = new THREE.InstancedMesh(new THREE.BoxGeometry(1, 1, 1), material, Math.max(n, 1));
  mesh.count = n;
  const m = new THREE.Matrix4();
  for (let i = 0; i < n; ++i) {
    m.makeScale(sizes[i], sizes[i], sizes[i]).setPosition(centres[3 * i], centres[3 * i + 1], centres[3 * i + 2]);
    mesh.setMatrixAt(i, m);
  }
  mesh.instanceMatrix.needsUpdate = true;
  return mesh;
}

/// One three.js object per obstacle (in the document's order), in one group.
export function buildObstacles(obstacles) {
  const group = new THREE.Group();
  const meshes = obstacles.map((o) => {
    const look = o.known ? kKnown : kUnknown;
    const material = new THREE.MeshStandardMaterial({
      color: look.color,
      transparent: look.opacity < 1,
      opacity: look.opacity,
      roughness: 0.8,
      depthWrite: look.opacity >= 1,
    });
    let object;
    const geometry = geometryOf(o);
    if (geometry) {
      object = new THREE.Mesh(geometry, material);
      if (!o.known) {
        const edges = new THREE.LineSegments(
          new THREE.EdgesGeometry(geometry, 30),
          new THREE.LineBasicMaterial({ color: 0xb35806 }),
        );
        object.add(edges);
      }
    } else if (o.voxelCentres) {
      object = voxelMesh(o, material);
    } else {
      object = new THREE.Group();
    }
    object.name = o.name;
    object.position.set(...o.pose.xyz);
    object.quaternion.set(...o.pose.quat);
    group.add(object);
    return object;
  });
  return { group, meshes };
}

/// Puts the moving obstacles where they are at time t.
export function placeObstacles(built, obstacles, t) {
  obstacles.forEach((o, i) => {
    if (o.motion && o.motion.length) built.meshes[i].position.set(...positionAt(o.motion, o.pose.xyz, t));
  });
}
