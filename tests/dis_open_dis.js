// dis_open_dis.js - the npm open-dis package (its DIS 7 classes) as an independent oracle for
// the DIS codec of libnpsoffdis (tests/unit/test_dis_oracles.c runs it).
//
//   node tests/dis_open_dis.js decode < hex-lines    one line of fields per PDU
//   node tests/dis_open_dis.js encode < field-lines  one line of hex per PDU
//
// Field lines, space-separated (numbers as JavaScript prints them: the shortest text that
// reads back to the same double, so a float32 survives exactly):
//   es site app entity force kind domain country category subcategory specific extra
//      vx vy vz x y z psi theta phi appearance dr ax ay az wx wy wz capabilities exercise
//      timestamp marking-hex
//   det fsite fapp fentity msite mapp mentity esite eapp enumber x y z kind domain country
//      category subcategory specific extra result status force-or-0 exercise timestamp
'use strict';

globalThis.dis = {}; // the package's scripts assign to a global of this name
require('open-dis/dist/dis7.min.js');
const D = globalThis.dis;

const hex = (bytes) => Buffer.from(bytes).toString('hex');
const unhex = (s) => {
  const b = Buffer.from(s, 'hex');
  return b.buffer.slice(b.byteOffset, b.byteOffset + b.length);
};

function typeFields(t) {
  return [t.entityKind, t.domain, t.country, t.category, t.subcategory, t.specific, t.extra];
}

function setType(t, f) {
  [t.entityKind, t.domain, t.country, t.category, t.subcategory, t.specific, t.extra] = f.map(Number);
}

function decode(line) {
  const data = unhex(line.trim());
  const type = new Uint8Array(data)[2];
  const input = new D.InputStream(data);
  if (type === 1) {
    const p = new D.EntityStatePdu();
    p.initFromBinary(input);
    const m = p.marking.characters.map((c) => (c & 0xff).toString(16).padStart(2, '0')).join('');
    const dr = p.deadReckoningParameters;
    return ['es', p.entityID.siteID, p.entityID.applicationID, p.entityID.entityID, p.forceId,
      ...typeFields(p.entityType), p.entityLinearVelocity.x, p.entityLinearVelocity.y,
      p.entityLinearVelocity.z, p.entityLocation.x, p.entityLocation.y, p.entityLocation.z,
      p.entityOrientation.psi, p.entityOrientation.theta, p.entityOrientation.phi,
      p.entityAppearance, dr.deadReckoningAlgorithm, dr.entityLinearAcceleration.x,
      dr.entityLinearAcceleration.y, dr.entityLinearAcceleration.z, dr.entityAngularVelocity.x,
      dr.entityAngularVelocity.y, dr.entityAngularVelocity.z, p.capabilities, p.exerciseID,
      p.timestamp, m].join(' ');
  }
  if (type === 3) {
    const p = new D.DetonationPdu();
    p.initFromBinary(input);
    const loc = p.locationInWorldCoordinates;
    return ['det', p.firingEntityID.siteID, p.firingEntityID.applicationID, p.firingEntityID.entityID,
      p.explodingEntityID.siteID, p.explodingEntityID.applicationID, p.explodingEntityID.entityID,
      p.eventID.simulationAddress.site, p.eventID.simulationAddress.application, p.eventID.eventNumber, loc.x, loc.y, loc.z,
      ...typeFields(p.descriptor.munitionType), p.detonationResult, p.pduStatus,
      p.descriptor.quantity, p.exerciseID, p.timestamp].join(' ');
  }
  return 'other ' + type;
}

function encode(line) {
  const f = line.trim().split(/\s+/);
  const n = (i) => Number(f[i]);
  const buffer = new ArrayBuffer(1024);
  const out = new D.OutputStream(buffer);
  if (f[0] === 'es') {
    const p = new D.EntityStatePdu();
    p.length = 144;
    p.entityID.siteID = n(1);
    p.entityID.applicationID = n(2);
    p.entityID.entityID = n(3);
    p.forceId = n(4);
    setType(p.entityType, f.slice(5, 12));
    [p.entityLinearVelocity.x, p.entityLinearVelocity.y, p.entityLinearVelocity.z] = [n(12), n(13), n(14)];
    [p.entityLocation.x, p.entityLocation.y, p.entityLocation.z] = [n(15), n(16), n(17)];
    [p.entityOrientation.psi, p.entityOrientation.theta, p.entityOrientation.phi] = [n(18), n(19), n(20)];
    p.entityAppearance = n(21);
    const dr = p.deadReckoningParameters;
    dr.deadReckoningAlgorithm = n(22);
    [dr.entityLinearAcceleration.x, dr.entityLinearAcceleration.y, dr.entityLinearAcceleration.z] = [n(23), n(24), n(25)];
    [dr.entityAngularVelocity.x, dr.entityAngularVelocity.y, dr.entityAngularVelocity.z] = [n(26), n(27), n(28)];
    p.capabilities = n(29);
    p.exerciseID = n(30);
    p.timestamp = n(31);
    p.marking.characterSet = 1;
    const m = Buffer.from(f[32], 'hex');
    for (let i = 0; i < 11; i++) p.marking.characters[i] = i < m.length ? m[i] : 0;
    p.encodeToBinary(out);
  } else if (f[0] === 'det') {
    const p = new D.DetonationPdu();
    p.length = 104;
    [p.firingEntityID.siteID, p.firingEntityID.applicationID, p.firingEntityID.entityID] = [n(1), n(2), n(3)];
    [p.explodingEntityID.siteID, p.explodingEntityID.applicationID, p.explodingEntityID.entityID] = [n(4), n(5), n(6)];
    [p.eventID.simulationAddress.site, p.eventID.simulationAddress.application, p.eventID.eventNumber] = [n(7), n(8), n(9)];
    [p.locationInWorldCoordinates.x, p.locationInWorldCoordinates.y, p.locationInWorldCoordinates.z] = [n(10), n(11), n(12)];
    setType(p.descriptor.munitionType, f.slice(13, 20));
    p.detonationResult = n(20);
    p.pduStatus = n(21);
    p.descriptor.quantity = n(22);
    p.exerciseID = n(23);
    p.timestamp = n(24);
    p.encodeToBinary(out);
  } else {
    throw new Error('unknown line: ' + line);
  }
  return hex(new Uint8Array(out.toByteArray()));
}

const mode = process.argv[2];
const lines = require('fs').readFileSync(0, 'utf8').split('\n').filter((l) => l.trim());
const fn = mode === 'decode' ? decode : mode === 'encode' ? encode : null;
if (!fn) {
  process.stderr.write('usage: node tests/dis_open_dis.js decode|encode < lines\n');
  process.exit(2);
}
process.stdout.write(lines.map(fn).join('\n') + '\n');
