// mover_programs.mjs - what one program fewer saves the first frame (docs/mover.md, "How fast it
// opens", tenth session): a page of its own, raw WebGL2, drawing what the jet's first frame
// draws in the states it draws them in (a lit object depth-tested and opaque, grid lines
// depth-tested and opaque, arrows blended over everything), warmed up on one pixel and
// flushed as view3d.js does, then drawn and read back 60 ms later; with two programs (the lit
// shader of the viewer's lamp and unlit.js's) in three states, or one (the lit shader with an
// unlit branch, as branch s10-jet's commit ab1f882 had it) in two.  The two take turns (ABBA);
// medians of the time to the pixels and of the GPU process's CPU per page, and the paired
// differences.   usage: node bench/mover_programs.mjs [RUNS]
import { mkdtempSync, readFileSync, readdirSync, rmSync } from 'node:fs';
import { tmpdir, loadavg } from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { CHROMIUM, CHROMIUM_ARGS } from '../tests/browser/lib.mjs';
// lighting.js's vertex shader and its lamp's fragment shader with ab1f882's unlit branch.
const vs = "precision highp float;\nuniform mat4 modelViewMatrix;\nuniform mat4 projectionMatrix;\nattribute vec3 position;\nattribute vec3 normal;\nattribute vec3 color;\nvarying vec3 vPos;\nvarying vec3 vNormal;\nvarying vec3 vColor;\nvoid main() {\n  vPos = position;\n  vNormal = normal;\n  vColor = color;\n  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);\n}";
const fs = "precision highp float;\nuniform float uUnlit;\nuniform vec3 uColor;\nuniform float uOpacity;\nuniform vec3 uEmission, uAmbient, uDiffuse, uSpecular;\nuniform float uShininess, uAlpha;\nuniform vec3 uSceneAmbient;\nuniform vec3 uAttenuation;\nuniform vec3 uLightColor[1];\nuniform vec3 uLightAmbient[1];\nuniform vec4 uLightPosition[1];\nuniform vec3 uSpotDirection[1];\nuniform float uSpotExponent[1];\nuniform float uSpotCosCutoff[1];\nuniform vec3 uEye;          // the camera, object frame\nuniform vec3 uViewDir;      // toward the camera from far away (the infinite viewer), object frame\nuniform sampler2D uTexture;\nuniform vec3 uBoxMin, uBoxSize;\nvarying vec3 vPos;\nvarying vec3 vNormal;\nvarying vec3 vColor;\n\nvec2 boxUV(vec3 p, vec3 n) {\n  vec3 a = abs(n);\n  vec3 t = (p - uBoxMin) / max(uBoxSize, vec3(1e-9));\n  if (a.x >= a.y && a.x >= a.z) return t.zy;\n  if (a.y >= a.z) return t.xz;\n  return t.xy;\n}\n\nvoid main() {\n  if (uUnlit > 0.5) {\n    gl_FragColor = vec4(uColor * vColor, uOpacity);\n    return;\n  }\n  vec3 n = normalize(vNormal);\n  vec3 c = uEmission + uSceneAmbient * uAmbient;\n  vec3 v = normalize(uViewDir);\n  {\n    vec3 l = normalize(uLightPosition[0].xyz);\n    float att = 1.0;\n    float nl = dot(n, l);\n    vec3 term = uLightAmbient[0] * uAmbient + max(nl, 0.0) * uLightColor[0] * uDiffuse;\n    if (nl > 0.0) {\n      vec3 h = normalize(l + v);\n      float nh = max(dot(n, h), 0.0);\n      term += (uShininess > 0.0 ? pow(nh, uShininess) : 1.0) * uLightColor[0] * uSpecular;\n    }\n    c += att * term;\n  }\n  c = clamp(c, 0.0, 1.0);\n  gl_FragColor = vec4(c, uAlpha);\n}";
const uvs = `precision highp float; uniform mat4 modelViewMatrix; uniform mat4 projectionMatrix; attribute vec3 position; attribute vec3 color; varying vec3 vColor;
void main() { vColor = color; gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0); }`;
const ufs = `precision highp float; uniform vec3 uColor; uniform float uOpacity; varying vec3 vColor; void main() { gl_FragColor = vec4(uColor * vColor, uOpacity); }`;
function pageFor(one) {
  return 'data:text/html,' + encodeURIComponent(`<!doctype html><body style="margin:0"><canvas id="c" width="940" height="549"></canvas><script>
const t0 = performance.now();
const gl = document.getElementById('c').getContext('webgl2', { antialias: false, preserveDrawingBuffer: true });
const sh = (t, s) => { const x = gl.createShader(t); gl.shaderSource(x, s); gl.compileShader(x); if (!gl.getShaderParameter(x, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(x)); return x; };
const prog = (v, f) => { const p = gl.createProgram(); gl.attachShader(p, sh(gl.VERTEX_SHADER, v)); gl.attachShader(p, sh(gl.FRAGMENT_SHADER, f));
  gl.bindAttribLocation(p, 0, 'position'); gl.linkProgram(p); if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p)); return p; };
const L = prog(${JSON.stringify(vs)}, ${JSON.stringify(fs)});
const U = ${one ? 'L' : `prog(${JSON.stringify(uvs)}, ${JSON.stringify(ufs)})`};
const I = new Float32Array([1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]);
const set = (p, unlit) => { gl.useProgram(p); const u = (n) => gl.getUniformLocation(p, n);
  gl.uniformMatrix4fv(u('modelViewMatrix'), false, I); gl.uniformMatrix4fv(u('projectionMatrix'), false, I);
  if (u('uUnlit')) gl.uniform1f(u('uUnlit'), unlit ? 1 : 0);
  if (u('uColor')) gl.uniform3f(u('uColor'), 0.5, 0.6, 0.7); if (u('uOpacity')) gl.uniform1f(u('uOpacity'), 1);
  if (!unlit) { gl.uniform3f(u('uDiffuse'), 0.8, 0.8, 0.8); gl.uniform3f(u('uAmbient'), 0.2, 0.2, 0.2); gl.uniform3f(u('uLightColor[0]'), 1, 1, 1);
    gl.uniform4f(u('uLightPosition[0]'), 0, 0, 1, 0); gl.uniform3f(u('uViewDir'), 0, 0, 1); gl.uniform3f(u('uSceneAmbient'), 0.2, 0.2, 0.2); } };
const buf = (data, loc, n, type = gl.FLOAT, norm = false) => { gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer()); gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
  gl.enableVertexAttribArray(loc); gl.vertexAttribPointer(loc, n, type, norm, 0, 0); };
// the object: 2000 triangles of a disc; grid: 42 lines; arrows: 40 triangles
const obj = gl.createVertexArray(); gl.bindVertexArray(obj);
const N = 2000, op = new Float32Array(N * 9), on = new Int16Array(N * 9);
for (let i = 0; i < N; i++) { const a = (2 * Math.PI * i) / N, b = (2 * Math.PI * (i + 1)) / N;
  op.set([0, 0, 0.1, 0.5 * Math.cos(a), 0.8 * Math.sin(a), 0.1, 0.5 * Math.cos(b), 0.8 * Math.sin(b), 0.1], 9 * i);
  on.set([0, 0, 32767, 20000, 0, 25000, 0, 20000, 25000], 9 * i); }
buf(op, 0, 3); buf(on, gl.getAttribLocation(L, 'normal'), 3, gl.SHORT, true);
const colL = gl.getAttribLocation(L, 'color'); if (colL >= 0) gl.vertexAttrib3f(colL, 1, 1, 1);
const lines = gl.createVertexArray(); gl.bindVertexArray(lines);
const gp = new Float32Array(84 * 3); for (let i = 0; i < 21; i++) { const x = -1 + i / 10;
  gp.set([x, -1, 0.5, x, 1, 0.5, -1, x, 0.5, 1, x, 0.5], 12 * i); }
buf(gp, 0, 3); const gc = new Float32Array(84 * 3).fill(0.7); buf(gc, gl.getAttribLocation(U, 'color'), 3);
const arr = gl.createVertexArray(); gl.bindVertexArray(arr);
const ap = new Float32Array(40 * 9); for (let i = 0; i < 40; i++) { const x = -0.9 + i * 0.045; ap.set([x, 0.5, 0, x + 0.04, 0.5, 0, x + 0.02, 0.7, 0], 9 * i); }
buf(ap, 0, 3); const colU = gl.getAttribLocation(U, 'color'); gl.vertexAttrib3f(colU, 1, 1, 1);
function frame() {
  gl.disable(gl.BLEND); gl.enable(gl.DEPTH_TEST); gl.depthMask(true);
  set(L, false); gl.bindVertexArray(obj); gl.drawArrays(gl.TRIANGLES, 0, N * 3);
  set(U, true); gl.bindVertexArray(lines); gl.drawArrays(gl.LINES, 0, 84);
  gl.enable(gl.BLEND); gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA); gl.disable(gl.DEPTH_TEST);
  gl.bindVertexArray(arr); gl.drawArrays(gl.TRIANGLES, 0, 120);
}
// warm-up on one pixel, flushed; then the frame 60 ms later (the page's own work meanwhile)
gl.enable(gl.SCISSOR_TEST); gl.scissor(0, 0, 1, 1); frame(); gl.disable(gl.SCISSOR_TEST); gl.flush();
const t1 = performance.now();
setTimeout(() => {
  gl.clearColor(0.1, 0.12, 0.15, 1); gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT); frame();
  const px = new Uint8Array(4); gl.readPixels(470, 274, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  window.done = { warm: t1 - t0, pixels: performance.now() - t0, px: Array.from(px) };
}, 60);
</script>`);
}
const TICK = 100;
function gpuCpu(profile) { let t = 0;
  for (const d of readdirSync('/proc')) { if (!/^\d+$/.test(d)) continue; let cmd; try { cmd = readFileSync(`/proc/${d}/cmdline`, 'utf8'); } catch { continue; }
    if (!cmd.includes(profile) || !cmd.includes('--type=gpu-process')) continue;
    const st = readFileSync(`/proc/${d}/stat`, 'utf8'); const f = st.slice(st.lastIndexOf(')') + 2).split(' '); t += (Number(f[11]) + Number(f[12])) / TICK; }
  return t * 1000; }
