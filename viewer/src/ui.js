// The page around the 3-D view: title and verdict, the metrics panel, play/pause, speed, the time
// slider with the clearance and activation curves under it, and the keyboard shortcuts.

export const kStyle = `
html, body { margin: 0; height: 100%; font: 13px/1.35 system-ui, sans-serif; color: #1d232b; background: #fff; }
body { display: flex; flex-direction: column; }
.ns-head { display: flex; flex-wrap: wrap; gap: 12px; align-items: baseline; padding: 6px 12px; border-bottom: 1px solid #dde1e6; }
.ns-head h1 { font-size: 15px; margin: 0; }
.ns-main { flex: 1; display: flex; min-height: 0; }
.ns-stage { flex: 1; position: relative; min-width: 0; }
.ns-stage canvas { display: block; }
.ns-label { position: absolute; font-weight: 600; pointer-events: none; background: rgba(255,255,255,0.8); padding: 1px 6px; border-radius: 3px; }
.ns-panel { width: 340px; overflow: auto; border-left: 1px solid #dde1e6; padding: 6px 10px; }
.ns-panel h2 { font-size: 13px; margin: 8px 0 4px; }
.ns-panel table { border-collapse: collapse; width: 100%; }
.ns-panel td { padding: 1px 4px; vertical-align: top; border-bottom: 1px solid #f0f1f3; }
.ns-panel td:last-child { text-align: right; font-variant-numeric: tabular-nums; overflow-wrap: anywhere; max-width: 150px; }
.ns-verdict { font-weight: 700; padding: 1px 6px; border-radius: 3px; }
.ns-ok { background: #d9f2dd; color: #17612a; }
.ns-bad { background: #fadbd8; color: #8f1d16; }
.ns-warn { background: #fdebd0; color: #7d4a00; }
.ns-bar { display: flex; gap: 8px; align-items: center; padding: 4px 12px; border-top: 1px solid #dde1e6; }
.ns-bar input[type=range] { flex: 1; }
.ns-time { font-variant-numeric: tabular-nums; min-width: 120px; }
.ns-plot { height: 110px; padding: 0 12px 6px; }
.ns-plot canvas { width: 100%; height: 100%; display: block; cursor: pointer; }
.ns-notice { background: #fff4d6; border-bottom: 1px solid #e8cf8a; padding: 6px 12px; }
.ns-error { color: #8f1d16; padding: 12px; white-space: pre-wrap; }
.ns-keys { color: #5c6570; font-size: 12px; }
`;

const kRunColors = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22'];

function el(tag, attrs = {}, text = '') {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
}

function verdictClass(reason) {
  if (reason === 'goal reached') return 'ns-ok';
  if (reason === 'collision') return 'ns-bad';
  return 'ns-warn';
}

function formatValue(v) {
  if (v === null || v === undefined) return '—';
  if (typeof v === 'number') return Number.isInteger(v) ? String(v) : v.toPrecision(4);
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  if (typeof v === 'string') return v;
  return JSON.stringify(v);
}

// The metrics the panel lists first; the others follow in the document's order.
const kFirst = [
  'success', 'end_reason', 'end_detail', 'duration_s', 'min_clearance_m', 'contact_steps', 'max_penetration_m',
  'final_position_error_m', 'final_orientation_error_rad', 'rms_tracking_error_m', 'path_length_m',
  'max_joint_velocity_ratio', 'max_joint_acceleration_ratio', 'protective_stops', 'plan_time_s',
];

function metricsTable(metrics) {
  const table = el('table');
  const keys = [...kFirst.filter((k) => k in metrics), ...Object.keys(metrics).filter((k) => !kFirst.includes(k))];
  for (const k of keys) {
    const v = metrics[k];
    if (v !== null && typeof v === 'object') continue;
    const tr = el('tr');
    tr.appendChild(el('td', {}, k));
    tr.appendChild(el('td', {}, formatValue(v)));
    table.appendChild(tr);
  }
  return table;
}

