// granvid dashboard: polls the JSON API (no build step, no dependency).
"use strict";

const POLL_MS = 500;          // events and cameras
const PICTURE_MS = 1000;      // the cameras' latest frames
const seenAt = new Map();     // event id -> when this page first showed it (Unix s)
let lastEvents = "", lastCameras = "", lastPicture = 0, selected = null;

const $ = (sel) => document.querySelector(sel);

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v;
    else if (k.startsWith("data-")) e.setAttribute(k, v);
    else e[k] = v;
  }
  for (const c of children) e.append(c instanceof Node ? c : document.createTextNode(c ?? ""));
  return e;
}

async function getJSON(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) {
    let why = r.statusText;
    try { why = (await r.json()).detail || why; } catch (_) { /* not JSON */ }
    throw new Error(`${r.status} ${why}`);
  }
  return r.json();
}

function when(t) {
  return t == null ? "–" : new Date(t * 1000).toLocaleString();
}

function fmt(x, digits = 2) {
  return x == null ? "–" : Number(x).toFixed(digits);
}

function setStatus(text, bad = false) {
  const s = $("#status");
  s.textContent = text;
  s.classList.toggle("bad", bad);
}

// -- tabs ------------------------------------------------------------------------------------
function showTab() {
  const name = (location.hash || "#cameras").slice(1);
  for (const t of document.querySelectorAll(".tab")) t.classList.toggle("active", t.id === `tab-${name}`);
  for (const a of document.querySelectorAll("nav a")) a.classList.toggle("active", a.dataset.tab === name);
}

// -- cameras ---------------------------------------------------------------------------------
function renderCameras(cams) {
  const box = $("#cameras");
  const key = JSON.stringify(cams.map((c) => [c.name, c.status, c.frame, c.objects]));
  if (key === lastCameras) return;
  lastCameras = key;
  if (!cams.length) return;
  const keep = new Map([...box.querySelectorAll(".camera")].map((c) => [c.dataset.camera, c]));
  box.querySelector(".empty")?.remove();
  for (const c of cams) {
    let card = keep.get(c.name);
    if (!card) {
      card = el("div", { class: "camera", "data-camera": c.name },
        el("h2", {}, el("span", { class: "name" }, c.name), el("span", { class: "badge" })),
        el("img", { alt: `latest frame of ${c.name}`, class: "live" }),
        el("div", { class: "meta" }),
        el("table", { class: "objects" }));
      box.append(card);
    }
    const badge = card.querySelector(".badge");
    badge.textContent = c.status;
    badge.className = `badge ${c.status}`;
    card.querySelector(".meta").textContent =
      `${c.source ?? ""} · frame ${c.frame ?? "–"} · ${c.events} events · updated ${when(c.updated_at)}`;
    const rows = c.objects.map((o) => el("tr", {}, el("td", {}, `#${o.id}`),
      el("td", { class: `cls-${o.class}` }, o.class), el("td", {}, fmt(o.ME))));
    card.querySelector(".objects").replaceChildren(
      el("tr", {}, el("th", {}, "object"), el("th", {}, "class"), el("th", {}, "ME")), ...rows);
  }
}

function refreshPictures(cams) {
  const now = Date.now();
  if (now - lastPicture < PICTURE_MS) return;
  lastPicture = now;
  for (const c of cams) {
    const img = document.querySelector(`.camera[data-camera="${CSS.escape(c.name)}"] img.live`);
    if (img && c.has_frame) img.src = `/api/cameras/${encodeURIComponent(c.name)}/latest.jpg?t=${now}`;
  }
}

function fillSelect(sel, values) {
  const have = new Set([...sel.options].map((o) => o.value));
  for (const v of values) if (!have.has(v)) sel.append(el("option", { value: v }, v));
}

// -- events ----------------------------------------------------------------------------------
function eventQuery() {
  const q = new URLSearchParams({ limit: "200" });
  for (const id of ["camera", "label", "class"]) {
    const v = $(`#f-${id}`).value;
    if (v) q.set(id, v);
  }
  const since = $("#f-since").value;
  if (since) q.set("after", String(Date.now() / 1000 - Number(since)));
  return q;
}

