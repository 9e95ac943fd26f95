// forces_view.js - the paper's force interface in 3-D: each local force an arrow from its
// origin along its direction, its length the magnitude at a scale the legend shows; the
// origin's range as a box (a segment when it varies along one axis), the magnitude's range
// as a ghost arrow; the selected force's gizmo (move the origin, turn the direction) and
// placing an origin by clicking the object's surface.
import * as THREE from '/vendor/three.module.js';
import { TransformControls } from '/vendor/addons/controls/TransformControls.js';
import { C } from './colors.js';
import { S } from './strings.js';
import { store, subscribe, currentDoc, fieldOf } from './store.js';
import { setField } from './actions.js';
import { unlit } from './unlit.js';

export function forceScale(doc) {
  let max = 0;
  for (const f of doc.forces || []) {
    const m = fieldOf(f, 'force_magnitude').value[0];
    const hi = fieldOf(f, 'force_magnitude_constraints').value;
    for (const v of [m, hi[0], hi[1]]) if (v !== null && Number.isFinite(v)) max = Math.max(max, Math.abs(v));
  }
  const r = doc.physics.sphere_radius || 1;
  return max > 0 ? (0.5 * r) / max : 1; // metres per newton
}

export class ForcesView {
  constructor(view) {
    this.view = view;
    this.group = new THREE.Group();
    view.root.add(this.group);
    this.legend = document.createElement('div');
    this.legend.className = 'legend';
    view.container.appendChild(this.legend);
    this.handle = new THREE.Object3D();
    view.root.add(this.handle);
    this.gizmo = null; // made when first shown (it is many meshes and programs: not for the first frame)
    this.key = null;
    subscribe((what) => { if (['doc', 'view', 'selection', 'current', 'gizmo'].includes(what)) this.sync(); });
    view.renderer.domElement.addEventListener('pointerdown', (e) => this.pointerDown(e));
    view.renderer.domElement.addEventListener('pointerup', (e) => this.pointerUp(e));
  }

  makeGizmo() {
    const view = this.view;
    this.gizmo = new TransformControls(view.camera, view.renderer.domElement);
    this.gizmo.setSize(0.8);
    this.gizmo.addEventListener('change', () => view.requestRender());
    this.gizmo.addEventListener('dragging-changed', (e) => {
      view.controls.enabled = !e.value && store.view.preset !== 'viewpoint';
      if (!e.value) this.commit();
    });
    view.scene.add(this.gizmo.getHelper());
  }

  selected() {
    const doc = currentDoc();
    return doc?.forces?.find((f) => f.name === store.selection.force) || null;
  }

  sync() {
    const doc = currentDoc();
    if (!doc || !doc.physics) return;
    const key = JSON.stringify([doc.revision, store.current, store.view.forces, store.view.controls, store.view.thresholds,
      store.selection.force,
      store.gizmo]);
    if (key === this.key) return;
    this.key = key;
    this.group.clear();
    const scale = forceScale(doc);
    const r = doc.physics.sphere_radius || 1;
    this.legend.textContent = [store.view.forces || store.view.controls ? S.forces.scale((1 / scale).toPrecision(3)) : '',
      store.view.controls ? S.view.reachLegend : '', store.view.thresholds ? S.view.thresholdLegend : '', S.view.axesLegend]
      .filter(Boolean).join('\n');
    if (store.view.forces) for (const f of doc.forces) this.group.add(forceObject(f, scale, r, f.name === store.selection.force));
    // The controls' reach: each force a control moves, as it acts with the control at either
    // end of its range (the server computes it through the runtime's mappings).
    if (store.view.controls) {
      for (const c of doc.controls || []) {
        for (const m of c.reach || []) {
          const v = new THREE.Vector3(...m.vector);
          const len = Math.max(v.length() * scale, r * 0.02);
          if (v.lengthSq() === 0) v.set(1, 0, 0);
          const a = new THREE.ArrowHelper(v.normalize(), new THREE.Vector3(...m.origin), len,
            m.end === 'upper' ? C.reachUpper : C.reachLower, Math.min(len * 0.3, r * 0.08), Math.min(len * 0.15, r * 0.04));
          a.name = `reach:${c.name}:${m.force}:${m.end}`;
          for (const mm of [a.line.material, a.cone.material]) { mm.depthTest = false; mm.transparent = true; mm.opacity = 0.6; }
          a.renderOrder = 4;
          this.group.add(unlit(a));
        }
      }
    }
    const sel = this.selected();
    if (sel && (store.gizmo === 'move' || store.gizmo === 'rotate')) {
      const o = fieldOf(sel, 'force_origin').value, d = fieldOf(sel, 'force_direction').value;
      this.handle.position.set(...o);
      this.handle.quaternion.setFromUnitVectors(new THREE.Vector3(1, 0, 0), new THREE.Vector3(...d).normalize());
      if (!this.gizmo) this.makeGizmo();
      this.gizmo.setMode(store.gizmo === 'move' ? 'translate' : 'rotate');
      this.gizmo.attach(this.handle);
    } else if (this.gizmo) {
      this.gizmo.detach();
    }
    this.view.requestRender();
  }

