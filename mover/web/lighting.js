// lighting.js - the fixed-function lighting of IRIS GL and OpenGL 1.x (docs/mover.md, "How the
// page lights an object"), in a shader, so a pixel can be computed by hand:
//   colour = emission + lmodel ambient * material ambient
//          + sum over the lights on: attenuation * spot * (light ambient * material ambient
//              + max(N.L, 0) * light colour * material diffuse
//              + [N.L > 0] max(N.H, 0)^shininess * light colour * material specular)
// clamped to [0, 1], written as it is (no colour-space conversion, no tone mapping); alpha is
// the material's.  Evaluated per pixel in the object's frame.
import * as THREE from '/vendor/three.module.js';

export const MAX_LIGHTS = 8;

export const DEFAULT_MATERIAL = { emission: [0, 0, 0], ambient: [0.2, 0.2, 0.2], diffuse: [0.8, 0.8, 0.8],
  specular: [0, 0, 0], shininess: 0, alpha: 1 };
export const DEFAULT_LMODEL = { ambient: [0.2, 0.2, 0.2], local_viewer: false, two_side: false, attenuation: [1, 0, 0] };

const vertexShader = `
varying vec3 vPos;
varying vec3 vNormal;
void main() {
  vPos = position;
  vNormal = normal;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;

// The fragment shader of one shape of lighting: the lights on (each directional or at a point,
// a spot or not), the light model's local viewer and two sides, a texture or not.  The numbers
// (colours, positions, the material) are uniforms; the shape is the program's own, written out
// light by light, with no loop and no branch on a uniform: SwiftShader, which draws on the CPU
// here, runs every pixel through each branch of a loop over all MAX_LIGHTS lights, and the one
// program for every shape cost the jet 5 to 7 times the pixels of a plain shader (docs/mover.md,
// "Input latency").  Programs are shared by the materials of one shape: a file that switches on
// no light (the viewer's lamp, one directional light) draws with the program view3d.js warms up.
function fragmentShader(shape) {
  const n = shape.lights.length;
  let sum = '';
  shape.lights.forEach((light, i) => {
    sum += '  {\n';
    if (!light.positional) {
      sum += `    vec3 l = normalize(uLightPosition[${i}].xyz);\n    float att = 1.0;\n`;
    } else {
      sum += `    vec3 d = uLightPosition[${i}].xyz / uLightPosition[${i}].w - vPos;\n    float dist = length(d);\n` +
        '    vec3 l = d / max(dist, 1e-12);\n' +
        '    float att = 1.0 / (uAttenuation.x + uAttenuation.y * dist + uAttenuation.z * dist * dist);\n';
    }
    if (light.spot) {
      sum += `    float sd = dot(-l, normalize(uSpotDirection[${i}]));\n` +
        `    att *= sd < uSpotCosCutoff[${i}] ? 0.0 : pow(max(sd, 0.0), uSpotExponent[${i}]);\n`;
    }
    sum += '    float nl = dot(n, l);\n' +
      `    vec3 term = uLightAmbient[${i}] * uAmbient + max(nl, 0.0) * uLightColor[${i}] * uDiffuse;\n` +
      '    if (nl > 0.0) {\n      vec3 h = normalize(l + v);\n      float nh = max(dot(n, h), 0.0);\n' +
      `      term += (uShininess > 0.0 ? pow(nh, uShininess) : 1.0) * uLightColor[${i}] * uSpecular;\n    }\n` +
      '    c += att * term;\n  }\n';
  });
  const size = Math.max(n, 1);
  return `
uniform vec3 uEmission, uAmbient, uDiffuse, uSpecular;
uniform float uShininess, uAlpha;
uniform vec3 uSceneAmbient;
uniform vec3 uAttenuation;
uniform vec3 uLightColor[${size}];
uniform vec3 uLightAmbient[${size}];
uniform vec4 uLightPosition[${size}];
uniform vec3 uSpotDirection[${size}];
uniform float uSpotExponent[${size}];
uniform float uSpotCosCutoff[${size}];
uniform vec3 uEye;          // the camera, object frame
uniform vec3 uViewDir;      // toward the camera from far away (the infinite viewer), object frame
uniform sampler2D uTexture;
uniform vec3 uBoxMin, uBoxSize;
varying vec3 vPos;
varying vec3 vNormal;