/// Builds the page; returns its parts and the hooks the viewer sets (onSeek, onPlay, onSpeed,
/// onShells) and calls (update, setPlaying, notice).
export function buildUi(body, doc) {
  const ui = { onSeek: () => {}, onPlay: () => {}, onSpeed: () => {}, onShells: () => {} };
  const head = el('div', { class: 'ns-head' });
  head.appendChild(el('h1', {}, doc.title || 'nullspace replay'));
  for (const run of doc.runs) {
    const reason = run.metrics.end_reason || '';
    head.appendChild(el('span', { class: `ns-verdict ${verdictClass(reason)}` }, `${run.label}: ${reason}`));
  }
  body.appendChild(head);
  const noticeBox = el('div', { class: 'ns-notice' });
  noticeBox.style.display = 'none';
  body.appendChild(noticeBox);
  const seen = new Set();
  ui.notice = (text) => {
    if (seen.has(text)) return;
    seen.add(text);
    noticeBox.style.display = '';
    noticeBox.appendChild(el('div', {}, text));
  };

  const main = el('div', { class: 'ns-main' });
  const stage = el('div', { class: 'ns-stage' });
  const labels = doc.runs.length > 1 ? doc.runs.map((run, i) => {
    const d = el('div', { class: 'ns-label' }, `${run.label}: ${run.metrics.end_reason || ''}`);
    d.style.color = kRunColors[i % kRunColors.length];
    stage.appendChild(d);
    return d;
  }) : [];
  ui.placeLabels = (viewports) => {
    labels.forEach((d, i) => {
      d.style.left = `${viewports[i].x + 6}px`;
      d.style.top = `${viewports[i].y + 6}px`;
    });
  };
  main.appendChild(stage);
  const panel = el('div', { class: 'ns-panel' });
  for (const run of doc.runs) {
    panel.appendChild(el('h2', {}, run.label));
    panel.appendChild(metricsTable(run.metrics));
  }
  panel.appendChild(el('h2', {}, 'Keys'));
  panel.appendChild(
    el(
      'div',
      { class: 'ns-keys' },
      'space play/pause · ←/→ step 10 ms (shift: 1 s) · home/end · [ ] speed · d distance shells · 1–9 seek to tenths',
    ),
  );
  main.appendChild(panel);
  body.appendChild(main);

  const bar = el('div', { class: 'ns-bar' });
  const play = el('button', { id: 'ns-play', title: 'play/pause (space)' }, '▶');
  const speeds = [0.1, 0.25, 0.5, 1, 2, 4];
  const speed = el('select', { id: 'ns-speed', title: 'speed ([ and ])' });
  for (const s of speeds) {
    const o = el('option', { value: String(s) }, `${s}×`);
    if (s === 1) o.selected = true;
    speed.appendChild(o);
  }
  const duration = Math.max(...doc.runs.map((r) => r.arrays.t.values[r.count - 1]));
  const slider = el('input', { id: 'ns-slider', type: 'range', min: '0', max: String(duration), step: '0.001', value: '0' });
  const time = el('span', { class: 'ns-time' }, '');
  const shells = el('label', { title: 'safety and influence distances around the closest point (d)' });
  const shellBox = el('input', { type: 'checkbox', id: 'ns-shells' });
  shells.appendChild(shellBox);
  shells.appendChild(document.createTextNode(' distance shells'));
  bar.append(play, speed, slider, time, shells);
  body.appendChild(bar);
  const plotBox = el('div', { class: 'ns-plot' });
  const plot = el('canvas', { id: 'ns-plot', title: 'clearance (solid) and avoidance activation (dashed); click to seek' });
  plotBox.appendChild(plot);
  body.appendChild(plotBox);

  play.addEventListener('click', () => ui.onPlay());
  speed.addEventListener('change', () => ui.onSpeed(Number(speed.value)));
  slider.addEventListener('input', () => ui.onSeek(Number(slider.value)));
  shellBox.addEventListener('change', () => ui.onShells(shellBox.checked));
  ui.setPlaying = (p) => {
    play.textContent = p ? '❚❚' : '▶';
  };
  const stepSpeed = (dir) => {
    const i = Math.min(Math.max(speed.selectedIndex + dir, 0), speeds.length - 1);
    speed.selectedIndex = i;
    ui.onSpeed(speeds[i]);
  };
  let current = 0;
  window.addEventListener('keydown', (e) => {
    // The menu, the slider and the checkbox keep their own keys.
    if (e.target && (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT')) return;
    const big = e.shiftKey ? 1 : 0.01;
    if (e.key === ' ') ui.onPlay();
    else if (e.key === 'ArrowRight') ui.onSeek(current + big);
    else if (e.key === 'ArrowLeft') ui.onSeek(current - big);
    else if (e.key === 'Home') ui.onSeek(0);
    else if (e.key === 'End') ui.onSeek(duration);
    else if (e.key === ']') stepSpeed(1);
    else if (e.key === '[') stepSpeed(-1);
    else if (e.key === 'd') {
      shellBox.checked = !shellBox.checked;
      ui.onShells(shellBox.checked);
    } else if (/^[1-9]$/.test(e.key)) ui.onSeek((Number(e.key) / 10) * duration);
    else return;
    e.preventDefault();
  });

  // The curves: clearance of every run (solid, clipped at twice the influence distance) and its
  // avoidance activation (dashed, 0 to 1), safety and influence distances as thin lines.
  const dmax = Math.max(2 * doc.influence_distance, 0.05);
  const drawPlot = () => {
    const ratio = window.devicePixelRatio || 1;
    const w = plot.clientWidth;
    const h = plot.clientHeight;
    plot.width = Math.max(1, Math.floor(w * ratio));
    plot.height = Math.max(1, Math.floor(h * ratio));
    const g = plot.getContext('2d');
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.clearRect(0, 0, w, h);
    const x = (t) => (t / Math.max(duration, 1e-9)) * w;
    const y = (d) => h - 4 - (Math.min(Math.max(d, 0), dmax) / dmax) * (h - 8);
    g.lineWidth = 1;
    g.strokeStyle = '#d62728';
    g.setLineDash([2, 3]);
    for (const d of [doc.safety_distance, doc.influence_distance]) {
      g.beginPath();
      g.moveTo(0, y(d));
      g.lineTo(w, y(d));
      g.stroke();
      g.strokeStyle = '#ff9f1c';
    }
    doc.runs.forEach((run, i) => {
      const color = kRunColors[i % kRunColors.length];
      const t = run.arrays.t.values;
      const stride = Math.max(1, Math.floor(run.count / (2 * w)));  // decimated for drawing only
      const curve = (values, scale, dash) => {
        g.strokeStyle = color;
        g.setLineDash(dash);
        g.beginPath();
        for (let k = 0; k < run.count; k += stride) {
          const v = scale(values[k]);
          if (k === 0) g.moveTo(x(t[k]), v);
          else g.lineTo(x(t[k]), v);
        }
        g.stroke();
      };
      curve(run.arrays.clearance.values, y, []);
      curve(run.arrays.activation.values, (a) => h - 4 - Math.min(Math.max(a, 0), 1) * (h - 8), [5, 3]);
    });
    g.setLineDash([]);
    g.strokeStyle = '#111';
    g.beginPath();
    g.moveTo(x(current), 0);
    g.lineTo(x(current), h);
    g.stroke();
    g.fillStyle = '#5c6570';
    g.fillText(`clearance 0–${(dmax * 100).toFixed(0)} cm · activation 0–1`, 4, 12);
  };
  plot.addEventListener('click', (e) => {
    const r = plot.getBoundingClientRect();
    ui.onSeek(((e.clientX - r.left) / r.width) * duration);
  });
  window.addEventListener('resize', drawPlot);

  ui.update = (t, indices) => {
    current = t;
    slider.value = String(t);
    const parts = doc.runs.map((run, i) => {
      const d = run.arrays.clearance.values[indices[i]];
      return Number.isFinite(d) && d < 1e8 ? `${(d * 100).toFixed(1)} cm` : '—';
    });
    time.textContent = `t = ${t.toFixed(3)} s / ${duration.toFixed(2)} s · clearance ${parts.join(' | ')}`;
    drawPlot();
  };
  ui.stage = stage;
  return ui;
}
