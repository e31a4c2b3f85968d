// The nullspace replay viewer: one page that plays one run, or several runs of a scene side by side
// on one clock and one camera. The data comes embedded in the page (docs/replay.md); nothing is
// fetched unless the page was written with its meshes as files beside it.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import URDFLoader from 'urdf-loader';

import { readReplay, sampleAt } from './data.js';
import { makeMeshLoader } from './meshes.js';
import { buildObstacles, placeObstacles } from './obstacles.js';
import { kStyle, buildUi } from './ui.js';

const kBackground = 0xeef0f3;
const kRobotDefault = 0x8d99a6;  // links whose URDF gives no material

function linkName(link) {
  return link.urdfName || link.name;
}

function fromPose(pose) {
  const m = new THREE.Matrix4();
  m.compose(
    new THREE.Vector3(...pose.xyz),
    new THREE.Quaternion(...pose.quat),
    new THREE.Vector3(1, 1, 1),
  );
  return m;
}

function lineOf(points, color, dashed) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(points, 3));
  const material = dashed
    ? new THREE.LineDashedMaterial({ color, dashSize: 0.02, gapSize: 0.015 })
    : new THREE.LineBasicMaterial({ color });
  const line = new THREE.Line(geometry, material);
  if (dashed) line.computeLineDistances();
  return line;
}

/// The colour of a clearance: red inside the safety distance, amber inside the influence
/// distance, green beyond.
function clearanceColor(d, doc) {
  if (d <= doc.safety_distance) return new THREE.Color(0xd62728);
  if (d <= doc.influence_distance) return new THREE.Color(0xff9f1c);
  return new THREE.Color(0x2ca02c);
}

/// The URDF with the collision geometry of links that have visuals left out: a link shows its
/// visuals, or its collision geometry when it has none (as the page embeds their meshes).
function drawnGeometry(urdf) {
  const xml = new DOMParser().parseFromString(urdf, 'application/xml');
  for (const link of xml.querySelectorAll('robot > link')) {
    const children = [...link.children];
    if (children.some((c) => c.nodeName === 'visual')) {
      for (const c of children) if (c.nodeName === 'collision') link.removeChild(c);
    }
  }
  return new XMLSerializer().serializeToString(xml);
}