function renderEvents(events) {
  const now = Date.now() / 1000;
  for (const e of events) if (!seenAt.has(e.id)) seenAt.set(e.id, now);
  const key = JSON.stringify(events.map((e) => [e.id, e.frames, e.state, e.class, e.me]));
  fillSelect($("#f-label"), events.map((e) => e.label));
  $("#event-count").textContent = `${events.length} event${events.length === 1 ? "" : "s"}`;
  $("#no-events").hidden = events.length > 0;
  if (key === lastEvents) return;
  lastEvents = key;
  const rows = events.map((e) => {
    const snap = e.frames > 0
      ? el("img", { src: `/api/events/${encodeURIComponent(e.id)}/snapshot.jpg`, alt: `snapshot of ${e.id}`, loading: "lazy" })
      : "–";
    const tr = el("tr", { "data-id": e.id, "data-seen-at": String(seenAt.get(e.id)), "data-camera": e.camera },
      el("td", {}, snap), el("td", {}, e.camera), el("td", {}, e.label),
      el("td", { class: `cls-${e.class}` }, e.class ?? "–"), el("td", {}, fmt(e.top_me ?? e.me)),
      el("td", {}, when(e.start_time)), el("td", {}, String(e.frames)), el("td", {}, e.state));
    tr.addEventListener("click", () => showEvent(e.id));
    return tr;
  });
  $("#events tbody").replaceChildren(...rows);
}

async function showEvent(id) {
  selected = id;
  const d = $("#event-detail");
  try {
    const e = await getJSON(`/api/events/${encodeURIComponent(id)}`);
    const figs = e.frame_ids.map((f) => el("figure", {},
      el("img", { src: `/api/frames/${f.id}.jpg`, alt: `${f.kind} frame ${f.frame}` }),
      el("figcaption", {}, `${f.kind} · frame ${f.frame ?? "–"}`)));
    d.replaceChildren(
      el("h3", {}, `${e.label} · ${e.camera} · event ${e.id}`),
      el("p", {}, `object ${e.object_id} · class ${e.class ?? "–"} · ME ${fmt(e.me)} (top ${fmt(e.top_me)}) · ` +
        `frames ${e.start_frame}–${e.end_frame ?? "open"} · change at ${e.change_frame} · ` +
        `started ${when(e.start_time)} · ended ${when(e.end_time)} · box ${JSON.stringify(e.box)}`),
      el("div", { class: "frames" }, ...figs));
    d.hidden = false;
  } catch (err) {
    d.replaceChildren(el("p", { class: "empty" }, `event ${id}: ${err.message}`));
    d.hidden = false;
  }
}

// -- results ---------------------------------------------------------------------------------
async function loadResults() {
  const r = await getJSON("/api/results");
  if (!r.root) return;
  const head = ["folder", "command", "source", "frames", "tracks", "events", "MOTA", "IDF1", "fps", "report"];
  const rows = r.results.map((x) => el("tr", {}, ...head.map((k) => {
    if (k === "report") return el("td", {}, x.report ? el("a", { href: `/results/${x.report}`, target: "_blank" }, "report") : "–");
    if (k === "folder") return el("td", {}, el("a", { href: `/results/${x.folder === "." ? "" : x.folder + "/"}summary.json`, target: "_blank" }, x.folder));
    const v = x[k];
    return el("td", {}, typeof v === "number" && !Number.isInteger(v) ? fmt(v, 3) : String(v ?? "–"));
  })));
  const parts = [el("h2", {}, `Results in ${r.root}`),
    el("table", { class: "results", id: "results-table" }, el("tr", {}, ...head.map((h) => el("th", {}, h))), ...rows)];
  if (r.batch.length) {
    const cols = Object.keys(r.batch[0]);
    parts.push(el("h2", {}, "batch.csv"), el("table", { class: "results", id: "batch-table" },
      el("tr", {}, ...cols.map((c) => el("th", {}, c))),
      ...r.batch.map((row) => el("tr", {}, ...cols.map((c) => el("td", {}, row[c]))))));
  }
  $("#results").replaceChildren(...parts);
}

// -- loop ------------------------------------------------------------------------------------
async function tick() {
  try {
    const [cams, events] = await Promise.all([getJSON("/api/cameras"), getJSON(`/api/events?${eventQuery()}`)]);
    fillSelect($("#f-camera"), cams.map((c) => c.name));
    renderCameras(cams);
    refreshPictures(cams);
    renderEvents(events);
    setStatus(`updated ${new Date().toLocaleTimeString()}`);
  } catch (err) {
    setStatus(`cannot reach the server: ${err.message}`, true);
  }
  setTimeout(tick, POLL_MS);
}

window.addEventListener("hashchange", showTab);
for (const id of ["#f-camera", "#f-label", "#f-class", "#f-since"]) {
  document.addEventListener("DOMContentLoaded", () => $(id).addEventListener("change", () => { lastEvents = ""; }));
}
document.addEventListener("DOMContentLoaded", () => {
  showTab();
  tick();
  loadResults().catch(() => {});
  setInterval(() => loadResults().catch(() => {}), 5000);
});