const profile = mkdtempSync(path.join(tmpdir(), 'offc-chromium-'));
const context = await chromium.launchPersistentContext(profile, { executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS, viewport: { width: 1280, height: 800 } });
const runs = Number(process.argv[2] || 15), res = { two: [], one: [] };
const l0 = loadavg()[0];
for (let i = 0; i < runs; i++) {
  const order = i % 2 ? ['one', 'two'] : ['two', 'one'];
  for (const k of order) {
    const page = await context.newPage(); const errs = []; page.on('pageerror', (e) => errs.push(e.message));
    await new Promise((r) => setTimeout(r, 300));
    const c0 = gpuCpu(profile), w0 = Date.now();
    await page.goto(pageFor(k === 'one'));
    await page.waitForFunction(() => window.done, null, { timeout: 60000 }).catch(() => {});
    const d = await page.evaluate(() => window.done);
    const c1 = gpuCpu(profile);
    if (errs.length || !d) throw new Error(errs.join('\n') || 'no result');
    res[k].push({ wall: Date.now() - w0, pixels: d.pixels, gpu: c1 - c0, px: d.px });
    await page.close(); await new Promise((r) => setTimeout(r, 1500));
  }
}
await context.close(); rmSync(profile, { recursive: true, force: true });
const med = (xs) => xs.slice().sort((a, b) => a - b)[Math.floor(xs.length / 2)];
console.log(`load ${l0.toFixed(1)} -> ${loadavg()[0].toFixed(1)}, ${runs} each, in turns`);
for (const k of ['two', 'one']) console.log(k, 'pixels', med(res[k].map((r) => r.pixels)).toFixed(0), 'gpu cpu', med(res[k].map((r) => r.gpu)).toFixed(0), 'px', res[k][0].px.join(','),
  'raw', res[k].map((r) => r.pixels.toFixed(0)).join(' '));
const d = res.one.map((r, i) => r.pixels - res.two[i].pixels), dg = res.one.map((r, i) => r.gpu - res.two[i].gpu);
console.log('one-two paired pixels', med(d).toFixed(0), 'gpu', med(dg).toFixed(0), 'one sooner in', d.filter((x) => x < 0).length);