/// One run's 3-D world: its robot, obstacles, paths, closest pair, markers and shells.
class RunView {
  constructor(doc, run, meshLoader) {
    this.doc = doc;
    this.run = run;
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(kBackground);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.0);
    sun.position.set(2, -1.5, 3);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(4, 40, 0xb0b4ba, 0xd5d8dc);
    grid.rotation.x = Math.PI / 2;  // z up
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(0.2));
    this.pending = 0;
    this.loadRobot(meshLoader);
    this.obstacles = buildObstacles(doc.obstacles);
    this.scene.add(this.obstacles.group);
    if (doc.goal) {
      const goal = new THREE.AxesHelper(0.1);  // the goal pose of the operational point
      goal.position.set(...doc.goal.xyz);
      goal.quaternion.set(...doc.goal.quat);
      this.scene.add(goal);
    }
    this.addPaths();
    this.addMarkers();
    this.index = -1;
  }

  loadRobot(meshLoader) {
    const loader = new URDFLoader();
    loader.parseCollision = true;
    loader.packages = (pkg) => `package://${pkg}`;
    loader.workingPath = '';
    loader.loadMeshCb = (path, manager, material, done) => {
      this.pending += 1;
      meshLoader(path, material, (mesh, err) => {
        this.pending -= 1;
        done(mesh, err);
      });
    };
    this.robot = loader.parse(drawnGeometry(this.doc.robot.urdf));
    this.root = new THREE.Group();
    this.root.matrixAutoUpdate = false;
    this.root.matrix.copy(fromPose(this.doc.robot.base));
    this.root.add(this.robot);
    this.scene.add(this.root);
    this.joints = this.doc.robot.joint_names.map((name) => this.robot.joints[name]);
  }

  /// Once the meshes are in: surfaces the URDF gives no material get the robot's default colour.
  styleRobot() {
    this.robot.traverse((c) => {
      if (c.isMesh && c.material && c.material.isMeshPhongMaterial && !c.material.name &&
          c.material.color.getHex() === 0xffffff) {
        c.material = c.material.clone();
        c.material.color.setHex(kRobotDefault);
      }
    });
  }

  addPaths() {
    const run = this.run;
    if (run.plannedPath) {
      this.planned = lineOf(new Float32Array(run.plannedPath.values), 0x1f77b4, true);
      this.scene.add(this.planned);
    }
    const pop = run.arrays.p_op.values;
    this.executed = lineOf(new Float32Array(pop), 0x6a3d9a, false);
    this.scene.add(this.executed);
    const closest = new Float32Array(6);
    this.closest = lineOf(closest, 0x2ca02c, false);
    this.closest.material.linewidth = 2;
    this.scene.add(this.closest);
    const shellMaterial = (color, opacity) =>
      new THREE.MeshBasicMaterial({ color, transparent: true, opacity, depthWrite: false });
    this.shells = new THREE.Group();
    this.safetyShell = new THREE.Mesh(new THREE.SphereGeometry(1, 32, 16), shellMaterial(0xd62728, 0.18));
    this.influenceShell = new THREE.Mesh(new THREE.SphereGeometry(1, 32, 16), shellMaterial(0xff9f1c, 0.08));
    this.safetyShell.scale.setScalar(Math.max(this.doc.safety_distance, 1e-4));
    this.influenceShell.scale.setScalar(Math.max(this.doc.influence_distance, 1e-4));
    this.shells.add(this.safetyShell, this.influenceShell);
    this.shells.visible = false;
    this.scene.add(this.shells);
  }

  addMarkers() {
    const group = new THREE.Group();
    const contact = new THREE.MeshBasicMaterial({ color: 0xd62728 });
    const stop = new THREE.MeshBasicMaterial({ color: 0xc51b7d });
    const replan = new THREE.MeshBasicMaterial({ color: 0x1f77b4 });
    // Contacts: red spheres; protective stops: magenta octahedra; replans: blue cubes.
    const look = {
      protective_stop: [() => new THREE.OctahedronGeometry(0.018), stop],
      replan: [() => new THREE.BoxGeometry(0.024, 0.024, 0.024), replan],
    };
    for (const e of this.run.events) {
      if (!e.point) continue;
      const [geometry, material] = look[e.type] || [() => new THREE.SphereGeometry(0.012, 16, 8), contact];
      const marker = new THREE.Mesh(geometry(), material);
      marker.position.set(...e.point);
      marker.userData = e;
      group.add(marker);
    }
    this.markers = group;
    this.scene.add(group);
  }

  /// Shows the sample of time t (the last at or before it).
  show(t) {
    const a = this.run.arrays;
    const k = sampleAt(a.t.values, t);
    this.index = k;
    const dof = this.joints.length;
    const q = a.q.values;
    for (let j = 0; j < dof; ++j) {
      const joint = this.joints[j];
      if (joint) joint.setJointValue(q[k * dof + j]);
    }
    placeObstacles(this.obstacles, this.doc.obstacles, a.t.values[k]);
    this.executed.geometry.setDrawRange(0, k + 1);
    const c = a.closest.values;
    const d = a.clearance.values[k];
    const has = a.closest_body.values[k] >= 0;
    this.closest.visible = has;
    if (has) {
      const pos = this.closest.geometry.attributes.position;
      for (let i = 0; i < 6; ++i) pos.array[i] = c[k * 6 + i];
      pos.needsUpdate = true;
      this.closest.geometry.computeBoundingSphere();
      this.closest.material.color.copy(clearanceColor(d, this.doc));
      this.shells.position.set(c[k * 6], c[k * 6 + 1], c[k * 6 + 2]);
    }
    const tk = a.t.values[k];
    for (const m of this.markers.children) m.visible = m.userData.t <= tk + 1e-12;
    this.scene.updateMatrixWorld(true);
  }

  /// World frames of the robot's links now: name → 16 numbers, column-major.
  linkFrames() {
    this.scene.updateMatrixWorld(true);
    const out = {};
    for (const [name, link] of Object.entries(this.robot.links)) out[linkName(link) || name] = link.matrixWorld.toArray();
    return out;
  }
}

