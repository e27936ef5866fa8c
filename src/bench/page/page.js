'use strict';
// The report page's script: draws what src/bench/page/data.rs embedded.
// Nothing here computes geometry; it filters, sorts, draws and animates.
(function () {
  const D = JSON.parse(document.getElementById('phpush-data').textContent);
  const NS = 'http://www.w3.org/2000/svg';
  const C = D.colours;
  // How long the arm takes to play one action, and the pause after it (ms).
  const MOVE_MS = 900;
  const HOLD_MS = 500;
  const filter = { folder: '', planner: '', outcome: '' };
  const $ = (sel) => document.querySelector(sel);

  function h(tag, attrs, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === 'onclick') e.addEventListener('click', v);
      else e.setAttribute(k, v);
    }
    for (const k of kids) e.append(k);
    return e;
  }

  function svgEl(tag, attrs) {
    const e = document.createElementNS(NS, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    return e;
  }

  function shown(p) {
    return (!filter.folder || p.folder === filter.folder) &&
      (!filter.planner || p.planner === filter.planner) &&
      (!filter.outcome || (filter.outcome === 'ok') === p.success);
  }

  // ---- filters -------------------------------------------------------
  function fillSelect(id, key, values) {
    const sel = $(id);
    sel.append(new Option('all', ''));
    for (const v of values) sel.append(new Option(v || '(none)', v));
    sel.addEventListener('change', () => { filter[key] = sel.value; apply(); });
  }
  const uniq = (xs) => [...new Set(xs)];

  // ---- table ---------------------------------------------------------
  let sortCol = -1;
  let sortDir = 1;

  function compareCells(a, b) {
    if (a[1] !== null && b[1] !== null) return a[1] - b[1];
    if (a[1] !== null) return -1;
    if (b[1] !== null) return 1;
    return a[0].localeCompare(b[0]);
  }

  function drawTable() {
    const t = $('#summary');
    t.textContent = '';
    const head = h('tr');
    D.columns.forEach((c, k) => {
      const arrow = k === sortCol ? (sortDir > 0 ? ' ▲' : ' ▼') : '';
      const th = h('th', { scope: 'col', title: 'sort by ' + c }, c + arrow);
      th.addEventListener('click', () => {
        sortDir = sortCol === k ? -sortDir : 1;
        sortCol = k;
        drawTable();
      });
      head.append(th);
    });
    t.append(h('thead', {}, head));
    let rows = D.rows.filter((r) => (!filter.folder || r.folder === filter.folder) &&
      (!filter.planner || r.planner === filter.planner));
    if (sortCol >= 0) {
      rows = rows.slice().sort((a, b) => sortDir * compareCells(a.cells[sortCol], b.cells[sortCol]));
    }
    const body = h('tbody');
    for (const r of rows) {
      body.append(h('tr', {}, ...r.cells.map((c, k) => h('td', k < 3 ? {} : { class: 'num' }, c[0]))));
    }
    t.append(body);
  }

  // ---- pictures ------------------------------------------------------
  // A scene's frames: the start, then the state after each action that
  // was executed (with the action that led to it).
  function frames(p) {
    const sc = D.scenes[p.scene];
    const out = [{ state: sc.start, action: null, k: -1 }];
    p.actions.forEach((a, k) => { if (a.state) out.push({ state: a.state, action: a, k: k }); });
    return out;
  }

  function shelfSvg(sc, cls) {
    const m = 0.04;
    const x0 = -0.12;
    const svg = svgEl('svg', {
      viewBox: `${x0} ${-(sc.width + m)} ${sc.depth - x0 + m} ${sc.width + 2 * m}`,
      class: cls,
      role: 'img',
    });
    const g = svgEl('g', { transform: 'scale(1,-1)' });
    svg.append(g);
    const d = sc.depth;
    const w = sc.width;
    g.append(svgEl('polyline', {
      points: `0,0 ${d},0 ${d},${w} 0,${w}`, fill: 'none', stroke: '#222', 'stroke-width': 0.006,
    }));
    g.append(svgEl('line', {
      x1: 0, y1: 0, x2: 0, y2: w, stroke: '#999', 'stroke-width': 0.003, 'stroke-dasharray': '0.01 0.01',
    }));
    return { svg, g };
  }

  const lerp = (a, b, t) => [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];

  // The point at share t of a polyline's length.
  function along(wp, t) {
    if (wp.length === 0) return null;
    const seg = [];
    let total = 0;
    for (let i = 1; i < wp.length; i++) {
      const l = Math.hypot(wp[i][0] - wp[i - 1][0], wp[i][1] - wp[i - 1][1]);
      seg.push(l);
      total += l;
    }
    let left = t * total;
    for (let i = 0; i < seg.length; i++) {
      if (left <= seg[i] || i === seg.length - 1) {
        return lerp(wp[i], wp[i + 1], seg[i] > 0 ? Math.min(1, left / seg[i]) : 1);
      }
      left -= seg[i];
    }
    return wp[0];
  }

  // Draws a state into layer g: Π(X), the cylinders (the action's own in
  // its colour), the target; `from` and t blend from an earlier state.
  function drawState(g, sc, state, from, t, action, k) {
    g.append(svgEl('polygon', {
      points: state.region.map((p) => p.join(',')).join(' '),
      fill: C.region, 'fill-opacity': 0.45,
    }));
    const removed = new Set(state.removed || []);
    const mine = new Set(action ? action.objects : []);
    state.o.forEach((p, i) => {
      if (removed.has(i) && (!from || (from.removed || []).includes(i) || t >= 1)) return;
      const at = from && from.o[i] ? lerp(from.o[i], p, t) : p;
      g.append(svgEl('circle', {
        cx: at[0], cy: at[1], r: sc.r,
        fill: mine.has(i) ? C.palette[k % C.palette.length] : '#bbb',
        stroke: '#555', 'stroke-width': 0.0015,
      }));
    });
    const tp = from ? lerp(from.t, state.t, t) : state.t;
    g.append(svgEl('circle', { cx: tp[0], cy: tp[1], r: sc.r, fill: C.target, stroke: '#600', 'stroke-width': 0.002 }));
  }

  function drawSweep(g, a, k, width) {
    g.append(svgEl('polyline', {
      points: a.wp.map((p) => p.join(',')).join(' '), fill: 'none',
      stroke: C.palette[k % C.palette.length], 'stroke-width': width,
      'stroke-linejoin': 'round', 'stroke-opacity': 0.9,
    }));
    if (a.mark && a.wp.length > 1) {
      const e = a.wp[Math.max(0, a.wp.length - 2)];
      const s = 0.015;
      for (const [dx, dy] of [[1, 1], [1, -1]]) {
        g.append(svgEl('line', {
          x1: e[0] - s * dx, y1: e[1] - s * dy, x2: e[0] + s * dx, y2: e[1] + s * dy,
          stroke: 'red', 'stroke-width': 0.006,
        }));
      }
    }
  }

  function thumbnail(p) {
    const sc = D.scenes[p.scene];
    const { svg, g } = shelfSvg(sc, 'thumb');
    drawState(g, sc, sc.start, null, 1, null, 0);
    p.actions.forEach((a, k) => drawSweep(g, a, k, 0.008));
    return svg;
  }

  // ---- cards ---------------------------------------------------------
  const tick = (ok) => (ok ? '✓' : '✗');
  // A noise level is named only where the run had more than one.
  const noiseLevels = uniq(D.pairs.map((p) => p.condition)).length;
  const noise = (p) => (noiseLevels > 1 ? ` · noise (mm) ${p.condition}` : '');

  function badges(p) {
    const b = h('div', { class: 'badges' });
    b.append(h('span', { class: 'badge ' + (p.d3.ok ? 'ok' : 'bad'), title: p.d3.why || '3D: every rule met' }, '3D ' + tick(p.d3.ok)));
    b.append(h('span', { class: 'badge ' + (p.d2.ok ? 'ok' : 'bad'), title: p.d2.why || '2D: every rule met' }, '2D ' + tick(p.d2.ok)));
    if (p.trials) {
      const [ok, n] = p.trials;
      b.append(h('span', { class: 'badge ' + (ok === n ? 'ok' : ok === 0 ? 'bad' : 'mid'), title: 'trials under noise' },
        `trials ${ok}/${n}`));
    }
    return b;
  }

  function card(p, i) {
    const what = p.actions.length === 1 ? '1 action' : `${p.actions.length} actions`;
    const c = h('div', { class: 'card ' + (p.success ? 'ok' : 'bad'), 'data-i': i, tabindex: 0, role: 'button' },
      h('div', { class: 'card-title' }, h('b', {}, p.name), ' · ', p.planner, noise(p)),
      h('div', { class: 'pic' }),
      badges(p),
      h('div', { class: 'why' }, p.success ? `${what}, ${p.exec_s.toFixed(1)} s` : (p.failure || p.status)));
    c.addEventListener('click', () => openViewer(i, true));
    c.addEventListener('keydown', (e) => { if (e.key === 'Enter') openViewer(i, true); });
    return c;
  }

  function drawThumb(c) {
    const pic = c.querySelector('.pic');
    if (pic.childElementCount) return;
    const p = D.pairs[+c.dataset.i];
    if (p.scene === null) pic.append(h('p', { class: 'note' }, 'no picture: the scene file could not be read'));
    else pic.append(thumbnail(p));
  }

  const cards = D.pairs.map(card);
  const grid = $('#grid');
  for (const c of cards) grid.append(c);
  if ('IntersectionObserver' in window) {
    const io = new IntersectionObserver((es) => {
      for (const e of es) if (e.isIntersecting) { drawThumb(e.target); io.unobserve(e.target); }
    }, { rootMargin: '400px' });
    cards.forEach((c) => io.observe(c));
  } else {
    cards.forEach(drawThumb);
  }

  // ---- the viewer ----------------------------------------------------
  const viewer = $('#viewer');
  let play = null;

  function stop() {
    if (play) { clearTimeout(play.timer); cancelAnimationFrame(play.raf); }
    play = null;
    viewer.dataset.playing = '0';
    const b = viewer.querySelector('.play');
    if (b) b.textContent = '▶ play';
  }

  function closeViewer() {
    stop();
    viewer.hidden = true;
    viewer.textContent = '';
  }

  function openViewer(i, autoplay) {
    stop();
    const p = D.pairs[i];
    viewer.textContent = '';
    viewer.hidden = false;
    viewer.dataset.i = i;
    const box = h('div', { class: 'box', role: 'dialog', 'aria-label': `${p.name} by ${p.planner}` });
    viewer.append(box);
    box.append(h('button', { class: 'close', title: 'close (Esc)', onclick: closeViewer }, '×'));
    box.append(h('h3', {}, `${p.name} · ${p.planner} · noise (mm) ${p.condition}`));
    box.append(badges(p));
    const facts = [
      `status: ${p.status}`,
      p.success ? 'success' : `failed: ${p.failure || p.status}`,
      `judged in ${p.evaluator}`,
      `planning ${p.plan_s.toFixed(3)} s`,
      `execution ${p.exec_s.toFixed(1)} s`,
    ];
    box.append(h('p', { class: 'facts' }, facts.join(' · ')));
    const tf = Object.entries(p.trial_failures);
    if (tf.length) box.append(h('p', { class: 'facts' }, 'failed trials: ' + tf.map(([k, v]) => `${k} (${v})`).join(', ')));
    if (p.scene === null) {
      box.append(h('p', { class: 'note' }, 'no picture: the scene file could not be read'));
      return;
    }
    const sc = D.scenes[p.scene];
    if (sc.note) box.append(h('p', { class: 'note' }, sc.note));
    const fs = frames(p);
    const { svg, g } = shelfSvg(sc, 'big');
    box.append(svg);
    const label = h('p', { class: 'step' });
    const controls = h('div', { class: 'controls' },
      h('button', { class: 'back', onclick: () => { stop(); show(Math.max(0, cur - 1)); } }, '◀ back'),
      h('button', { class: 'play', onclick: () => (play ? stop() : start()) }, '▶ play'),
      h('button', { class: 'step-btn', onclick: () => { stop(); if (cur < fs.length - 1) animate(cur + 1, null); } }, 'step ▶'));
    box.append(controls, label);
    let cur = 0;

    function caption(f) {
      const fr = fs[f];
      if (!fr.action) {
        return fs.length > 1 ? `start (${fs.length - 1} actions to play)` : (p.actions.length ? 'start (no executed states in this line)' : 'start: no actions planned');
      }
      const a = fr.action;
      const what = a.pick !== null && a.pick !== undefined ? `pick of obstacle ${a.pick}` : `${a.primitive}, obstacles ${a.objects.join(', ') || '–'}`;
      return `after action ${fr.k + 1} of ${p.actions.length}: ${what}` + (a.mark ? ` (${a.mark})` : '') + (a.failure ? ` — ${a.failure}` : '');
    }

    // Frame f, or between f−1 and f at share t with the arm at its tip.
    function draw(f, t) {
      g.querySelectorAll('.layer').forEach((e) => e.remove());
      const layer = svgEl('g', { class: 'layer' });
      g.append(layer);
      const fr = fs[f];
      const from = t < 1 && f > 0 ? fs[f - 1].state : null;
      drawState(layer, sc, fr.state, from, t, fr.action, Math.max(0, fr.k));
      for (let j = 1; j <= f; j++) drawSweep(layer, fs[j].action, fs[j].k, j === f ? 0.008 : 0.003);
      if (fr.action && t < 1) {
        const tip = along(fr.action.wp, t);
        if (tip) layer.append(svgEl('circle', { cx: tip[0], cy: tip[1], r: sc.arm_r, fill: '#333', 'fill-opacity': 0.35, class: 'arm' }));
      }
    }

    function show(f) {
      cur = f;
      draw(f, 1);
      viewer.dataset.frame = f;
      label.textContent = caption(f);
    }

    function animate(f, then) {
      const t0 = performance.now();
      const state = play || { timer: 0, raf: 0 };
      const stepper = (now) => {
        const t = Math.min(1, (now - t0) / MOVE_MS);
        if (t < 1) {
          draw(f, t);
          state.raf = requestAnimationFrame(stepper);
        } else {
          show(f);
          if (then) state.timer = setTimeout(then, HOLD_MS);
        }
      };
      label.textContent = caption(f);
      state.raf = requestAnimationFrame(stepper);
    }

    function next() {
      if (!play) return;
      if (cur >= fs.length - 1) { stop(); return; }
      animate(cur + 1, next);
    }

    function start() {
      if (fs.length < 2) return;
      play = { timer: 0, raf: 0 };
      viewer.dataset.playing = '1';
      controls.querySelector('.play').textContent = '❚❚ pause';
      if (cur >= fs.length - 1) show(0);
      play.timer = setTimeout(next, HOLD_MS / 2);
    }

    show(0);
    if (autoplay) start();
  }

  viewer.addEventListener('click', (e) => { if (e.target === viewer) closeViewer(); });
  document.addEventListener('keydown', (e) => { if (e.key === 'Escape' && !viewer.hidden) closeViewer(); });

  // ---- failures ------------------------------------------------------
  function drawFailures() {
    const list = $('#fail-list');
    list.textContent = '';
    const groups = new Map();
    D.pairs.forEach((p, i) => {
      if (p.success || !shown(p)) return;
      const why = p.failure || p.status;
      if (!groups.has(why)) groups.set(why, []);
      groups.get(why).push(i);
    });
    if (!groups.size) { list.append(h('p', {}, 'No failed pairs under these filters.')); return; }
    for (const [why, is] of [...groups].sort((a, b) => b[1].length - a[1].length)) {
      const items = is.map((i) => {
        const p = D.pairs[i];
        return h('button', { class: 'pair', onclick: () => openViewer(i, true) }, `${p.name} · ${p.planner}`);
      });
      list.append(h('details', {}, h('summary', {}, `${why} (${is.length})`), h('div', { class: 'pairs' }, ...items)));
    }
    const trials = new Map();
    for (const p of D.pairs) {
      if (!shown(p)) continue;
      for (const [k, v] of Object.entries(p.trial_failures)) trials.set(k, (trials.get(k) || 0) + v);
    }
    if (trials.size) {
      list.append(h('h3', {}, 'Failed trials under noise, by reason'));
      list.append(h('ul', {}, ...[...trials].sort((a, b) => b[1] - a[1]).map(([k, v]) => h('li', {}, `${k}: ${v}`))));
    }
  }

  // ---- filters applied -------------------------------------------------
  function apply() {
    drawTable();
    let n = 0;
    cards.forEach((c, i) => {
      const on = shown(D.pairs[i]);
      c.hidden = !on;
      n += on;
    });
    $('#f-count').textContent = `${n} of ${D.pairs.length} results`;
    drawFailures();
  }

  fillSelect('#f-folder', 'folder', uniq(D.pairs.map((p) => p.folder).concat(D.rows.map((r) => r.folder))));
  fillSelect('#f-planner', 'planner', uniq(D.pairs.map((p) => p.planner).concat(D.rows.map((r) => r.planner))));
  $('#f-outcome').addEventListener('change', (e) => { filter.outcome = e.target.value; apply(); });
  if (!D.rows.length) $('#table').hidden = true;
  if (!document.querySelector('#charts figure')) $('#charts').hidden = true;
  apply();
  document.body.dataset.ready = '1';
})();
