// drive_view.js - the test drive in 3-D, drawn from the server's state frames: the driven
// object at its pose, the testbed objects, the shards of broken polygons and the bent ones as
// the runtime's geometry stands each frame, the forces as they act, the spring of a push; the
// cameras (orbit, chase, cockpit, a ground observer); and the mouse's drive tools (push with a
// spring at the grabbed point, explode at a clicked point).
import * as THREE from '/vendor/three.module.js';
import { C } from './colors.js';
import { store, subscribe, currentDoc, currentGeometry } from './store.js';
import { drive } from './actions.js';
import { forceScale } from './forces_view.js';
import { DEFAULT_MATERIAL } from './lighting.js';
import { unlit, setUnlitColor } from './unlit.js';

const q = new THREE.Quaternion(), p = new THREE.Vector3();
// While the drive plays, the view draws at most this many frames a second, but a frame that
// shows a new input (a key, the gamepad, a slider, a push) is drawn at the next animation frame:
// each drawn frame costs the browser a composite of the whole page (docs/mover.md, "Input
// latency"), and the CPU it takes is what the browser's network side waits for.
const PLAYING_FPS = 30;
// The display's frame period (60 a second; a longer one only makes the asks earlier than need
// be), and how long before the display frame a capped frame asks for its animation frame.
const DISPLAY_MS = 1000 / 60;
const ASK_BEFORE_MS = 4;

// Whether the drive has moved anything: the view then follows it.
export function driving() {
  const f = store.state;
  return !!f && (f.step > 0 || f.playing);
}

export class DriveView {
  constructor(view, objectView, forcesView) {
    this.view = view;
    this.objectView = objectView;
    this.forcesView = forcesView;
    this.world = new THREE.Group();        // world-frame things: shards, testbed, the push's arrow
    view.scene.add(this.world);
    this.live = new THREE.Group();         // the forces as they act, in the object's frame
    view.root.add(this.live);
    this.bent = null;                      // the driven object's bent polygons, as fans
    this.original = null;                  // its positions before any polygon broke or bent
    this.deformKey = '';
    this.instances = new Map();            // doc -> InstancedMesh of its testbed copies
    this.instanceKey = '';
    this.shards = new THREE.Mesh(new THREE.BufferGeometry(), new THREE.MeshLambertMaterial({ color: C.shard, side: THREE.DoubleSide }));
    this.shards.name = 'shards';
    this.shards.frustumCulled = false;
    this.shards.visible = false; // until there are shards: its program is linked when the drive first shows them
    this.world.add(this.shards);
    this.grabArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, C.grab);
    this.grabArrow.visible = false;
    this.grabArrow.name = 'grab';
    for (const m of [this.grabArrow.line.material, this.grabArrow.cone.material]) m.depthTest = false;
    // The helpers draw with the page's one unlit program (unlit.js), compiled before the first
    // frame, not with three.js's own, which would be compiled when the drive first shows them.
    unlit(this.grabArrow);
    this.grabArrow.renderOrder = 20;
    this.world.add(this.grabArrow);
    // The testbed's and the shards' lamp (the designed object has its own lighting).
    this.world.add(new THREE.AmbientLight(0xffffff, 0.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.0);
    sun.position.set(1, 2, 1.5);
    this.world.add(sun);
    this.ground = new THREE.GridHelper(20000, 200, C.gridCenter, C.grid);
    this.ground.name = 'world-grid';
    unlit(this.ground);
    this.ground.visible = false;
    this.world.add(this.ground);
    // The DIS ghosts (offc mover --dis): a translucent box of each remote entity's size, its
    // edges, and its marking as a label above it, kept by entity ID.
    this.ghostGroup = new THREE.Group();
    this.ghostGroup.name = 'ghosts';
    this.world.add(this.ghostGroup);
    this.ghostMeshes = new Map();
    this.observer = null;
    this.grabbing = false;
    this.raycaster = new THREE.Raycaster();
    subscribe((what) => {
      if (what === 'state') this.frame();
      if (what === 'drive') { this.observer = null; this.instanceKey = ''; this.frame(); }
      if (what === 'geometry') { this.original = null; this.instanceKey = ''; }
    });
    const el = view.renderer.domElement;
    el.addEventListener('pointerdown', (e) => this.pointerDown(e));
    el.addEventListener('pointermove', (e) => this.pointerMove(e));
    el.addEventListener('pointerup', (e) => this.pointerUp(e));
    view.beforeRender.push(() => { this.interpolate(); this.camera(); });
    this.lastDrawn = 0;
    this.drawnInput = 0;
    this.timer = 0;
    this.moving = false;
    // After the frame is drawn: the next one of an unfinished move, no sooner than the cap.
    view.onRender.push(() => { this.lastDrawn = performance.now(); if (this.moving) this.draw(false); });
  }