function initialCamera(camera, views) {
  const box = new THREE.Box3();
  for (const v of views) {
    v.scene.updateMatrixWorld(true);
    box.expandByObject(v.root);
    box.expandByObject(v.obstacles.group);
  }
  if (box.isEmpty()) box.set(new THREE.Vector3(-0.5, -0.5, 0), new THREE.Vector3(0.5, 0.5, 1));
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  const direction = new THREE.Vector3(1.6, -1.25, 0.9).normalize();
  const distance = (Math.max(size, 0.4) / (2 * Math.tan((camera.fov * Math.PI) / 360))) * 0.8;
  camera.position.copy(centre).addScaledVector(direction, distance);
  camera.near = distance / 200;
  camera.far = distance * 20;
  camera.lookAt(centre);
  camera.updateProjectionMatrix();
  return centre;
}

// The colour [r, g, b] the last render left at page pixel (x, y) (the renderer keeps its drawing
// buffer for this and for screenshots).
function readPixels(renderer, x, y) {
  const rect = renderer.domElement.getBoundingClientRect();
  const ratio = renderer.getPixelRatio();
  const px = Math.floor((x - rect.left) * ratio);
  const py = Math.floor((rect.bottom - y) * ratio);  // WebGL rows start at the bottom
  const gl = renderer.getContext();
  const out = new Uint8Array(4);
  if (px < 0 || py < 0 || px >= gl.drawingBufferWidth || py >= gl.drawingBufferHeight) return null;
  gl.readPixels(px, py, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, out);
  return [out[0], out[1], out[2]];
}

