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

const fragmentShader = `
#define MAX_LIGHTS ${MAX_LIGHTS}
uniform vec3 uEmission, uAmbient, uDiffuse, uSpecular;
uniform float uShininess, uAlpha;
uniform vec3 uSceneAmbient;
uniform bool uLocalViewer, uTwoSide;
uniform vec3 uAttenuation;
uniform int uNumLights;
uniform vec3 uLightColor[MAX_LIGHTS];
uniform vec3 uLightAmbient[MAX_LIGHTS];
uniform vec4 uLightPosition[MAX_LIGHTS];
uniform vec3 uSpotDirection[MAX_LIGHTS];
uniform float uSpotExponent[MAX_LIGHTS];
uniform float uSpotCosCutoff[MAX_LIGHTS];
uniform vec3 uEye;          // the camera, object frame
uniform vec3 uViewDir;      // toward the camera from far away (the infinite viewer), object frame
uniform bool uTextured;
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
  if (uTwoSide && !gl_FrontFacing) n = -n;
  vec3 c = uEmission + uSceneAmbient * uAmbient;
  vec3 v = uLocalViewer ? normalize(uEye - vPos) : normalize(uViewDir);
  for (int i = 0; i < MAX_LIGHTS; i++) {
    if (i >= uNumLights) break;
    vec4 lp = uLightPosition[i];
    vec3 l;
    float att = 1.0;
    if (lp.w == 0.0) {
      l = normalize(lp.xyz);
    } else {
      vec3 d = lp.xyz / lp.w - vPos;
      float dist = length(d);
      l = d / max(dist, 1e-12);
      att = 1.0 / (uAttenuation.x + uAttenuation.y * dist + uAttenuation.z * dist * dist);
    }
    float spot = 1.0;
    if (uSpotCosCutoff[i] > -1.5) {   // -2: no spot (cutoff 180 degrees)
      float sd = dot(-l, normalize(uSpotDirection[i]));
      spot = sd < uSpotCosCutoff[i] ? 0.0 : pow(max(sd, 0.0), uSpotExponent[i]);
    }
    float nl = dot(n, l);
    vec3 term = uLightAmbient[i] * uAmbient + max(nl, 0.0) * uLightColor[i] * uDiffuse;
    if (nl > 0.0) {
      vec3 h = normalize(l + v);
      float nh = max(dot(n, h), 0.0);
      term += (uShininess > 0.0 ? pow(nh, uShininess) : 1.0) * uLightColor[i] * uSpecular;
    }
    c += att * spot * term;
  }
  c = clamp(c, 0.0, 1.0);
  if (uTextured) c *= texture2D(uTexture, boxUV(vPos, n)).rgb;
  gl_FragColor = vec4(c, uAlpha);
}`;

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
  const L = lamp ? [] : lights.slice(0, MAX_LIGHTS);
  const arr = (f, def) => Array.from({ length: MAX_LIGHTS }, (_, i) => (i < L.length ? f(L[i]) : def()));
  const uniforms = {
    ...sharedUniforms,
    uEmission: { value: v3(m.emission) }, uAmbient: { value: v3(m.ambient) }, uDiffuse: { value: v3(m.diffuse) },
    uSpecular: { value: v3(m.specular) }, uShininess: { value: m.shininess }, uAlpha: { value: m.alpha },
    uSceneAmbient: { value: v3(lm.ambient) }, uLocalViewer: { value: !!lm.local_viewer },
    uTwoSide: { value: !!lm.two_side }, uAttenuation: { value: v3(lm.attenuation) },
    uNumLights: { value: lamp ? 1 : L.length },
    uLightColor: { value: arr((l) => v3(l.color), () => new THREE.Vector3(1, 1, 1)) },
    uLightAmbient: { value: arr((l) => v3(l.ambient), () => new THREE.Vector3()) },
    uLightPosition: { value: arr((l) => new THREE.Vector4(...l.position), () => new THREE.Vector4(0, 0, 1, 0)) },
    uSpotDirection: { value: arr((l) => v3(l.spot_direction), () => new THREE.Vector3(0, 0, -1)) },
    uSpotExponent: { value: arr((l) => l.spot_exponent, () => 0) },
    uSpotCosCutoff: { value: arr((l) => (l.spot_cutoff >= Math.PI - 1e-9 ? -2 : Math.cos(l.spot_cutoff)), () => -2) },
    uTextured: { value: !!texture }, uTexture: { value: texture || null },
  };
  const mat = new THREE.ShaderMaterial({
    uniforms, vertexShader, fragmentShader, side: THREE.DoubleSide,
    transparent: m.alpha < 1, depthWrite: m.alpha >= 1,
  });
  mat.userData.lamp = lamp;
  return mat;
}

// The viewer's lamp follows the camera: its direction is uViewDir, set each frame.
export function updateLamp(mat) {
  if (mat.userData.lamp) mat.uniforms.uLightPosition.value[0].set(...sharedUniforms.uViewDir.value.toArray(), 0);
}