  commit() {
    const sel = this.selected();
    if (!sel) return;
    if (store.gizmo === 'move') {
      setField('defforce', sel.name, 'force_origin', this.handle.position.toArray()).catch(() => this.sync());
    } else if (store.gizmo === 'rotate') {
      const d = new THREE.Vector3(1, 0, 0).applyQuaternion(this.handle.quaternion).normalize().toArray();
      setField('defforce', sel.name, 'force_direction', d.map((x) => Math.round(x * 1e6) / 1e6)).catch(() => this.sync());
    }
    this.key = null;
  }

  pointerDown(e) { this.down = [e.clientX, e.clientY]; }

  // A click (not a drag) on the object's surface in place mode puts the selected force's
  // origin where it hit.
  pointerUp(e) {
    if (store.gizmo !== 'place' || !this.down) return;
    if (Math.hypot(e.clientX - this.down[0], e.clientY - this.down[1]) > 4) return;
    const sel = this.selected();
    const hit = this.pick(e.clientX, e.clientY);
    if (sel && hit) setField('defforce', sel.name, 'force_origin', hit.point.toArray());
  }

  // The first surface point of the object under a pixel of the window, or null.
  pick(clientX, clientY) {
    const rect = this.view.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.view.camera);
    const mesh = this.view.root.getObjectByName('object');
    if (!mesh) return null;
    const hits = ray.intersectObject(mesh, false);
    return hits.length ? hits[0] : null;
  }
}

function forceObject(f, scale, r, selected) {
  const g = new THREE.Group();
  g.name = `force:${f.name}`;
  const o = new THREE.Vector3(...fieldOf(f, 'force_origin').value);
  const d = new THREE.Vector3(...fieldOf(f, 'force_direction').value).normalize();
  const m = fieldOf(f, 'force_magnitude').value[0];
  const asleep = fieldOf(f, 'asleep').value === 'yes';
  const color = selected ? C.forceSelected : asleep ? C.forceAsleep : C.force;
  const arrow = (mag, col, opacity) => {
    const len = Math.max(Math.abs(mag) * scale, r * 0.02);
    const a = new THREE.ArrowHelper(mag < 0 ? d.clone().negate() : d, o, len, col, Math.min(len * 0.3, r * 0.08), Math.min(len * 0.15, r * 0.04));
    a.line.material.depthTest = false;
    a.cone.material.depthTest = false;
    if (opacity < 1) for (const mm of [a.line.material, a.cone.material]) { mm.transparent = true; mm.opacity = opacity; }
    a.renderOrder = 5;
    return unlit(a);
  };
  g.add(arrow(m, color, 1));
  const mc = fieldOf(f, 'force_magnitude_constraints').value;
  if (mc[1] !== null && Number.isFinite(mc[1]) && mc[1] !== m) g.add(arrow(mc[1], C.ghost, 0.3));
  if (mc[0] !== null && Number.isFinite(mc[0]) && mc[0] < 0 && mc[0] !== m) g.add(arrow(mc[0], C.ghost, 0.3));
  const lo = fieldOf(f, 'force_origin_low').value, hi = fieldOf(f, 'force_origin_high').value;
  if (lo.every((v) => v !== null) && hi.every((v) => v !== null) && lo.some((v, i) => v !== hi[i])) {
    const b = new THREE.Box3(new THREE.Vector3(...lo).min(new THREE.Vector3(...hi)), new THREE.Vector3(...hi).max(new THREE.Vector3(...lo)));
    const h = new THREE.Box3Helper(b, C.range);
    h.material.depthTest = false;
    h.renderOrder = 6;
    g.add(unlit(h));
  }
  return g;
}