  // A frame of the drive wanted: at the next animation frame when it shows a new input or the
  // drive is not playing, else no sooner than 1/PLAYING_FPS after the last one drawn.
  draw(urgent) {
    const now = performance.now();
    let wait = this.lastDrawn + 1000 / PLAYING_FPS - 4 - now;
    // The animation frame is asked for shortly before the display frame it is drawn in, not up
    // to a display frame before it: while one is asked for, a key event makes Chrome hold the
    // stream until it has run (docs/mover.md, "Input latency").
    const t0 = this.view.frameTime;
    if (wait > 0 && t0 > 0) {
      const due = t0 + Math.ceil((now + wait - t0) / DISPLAY_MS) * DISPLAY_MS;
      wait = due - ASK_BEFORE_MS - now;
    }
    if (urgent || wait <= 0 || !store.state?.playing) {
      clearTimeout(this.timer);
      this.timer = 0;
      this.view.requestRender();
    } else if (!this.timer) {
      this.timer = setTimeout(() => { this.timer = 0; this.view.requestRender(); }, wait);
    }
  }

  // The driven object's pose from the frame (its origin and orientation in the world).
  pose(f, i) {
    const k = 7 * i, a = f.poses;
    return { position: new THREE.Vector3(a[k], a[k + 1], a[k + 2]), quaternion: new THREE.Quaternion(a[k + 4], a[k + 5], a[k + 6], a[k + 3]) };
  }

  frame() {
    const f = store.state, d = store.drive;
    if (!f || !d || f.revision !== (d.revision >>> 0)) return;
    const doc = currentDoc();
    const root = this.view.root;
    const drivenHere = d.doc === store.current;
    this.view.setPlaying(f.playing);
    if (drivenHere && f.nobjects > 0) {
      const { position, quaternion } = this.pose(f, 0);
      this.moveTo(position, quaternion, f.playing);
    } else {
      this.from = null;
      root.position.set(0, 0, 0);
      root.quaternion.identity();
    }
    root.updateMatrixWorld(true);
    const on = driving() && drivenHere;
    this.forcesView.group.visible = !on;
    this.ground.visible = on && store.view.grid;
    this.liveForces(on ? f.detail.find((x) => x.index === 0) : null, doc);
    this.testbed(f, d);
    this.ghosts(f);
    this.shardMesh(f);
    this.deform(f, drivenHere);
    const det = f.detail.find((x) => x.index === 0);
    if (det?.grab) {
      const a = new THREE.Vector3(...det.grab.point), b = new THREE.Vector3(...det.grab.target);
      const v = b.clone().sub(a), len = v.length();
      this.grabArrow.visible = len > 1e-9;
      if (len > 1e-9) {
        this.grabArrow.position.copy(a);
        this.grabArrow.setDirection(v.normalize());
        const r = doc?.physics?.sphere_radius || 1;
        this.grabArrow.setLength(len, Math.min(len * 0.3, r * 0.1), Math.min(len * 0.15, r * 0.05));
      }
    } else {
      this.grabArrow.visible = false;
    }
    const input = f.inputId !== this.drawnInput;
    this.drawnInput = f.inputId;
    this.draw(input);
  }

