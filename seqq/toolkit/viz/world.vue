<template>
  <div style="width: 100%">
    <div class="seqq-title" style="font-size: 0.85em"><b>{{ frame.title }}</b></div>
    <div class="seqq-world" ref="box" style="display: flex; flex-wrap: wrap; gap: 8px; align-items: flex-start; width: 100%">
      <canvas ref="canvas" role="img" style="display: block"></canvas>
      <div class="seqq-legend" v-html="legend" style="flex: none"></div>
    </div>
  </div>
</template>
<script>
// Draws one frame of the world (seqq.toolkit.viz.world.world_frame) on a canvas: the
// positions come as little-endian uint16 in base64, scaled over the world's limits. The
// canvas takes the width it is given and the height of the window, whichever is less.
//
// A frame is drawn at the browser's next animation frame, once, however many frames came in
// since the last: a large world arriving faster than the screen shows it would otherwise be
// drawn for nothing, and starve the screen's own redraws (docs/app.md).
module.exports = {
  mounted() {
    this.observer = new ResizeObserver(() => this.schedule());
    this.observer.observe(this.$refs.box);
    window.addEventListener("resize", this.schedule);
    this.draw();
  },
  destroyed() {
    if (this.observer) this.observer.disconnect();
    window.removeEventListener("resize", this.schedule);
    if (this.pending) cancelAnimationFrame(this.pending);
  },
  watch: { frame() { this.schedule(); } },
  methods: {
    schedule() {
      if (this.pending) return;
      this.pending = requestAnimationFrame(() => { this.pending = null; this.draw(); });
    },
    decode(text) {
      const bin = atob(text || "");
      const bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      return bytes;
    },
    points(text) { return new Uint16Array(this.decode(text).buffer); },
    draw() {
      const f = this.frame, canvas = this.$refs.canvas, box = this.$refs.box;
      if (!f || !f.xlim || !canvas || !box) return;
      const began = performance.now();
      const legend = box.querySelector(".seqq-legend");
      const wide = box.clientWidth - (legend ? legend.offsetWidth + 8 : 0);
      const room = box.clientWidth < 2 * (legend ? legend.offsetWidth : 0) ? box.clientWidth : wide;
      const top = box.getBoundingClientRect().top + window.scrollY;
      const high = Math.max(200, window.innerHeight - Math.max(0, top - window.scrollY) - 16);
      const pad = { l: 40, t: 8, r: 10, b: 24 };
      const dx = f.xlim[1] - f.xlim[0], dy = f.ylim[1] - f.ylim[0];
      const scale = Math.max(1, Math.min((Math.max(room, 160) - pad.l - pad.r) / dx,
                                         (Math.min(high, f.max_px || 1e9) - pad.t - pad.b) / dy));
      const w = dx * scale, h = dy * scale;
      const cw = w + pad.l + pad.r, ch = h + pad.t + pad.b, ratio = window.devicePixelRatio || 1;
      const wide_px = Math.round(cw * ratio), high_px = Math.round(ch * ratio);
      if (canvas.width !== wide_px || canvas.height !== high_px) {  // a new size only: a new bitmap
        canvas.width = wide_px; canvas.height = high_px;
        canvas.style.width = cw + "px"; canvas.style.height = ch + "px";
      }
      const ctx = canvas.getContext("2d");
      ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
      ctx.clearRect(0, 0, cw, ch);
      const px = (u) => pad.l + (u / 65535) * w, py = (u) => pad.t + h - (u / 65535) * h;
      const X = (v) => pad.l + (v - f.xlim[0]) * scale, Y = (v) => pad.t + (f.ylim[1] - v) * scale;
      // markers shrink with the scale when the world is large, as far as a third of their size
      const shrink = Math.min(1, Math.max(1 / 3, scale / (f.full_scale || scale)));
      const counts = {};
      ctx.save();
      ctx.beginPath(); ctx.rect(pad.l, pad.t, w, h); ctx.clip();
      for (const layer of f.layers) {
        const xy = this.points(layer.xy), n = xy.length / 2;
        counts[layer.name] = (counts[layer.name] || 0) + n;
        const alpha = layer.alpha ? this.decode(layer.alpha) : null;
        ctx.lineWidth = layer.width * (layer.unit === "px" ? shrink : 1);
        ctx.setLineDash(layer.dash || []);
        ctx.globalAlpha = layer.opacity;
        if (layer.kind === "trail") {
          const k = layer.length;
          ctx.strokeStyle = layer.stroke;
          ctx.beginPath();
          for (let a = 0; a < n / k; a++) {
            let on = false;
            for (let t = 0; t < k; t++) {
              const i = t * (n / k) + a, x = xy[2 * i], y = xy[2 * i + 1];
              if (x === 65535 && y === 65535) { on = false; continue; }  // a break
              if (on) ctx.lineTo(px(x), py(y)); else ctx.moveTo(px(x), py(y));
              on = true;
            }
          }
          ctx.stroke();
          continue;
        }
        const size = layer.unit === "px" ? layer.size * shrink : layer.size * scale;
        if (layer.fill) ctx.fillStyle = layer.fill;
        if (layer.stroke) ctx.strokeStyle = layer.stroke;
        const one = !alpha && !(layer.fill && layer.stroke);
        if (one) ctx.beginPath();
        for (let i = 0; i < n; i++) {
          const x = px(xy[2 * i]), y = py(xy[2 * i + 1]);
          if (!one) { ctx.beginPath(); if (alpha) ctx.globalAlpha = layer.opacity * alpha[i] / 255; }
          if (layer.kind === "circle") { ctx.moveTo(x + size, y); ctx.arc(x, y, size, 0, 2 * Math.PI); }
          else ctx.rect(x - size / 2, y - size / 2, size, size);
          if (!one) { if (layer.fill) ctx.fill(); if (layer.stroke) ctx.stroke(); }
        }
        if (one) { if (layer.fill) ctx.fill(); else ctx.stroke(); }
      }
      ctx.setLineDash([]);
      for (const group of f.agents) {
        const xy = this.points(group.xy), n = xy.length / 2;
        counts[group.name] = (counts[group.name] || 0) + n;
        // one path for the whole look: a copy of the marker at every agent
        const mark = new Path2D(group.path), all = new Path2D();
        for (let i = 0; i < n; i++) {
          all.addPath(mark, new DOMMatrix([shrink, 0, 0, shrink, px(xy[2 * i]), py(xy[2 * i + 1])]));
        }
        ctx.globalAlpha = group.alpha;
        ctx.lineWidth = group.width * shrink;
        ctx.fillStyle = group.fill; ctx.strokeStyle = group.stroke;
        if (group.filled) ctx.fill(all);
        ctx.stroke(all);
      }
      ctx.restore();
      ctx.globalAlpha = 1; ctx.lineWidth = 0.8; ctx.strokeStyle = "black"; ctx.fillStyle = "black";
      ctx.strokeRect(pad.l, pad.t, w, h);
      ctx.font = "11px sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "top";
      ctx.beginPath();
      for (const t of f.xticks) { ctx.moveTo(X(t), pad.t + h); ctx.lineTo(X(t), pad.t + h + 4); ctx.fillText(String(t), X(t), pad.t + h + 6); }
      ctx.textAlign = "right"; ctx.textBaseline = "middle";
      for (const t of f.yticks) { ctx.moveTo(pad.l, Y(t)); ctx.lineTo(pad.l - 4, Y(t)); ctx.fillText(String(t), pad.l - 6, Y(t)); }
      ctx.stroke();
      // what was drawn (not what came last): the label, the step and the marks, for the tests
      canvas.setAttribute("aria-label", f.label);
      canvas.setAttribute("data-step", f.step);
      canvas.setAttribute("data-drawn", JSON.stringify(counts));
      canvas.setAttribute("data-ms", (performance.now() - began).toFixed(1));  // the benchmark
    },
  },
};
</script>
