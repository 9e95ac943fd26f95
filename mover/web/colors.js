// colors.js - every colour the page draws with, in one place (0xRRGGBB).
export const C = {
  background: 0x1b1f27,
  grid: 0x3a4250,
  gridCenter: 0x566070,
  axisX: 0xe05050, axisY: 0x50c050, axisZ: 0x5080e0,
  sphere: 0x66c2ff,
  box: 0xffc857,
  com: 0xff5cf0,
  viewpoint: 0x7cffb2,
  normals: 0xa0ffa0,
  force: 0xff8c1a,
  forceSelected: 0xffff40,
  forceAsleep: 0x808080,
  ghost: 0xff8c1a,
  range: 0xffe066,
  reachUpper: 0xc77dff, reachLower: 0x7d8dff,
  forceLimit: 0xff3030,   // a force at one end of its magnitude constraints
  shard: 0xd08040,
  grab: 0x40ffff,         // the push's spring, from the grabbed point to where it pulls
  // DIS ghosts by force ID, as on a situation map: other, friendly, opposing, neutral.
  disForce: [0xc0c0c0, 0x4da3ff, 0xff4d4d, 0x4dff88],
  threshBreak: [0.55, 0.05, 0.05], threshBreakHigh: [1.0, 0.55, 0.55],
  threshBend: [1.0, 0.6, 0.1], threshNone: [0.45, 0.45, 0.45],
};