  // The forces as they act now (after their mappings and constraints), at the legend's scale;
  // the arrows are kept and moved, not made again, at every frame.
  liveForces(det, doc) {
    const arrows = this.live.children;
    if (!det || !doc?.physics || !store.view.forces) { for (const a of arrows) a.visible = false; return; }
    const scale = forceScale(doc), r = doc.physics.sphere_radius || 1;
    while (arrows.length < det.forces.length) {
      const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, C.force);
      for (const m of [a.line.material, a.cone.material]) m.depthTest = false;
      a.renderOrder = 5;
      this.live.add(unlit(a));
    }
    arrows.forEach((a, i) => {
      const x = det.forces[i];
      const v = x ? new THREE.Vector3(...x.vector) : null;
      const len = v ? v.length() * scale : 0;
      a.visible = len > r * 1e-3;
      if (!a.visible) return;
      a.position.set(...x.origin);
      a.setDirection(v.normalize());
      a.setLength(len, Math.min(len * 0.3, r * 0.1), Math.min(len * 0.15, r * 0.05));
      setUnlitColor(a, x.asleep ? C.forceAsleep : x.atLimit ? C.forceLimit : C.force);
    });
  }

  // The testbed objects: one instanced mesh per document, at the frame's poses, in the diffuse
  // colour of their first material under a plain lamp.
  testbed(f, d) {
    const docs = d.object_docs || [];
    const key = `${d.revision}:${docs.length}:${store.geometry.map((g) => g?.revision).join(',')}`;
    if (key !== this.instanceKey) {
      this.instanceKey = key;
      for (const m of this.instances.values()) this.world.remove(m);
      this.instances.clear();
      const counts = new Map();
      docs.forEach((doc, i) => { if (i > 0) counts.set(doc, (counts.get(doc) || 0) + 1); });
      for (const [doc, n] of counts) {
        const g = store.geometry[doc], dd = store.docs[doc];
        if (!g || !dd) continue;
        const geo = new THREE.BufferGeometry();
        geo.setAttribute('position', new THREE.BufferAttribute(g.positions, 3));
        geo.setAttribute('normal', new THREE.BufferAttribute(g.normals, 3, true));
        const mat = dd.materials?.[g.runs[0]?.material] || DEFAULT_MATERIAL;
        const mesh = new THREE.InstancedMesh(geo, new THREE.MeshLambertMaterial({ color: new THREE.Color(...mat.diffuse), side: THREE.DoubleSide }), n);
        mesh.name = `testbed:${doc}`;
        mesh.frustumCulled = false;
        mesh.userData.objects = docs.map((x, i) => (i > 0 && x === doc ? i : -1)).filter((i) => i >= 0);
        this.instances.set(doc, mesh);
        this.world.add(mesh);
      }
    }
    const m4 = new THREE.Matrix4(), one = new THREE.Vector3(1, 1, 1);
    for (const mesh of this.instances.values()) {
      mesh.userData.objects.forEach((obj, k) => {
        if (obj >= f.nobjects) return;
        const { position, quaternion } = this.pose(f, obj);
        mesh.setMatrixAt(k, m4.compose(position, quaternion, one));
      });
      mesh.instanceMatrix.needsUpdate = true;
    }
  }

  // The remote entities of a DIS exercise: boxes of their extents at their dead-reckoned poses,
  // coloured by force, labelled with their marking (docs/mover.md, "In a DIS exercise").
  ghosts(f) {
    const seen = new Set();
    for (const g of f.ghosts || []) {
      const key = g.id.join(':');
      seen.add(key);
      let e = this.ghostMeshes.get(key);
      const size = g.extent.map((x) => (x > 0 ? x : 1));
      const sizeKey = size.join(',') + ':' + g.force + ':' + g.marking;
      if (!e || e.sizeKey !== sizeKey) {
        if (e) this.ghostGroup.remove(e.group);
        const color = C.disForce[g.force] ?? C.disForce[0];
        const group = new THREE.Group();
        group.name = `ghost:${key}`;
        const geo = new THREE.BoxGeometry(...size);
        const box = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ color, transparent: true, opacity: 0.45, side: THREE.DoubleSide }));
        box.name = 'ghost-box';
        const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geo), new THREE.LineBasicMaterial({ color }));
        edges.name = 'ghost-edges';
        group.add(box, edges);
        const canvas = document.createElement('canvas');
        canvas.width = 256; canvas.height = 64;
        const ctx = canvas.getContext('2d');
        ctx.font = 'bold 40px sans-serif';
        ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
        ctx.fillStyle = '#' + color.toString(16).padStart(6, '0');
        ctx.fillText(g.marking || key, 128, 32);
        const label = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false, transparent: true }));
        label.name = 'ghost-label';
        label.userData.text = g.marking || key;
        const h = Math.max(...size) * 0.25;
        label.scale.set(4 * h, h, 1);
        label.renderOrder = 10;
        this.ghostGroup.add(group, label);
        e = { group, label, sizeKey, size, marking: g.marking };
        this.ghostMeshes.set(key, e);
      }
      e.group.position.set(...g.position);
      e.group.quaternion.set(g.quaternion[1], g.quaternion[2], g.quaternion[3], g.quaternion[0]);
      e.label.position.set(g.position[0], g.position[1] + 0.5 * e.size[1] + e.label.scale.y, g.position[2]);
    }
    for (const [key, e] of this.ghostMeshes) {
      if (seen.has(key)) continue;
      this.ghostGroup.remove(e.group, e.label);
      this.ghostMeshes.delete(key);
    }
  }

  // What the ghosts look like now (for the tests): marking, entity, where, how big.
  ghostsDrawn() {
    return [...this.ghostMeshes.entries()].map(([key, e]) => ({ id: key, marking: e.marking, label: e.label.userData.text,
      visible: e.group.visible && this.ghostGroup.visible, position: e.group.position.toArray(), size: e.size }));
  }

  // The shards: world-frame triangles, as the runtime has them.
  shardMesh(f) {
    const n = f.shards.length / 9;
    const geo = this.shards.geometry;
    if (!n) { this.shards.visible = false; return; }
    const pos = geo.getAttribute('position');
    if (!pos || pos.array.length !== f.shards.length) {
      geo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(f.shards), 3));
    } else {
      pos.array.set(f.shards);
      pos.needsUpdate = true;
    }
    geo.computeVertexNormals();
    geo.computeBoundingSphere();
    this.shards.visible = true;
  }

  // The driven object's broken polygons vanish, its bent ones are drawn as the fan round their
  // moving point (the runtime's npsoff_geometry, as the frame carries it).
  deform(f, drivenHere) {
    const mesh = this.objectView.mesh, g = currentGeometry();
    const entries = drivenHere ? f.deform.filter((x) => x.object === 0) : [];
    const key = JSON.stringify(entries);
    if (!mesh || !g || key === this.deformKey) return;
    this.deformKey = key;
    const pos = mesh.geometry.getAttribute('position');
    if (!this.original || this.original.length !== pos.array.length) this.original = pos.array.slice();
    pos.array.set(this.original);
    if (this.bent) { this.view.root.remove(this.bent); this.bent.geometry.dispose(); this.bent = null; }
    const fans = [];
    for (const e of entries) {
      const t0 = g.polyFirst[e.polygon], t1 = g.polyFirst[e.polygon + 1];
      // The polygon's corners from its fan: c0, c1, then each triangle's third corner.
      const corners = [];
      for (let t = t0; t < t1; t++) {
        if (t === t0) corners.push(this.original.slice(9 * t, 9 * t + 3), this.original.slice(9 * t + 3, 9 * t + 6));
        corners.push(this.original.slice(9 * t + 6, 9 * t + 9));
      }
      for (let t = t0; t < t1; t++) pos.array.fill(0, 9 * t, 9 * t + 9); // hidden: no area
      if (e.state === 1)
        for (let i = 0; i < corners.length; i++) fans.push(...e.point, ...corners[i], ...corners[(i + 1) % corners.length]);
    }
    pos.needsUpdate = true;
    if (fans.length) {
      const geo = new THREE.BufferGeometry();
      geo.setAttribute('position', new THREE.BufferAttribute(new Float32Array(fans), 3));
      geo.computeVertexNormals();
      const mat = currentDoc()?.materials?.[g.runs[0]?.material] || DEFAULT_MATERIAL;
      this.bent = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ color: new THREE.Color(...mat.diffuse), side: THREE.DoubleSide }));
      this.bent.name = 'bent';
      this.view.root.add(this.bent);
    }
  }

  // The driven object's pose from a frame.  Playing, the view moves it from where it is drawn to
  // the frame's pose over the time between the last two frames (at most 0.1 s), so that frames
  // fewer than the display's own still move it smoothly; paused, stepped, sought, it is put
  // there at once.  The HUD, the plots and the exports show the frames' own states.
  moveTo(position, quaternion, playing) {
    const root = this.view.root, now = performance.now();
    if (playing && this.lastArrival !== undefined && now - this.lastArrival < 250) {
      this.interval = Math.min(100, Math.max(1, now - this.lastArrival));
      this.from = { position: root.position.clone(), quaternion: root.quaternion.clone() };
      this.to = { position, quaternion };
    } else {
      this.from = null;
      root.position.copy(position);
      root.quaternion.copy(quaternion);
    }
    this.lastArrival = now;
  }

  interpolate() {
    this.moving = false;
    if (!this.from) return;
    const root = this.view.root;
    const a = Math.min(1, (performance.now() - this.lastArrival) / this.interval);
    root.position.lerpVectors(this.from.position, this.to.position, a);
    root.quaternion.slerpQuaternions(this.from.quaternion, this.to.quaternion, a);
    root.updateMatrixWorld(true);
    this.moving = a < 1;
    if (!this.moving) this.from = null;
  }

  // ---- the cameras ----

  camera() {
    const mode = store.driveView.camera, doc = currentDoc();
    this.view.cockpit = mode === 'cockpit' && driving();
    const ctl = this.view.controls;
    if (!doc?.physics || !driving() || mode === 'orbit') {
      // Back in orbit from another camera: where the orbit camera was about the object, not
      // where the other one left it.
      if (this.orbitFrom && doc?.physics) {
        const center = new THREE.Vector3(...doc.physics.sphere_center).applyMatrix4(this.view.root.matrixWorld);
        ctl.target.copy(center);
        this.view.camera.position.copy(center).add(this.orbitFrom.offset);
        this.view.camera.up.set(0, 1, 0);
        this.view.camera.near = this.orbitFrom.near;
        this.view.camera.updateProjectionMatrix();
        ctl.update();
        this.orbitFrom = null;
      }
      if (driving() && mode === 'orbit') this.follow();
      return;
    }
    if (!this.orbitFrom) this.orbitFrom = { offset: this.view.camera.position.clone().sub(ctl.target), near: this.view.camera.near };
    const cam = this.view.camera, root = this.view.root, r = doc.physics.sphere_radius || 1;
    this.view.controls.enabled = false;
    const center = new THREE.Vector3(...doc.physics.sphere_center).applyMatrix4(root.matrixWorld);
    if (mode === 'cockpit') {
      const vp = doc.physics.fields.find((x) => x.field === 'setviewpoint')?.value || [0, 0, 0];
      cam.position.copy(new THREE.Vector3(...vp).applyMatrix4(root.matrixWorld));
      cam.up.copy(new THREE.Vector3(0, 1, 0).applyQuaternion(root.quaternion));
      cam.lookAt(cam.position.clone().add(new THREE.Vector3(1, 0, 0).applyQuaternion(root.quaternion)));
      cam.near = Math.min(0.01, r / 1000);
    } else if (mode === 'chase') {
      // Behind and above, along the object's own axes, looking at it.
      const off = new THREE.Vector3(-3 * r, 1.0 * r, 0).applyQuaternion(root.quaternion);
      cam.position.copy(center).add(off);
      cam.up.set(0, 1, 0);
      cam.lookAt(center);
      cam.near = r / 100;
    } else if (mode === 'ground') {
      // A fixed observer on the ground beside where the drive began, turning to follow.
      if (!this.observer) {
        const pmin = doc.physics.box_min[1];
        this.observer = new THREE.Vector3(center.x + 4 * r, Math.min(center.y, pmin) + 0.1 * r, center.z + 8 * r);
      }
      cam.position.copy(this.observer);
      cam.up.set(0, 1, 0);
      cam.lookAt(center);
      cam.near = r / 100;
    }
    cam.far = 1e6;
    cam.updateProjectionMatrix();
  }

  // Orbit about the object as it moves: the target and the camera go with it.
  follow() {
    const doc = currentDoc(), root = this.view.root;
    const center = new THREE.Vector3(...doc.physics.sphere_center).applyMatrix4(root.matrixWorld);
    const ctl = this.view.controls;
    const delta = center.clone().sub(ctl.target);
    if (delta.lengthSq() === 0) return;
    ctl.target.add(delta);
    this.view.camera.position.add(delta);
    this.view.camera.far = Math.max(this.view.camera.far, 1e5);
    this.view.camera.updateProjectionMatrix();
    // Called while the frame is drawn: the controls' "change" would ask for another frame at
    // once (the view drew at every display frame while the drive played, whatever the cap).
    const asked = this.view.needsRender;
    ctl.update();
    this.view.needsRender = asked;
  }

  // ---- the mouse's tools ----

  ray(e) {
    const rect = this.view.renderer.domElement.getBoundingClientRect();
    const v = new THREE.Vector2(((e.clientX - rect.left) / rect.width) * 2 - 1, -((e.clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(v, this.view.camera);
    return this.raycaster;
  }

  pointerDown(e) {
    const tool = store.driveView.tool;
    if (tool === 'none' || !store.drive || e.button !== 0) return;
    const ray = this.ray(e);
    const mesh = this.objectView.mesh;
    if (tool === 'push') {
      const hit = mesh ? ray.intersectObject(mesh, false)[0] : null;
      if (!hit) return;
      this.grabbing = true;
      this.view.controls.enabled = false;
      // The plane the target moves in: through the grabbed point, facing the camera.
      this.plane = new THREE.Plane().setFromNormalAndCoplanarPoint(this.view.camera.getWorldDirection(new THREE.Vector3()).negate(), hit.point);
      const local = this.view.root.worldToLocal(hit.point.clone());
      drive.grab(0, local.toArray(), hit.point.toArray()).catch(() => {});
      e.preventDefault();
    } else if (tool === 'explode') {
      const targets = [mesh, ...this.instances.values(), this.shards].filter(Boolean);
      const first = ray.intersectObjects(targets, false)[0];
      let hit = first?.point;
      // Off a surface by a twentieth of the object's radius, on the side it was clicked from, so
      // the blast blows it away from that side (docs/mover.md).
      if (first?.face) {
        const n = first.face.normal.clone().transformDirection(first.object.matrixWorld);
        if (n.dot(ray.ray.direction) > 0) n.negate();
        hit = hit.clone().addScaledVector(n, 0.05 * (currentDoc()?.physics?.sphere_radius || 1));
      }
      if (!hit) { // the ground plane at the bottom of the object where it began
        const y = currentDoc()?.physics?.box_min?.[1] ?? 0;
        hit = ray.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 1, 0), -y), new THREE.Vector3());
      }
      if (hit) drive.explode(hit.toArray(), store.driveView.explosion).then((m) => {
        store.lastExplosion = m.report;
      }).catch(() => {});
    }
  }

  pointerMove(e) {
    if (!this.grabbing) return;
    const at = this.ray(e).ray.intersectPlane(this.plane, new THREE.Vector3());
    if (at && (!this.lastDrag || performance.now() - this.lastDrag > 15)) {
      this.lastDrag = performance.now();
      drive.drag(0, at.toArray()).catch(() => {});
    }
  }

  pointerUp() {
    if (!this.grabbing) return;
    this.grabbing = false;
    this.view.controls.enabled = store.view.preset !== 'viewpoint';
    drive.release(0).catch(() => {});
  }
}
