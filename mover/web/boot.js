// boot.js - the page's first script, a classic one run as soon as it arrives: it starts the
// worker that opens the WebSocket, on which the server greets it (its hello), while the browser
// still fetches and parses the page's bundle, so the server's state and geometry are on their
// way (or already here) when the views are built.  What comes before connection.js takes the
// worker over is kept, in order.  It makes the view's WebGL context as well.
'use strict';
(() => {
  // The WebSocket is opened by its worker (socket_worker.js: "?hello=1", the server greets
  // the page as if its first message were the hello, id 0, which connection.js settles), off
  // this thread, whatever it is doing then; what it posts is kept until connection.js takes
  // the worker over.
  const boot = { worker: null, queued: [], failed: false };
  try {
    boot.worker = new Worker('/socket.js', { type: 'module', name: 'offc-mover-socket' });
    boot.worker.onmessage = (ev) => boot.queued.push(ev.data);
    // Its script did not load or run (a later error, once the socket is open, is reported as any).
    boot.worker.onerror = () => { if (!boot.queued.some((m) => m.t === 'open')) boot.failed = true; };
  } catch {
    boot.failed = true;
  }
  // The first document's geometry frame comes by HTTP (the worker greets the server with
  // "&geometry=http"), asked for now; geometry_fetch.js takes it.
  boot.geometry = fetch('/geometry/0').then((r) => (r.ok ? r.arrayBuffer() : null)).catch(() => null);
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
    // What three.js's renderer asks of a new context first (the extensions it enables, the
    // shaders' precisions), asked now, while the page waits for its bundle: each first answer
    // is a round trip to the browser's GPU process (three of them the extensions' list, read
    // again after each is enabled), which the browser then keeps, so the renderer is made
    // without waiting for them (view3d.js).
    const gl = boot.gl;
    if (!gl) return;
    for (const name of ['EXT_color_buffer_float', 'WEBGL_clip_cull_distance', 'OES_texture_float_linear', 'EXT_color_buffer_half_float',
      'WEBGL_multisampled_render_to_texture', 'WEBGL_render_shared_exponent', 'EXT_texture_filter_anisotropic', 'KHR_parallel_shader_compile']) {
      gl.getExtension(name);
    }
    for (const shader of [gl.VERTEX_SHADER, gl.FRAGMENT_SHADER])
      for (const precision of [gl.HIGH_FLOAT, gl.MEDIUM_FLOAT]) gl.getShaderPrecisionFormat(shader, precision);
  };
  window.moverBoot = boot;
  context();
  performance.mark('mover:context');
})();
