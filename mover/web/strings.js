// strings.js - every piece of text the page shows, in one place.
export const S = {
  title: 'offc mover',
  connecting: 'connecting…',
  connected: 'connected',
  disconnected: 'the server is gone: restart offc mover and reload this page',
  diagnostics: 'Diagnostics',
  source: 'Source',
  noDiagnostics: 'no problems',
  textureProblem: 'texture not drawn',
  textureUndecodable: (file, why) => `the browser cannot decode texture '${file}' (${why})`,
  computed: 'computed',
  given: 'given',
  defaulted: 'default',
  backToComputed: '↺ back to computed',
  backToDefault: '↺ back to default',
  unbounded: '∞',
  conflict: (p) => `'${p}' was changed by another program since it was read.`,
  reload: 'Reload it (drop my edits)',
  overwrite: 'Overwrite it with my version',
  saved: (p) => `saved ${p}`,
  stale: 'the text has errors: the view shows the last version that compiled',
  readOnly: 'binary file: read-only (use save as)',
  partialSource: (n) => `… (${n} lines; only the parts round the changes and diagnostics are shown)`,
  panels: {
    file: 'File', view: 'View', physics: 'Physics', forces: 'Forces', globals: 'Global forces',
    controls: 'Controls', mappings: 'Mappings',
  },
  file: {
    path: 'file', undo: 'undo', redo: 'redo', save: 'save', saveAs: 'save as…', reload: 'reload from disk',
    saveAsPrompt: 'New file name (a .off beside this one):', state: 'state',
  },
  view: {
    preset: 'camera', front: 'front', side: 'side', top: 'top', threeQuarter: 'three-quarter', viewpoint: 'own viewpoint',
    wireframe: 'wireframe', normals: 'normals', sphere: 'bounding sphere', box: 'bounding box', com: 'centre of mass',
    viewpointMarker: 'viewpoint marker', thresholds: 'break/bend thresholds', forces: 'force arrows', controls: 'controls: their reach',
    grid: 'ground grid', axes: 'axes',
    axesLegend: 'X red: longitudinal (nose)   Y green: vertical   Z blue: lateral (right wing)',
    reachLegend: 'controls: violet at the upper ends of their ranges, blue at the lower',
    thresholdLegend: 'thresholds: red breaks (darker: lower), orange bends only, grey neither',
  },
  forces: {
    select: 'force', add: 'add force', duplicate: 'duplicate', remove: 'delete', gizmo: 'gizmo',
    gizmoOff: 'off', gizmoMove: 'move origin', gizmoRotate: 'rotate direction', place: 'place origin by clicking the surface',
    scale: (s) => `arrow scale: 1 m = ${s} N`, none: '(none)',
    addGlobal: 'add gravity', selectGlobal: 'global force',
  },
  controls: { select: 'control', mapping: 'mapping', keys: 'key poses' },
  errors: { prefix: 'refused: ' },
};

// The units the page shows a field in: SI, except angles in degrees.
const DEG = 180 / Math.PI;
export const DISPLAY = {
  'rad': { unit: '°', k: DEG },
  'rad/s': { unit: '°/s', k: DEG },
  'm/rad': { unit: 'm/°', k: 1 / DEG },
  'N/rad': { unit: 'N/°', k: 1 / DEG },
};
export function display(unit) { return DISPLAY[unit] || { unit, k: 1 }; }
