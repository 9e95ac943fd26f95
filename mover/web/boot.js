// boot.js - the page's first script, a classic one run as soon as it arrives: it opens the
// WebSocket and says hello while the browser still fetches and parses the page's bundle, so
// the server's state and geometry are on their way (or already here) when the views are
// built.  What comes before connection.js takes the socket over is kept, in order.
'use strict';
(() => {
  const s = new WebSocket(`ws://${location.host}/`, 'offc-mover-1');
  s.binaryType = 'arraybuffer';
  const boot = { socket: s, queued: [], opened: false, closed: false };
  s.onopen = () => {
    boot.opened = true;
    performance.mark('mover:ws-open');
    // The hello's id is 0: connection.js settles it (docs/mover-protocol.md).
    s.send(JSON.stringify({ v: 1, id: 0, type: 'hello' }));
  };
  s.onmessage = (ev) => boot.queued.push(ev.data);
  s.onclose = () => { boot.closed = true; };
  window.moverBoot = boot;
})();