vec2 boxUV(vec3 p, vec3 n) {
  vec3 a = abs(n);
  vec3 t = (p - uBoxMin) / max(uBoxSize, vec3(1e-9));
  if (a.x >= a.y && a.x >= a.z) return t.zy;
  if (a.y >= a.z) return t.xz;
  return t.xy;
}

void main() {
  vec3 n = normalize(vNormal);
${shape.twoSide ? '  if (!gl_FrontFacing) n = -n;\n' : ''}  vec3 c = uEmission + uSceneAmbient * uAmbient;
  vec3 v = ${shape.localViewer ? 'normalize(uEye - vPos)' : 'normalize(uViewDir)'};
${sum}  c = clamp(c, 0.0, 1.0);
${shape.textured ? '  c *= texture2D(uTexture, boxUV(vPos, n)).rgb;\n' : ''}  gl_FragColor = vec4(c, uAlpha);
}`;
}

const v3 = (a) => new THREE.Vector3(a[0], a[1], a[2]);

// Uniforms every lit material shares, set once a frame: the viewer in the object's frame.
export const sharedUniforms = {
  uEye: { value: new THREE.Vector3() },
  uViewDir: { value: new THREE.Vector3(0, 0, 1) },
  uBoxMin: { value: new THREE.Vector3() },
  uBoxSize: { value: new THREE.Vector3(1, 1, 1) },
};

// lights: the IR's lights (object frame) that are on; none: the viewer's lamp, a white
// directional light from the camera (docs/mover.md).
export function litMaterial(material, lmodel, lights, texture) {
  const m = material || DEFAULT_MATERIAL, lm = lmodel || DEFAULT_LMODEL;
  const lamp = lights.length === 0;
  // The viewer's lamp: one white directional light, its direction set each frame (updateLamp).
  const L = lamp ? [{ color: [1, 1, 1], ambient: [0, 0, 0], position: [0, 0, 1, 0], spot_direction: [0, 0, -1], spot_exponent: 0,
    spot_cutoff: Math.PI }] : lights.slice(0, MAX_LIGHTS);
  const spot = (l) => l.spot_cutoff < Math.PI - 1e-9;
  const shape = { lights: L.map((l) => ({ positional: l.position[3] !== 0, spot: spot(l) })), localViewer: !!lm.local_viewer,
    twoSide: !!lm.two_side, textured: !!texture };
  const arr = (f) => (L.length ? L.map(f) : [f(null)]);
  const uniforms = {
    ...sharedUniforms,
    uEmission: { value: v3(m.emission) }, uAmbient: { value: v3(m.ambient) }, uDiffuse: { value: v3(m.diffuse) },
    uSpecular: { value: v3(m.specular) }, uShininess: { value: m.shininess }, uAlpha: { value: m.alpha },
    uSceneAmbient: { value: v3(lm.ambient) }, uAttenuation: { value: v3(lm.attenuation) },
    uLightColor: { value: arr((l) => (l ? v3(l.color) : new THREE.Vector3())) },
    uLightAmbient: { value: arr((l) => (l ? v3(l.ambient) : new THREE.Vector3())) },
    uLightPosition: { value: arr((l) => (l ? new THREE.Vector4(...l.position) : new THREE.Vector4(0, 0, 1, 0))) },
    uSpotDirection: { value: arr((l) => (l ? v3(l.spot_direction) : new THREE.Vector3(0, 0, -1))) },
    uSpotExponent: { value: arr((l) => (l ? l.spot_exponent : 0)) },
    uSpotCosCutoff: { value: arr((l) => (l && spot(l) ? Math.cos(l.spot_cutoff) : -2)) },
    uTexture: { value: texture || null },
  };
  const mat = new THREE.ShaderMaterial({
    uniforms, vertexShader, fragmentShader: fragmentShader(shape), side: THREE.DoubleSide,
    transparent: m.alpha < 1, depthWrite: m.alpha >= 1,
  });
  mat.userData.lamp = lamp;
  return mat;
}

// The viewer's lamp follows the camera: its direction is uViewDir, set each frame.
export function updateLamp(mat) {
  if (mat.userData.lamp) mat.uniforms.uLightPosition.value[0].set(...sharedUniforms.uViewDir.value.toArray(), 0);
}