async function main() {
  const style = document.createElement('style');
  style.textContent = kStyle;
  document.head.appendChild(style);
  const element = document.getElementById('nullspace-replay');
  const api = { ready: false, error: null };
  window.nullspaceReplay = api;
  try {
    const doc = readReplay(JSON.parse(element.textContent));
    const ui = buildUi(document.body, doc);
    const meshLoader = makeMeshLoader(doc, ui.notice);
    const views = doc.runs.map((run) => new RunView(doc, run, meshLoader));

    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setScissorTest(true);
    ui.stage.appendChild(renderer.domElement);
    const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
    camera.up.set(0, 0, 1);
    const controls = new OrbitControls(camera, renderer.domElement);
    const duration = Math.max(...doc.runs.map((r) => r.arrays.t.values[r.count - 1]));
    let t = 0;
    let playing = false;
    let speed = 1;

    // One view per run: in a row up to three, else on a grid; the same camera for all.
    const viewports = () => {
      const w = ui.stage.clientWidth;
      const h = ui.stage.clientHeight;
      const n = views.length;
      const cols = n <= 3 ? n : Math.ceil(Math.sqrt(n));
      const rows = Math.ceil(n / cols);
      return views.map((_, i) => {
        const c = i % cols;
        const r = Math.floor(i / cols);
        const x = Math.floor((c * w) / cols);
        const y = Math.floor((r * h) / rows);
        return { x, y, w: Math.floor(((c + 1) * w) / cols) - x, h: Math.floor(((r + 1) * h) / rows) - y };
      });
    };
    const render = () => {
      const w = ui.stage.clientWidth;
      const h = ui.stage.clientHeight;
      renderer.setSize(w, h, false);
      renderer.domElement.style.width = `${w}px`;
      renderer.domElement.style.height = `${h}px`;
      const vps = viewports();
      camera.aspect = vps[0].w / Math.max(vps[0].h, 1);
      camera.updateProjectionMatrix();
      ui.placeLabels(vps);
      views.forEach((v, i) => {
        const p = vps[i];
        renderer.setViewport(p.x, h - p.y - p.h, p.w, p.h);
        renderer.setScissor(p.x, h - p.y - p.h, p.w, p.h);
        renderer.render(v.scene, camera);
      });
    };
    const seek = (time) => {
      t = Math.min(Math.max(time, 0), duration);
      for (const v of views) v.show(t);
      ui.update(t, views.map((v) => v.index));
      render();
    };

    const centre = initialCamera(camera, views);
    controls.target.copy(centre);
    controls.update();
    controls.addEventListener('change', render);
    window.addEventListener('resize', render);

    ui.onSeek = seek;
    ui.onPlay = (p) => {
      playing = p === undefined ? !playing : p;
      if (playing && t >= duration) seek(0);
      ui.setPlaying(playing);
    };
    ui.onSpeed = (s) => {
      speed = s;
    };
    ui.onShells = (on) => {
      for (const v of views) v.shells.visible = on;
      render();
    };
    let last = null;
    const frame = (now) => {
      if (playing && last !== null) {
        const next = t + ((now - last) / 1000) * speed;
        seek(next);
        if (next >= duration) {
          playing = false;
          ui.setPlaying(false);
        }
      }
      last = now;
      requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);

    // Waits for meshes loaded from files (embedded ones load at once).
    await new Promise((resolve) => {
      const poll = () => (views.every((v) => v.pending === 0) ? resolve() : setTimeout(poll, 20));
      poll();
    });
    for (const v of views) {
      v.styleRobot();
      v.robot.updateMatrixWorld(true);
    }
    seek(0);

    // For tests and other tools: seek, read the link frames and obstacle positions shown, and
    // project a world point to page pixels.
    Object.assign(api, {
      duration,
      runs: doc.runs.map((r) => r.label),
      seek: (time) => {
        seek(time);
        return views.map((v) => v.index);
      },
      time: () => t,
      sampleIndex: (run = 0) => views[run].index,
      linkFrames: (run = 0) => views[run].linkFrames(),
      obstaclePositions: (run = 0) => {
        const out = {};
        views[run].obstacles.meshes.forEach((m, i) => {
          out[doc.obstacles[i].name] = m.position.toArray();
        });
        return out;
      },
      project: (run, point) => {
        const p = new THREE.Vector3(...point).project(camera);
        const vp = viewports()[run];
        const rect = renderer.domElement.getBoundingClientRect();
        return [rect.left + vp.x + ((p.x + 1) / 2) * vp.w, rect.top + vp.y + ((1 - p.y) / 2) * vp.h];
      },
      setPlaying: (p) => ui.onPlay(p),
      // The colour [r, g, b] of the 3-D view at page pixel (x, y), as drawn last.
      pixel: (x, y) => readPixels(renderer, x, y),
      // The view's colours on a cols × rows grid of points (row-major, [r, g, b] each).
      grid: (cols, rows) => {
        const rect = renderer.domElement.getBoundingClientRect();
        const out = [];
        for (let j = 0; j < rows; ++j)
          for (let i = 0; i < cols; ++i)
            out.push(readPixels(renderer, rect.left + ((i + 0.5) * rect.width) / cols, rect.top + ((j + 0.5) * rect.height) / rows));
        return out;
      },
      setRobotVisible: (on) => {
        for (const v of views) v.root.visible = on;
        render();
      },
      ready: true,
    });
  } catch (err) {
    api.error = String(err && err.message ? err.message : err);
    const box = document.createElement('pre');
    box.className = 'ns-error';
    box.textContent = `This replay could not be shown: ${api.error}`;
    document.body.appendChild(box);
    throw err;
  }
}

main();
