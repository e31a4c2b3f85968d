// Mesh files of the robot's visuals: from the page (embedded, base64) or from files beside the
// page (written so when they make a page too large; they need the page served over HTTP, as
// `nullspace view DIR` does).
import * as THREE from 'three';
import { ColladaLoader } from 'three/examples/jsm/loaders/ColladaLoader.js';
import { OBJLoader } from 'three/examples/jsm/loaders/OBJLoader.js';
import { STLLoader } from 'three/examples/jsm/loaders/STLLoader.js';

import { decodeBytes } from './data.js';

function extension(uri) {
  const m = /\.([a-z0-9]+)$/i.exec(uri);
  return m ? m[1].toLowerCase() : '';
}

/// A three.js object from mesh file bytes, by the URI's extension (STL, DAE, OBJ).
export function parseMesh(uri, bytes, material) {
  const kind = extension(uri);
  const surface = material || new THREE.MeshPhongMaterial({ color: 0xb8bcc4 });
  if (kind === 'stl') {
    const geometry = new STLLoader().parse(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length));
    geometry.computeVertexNormals();
    return new THREE.Mesh(geometry, surface);
  }
  const text = new TextDecoder().decode(bytes);
  if (kind === 'dae') {
    // The URDF convention: a mesh's vertices are in its link frame whatever the file's up axis
    // (the loader would turn Z-up assets to three.js's Y-up; undo that).
    const dae = new ColladaLoader().parse(text.replace(/<up_axis>\s*Z_UP\s*<\/up_axis>/, ''), '');
    return dae.scene;
  }
  if (kind === 'obj') {
    const group = new OBJLoader().parse(text);
    group.traverse((c) => {
      if (c.isMesh && material) c.material = material;
    });
    return group;
  }
  throw new Error(`mesh '${uri}': no loader for .${kind} (STL, DAE and OBJ are read)`);
}

/// The loader the URDF loader calls: (uri, material, done(object, error)).
export function makeMeshLoader(doc, notice) {
  const embedded = doc.robot.meshes || {};
  const files = doc.robot.mesh_files || {};
  return (uri, material, done) => {
    try {
      if (uri in embedded) {
        done(parseMesh(uri, decodeBytes(embedded[uri]), material));
        return;
      }
      if (uri in files) {
        if (location.protocol === 'file:') {
          notice(
            'This page keeps its robot meshes in files beside it, which a browser does not read from a ' +
              'file:// page. Serve the folder with `nullspace view DIR` and open the address it prints.',
          );
          done(null, new Error('mesh files need the page served over HTTP'));
          return;
        }
        fetch(files[uri])
          .then((r) => {
            if (!r.ok) throw new Error(`${files[uri]}: HTTP ${r.status}`);
            return r.arrayBuffer();
          })
          .then((buffer) => done(parseMesh(uri, new Uint8Array(buffer), material)))
          .catch((err) => {
            notice(`A mesh could not be loaded: ${err.message}`);
            done(null, err);
          });
        return;
      }
      notice(`The robot's mesh '${uri}' is not in this page; the link is drawn without it.`);
      done(null, new Error(`mesh '${uri}' not in the page`));
    } catch (err) {
      notice(String(err.message || err));
      done(null, err);
    }
  };
}
