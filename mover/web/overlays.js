// overlays.js - what helps the eye: ground grid and axes, bounding sphere and box, centre of
// mass, the viewpoint marker, polygon normals; each toggled from the view panel.
import * as THREE from '/vendor/three.module.js';
import { C } from './colors.js';
import { store, subscribe, currentDoc, currentGeometry, fieldOf } from './store.js';
import { polygonOfTriangle } from './frames.js';
import { unlit } from './unlit.js';

const MAX_NORMALS = 20000;

export class Overlays {
  constructor(view) {
    this.view = view;
    this.group = new THREE.Group();
    view.scene.add(this.group);
    this.key = null;
    subscribe((what) => { if (['doc', 'geometry', 'view', 'current'].includes(what)) this.sync(); });
  }

  sync() {
    const doc = currentDoc(), g = currentGeometry();
    if (!doc || !doc.physics) return;
    const v = store.view;
    const key = JSON.stringify([doc.revision, store.current, g?.revision, v]);
    if (key === this.key) return;
    this.key = key;
    this.group.clear();
    const p = doc.physics;
    const r = p.sphere_radius || 1;
    const center = new THREE.Vector3(...p.sphere_center);
    if (v.grid) {
      const size = Math.pow(10, Math.ceil(Math.log10(r * 4)));
      const grid = new THREE.GridHelper(size, 20, C.gridCenter, C.grid);
      grid.position.y = p.box_min[1];
      grid.name = 'grid';
      this.group.add(unlit(grid));
    }
    if (v.axes) {
      const axes = new THREE.AxesHelper(r * 0.6);
      axes.setColors(new THREE.Color(C.axisX), new THREE.Color(C.axisY), new THREE.Color(C.axisZ));
      axes.name = 'axes';
      this.group.add(unlit(axes));
    }
    if (v.sphere) {
      const s = new THREE.LineSegments(new THREE.WireframeGeometry(new THREE.SphereGeometry(r, 32, 16)),
        new THREE.LineBasicMaterial({ color: C.sphere }));
      s.position.copy(center);
      s.name = 'bounding-sphere';
      this.group.add(unlit(s));
    }
    if (v.box) {
      const b = new THREE.Box3(new THREE.Vector3(...p.box_min), new THREE.Vector3(...p.box_max));
      const h = new THREE.Box3Helper(b, C.box);
      h.name = 'bounding-box';
      this.group.add(unlit(h));
    }
    if (v.com) {
      const c = fieldOf(p, 'mass_center').value;
      const m = new THREE.Mesh(new THREE.SphereGeometry(r * 0.025, 16, 8),
        new THREE.MeshBasicMaterial({ color: C.com, depthTest: false }));
      m.position.set(...c);
      m.renderOrder = 10;
      m.name = 'center-of-mass';
      this.group.add(unlit(m));
    }
    if (v.viewpointMarker && v.preset !== 'viewpoint') {
      const vp = fieldOf(p, 'setviewpoint').value;
      const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(...vp), r * 0.15, C.viewpoint,
        r * 0.05, r * 0.03);
      a.name = 'viewpoint';
      this.group.add(unlit(a));
    }
    if (v.normals && g) this.group.add(normalLines(g, r * 0.04));
    this.view.requestRender();
  }
}

// A short line from each polygon's centre along its normal (the first MAX_NORMALS polygons).
function normalLines(g, len) {
  const n = Math.min(g.npoly, MAX_NORMALS);
  const pos = new Float32Array(n * 6);
  for (let i = 0; i < n; i++) {
    const t0 = g.polyFirst[i], t1 = g.polyFirst[i + 1];
    if (t1 === t0) continue;
    let x = 0, y = 0, z = 0, k = 0;
    for (let t = t0; t < t1; t++)
      for (let v = 0; v < 3; v++) { x += g.positions[9 * t + 3 * v]; y += g.positions[9 * t + 3 * v + 1]; z += g.positions[9 * t + 3 * v + 2]; k++; }
    x /= k; y /= k; z /= k;
    const nx = g.normals[9 * t0] / 32767, ny = g.normals[9 * t0 + 1] / 32767, nz = g.normals[9 * t0 + 2] / 32767;
    pos.set([x, y, z, x + nx * len, y + ny * len, z + nz * len], 6 * i);
  }
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  const l = new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ color: C.normals }));
  l.name = 'normals';
  return unlit(l);
}

export { polygonOfTriangle };
