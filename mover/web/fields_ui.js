// fields_ui.js - one row per field of a block, in any panel: its value in display units
// (angles in degrees), marked computed or default when the file leaves it out; an edit sends
// the whole field in SI, and "back to computed" removes it from the file.
import { S, display } from './strings.js';
import { setField, removeField } from './actions.js';
import { update } from './store.js';

const WORDS = {
  force_type: { defforce: ['non-deforming', 'deforming'], defglobalforce: ['gravity', 'constant', 'drag'] },
  asleep: ['no', 'yes'],
};
// Fields a block cannot do without: no "back to default" for them.
const REQUIRED = new Set(['defforce/force_direction', 'defmapping/object', 'defmapping/force', 'defglobalforce/force_type']);

function fmtOne(v, field, i) {
  if (v === null) return /(_lower|_low)$/.test(field) || (field === 'force_magnitude_constraints' && i === 0) ? '-' + S.unbounded : S.unbounded;
  return String(Number(v.toPrecision(12)));
}

export function formatValue(f) {
  const d = display(f.unit);
  return f.value.map((v, i) => fmtOne(v === null ? null : v * d.k, f.field, i)).join(', ');
}

// The numbers of a typed value, in SI; throws with a message when it is not n numbers.
export function parseValue(text, f) {
  const parts = text.trim().split(/[\s,;]+/).filter(Boolean);
  const d = display(f.unit);
  if (parts.length !== f.value.length) throw new Error(`'${f.field}' takes ${f.value.length} number(s)`);
  return parts.map((p) => {
    const x = Number(p);
    if (!Number.isFinite(x)) throw new Error(`'${p}' is not a finite number (leave a bound out for unbounded)`);
    return x / d.k;
  });
}

// Adds rows to a lil-gui folder for block (a server block descriptor) of kind `kind`.
export function addFieldRows(folder, kind, block, choices = {}) {
  const name = kind === 'defphysics' ? null : block.name;
  for (const f of block.fields) {
    const mark = f.given ? '' : f.computed ? ` (${S.computed})` : ` (${S.defaulted})`;
    const unit = display(f.unit).unit;
    const label = `${f.field}${unit ? ` [${unit}]` : ''}${mark}`;
    let c;
    const words = choices[f.field] || (WORDS[f.field] && (Array.isArray(WORDS[f.field]) ? WORDS[f.field] : WORDS[f.field][kind]));
    if (typeof f.value === 'string' || words) {
      const obj = { v: f.value };
      c = folder.add(obj, 'v', words || undefined).name(label);
      c.onChange((v) => setField(kind, name, f.field, [v]).catch(() => c.setValue(f.value)));
    } else {
      const obj = { v: formatValue(f) };
      c = folder.add(obj, 'v').name(label);
      c.onFinishChange((text) => {
        let args;
        try { args = parseValue(text, f); } catch (e) {
          obj.v = formatValue(f); c.updateDisplay();
          update('status', { status: S.errors.prefix + e.message, statusError: true });
          return;
        }
        setField(kind, name, f.field, args).catch(() => { obj.v = formatValue(f); c.updateDisplay(); });
      });
    }
    c.domElement.dataset.field = f.field;
    c.domElement.classList.toggle('computed', !f.given);
    if (f.given && !REQUIRED.has(`${kind}/${f.field}`)) {
      const back = { fn: () => removeField(kind, name, f.field) };
      folder.add(back, 'fn').name(`${f.computed || isComputable(kind, f.field) ? S.backToComputed : S.backToDefault}: ${f.field}`);
    }
  }
}

// Fields offc computes when they are left out (formats/npsoff.md 7.2).
const COMPUTABLE = new Set(['mass_amount', 'mass_center', 'inertia', 'bv_radius', 'bv_latitude', 'bv_longitude',
  'bv_vertical', 'setviewpoint', 'bend_stiffness', 'bend_damping']);
function isComputable(kind, field) { return kind === 'defphysics' && COMPUTABLE.has(field); }
