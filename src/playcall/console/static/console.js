// playcall console: plain JavaScript, no build step, nothing fetched but this console's API.
// The server pushes the live picture over the WebSocket /api/ws (docs/console.md); plays
// are called and faults injected over HTTP (operators only).
"use strict";

(function () {
  const SVG_NS = "http://www.w3.org/2000/svg";
  const PALETTE = ["#2f6fde", "#d9480f", "#2b8a3e", "#9c36b5", "#c2255c", "#1098ad", "#e67700", "#5c7cfa"];
  const MAP_SCALE = 40;          // SVG units per map unit
  const MAP_PAD = 22;
  const TIMELINE_WINDOW = 300;   // mission seconds shown at most
  const MAX_ALERTS_SHOWN = 60;
  const MAX_ACTIVITY_SHOWN = 60;

  const state = {
    fleet: null,
    session: { signed_in: false, role: "observer", name: null },
    vehicles: {},      // id -> status
    timelines: {},     // id -> samples
    trails: {},        // id -> points
    alerts: [],
    activity: [],
    colors: {},
    time: 0,           // mission time of the last message
    timeAt: 0,         // performance.now() then
    ws: null,
    wsUp: false,
    retry: 500,
    design: { list: [], current: null, cache: {} },
    dirty: { map: true, cards: true, timelines: true, alerts: true, activity: true, constraints: true },
    team: null,
  };

  // --- DOM helpers ---------------------------------------------------------------

  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    setAttrs(node, attrs);
    append(node, children);
    return node;
  }

  function sv(tag, attrs, ...children) {
    const node = document.createElementNS(SVG_NS, tag);
    setAttrs(node, attrs);
    append(node, children);
    return node;
  }

  function setAttrs(node, attrs) {
    if (!attrs) return;
    for (const [key, value] of Object.entries(attrs)) {
      if (value === null || value === undefined || value === false) continue;
      if (key === "text") node.textContent = value;
      else if (key === "class") node.setAttribute("class", value);
      else if (key === "dataset") Object.assign(node.dataset, value);
      else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
      else node.setAttribute(key, value === true ? "" : String(value));
    }
  }

  function append(node, children) {
    for (const child of children.flat(Infinity)) {
      if (child === null || child === undefined || child === false) continue;
      node.appendChild(typeof child === "string" || typeof child === "number"
        ? document.createTextNode(String(child)) : child);
    }
  }

  function $(id) { return document.getElementById(id); }

  function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); }

  function fmtTime(t) {
    if (t === null || t === undefined) return "-";
    if (t < 60) return `${t.toFixed(1)} s`;
    const m = Math.floor(t / 60);
    return `${m}:${String(Math.floor(t - 60 * m)).padStart(2, "0")}`;
  }

  function toast(message, kind) {
    const box = $("toasts");
    const item = el("div", { class: `toast ${kind || ""}`, "data-testid": "toast", text: message });
    box.appendChild(item);
    while (box.children.length > 4) box.removeChild(box.firstChild);
    setTimeout(() => item.remove(), kind === "error" ? 9000 : 5000);
  }

  function missionNow() {
    if (!state.fleet) return state.time;
    return state.time + ((performance.now() - state.timeAt) / 1000) * (state.fleet.time_scale || 1);
  }

  function kitOf(id) { return state.fleet.vehicles.find((v) => v.vehicle === id); }

  // --- HTTP ------------------------------------------------------------------------

  async function api(method, path, body) {
    const options = { method, credentials: "same-origin", headers: {} };
    if (body !== undefined) {
      options.headers["Content-Type"] = "application/json";
      options.body = JSON.stringify(body);
    }
    const response = await fetch(path, options);
    let data = null;
    try { data = await response.json(); } catch (e) { data = null; }
    return { status: response.status, ok: response.ok, data };
  }

  function refused(result) {
    const message = (result.data && result.data.error) || `HTTP ${result.status}`;
    const prefix = result.status === 403 ? "refused (403)" : result.status === 401
      ? "not signed in (401)" : `error ${result.status}`;
    toast(`${prefix}: ${message}`, "error");
    return result;
  }

  async function callPlay(target, play) {
    const path = target.team
      ? `/api/teams/${encodeURIComponent(target.team)}/call`
      : `/api/vehicles/${encodeURIComponent(target.vehicle)}/call`;
    const result = await api("POST", path, { play });
    if (!result.ok) return refused(result);
    const acked = Object.entries(result.data.acknowledged);
    const missing = acked.filter(([, ok]) => !ok).map(([v]) => v);
    const what = play || "cancel";
    const where = target.team ? `team ${target.team}` : target.vehicle;
    if (missing.length) toast(`${what} → ${where}: not yet acknowledged by ${missing.join(", ")}`, "");
    else toast(`${what} → ${where}: acknowledged`, "ok");
    return result;
  }

  async function inject(vehicle, sensor, value) {
    const result = await api("POST", `/api/vehicles/${encodeURIComponent(vehicle)}/sensors`,
      { sensor, value });
    if (!result.ok) return refused(result);
    const kit = kitOf(vehicle);
    const health = kit && kit.health_sensors.includes(sensor);
    const verb = value === null ? "released" : health ? (value ? "restored" : "failed")
      : (value ? "raised" : "cleared");
    toast(`${vehicle}: ${sensor} ${verb}`, "ok");
    return result;
  }

  // --- session ---------------------------------------------------------------------

  function renderSession() {
    const s = state.session;
    $("login-form").hidden = s.signed_in;
    $("session-info").hidden = !s.signed_in;
    const role = $("session-role");
    role.textContent = s.role;
    role.className = `role-badge ${s.role}`;
    $("session-name").textContent = s.name || "";
    document.body.dataset.role = s.signed_in ? s.role : "none";
    state.dirty.cards = true;
    state.dirty.teams = true;
    scheduleRender();
  }

  function mayAct() { return state.session.signed_in && state.session.role === "operator"; }

  async function login(role) {
    const body = { role, name: $("login-name").value.trim() || null };
    if (role === "operator") body.key = $("login-key").value;
    const result = await api("POST", "/api/login", body);
    if (!result.ok) { refused(result); return; }
    $("login-key").value = "";
    state.session = result.data;
    toast(`signed in as ${result.data.role} ${result.data.name}`, "ok");
    renderSession();
  }

  async function logout() {
    const result = await api("POST", "/api/logout");
    state.session = result.data || { signed_in: false, role: "observer", name: null };
    renderSession();
  }

  // --- the WebSocket -----------------------------------------------------------------

  function connect() {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${scheme}://${location.host}/api/ws`);
    state.ws = ws;
    ws.onopen = () => { state.wsUp = true; state.retry = 500; renderStatus(); };
    ws.onclose = () => {
      state.wsUp = false;
      renderStatus();
      setTimeout(connect, state.retry);
      state.retry = Math.min(state.retry * 2, 8000);
    };
    ws.onmessage = (event) => {
      let message;
      try { message = JSON.parse(event.data); } catch (e) { return; }
      onMessage(message);
    };
  }

  function setTime(t) {
    if (typeof t === "number") { state.time = t; state.timeAt = performance.now(); }
  }

  function pushUnique(list, items, key, limit) {
    const last = list.length ? list[list.length - 1][key] : -1;
    for (const item of items) if (item[key] > last) list.push(item);
    if (list.length > limit) list.splice(0, list.length - limit);
  }

  function onMessage(m) {
    switch (m.type) {
      case "snapshot":
        setTime(m.time);
        state.vehicles = {};
        for (const v of m.vehicles) state.vehicles[v.vehicle] = v;
        state.timelines = m.timelines;
        state.trails = m.trails;
        state.alerts = m.alerts;
        state.activity = m.activity;
        state.team = m.team || null;
        markAll();
        break;
      case "team":
        state.team = m.team;
        state.dirty.constraints = true;
        break;
      case "vehicle": {
        const v = m.vehicle;
        state.vehicles[v.vehicle] = v;
        pushUnique(state.timelines[v.vehicle] = state.timelines[v.vehicle] || [], m.samples, "n", 4000);
        pushUnique(state.trails[v.vehicle] = state.trails[v.vehicle] || [], m.trail, "n", 400);
        state.dirty.map = state.dirty.cards = state.dirty.timelines = true;
        break;
      }
      case "alert":
        pushUnique(state.alerts, [m.alert], "id", 500);
        setTime(m.alert.t);
        state.dirty.alerts = state.dirty.map = true;
        break;
      case "activity":
        pushUnique(state.activity, [m.activity], "id", 500);
        state.dirty.activity = true;
        break;
      case "tick":
      case "pong":
        setTime(m.time);
        state.dirty.timelines = true;
        break;
      default:
        break;
    }
    scheduleRender();
  }

  function markAll() {
    for (const key of Object.keys(state.dirty)) state.dirty[key] = true;
    scheduleRender();
  }

  let renderQueued = false;
  function scheduleRender() {
    if (renderQueued) return;
    renderQueued = true;
    requestAnimationFrame(() => {
      renderQueued = false;
      render();
    });
  }

  let lastTimelineRender = 0;
  function render() {
    if (!state.fleet) return;
    const d = state.dirty;
    if (d.map) { renderVehiclesOnMap(); d.map = false; }
    if (d.cards) { renderCards(); d.cards = false; }
    if (d.teams) { renderTeams(); d.teams = false; }
    if (d.constraints) { renderConstraints(); d.constraints = false; }
    if (d.alerts) { renderAlerts(); d.alerts = false; }
    if (d.activity) { renderActivity(); d.activity = false; }
    const now = performance.now();
    if (d.timelines && now - lastTimelineRender > 200) {
      renderTimelines();
      d.timelines = false;
      lastTimelineRender = now;
    } else if (d.timelines) {
      setTimeout(scheduleRender, 220);
    }
    renderStatus();
  }

  function renderStatus() {
    const line = $("status-line");
    clear(line);
    const f = state.fleet;
    line.appendChild(el("span", { class: `dot ${state.wsUp ? "on" : "off"}` }));
    const parts = [state.wsUp ? "live" : "reconnecting…"];
    if (f) {
      parts.push(f.mode === "embedded" ? "simulated in the console" : f.backend);
      if (f.time_scale && f.time_scale !== 1) parts.push(`time ×${f.time_scale}`);
      parts.push(`mission time ${fmtTime(missionNow())}`);
    }
    line.appendChild(document.createTextNode(parts.join(" · ")));
  }

  // --- the map ------------------------------------------------------------------------

  let mapGeom = null;

  function mapX(x) { return MAP_PAD + (x - mapGeom.minx) * MAP_SCALE; }
  function mapY(y) { return MAP_PAD + (mapGeom.maxy - y) * MAP_SCALE; }

  function buildMap() {
    const svg = $("map");
    clear(svg);
    const m = state.fleet.map;
    const [minx, miny, maxx, maxy] = m.bounds;
    mapGeom = { minx, miny, maxx, maxy };
    const width = (maxx - minx) * MAP_SCALE + 2 * MAP_PAD;
    const height = (maxy - miny) * MAP_SCALE + 2 * MAP_PAD;
    svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
    const grid = sv("g", { class: "map-grid" });
    const axis = sv("g", { class: "map-axis" });
    for (let x = Math.ceil(minx); x <= maxx; x += 1) {
      grid.appendChild(sv("line", { x1: mapX(x), x2: mapX(x), y1: mapY(miny), y2: mapY(maxy) }));
      if (x % 2 === 0) axis.appendChild(sv("text", { x: mapX(x), y: height - 6, "text-anchor": "middle", text: x }));
    }
    for (let y = Math.ceil(miny); y <= maxy; y += 1) {
      grid.appendChild(sv("line", { x1: mapX(minx), x2: mapX(maxx), y1: mapY(y), y2: mapY(y) }));
      if (y % 2 === 0) axis.appendChild(sv("text", { x: 4, y: mapY(y) + 3, text: y }));
    }
    const regions = sv("g", { id: "map-regions" });
    const labels = sv("g", { id: "map-labels" });
    const several = m.layers.length > 1;
    const points = (r) => r.polygon.map(([x, y]) => `${mapX(x)},${mapY(y)}`).join(" ");
    // the hubs first, as the background (one polygon for hubs of the same shape), then
    // every layer's other regions; with several layers, names only (descriptions in
    // the tooltips) and each layer in its own style
    const hubs = [];
    for (const layer of m.layers) {
      for (const r of layer.regions.filter((x) => x.hub)) {
        const shape = JSON.stringify(r.polygon);
        const same = hubs.find((h) => h.shape === shape);
        if (same) same.names.push(r.name); else hubs.push({ shape, region: r, layer, names: [r.name] });
      }
    }
    for (const h of hubs) {
      regions.appendChild(sv("polygon", {
        points: points(h.region), class: "region hub", id: `region-${h.layer.id}-${h.region.name}`,
        "data-region": h.region.name,
      }, sv("title", { text: `${h.names.join(" / ")}: ${h.region.description || "hub"}` })));
      regionText(labels, h.region, h.names.join(" · "), !several);
    }
    m.layers.forEach((layer, index) => {
      for (const r of layer.regions.filter((x) => !x.hub)) {
        regions.appendChild(sv("polygon", {
          points: points(r), class: `region ${index % 2 === 0 ? "plain" : "layer-1"}`,
          id: `region-${layer.id}-${r.name}`, "data-region": r.name, "data-layer": layer.id,
        }, sv("title", { text: `${r.name}: ${r.description || ""} (${layer.playbook})` })));
        regionText(labels, r, r.name, !several);
      }
    });
    const targets = sv("g", { id: "map-targets" });
    for (const t of m.targets) {
      const [x, y] = t.at;
      const s = 6;
      targets.appendChild(sv("path", {
        class: "target-mark",
        d: `M${mapX(x)} ${mapY(y) - s} L${mapX(x) + s} ${mapY(y)} L${mapX(x)} ${mapY(y) + s} L${mapX(x) - s} ${mapY(y)} Z`,
      }, sv("title", { text: `target ${t.name}` })));
      targets.appendChild(sv("text", { x: mapX(x) + 9, y: mapY(y) + 4, class: "target-label", text: t.name }));
    }
    svg.append(grid, regions, labels, targets, sv("g", { id: "map-dynamic" }), axis);
    const empty = m.layers.every((l) => l.regions.length === 0);
    let hint = "shaded: the region a vehicle is in · dashed line: to its goal region";
    if (several) {
      hint += " · " + m.layers.map((l, i) => `${i % 2 === 0 ? "solid" : "dotted"}: ${l.playbook} (${l.vehicles.join(", ")})`).join(" · ");
    }
    $("map-hint").textContent = empty ? "the playbooks have no region polygons to draw" : hint;
  }

  function regionText(labels, r, name, describe) {
    const [lx, ly] = r.label;
    const anchor = r.anchor || "middle";
    const corner = anchor === "start";
    const x0 = mapX(lx) + (corner ? 4 : 0);
    const y0 = mapY(ly) + (corner ? 15 : (describe && r.description && !r.hub ? -4 : 5));
    labels.appendChild(sv("text", {
      x: x0, y: y0, "text-anchor": anchor, class: `region-label${r.hub ? " hub" : ""}`,
      "data-region": r.name, text: name,
    }));
    if (describe && r.description) {
      const xs = r.polygon.map((p) => p[0]);
      const room = ((Math.max(...xs) - Math.min(...xs)) * MAP_SCALE - 10) / 5.6;
      labels.appendChild(sv("text", {
        x: x0, y: y0 + 14, "text-anchor": anchor, class: "region-desc",
        text: shorten(r.description, Math.max(8, Math.floor(room))),
      }));
    }
  }

  function shorten(text, n) { return text.length > n ? `${text.slice(0, n - 1)}…` : text; }

  function layerOf(vehicle) {
    return state.fleet.map.layers.find((l) => l.vehicles.includes(vehicle));
  }

  function regionCenter(layer, name) {
    const r = layer && layer.regions.find((x) => x.name === name);
    if (!r) return null;
    const xs = r.polygon.map((p) => p[0]);
    const ys = r.polygon.map((p) => p[1]);
    return [(Math.min(...xs) + Math.max(...xs)) / 2, (Math.min(...ys) + Math.max(...ys)) / 2];
  }

  function renderVehiclesOnMap() {
    const dyn = $("map-dynamic");
    if (!dyn) return;
    clear(dyn);
    for (const poly of document.querySelectorAll("#map-regions polygon")) {
      poly.classList.remove("occupied");
      poly.style.stroke = "";
      poly.style.fill = "";
    }
    const ids = state.fleet.vehicles.map((v) => v.vehicle);
    for (const id of ids) {
      const v = state.vehicles[id];
      const layer = layerOf(id);
      if (!v || !layer || !v.region) continue;
      const poly = document.getElementById(`region-${layer.id}-${v.region}`);
      if (poly && !poly.classList.contains("hub") && !poly.classList.contains("occupied")) {
        poly.classList.add("occupied");
        poly.style.stroke = state.colors[id];
        poly.style.fill = tint(state.colors[id], 0.18);
      }
    }
    for (const id of ids) {
      const color = state.colors[id];
      const trail = state.trails[id] || [];
      if (trail.length > 1) {
        dyn.appendChild(sv("polyline", {
          class: "trail", stroke: color,
          points: trail.map((p) => `${mapX(p.x).toFixed(1)},${mapY(p.y).toFixed(1)}`).join(" "),
        }));
      }
    }
    // vehicles at (nearly) the same place are fanned out around it, so that each shows
    const placed = ids.filter((id) => state.vehicles[id] && state.vehicles[id].position);
    const offsets = {};
    const groups = [];
    for (const id of placed) {
      const [x, y] = state.vehicles[id].position;
      const group = groups.find((g) => Math.hypot(g.x - x, g.y - y) < 0.35);
      if (group) group.ids.push(id); else groups.push({ x, y, ids: [id] });
    }
    for (const g of groups) {
      g.ids.forEach((id, i) => {
        const angle = (2 * Math.PI * i) / g.ids.length - Math.PI / 2;
        offsets[id] = g.ids.length > 1 ? [12 * Math.cos(angle), 12 * Math.sin(angle), i] : [0, 0, 0];
      });
    }
    for (const id of placed) {
      const v = state.vehicles[id];
      const color = state.colors[id];
      const [ox, oy, rank] = offsets[id];
      const x = v.position[0] + ox / MAP_SCALE;
      const y = v.position[1] - oy / MAP_SCALE;
      const layer = layerOf(id);
      const hub = layer && v.goal === layer.hub;
      const goal = v.goal && v.goal !== v.region && !hub ? regionCenter(layer, v.goal) : null;
      if (goal && v.link !== "lost") {
        dyn.appendChild(sv("line", {
          class: "goal-line", stroke: color,
          x1: mapX(x), y1: mapY(y), x2: mapX(goal[0]), y2: mapY(goal[1]),
        }));
      }
      const g = sv("g", { class: "vehicle", "data-vehicle": id, "data-region": v.region || "" });
      if (v.fallback || (v.failed && v.failed.length)) {
        g.appendChild(sv("circle", { class: "vehicle-ring", cx: mapX(x), cy: mapY(y), r: 14 }));
      }
      g.appendChild(sv("circle", {
        class: `vehicle-dot${v.link === "lost" ? " lost" : ""}`, cx: mapX(x), cy: mapY(y), r: 9,
        fill: color,
      }, sv("title", { text: `${id}: ${v.play || "no play"} in ${v.region}` })));
      g.appendChild(sv("text", {
        class: "vehicle-label", x: mapX(x) + 12, y: mapY(y) - 10 + 15 * rank, fill: color,
        text: v.link === "lost" ? `${id} (LOST)` : id,
      }));
      dyn.appendChild(g);
    }
  }

  function tint(hex, alpha) {
    const n = parseInt(hex.slice(1), 16);
    return `rgba(${(n >> 16) & 255}, ${(n >> 8) & 255}, ${n & 255}, ${alpha})`;
  }

  // --- vehicle cards --------------------------------------------------------------------

  function renderCards() {
    const box = $("cards");
    const ids = state.fleet.vehicles.map((v) => v.vehicle);
    if (box.children.length !== ids.length) {
      clear(box);
      for (const id of ids) box.appendChild(el("div", { class: "card", id: `card-${id}`, "data-testid": `card-${id}` }));
    }
    for (const id of ids) fillCard($(`card-${id}`), id);
  }

  function chip(text, cls, title) { return el("span", { class: `chip ${cls || ""}`, text, title }); }

  // A card has three parts, each rebuilt only when what it shows changes (so that a
  // button is never replaced under the pointer while it is being clicked).
  function fillCard(card, id) {
    const kit = kitOf(id);
    const v = state.vehicles[id] || { link: "unseen", sensors: {}, behaviors: [], failed: [] };
    const color = state.colors[id];
    card.style.borderTopColor = color;
    card.classList.toggle("alarm", v.link === "lost" || (v.failed || []).length > 0 || v.fallback);
    if (!card.firstChild) {
      card.append(el("div", { class: "card-head" }), el("div", { class: "kv" }), el("div", { class: "card-actions" }));
    }
    const [head, body, actions] = card.children;
    update(head, [v.link, kit.playbook], () => cardHead(id, kit, v, color));
    update(body, [v.play, v.contingency, v.fallback, v.region, v.goal, v.behaviors, v.sensors,
      v.fsa_state, v.step, v.simulated, v.fuel && v.fuel.toFixed(3), v.storage && v.storage.toFixed(3)],
    () => cardBody(id, kit, v));
    update(actions, [mayAct(), v.play, v.sensors, v.simulated], () => cardActions(id, kit, v));
  }

  function update(node, inputs, build) {
    const signature = JSON.stringify(inputs);
    if (node.dataset.signature === signature) return;
    node.dataset.signature = signature;
    clear(node);
    append(node, [build()]);
  }

  function cardHead(id, kit, v, color) {
    return [
      el("span", { class: "swatch", style: `background:${color}` }),
      el("h3", { text: id }),
      el("span", { class: `link ${v.link}`, "data-testid": `link-${id}`, text: v.link }),
      el("span", { class: "playbook", text: kit.playbook || "" }),
    ];
  }

  function cardBody(id, kit, v) {
    const playCell = el("div", { class: "v", "data-testid": `play-${id}` },
      v.play ? el("span", { class: "play-name", text: v.play }) : el("span", { class: "play-none", text: "no play" }));
    if (v.contingency) {
      playCell.appendChild(el("span", { class: "banner contingency", "data-testid": `contingency-${id}`, text: `contingency ${v.contingency}` }));
    }
    if (v.fallback) playCell.appendChild(el("span", { class: "banner fallback", text: "FALLBACK" }));
    const where = el("div", { class: "v", "data-testid": `region-${id}` }, el("strong", { text: v.region || "-" }));
    if (v.goal && v.goal !== v.region) where.appendChild(el("span", { class: "small", text: `  → heading to ${v.goal}` }));
    // the controller's behaviors are performed in its goal region: on the way there
    // they are shown as pending
    const pending = v.goal && v.goal !== v.region;
    const behaviors = el("div", { class: "v chips", "data-testid": `behaviors-${id}` },
      (v.behaviors || []).length
        ? [v.behaviors.map((b) => chip(b, pending ? "behavior pending" : "behavior",
          pending ? `once in ${v.goal}` : "performing")),
        pending ? el("span", { class: "small", text: `once in ${v.goal}` }) : null]
        : el("span", { class: "small", text: "none" }));
    const mission = el("div", { class: "v chips", "data-testid": `mission-${id}` },
      kit.mission_sensors.map((s) => chip(s, v.sensors[s] ? "on" : "off", v.sensors[s] ? "true" : "false")));
    const health = el("div", { class: "v chips", "data-testid": `health-${id}` },
      kit.health_sensors.map((s) => chip(v.sensors[s] === false ? `${s} FAILED` : s,
        v.sensors[s] === false ? "failed" : "ok")));
    const fsa = el("div", { class: "v small", "data-testid": `fsa-${id}` },
      `state ${v.fsa_state ?? "-"} · step ${v.step ?? "-"}`);
    const out = [
      el("div", { class: "k", text: "Play" }), playCell,
      el("div", { class: "k", text: "Region" }), where,
      el("div", { class: "k", text: "Behaviors" }), behaviors,
      el("div", { class: "k", text: "Mission" }), mission,
      el("div", { class: "k", text: "Health" }), health,
      el("div", { class: "k", text: "Controller" }), fsa,
    ];
    if (v.simulated) {
      const fuel = v.fuel ?? 0;
      const storage = v.storage ?? 0;
      const reserve = state.fleet.world.fuel_reserve ?? 0.2;
      // the tank is called by the vehicle's own sensor (Fuel, Battery ...), else "energy"
      const energy = kit.energy || "energy";
      const tank = energy.charAt(0).toUpperCase() + energy.slice(1);
      out.push(el("div", { class: "k", text: `${tank} / data` }), el("div", { class: "v small" },
        el("span", { class: `meter${fuel <= reserve ? " low" : ""}`, title: `${energy} ${(100 * fuel).toFixed(0)} %` },
          el("span", { style: `width:${(100 * fuel).toFixed(1)}%` })),
        `${(100 * fuel).toFixed(0)} %  `,
        el("span", { class: "meter storage", title: `storage ${(100 * storage).toFixed(0)} %` },
          el("span", { style: `width:${(100 * storage).toFixed(1)}%` })),
        `${(100 * storage).toFixed(0)} %`));
    }
    return out;
  }

  function cardActions(id, kit, v) {
    const can = mayAct();
    const why = can ? null : "observers cannot call plays: sign in as an operator";
    const plays = el("div", { class: "button-row" }, el("span", { class: "label", text: "Call" }));
    for (const play of kit.plays) {
      plays.appendChild(el("button", {
        type: "button", class: `play-button${v.play === play ? " active" : ""}`,
        "data-testid": `call-${id}-${play}`, disabled: !can, title: why || `call ${play} on ${id}`,
        text: play, onclick: () => callPlay({ vehicle: id }, play),
      }));
    }
    plays.appendChild(el("button", {
      type: "button", class: "play-button", "data-testid": `call-${id}-cancel`, disabled: !can || !v.play,
      title: why || "cancel the play", text: "Cancel", onclick: () => callPlay({ vehicle: id }, null),
    }));
    const actions = [plays];
    if (v.simulated) {
      const faults = el("div", { class: "button-row" }, el("span", { class: "label", text: "Faults" }));
      for (const s of kit.health_sensors) {
        const failed = v.sensors[s] === false;
        faults.appendChild(el("button", {
          type: "button", class: `fault-button ${failed ? "restore" : "fail"}`,
          "data-testid": `fault-${id}-${s}`, disabled: !can,
          title: why || (failed ? `restore ${s}` : `fail the health sensor ${s}`),
          text: failed ? `Restore ${s}` : `Fail ${s}`, onclick: () => inject(id, s, failed),
        }));
      }
      for (const s of kit.mission_sensors) {
        const on = !!v.sensors[s];
        faults.appendChild(el("button", {
          type: "button", class: "fault-button", "data-testid": `fault-${id}-${s}`, disabled: !can,
          title: why || (on ? `clear ${s}` : `raise ${s}`),
          text: on ? `Clear ${s}` : `Raise ${s}`, onclick: () => inject(id, s, !on),
        }));
      }
      actions.push(faults);
    }
    if (!can) actions.push(el("div", { class: "observer-note", text: "Sign in as an operator to call plays and inject faults." }));
    return actions;
  }

  function renderTeams() {
    const box = $("teams");
    clear(box);
    const can = mayAct();
    if (!state.fleet.teams.length) { box.appendChild(el("p", { class: "empty", text: "no teams" })); return; }
    for (const team of state.fleet.teams) {
      const row = el("div", { class: "team-row" }, el("span", { class: "team-name", text: team.team }));
      for (const play of team.plays) {
        row.appendChild(el("button", {
          type: "button", class: "play-button", "data-testid": `team-${team.team}-${play}`,
          disabled: !can, title: can ? `call ${play} on ${team.members.join(", ")}` : "observers cannot call plays",
          text: play, onclick: () => callPlay({ team: team.team }, play),
        }));
      }
      row.appendChild(el("button", {
        type: "button", class: "play-button", disabled: !can, text: "Cancel",
        onclick: () => callPlay({ team: team.team }, null),
      }));
      row.appendChild(el("div", { class: "team-members", text: team.members.join(", ") }));
      box.appendChild(row);
    }
  }

  // --- team constraints (the team coordinator, docs/team.md) -----------------------------

  function constraintRow(c, live, contracts) {
    const li = el("li", { class: `constraint ${c.kind}`, "data-testid": `constraint-${c.name}` });
    li.appendChild(el("span", { class: "constraint-name", text: c.name, title: c.summary }));
    if (!live && (c.kind === "at_most" || c.kind === "separation" || c.kind === "coverage")) {
      li.appendChild(el("span", { class: "hint", text: "no status yet", title: c.summary }));
    } else if (c.kind === "at_most" || c.kind === "separation") {
      for (const r of c.regions) {
        const who = r.holders.length ? r.holders.join(", ") : "free";
        const cls = r.ok ? (r.holders.length || r.reserved.length ? "held" : "free") : "broken";
        const parts = [`${r.region}: ${who}`];
        if (r.reserved.length) parts.push(`reserved for ${r.reserved.join(", ")} (lost)`);
        if (r.arriving.length) parts.push(`${r.arriving.join(", ")} ${contracts ? "has the token" : "arriving"}`);
        if (r.waiting.length) parts.push(`${r.waiting.join(", ")} waiting`);
        li.appendChild(el("span", { class: `holder ${cls}`, text: parts.join(" · ") }));
      }
    } else if (c.kind === "coverage") {
      const texts = {
        covered: `${c.region} covered by ${c.covered_by.join(", ")}`,
        reaching: `${c.region}: ${c.play} called, reaching it`,
        uncovered: `${c.region} NOT covered`,
        "not-called": `${c.region}: ${c.play} not called`,
      };
      li.appendChild(el("span", {
        class: `indicator ${c.indicator}`, "data-testid": `coverage-${c.name}`,
        title: c.summary, text: texts[c.indicator] || c.indicator,
      }));
      if (c.waiting.length) li.appendChild(el("span", { class: "hint", text: `${c.waiting.join(", ")} waiting for a relief` }));
    } else {
      li.appendChild(el("span", { class: "hint", text: c.kind === "guarantee" ? "guaranteed" : "assumed", title: c.summary }));
    }
    return li;
  }

  function renderConstraints() {
    const panel = $("constraints-panel");
    const t = state.team;
    panel.hidden = !t;
    if (!t) return;
    const contracts = t.mode === "contracts";
    $("constraints-step").textContent = contracts
      ? "contracts: every vehicle its own controller, tokens on the bus"
      : (t.step === null ? "starting" : `joint step ${t.step}`);
    // a console joined to another operator's fleet shows the status that coordinator publishes
    const remote = t.remote || null;
    const live = !remote || remote.received;
    const source = $("team-source");
    source.hidden = !remote;
    source.classList.toggle("stale", Boolean(remote && remote.stale));
    if (remote) {
      if (!remote.received) {
        $("constraints-step").textContent = "no status yet";
        source.textContent = "waiting for the team coordinator's status on the bus (it runs where the fleet runs)";
      } else {
        const when = remote.ts_ms ? new Date(remote.ts_ms).toLocaleTimeString() : "?";
        source.textContent = remote.stale
          ? `the team coordinator is silent (last status at ${when}): this picture may be out of date`
          : "status published by the team coordinator of the fleet (on the bus)";
      }
    }
    const banner = $("team-fallback");
    const lost = Object.entries(t.lost || {});
    banner.hidden = !(t.fallback || t.joint_fallback);
    banner.textContent = t.fallback
      ? `SAFE FALLBACK: ${lost.map(([v, r]) => `${v} lost, ${r.join(", ") || "nothing"} reserved`).join("; ")}`
      : (t.joint_fallback ? "the joint controller runs in fallback" : "");
    const list = $("constraints");
    clear(list);
    for (const c of t.constraints) list.appendChild(constraintRow(c, live, contracts));
  }

  // --- alerts and activity ---------------------------------------------------------------

  function renderAlerts() {
    const list = $("alerts");
    clear(list);
    const items = state.alerts.slice(-MAX_ALERTS_SHOWN).reverse();
    if (!items.length) list.appendChild(el("li", { class: "info", text: "No alerts." }));
    for (const a of items) {
      list.appendChild(el("li", { class: a.level, "data-kind": a.kind, "data-testid": "alert" },
        el("span", { class: "t", text: fmtTime(a.t) }), el("span", { text: a.message })));
    }
    const danger = state.alerts.filter((a) => a.level === "danger").length;
    $("alert-count").textContent = state.alerts.length ? `${state.alerts.length} (${danger} serious)` : "";
  }

  function renderActivity() {
    const list = $("activity");
    clear(list);
    const items = state.activity.slice(-MAX_ACTIVITY_SHOWN).reverse();
    if (!items.length) list.appendChild(el("li", { text: "No calls yet." }));
    for (const a of items) {
      const by = a.by || {};
      list.appendChild(el("li", { "data-testid": "activity", title: `from ${by.remote}` },
        el("span", { class: "t", text: fmtTime(a.t) }), el("span", { text: a.message })));
    }
  }

  // --- timelines ----------------------------------------------------------------------

  const GROUPS = [
    { key: "plays", title: "PLAYS", color: "#7048e8" },
    { key: "mission_sensors", title: "MISSION", color: "#1c7ed6" },
    { key: "health_sensors", title: "HEALTH", color: "#2b8a3e" },
    { key: "behaviors", title: "BEHAVIORS", color: "#e8590c" },
    { key: "regions", title: "REGIONS", color: "#0c8599" },
  ];

  function laneValue(group, name, sample) {
    switch (group) {
      case "plays": return sample.play === name;
      case "mission_sensors":
      case "health_sensors": return sample.sensors[name] === true;
      case "behaviors": return sample.behaviors.includes(name);
      case "regions": return sample.region === name;
      default: return false;
    }
  }

  function renderTimelines() {
    const box = $("timelines");
    clear(box);
    const now = missionNow();
    const t1 = Math.max(now, 10);
    const t0 = Math.max(0, t1 - TIMELINE_WINDOW);
    for (const kit of state.fleet.vehicles) {
      box.appendChild(timeline(kit, state.timelines[kit.vehicle] || [], t0, t1, now));
    }
  }

  function timeline(kit, samples, t0, t1, now) {
    const id = kit.vehicle;
    const labelW = 170;
    const width = 1000;
    const lane = 13;
    const gap = 7;
    const plotW = width - labelW - 10;
    const x = (t) => labelW + ((t - t0) / (t1 - t0)) * plotW;
    const svg = sv("svg", { "data-testid": `timeline-${id}` });
    let y = 4;
    for (const group of GROUPS) {
      const names = kit[group.key] || [];
      if (!names.length) continue;
      const top = y;
      for (const name of names) {
        svg.appendChild(sv("rect", { class: "tl-lane-bg", x: labelW, y, width: plotW, height: lane - 2 }));
        svg.appendChild(sv("text", { class: "tl-lane-label", x: labelW - 6, y: y + lane - 4, "text-anchor": "end", text: name }));
        for (let i = 0; i < samples.length; i += 1) {
          const s = samples[i];
          const start = Math.max(s.t, t0);
          const end = Math.min(i + 1 < samples.length ? samples[i + 1].t : now, t1);
          if (end <= start) continue;
          const on = laneValue(group.key, name, s);
          let fill = on ? group.color : null;
          if (group.key === "health_sensors" && s.sensors[name] === false) fill = "#e03131";
          if (!fill) continue;
          svg.appendChild(sv("rect", {
            x: x(start), y: y + 1, width: Math.max(1, x(end) - x(start)), height: lane - 4, fill,
            opacity: group.key === "health_sensors" && on ? 0.55 : 0.9,
          }));
        }
        y += lane;
      }
      svg.appendChild(sv("text", { class: "tl-group-label", x: 4, y: (top + y) / 2 + 3, fill: group.color, text: group.title }));
      svg.appendChild(sv("rect", { x: 0, y: top, width: 2.5, height: y - top - 2, fill: group.color }));
      y += gap;
    }
    const axis = sv("g", { class: "tl-axis" });
    const span = t1 - t0;
    const step = span <= 30 ? 5 : span <= 90 ? 10 : span <= 200 ? 20 : 30;
    for (let t = Math.ceil(t0 / step) * step; t <= t1; t += step) {
      axis.appendChild(sv("line", { x1: x(t), x2: x(t), y1: 4, y2: y - gap }));
      axis.appendChild(sv("text", { x: x(t), y: y + 6, "text-anchor": "middle", text: `${t}s` }));
    }
    svg.insertBefore(axis, svg.firstChild);
    if (now >= t0 && now <= t1) svg.appendChild(sv("line", { class: "tl-now", x1: x(now), x2: x(now), y1: 2, y2: y - gap }));
    const height = y + 12;
    svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
    return el("div", { class: "timeline-block" },
      el("h3", {}, el("span", { class: "swatch", style: `background:${state.colors[id]}` }), id,
        el("span", { class: "small", text: `  ${samples.length} changes` })),
      svg);
  }

  // --- design view --------------------------------------------------------------------

  async function loadPlaybooks() {
    const result = await api("GET", "/api/playbooks");
    if (!result.ok) return;
    state.design.list = result.data;
    const list = $("playbooks");
    clear(list);
    for (const pb of result.data) {
      list.appendChild(el("li", {}, el("button", {
        type: "button", "data-id": pb.id, "data-testid": `playbook-${pb.id}`,
        onclick: () => showPlaybook(pb.id),
      }, el("strong", { text: pb.name }), el("span", { class: "pb-vehicles",
        text: pb.in_fleet ? `flown by ${pb.vehicles.join(", ")}` : "design file" }))));
    }
    if (!state.design.current && result.data.length) showPlaybook(result.data[0].id);
  }

  async function showPlaybook(ident) {
    state.design.current = ident;
    for (const b of document.querySelectorAll("#playbooks button")) b.classList.toggle("active", b.dataset.id === ident);
    const body = $("design-body");
    let data = state.design.cache[ident];
    if (!data) {
      clear(body);
      body.appendChild(el("p", { class: "empty", text: "Analysing…" }));
      const result = await api("GET", `/api/playbooks/${encodeURIComponent(ident)}`);
      if (!result.ok) { refused(result); return; }
      data = state.design.cache[ident] = result.data;
    }
    if (state.design.current === ident) renderAnalysis(data);
  }

  async function checkDraft() {
    const text = $("draft-text").value;
    if (!text.trim()) { toast("paste a playbook first", "error"); return; }
    for (const b of document.querySelectorAll("#playbooks button")) b.classList.remove("active");
    state.design.current = "<draft>";
    const body = $("design-body");
    clear(body);
    body.appendChild(el("p", { class: "empty", text: "Analysing the draft…" }));
    const result = await api("POST", "/api/playbooks/check", { yaml: text });
    if (state.design.current !== "<draft>") return;
    if (!result.ok) {
      clear(body);
      const panel = el("div", { class: "panel" }, el("h3", { text: `The draft cannot be analysed: ${result.data ? result.data.error : result.status}` }));
      for (const d of (result.data && result.data.diagnostics) || []) panel.appendChild(el("div", { class: "diag", text: d.text }));
      body.appendChild(panel);
      return;
    }
    renderAnalysis(result.data);
  }

  function cell(value) {
    return value === null || value === undefined || value === ""
      ? el("td", { class: "dash", text: "-" }) : el("td", { text: String(value) });
  }

  function table(caption, columns, rows, testid) {
    return el("table", { class: "tbl", "data-testid": testid },
      el("caption", { text: caption }),
      el("thead", {}, el("tr", {}, columns.map((c) => el("th", { text: c })))),
      el("tbody", {}, rows.length ? rows.map((r) => el("tr", {}, columns.map((c) => cell(r[c]))))
        : el("tr", { class: "note" }, el("td", { colspan: columns.length, text: "none" }))));
  }

  function renderAnalysis(data) {
    const body = $("design-body");
    clear(body);
    const t = data.tables;
    const head = el("div", { class: "panel design-head" },
      el("h2", { text: data.name }),
      el("span", { class: `verdict ${data.realizable ? "yes" : "no"}`, "data-testid": "verdict",
        text: data.realizable ? "REALIZABLE" : "UNREALIZABLE" }),
      el("span", { class: "small", text: `${data.source} · vehicles ${data.vehicles.join(", ")} · checked in ${(1000 * data.timings.realizability_s).toFixed(0)} ms` }));
    body.appendChild(head);
    if (data.description) head.appendChild(el("div", { class: "small", text: data.description }));
    if (data.controller) {
      head.appendChild(el("div", { class: "small", "data-testid": "controller-size",
        text: `controller: symbolic, ${data.controller.bdd_nodes} BDD nodes, ${data.controller.goals} goals, verified` }));
    }
    if (!data.realizable && data.explanation) body.appendChild(explanation(data.explanation));
    const plays = el("div", { class: "panel" },
      table("Plays (the paper's Tables 5–7)", t.play_columns, t.plays, "plays-table"));
    const descriptions = t.plays.filter((p) => p.description);
    if (descriptions.length) {
      plays.appendChild(el("ul", { class: "small" }, descriptions.map((p) => el("li", {}, el("strong", { text: p.Command }), `: ${p.description}`))));
    }
    body.appendChild(plays);
    body.appendChild(el("div", { class: "panel" },
      table("Contingencies (Table 4)", t.contingency_columns, t.contingencies, "contingencies-table")));
    body.appendChild(el("div", { class: "two-col" },
      el("div", { class: "panel" }, table("Behaviors", ["name", "task", "description"], t.behaviors, "behaviors-table")),
      el("div", { class: "panel" }, table("Sensors", ["name", "kind", "description"], t.sensors, "sensors-table"))));
    body.appendChild(el("div", { class: "panel" }, table("Regions", ["name", "neighbours", "description"],
      t.regions.map((r) => ({ ...r, name: r.hub ? `${r.name} (hub)` : r.name, neighbours: r.neighbours.join(", ") })), "regions-table"),
      t.assumptions.length ? el("p", { class: "small" }, "Assumptions: ", t.assumptions.map((a) => el("code", { text: `${a}  ` }))) : null,
      t.guarantees.length ? el("p", { class: "small" }, "Guarantees: ", t.guarantees.map((a) => el("code", { text: `${a}  ` }))) : null));
    if (data.warnings.length) {
      body.appendChild(el("div", { class: "panel" }, el("h3", { text: "Warnings" }),
        data.warnings.map((w) => el("div", { class: "suggestion", text: w.text }))));
    }
    body.appendChild(specPanel(data.spec));
  }

  const PART_TITLES = {
    env_init: "Environment initial condition (θe)",
    env_safety: "Environment safety (□ρe)",
    env_liveness: "Environment liveness (□◇Je)",
    sys_init: "System initial condition (θs)",
    sys_safety: "System safety (□ρs)",
    sys_liveness: "System liveness (□◇Js)",
  };

  function specPanel(spec) {
    const panel = el("div", { class: "panel", "data-testid": "spec" },
      el("h3", { text: "Generated GR(1) specification" }),
      el("p", { class: "small" }, "(θe ∧ □ρe ∧ ⋀□◇Je) → (θs ∧ □ρs ∧ ⋀□◇Js) · ",
        `${spec.variables.length} variables · every formula with where it comes from`));
    for (const [part, formulas] of Object.entries(spec.parts)) {
      const details = el("details", { class: "spec-part", open: part.endsWith("liveness") || part.endsWith("init") },
        el("summary", {}, PART_TITLES[part] || part, el("span", { class: "n", text: `  ${formulas.length}` })));
      for (const f of formulas) {
        details.appendChild(el("div", { class: "formula" },
          el("div", { class: "f", text: f.unicode }),
          el("div", { class: "prov" }, f.provenance.map((p) => el("span", {},
            el("span", { class: "tag", text: `${p.kind} ${p.name}` }),
            p.template ? `template ${p.template} ` : "",
            p.line ? `line ${p.line}${p.field ? ` (${p.field})` : ""} ` : "",
            p.detail ? `— ${p.detail} ` : "")))));
      }
      panel.appendChild(details);
    }
    return panel;
  }

  function explanation(ex) {
    const panel = el("div", { class: "panel", "data-testid": "explanation" },
      el("h3", { text: "Why it is unrealizable" }),
      el("p", { class: "small", text: `A ${ex.minimal ? "minimal " : ""}unrealizable core: removing any one of these makes the playbook realizable (${ex.checks} checks).` }),
      el("ul", { class: "explain-core" }, ex.core.map((e) => el("li", {},
        el("strong", { text: `${e.kind} ${e.name}` }), `: ${e.description}`,
        e.location && e.location.line ? el("span", { class: "small", text: ` (line ${e.location.line})` }) : null))));
    const cp = ex.counterplay;
    if (cp) {
      panel.appendChild(el("h3", { text: "Counter-play: how the environment defeats the vehicle" }));
      panel.appendChild(el("p", { text: cp.summary }));
      const columns = ["step", "play", "sensors", "region", "behaviors", "note"];
      const rows = cp.steps.map((s) => ({
        step: s.step, play: s.play, region: s.region, note: s.note,
        sensors: Object.entries(s.sensors).filter(([, v]) => v).map(([k]) => k).join(", ") || null,
        behaviors: s.behaviors.join(", ") || null,
      }));
      const tbl = table(`blocked goal: ${cp.blocked_goal}${cp.loop_start !== null ? ` · repeats from step ${cp.loop_start}` : ""}`, columns, rows, "counterplay-table");
      if (cp.loop_start !== null) {
        const tr = tbl.querySelectorAll("tbody tr")[cp.steps.findIndex((s) => s.step === cp.loop_start)];
        if (tr) tr.classList.add("loop-start");
      }
      panel.appendChild(tbl);
    }
    if (ex.suggestions.length) {
      panel.appendChild(el("h3", { text: "Suggestions" }));
      for (const s of ex.suggestions) {
        panel.appendChild(el("div", { class: "suggestion" }, el("div", { text: s.message }),
          el("div", { class: "fix" }, el("strong", { text: "fix: " }), s.fix)));
      }
    }
    return panel;
  }

  // --- views and start-up ------------------------------------------------------------------

  function showView(name) {
    for (const tab of document.querySelectorAll(".tab")) tab.classList.toggle("active", tab.dataset.view === name);
    $("view-mission").hidden = name !== "mission";
    $("view-design").hidden = name !== "design";
    if (name === "design" && !state.design.list.length) loadPlaybooks();
    if (location.hash !== `#${name}`) history.replaceState(null, "", `#${name}`);
  }

  async function start() {
    for (const tab of document.querySelectorAll(".tab")) tab.addEventListener("click", () => showView(tab.dataset.view));
    $("login-form").addEventListener("submit", (e) => { e.preventDefault(); login("operator"); });
    $("login-observer").addEventListener("click", () => login("observer"));
    $("logout").addEventListener("click", logout);
    $("draft-check").addEventListener("click", checkDraft);
    const [fleet, session] = await Promise.all([api("GET", "/api/fleet"), api("GET", "/api/session")]);
    state.fleet = fleet.data;
    state.session = session.data;
    state.fleet.vehicles.forEach((v, i) => { state.colors[v.vehicle] = PALETTE[i % PALETTE.length]; });
    $("fleet-name").textContent = `fleet ${state.fleet.fleet}`;
    document.title = `playcall console: ${state.fleet.fleet}`;
    buildMap();
    renderSession();
    markAll();
    connect();
    setInterval(() => { state.dirty.timelines = true; scheduleRender(); }, 1000);
    showView(location.hash === "#design" ? "design" : "mission");
    document.body.dataset.ready = "true";
  }

  window.playcallConsole = { state, callPlay, inject, login, logout, showView, api };
  document.addEventListener("DOMContentLoaded", start);
})();
