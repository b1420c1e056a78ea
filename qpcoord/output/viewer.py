"""One self-contained HTML page of a run: play it, scrub it, hover a robot.

``qpcoord view RUN_DIR`` (and ``qpcoord solve --html``) writes it from what a run folder holds
(``summary.json`` and ``trajectory.npz``): the world from above, every robot's footprint and
heading, its trail, its chord as it evolves (the latest snapshot at or before the time shown),
where the safety layer acted (a ring around the robot while it acts, marks along the trail where
it did), and for every manipulator its arm's control points joined in kinematic order, from
above and in a side view (world x against height) beside the other robots' cylinders. A slider
and play/pause drive the time; hovering a robot names it, with its model, priority, speed and
what the safety layer did to it in the step shown.

The page needs no network: the data is a JSON block and the drawing a short inline script on
canvases. Its script exposes ``window.qpcoordView`` (``count``, ``show(k)``, ``index()``,
``pixelsPerMetre``, ``screen(i)``: robot ``i``'s footprint centre in the window) for tests and
for embedding.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

import numpy as np

from qpcoord.errors import ScenarioError
from qpcoord.geometry import Array

#: Decimals kept for positions (m) and angles (rad): a tenth of a millimetre.
DECIMALS = 4
#: Colours per robot (matplotlib's tab20, in its order), then line dashes once they repeat.
PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94",
    "#f7b6d2", "#c7c7c7", "#dbdb8d", "#9edae5",
)  # fmt: skip


def _rounded(a: Array) -> Any:
    return np.round(np.asarray(a, float), DECIMALS).tolist()


def _obstacles(scenario: Any) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for o in scenario.world.obstacles:
        if o.circle is not None:
            out.append({"circle": [*o.circle.center, o.circle.radius], "height": o.height})
        else:
            out.append({"polygon": [list(v) for v in o.polygon or []], "height": o.height})
    return out


def _arms(scenario: Any, arrays: dict[str, Array]) -> dict[str, Any]:
    """Per manipulator (by robot index), its control points at every sample: (T, P, 3)."""
    from qpcoord.chords.arm_forces import control_point_paths
    from qpcoord.robots.manipulator import manipulator_for

    arms: dict[str, Any] = {}
    for i, spec in enumerate(scenario.robots):
        joints = arrays.get(f"arm_joints_{spec.name}")
        if joints is None:
            continue
        arm = manipulator_for(spec.robot_model())
        configurations = np.hstack([arrays["poses"][:, i], joints])
        arms[str(i)] = _rounded(control_point_paths(arm, configurations))
    return arms


def view_data(summary: dict[str, Any], arrays: dict[str, Array]) -> dict[str, Any]:
    """What the page shows, as JSON-able values: the world, the robots, every sample."""
    from qpcoord.scenario import Scenario

    scenario = Scenario.model_validate(summary["scenario"])
    rows = {row["robot"]: row for row in summary.get("robots", [])}
    poses = np.asarray(arrays["poses"], float)  # (T, R, 3)
    events = arrays.get("safety_events")
    robots = []
    for i, spec in enumerate(scenario.robots):
        model = spec.robot_model()
        robots.append({
            "name": spec.name, "model": spec.model, "priority": rows.get(spec.name, {}).get(
                "priority", spec.priority), "radius": model.radius_m, "height": model.height_m,
            "colour": PALETTE[i % len(PALETTE)], "dashed": i >= len(PALETTE),
            "goal": list(spec.goal.base),
        })  # fmt: skip
    run = summary.get("run", {})
    return {
        "name": scenario.name,
        "update": run.get("update", ""),
        "run": {k: run.get(k) for k in ("success", "collisions", "min_clearance_m", "makespan_s")},
        "bounds": list(scenario.world.bounds),
        "obstacles": _obstacles(scenario),
        "robots": robots,
        "t": _rounded(arrays["time_s"]),
        "x": _rounded(poses[:, :, 0].T),
        "y": _rounded(poses[:, :, 1].T),
        "theta": _rounded(poses[:, :, 2].T),
        "chord_t": _rounded(arrays["chord_time_s"]),
        "chords": _rounded(arrays["chords"]),
        "events": None if events is None else np.asarray(events, int).T.tolist(),
        "arms": _arms(scenario, arrays),
    }


def view_html(summary: dict[str, Any], arrays: dict[str, Array]) -> str:
    """The page of one run (see the module docstring)."""
    data = json.dumps(view_data(summary, arrays), separators=(",", ":"), allow_nan=False)
    title = html.escape(f"{summary['scenario']['name']} ({summary.get('run', {}).get('update')})")
    # "</" would end the script element early: JSON allows "<\/" for it.
    return PAGE.replace("@TITLE@", title).replace("@DATA@", data.replace("</", "<\\/"))


def read_run(run_dir: str | Path) -> tuple[dict[str, Any], dict[str, Array]]:
    """A run folder's summary and arrays; a folder that is not one is a one-line error."""
    folder = Path(run_dir)
    for name in ("summary.json", "trajectory.npz"):
        if not (folder / name).is_file():
            raise ScenarioError(
                str(folder), name, "missing: not a run folder (qpcoord solve --out DIR writes "
                "DIR/<scenario>/<update>/)",
            )  # fmt: skip
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        with np.load(folder / "trajectory.npz", allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError) as err:
        raise ScenarioError(str(folder), "", f"unreadable run folder: {err}") from err
    if not isinstance(summary, dict) or "scenario" not in summary:
        raise ScenarioError(str(folder), "summary.json", "holds no scenario")
    return summary, arrays


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>@TITLE@</title>
<style>
body{font:13px system-ui,sans-serif;margin:12px;color:#222;background:#fff}
#bar{display:flex;gap:10px;align-items:center;margin:6px 0}
#time{flex:1}#views{display:flex;gap:12px;flex-wrap:wrap;align-items:flex-start}
canvas{border:1px solid #ccc;background:#fff}
#tip{position:fixed;pointer-events:none;background:#222;color:#fff;padding:4px 7px;
border-radius:4px;font-size:12px;display:none;white-space:pre}
#key span{display:inline-block;width:11px;height:11px;border-radius:50%;margin:0 3px 0 10px;
vertical-align:-1px}
</style></head><body>
<div id="head"></div>
<div id="bar"><button id="play">play</button>
<input id="time" type="range" min="0" value="0" step="1">
<span id="clock"></span>
<select id="speed"><option>0.5</option><option selected>1</option><option>2</option>
<option>5</option><option>10</option></select>&times;</div>
<div id="key">safety layer:<span style="background:#f5a623"></span>changed a command
<span style="background:#d0021b"></span>braked<span style="background:#7b2cbf"></span>steered out
of a margin &middot; dots: chord way poses &middot; thin line: trail</div>
<div id="views"><canvas id="world"></canvas><div id="sides"></div></div>
<div id="tip"></div>
<script type="application/json" id="run-data">@DATA@</script>
<script>
(function () {
"use strict";
const D = JSON.parse(document.getElementById("run-data").textContent);
const R = D.robots.length, T = D.t.length;
const EVENT = ["", "#f5a623", "#d0021b", "#7b2cbf"];
const EVENT_NAME = ["none", "changed its command", "braked it", "steered it out of a margin"];
const canvas = document.getElementById("world"), ctx = canvas.getContext("2d");
const slider = document.getElementById("time"), clock = document.getElementById("clock");
const tip = document.getElementById("tip"), play = document.getElementById("play");
const [x0, y0, x1, y1] = D.bounds, pad = 12;
const scale = Math.min(900 / (x1 - x0), 640 / (y1 - y0));
canvas.width = Math.round((x1 - x0) * scale + 2 * pad);
canvas.height = Math.round((y1 - y0) * scale + 2 * pad);
const sx = x => pad + (x - x0) * scale, sy = y => pad + (y1 - y) * scale;
const run = D.run, ok = run.success ? "success" : "no success";
document.getElementById("head").innerHTML = "<b>" + D.name + "</b> &middot; " + D.update +
  " &middot; " + R + " robots &middot; " + ok + ", " + run.collisions + " collisions, " +
  "min clearance " + Number(run.min_clearance_m).toFixed(4) + " m" +
  (run.makespan_s === null ? "" : ", makespan " + run.makespan_s + " s");
slider.max = String(T - 1);
let k = 0, playing = false, last = null, sim = 0;

function line(g, pts) {  // a polyline through canvas points, on the current path
  pts.forEach((p, n) => n ? g.lineTo(p[0], p[1]) : g.moveTo(p[0], p[1]));
}
function dot(g, x, y, r) { g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.fill(); }
function chordAt(t) {  // the latest snapshot at or before t
  let s = 0;
  while (s + 1 < D.chord_t.length && D.chord_t[s + 1] <= t + 1e-9) s++;
  return s;
}
function speed(i, j) {
  if (j === 0) return 0;
  const dt = D.t[j] - D.t[j - 1];
  return Math.hypot(D.x[i][j] - D.x[i][j - 1], D.y[i][j] - D.y[i][j - 1]) / dt;
}
function drawWorld() {
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = "#555"; ctx.lineWidth = 2;
  ctx.strokeRect(sx(x0), sy(y1), (x1 - x0) * scale, (y1 - y0) * scale);
  ctx.fillStyle = "#9a9a9a";
  for (const o of D.obstacles) {
    ctx.beginPath();
    if (o.circle) ctx.arc(sx(o.circle[0]), sy(o.circle[1]), o.circle[2] * scale, 0, 2 * Math.PI);
    else line(ctx, o.polygon.map(v => [sx(v[0]), sy(v[1])]));
    ctx.closePath(); ctx.fill();
  }
}
function drawPaths(i, j) {  // chord, trail, where the layer acted, goal
  const r = D.robots[i], c = r.colour;
  ctx.setLineDash(r.dashed ? [6, 4] : []);
  const s = D.chords[chordAt(D.t[j])][i];  // the chord
  ctx.strokeStyle = c; ctx.globalAlpha = 0.55; ctx.lineWidth = 1.2; ctx.beginPath();
  line(ctx, s.map(p => [sx(p[0]), sy(p[1])]));
  ctx.stroke(); ctx.fillStyle = c;
  for (const p of s) dot(ctx, sx(p[0]), sy(p[1]), 2);
  ctx.globalAlpha = 1; ctx.lineWidth = 1.5; ctx.beginPath();  // the trail
  line(ctx, D.x[i].slice(0, j + 1).map((x, n) => [sx(x), sy(D.y[i][n])]));
  ctx.stroke(); ctx.setLineDash([]);
  if (D.events) for (let n = 1; n <= j; n++) if (D.events[i][n]) {
    ctx.fillStyle = EVENT[D.events[i][n]];
    ctx.fillRect(sx(D.x[i][n]) - 1.5, sy(D.y[i][n]) - 1.5, 3, 3);
  }
  ctx.strokeStyle = c; ctx.lineWidth = 1; ctx.beginPath();  // the goal
  ctx.arc(sx(r.goal[0]), sy(r.goal[1]), r.radius * scale, 0, 2 * Math.PI); ctx.stroke();
}
function drawBody(i, j) {  // footprint, heading, the layer's ring, the arm from above
  const r = D.robots[i], c = r.colour;
  const X = sx(D.x[i][j]), Y = sy(D.y[i][j]), th = D.theta[i][j], rad = r.radius * scale;
  ctx.fillStyle = c; ctx.globalAlpha = 0.8; ctx.beginPath();  // the footprint
  ctx.arc(X, Y, rad, 0, 2 * Math.PI); ctx.fill(); ctx.globalAlpha = 1;
  ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.beginPath();  // the heading
  ctx.moveTo(X, Y); ctx.lineTo(X + rad * Math.cos(th), Y - rad * Math.sin(th)); ctx.stroke();
  const e = D.events ? D.events[i][j] : 0;
  if (e) { ctx.strokeStyle = EVENT[e]; ctx.lineWidth = 3; ctx.beginPath();
    ctx.arc(X, Y, rad + 4, 0, 2 * Math.PI); ctx.stroke(); }
  const arm = D.arms[String(i)];
  if (arm) { ctx.strokeStyle = "#111"; ctx.lineWidth = 2; ctx.beginPath();
    line(ctx, arm[j].map(p => [sx(p[0]), sy(p[1])]));
    ctx.stroke(); }
}
const sides = Object.keys(D.arms).map(key => {  // a side view per manipulator
  const c = document.createElement("canvas"); c.width = 420; c.height = 240;
  const label = document.createElement("div");
  label.textContent = D.robots[+key].name + ", side view (x, height)";
  const box = document.createElement("div"); box.append(label, c);
  document.getElementById("sides").append(box);
  return [+key, c];
});
function drawSide(i, c, j) {
  const g = c.getContext("2d"), pts = D.arms[String(i)][j];
  const reach = 1.6, cx = D.x[i][j], top = 2.0;
  const u = Math.min(c.width / (2 * reach), (c.height - 20) / top);
  const px = x => c.width / 2 + (x - cx) * u, pz = z => c.height - 10 - z * u;
  g.fillStyle = "#fff"; g.fillRect(0, 0, c.width, c.height);
  g.strokeStyle = "#999"; g.lineWidth = 1; g.beginPath(); line(g, [[0, pz(0)], [c.width, pz(0)]]);
  g.stroke();
  for (let n = 0; n < R; n++) {  // every robot's cylinder, seen from the side
    const r = D.robots[n]; if (Math.abs(D.x[n][j] - cx) > reach + r.radius) continue;
    g.fillStyle = r.colour; g.globalAlpha = n === i ? 0.35 : 0.6;
    g.fillRect(px(D.x[n][j] - r.radius), pz(r.height), 2 * r.radius * u, r.height * u);
  }
  g.globalAlpha = 1; g.strokeStyle = "#111"; g.lineWidth = 2; g.beginPath();
  line(g, pts.map(p => [px(p[0]), pz(p[2])]));
  g.stroke(); g.fillStyle = "#111";
  for (const p of pts) dot(g, px(p[0]), pz(p[2]), 3);
}
function show(j) {
  k = Math.max(0, Math.min(T - 1, j | 0)); slider.value = String(k);
  clock.textContent = "t = " + D.t[k].toFixed(1) + " s of " + D.t[T - 1].toFixed(1) + " s";
  drawWorld();
  for (let i = 0; i < R; i++) drawPaths(i, k);
  for (let i = 0; i < R; i++) drawBody(i, k);
  for (const [i, c] of sides) drawSide(i, c, k);
}
function frame(now) {
  if (!playing) return;
  if (last !== null) sim += (now - last) / 1000 * Number(document.getElementById("speed").value);
  last = now;
  let j = k; while (j + 1 < T && D.t[j + 1] - D.t[0] <= sim) j++;
  show(j);
  if (k >= T - 1) { playing = false; play.textContent = "play"; return; }
  requestAnimationFrame(frame);
}
play.onclick = () => {
  playing = !playing; play.textContent = playing ? "pause" : "play";
  if (!playing) return;
  if (k >= T - 1) show(0);
  sim = D.t[k] - D.t[0]; last = null; requestAnimationFrame(frame);
};
slider.oninput = () => { playing = false; play.textContent = "play"; show(Number(slider.value)); };
canvas.onmousemove = ev => {
  const b = canvas.getBoundingClientRect();
  const mx = ev.clientX - b.left - canvas.clientLeft, my = ev.clientY - b.top - canvas.clientTop;
  let best = -1, dist = Infinity;
  for (let i = 0; i < R; i++) {
    const d = Math.hypot(sx(D.x[i][k]) - mx, sy(D.y[i][k]) - my);
    if (d <= Math.max(D.robots[i].radius * scale, 6) && d < dist) { best = i; dist = d; }
  }
  if (best < 0) { tip.style.display = "none"; return; }
  const r = D.robots[best], e = D.events ? D.events[best][k] : 0;
  tip.textContent = r.name + " (" + r.model + ")\\npriority " + r.priority + "\\nspeed " +
    speed(best, k).toFixed(2) + " m/s\\nsafety layer: " + EVENT_NAME[e];
  tip.style.left = ev.clientX + 14 + "px"; tip.style.top = ev.clientY + 10 + "px";
  tip.style.display = "block";
};
canvas.onmouseleave = () => { tip.style.display = "none"; };
window.qpcoordView = { count: T, show: show, index: () => k, pixelsPerMetre: scale,
  screen: i => { const b = canvas.getBoundingClientRect();
    return [b.left + canvas.clientLeft + sx(D.x[i][k]),
            b.top + canvas.clientTop + sy(D.y[i][k])]; } };
show(0);
})();
</script></body></html>
"""
