// boot.js - the page's first script, a classic one run as soon as it arrives: it opens the
// WebSocket and says hello while the browser still fetches and parses the page's bundle, so
// the server's state and geometry are on their way (or already here) when the views are
// built.  What comes before connection.js takes the socket over is kept, in order.  It makes
// the view's WebGL context as well.
'use strict';
(() => {
  const s = new WebSocket(`ws://${location.host}/`, 'offc-mover-1');
  s.binaryType = 'arraybuffer';
  const boot = { socket: s, queued: [], opened: false, closed: false };
  // The view's WebGL context, made at once, while the socket's handshake is under way and the
  // bundle is fetched (making it holds this thread until the browser's GPU side has it, and
  // the thread would otherwise wait idle for the socket); view3d.js gives it to three.js,
  // with the attributes three.js would ask for.
  boot.canvas = null;
  boot.gl = null;
  boot.taken = false;
  const context = () => {
    if (boot.taken || boot.gl) return;
    boot.canvas = document.createElement('canvas');
    try {
      boot.gl = boot.canvas.getContext('webgl2', { alpha: true, depth: true, stencil: false, antialias: false,
        premultipliedAlpha: true, preserveDrawingBuffer: true, powerPreference: 'default', failIfMajorPerformanceCaveat: false });
    } catch {
      boot.gl = null; // three.js makes its own, and says why it cannot
    }
  };
  s.onopen = () => {
    boot.opened = true;
    performance.mark('mover:ws-open');
    // The hello's id is 0: connection.js settles it (docs/mover-protocol.md).
    s.send(JSON.stringify({ v: 1, id: 0, type: 'hello' }));
  };
  s.onmessage = (ev) => boot.queued.push(ev.data);
  s.onclose = () => { boot.closed = true; };
  window.moverBoot = boot;
  context();
  performance.mark('mover:context');
})();
