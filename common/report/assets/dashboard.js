// gaitsweep dashboard: polls the server's JSON endpoints and redraws. Every value is shown
// as text (textContent) or given to Vega as data; nothing from the database is parsed as markup.
"use strict";
var gs = gs || {};

gs.dash = {
  views: {},      // chart id → Vega view (drawn once, then updated)
  poll: 2.0,
};

gs.el = function (tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined && text !== null) e.textContent = String(text);
  if (cls) e.className = cls;
  return e;
};

gs.get = function (path) {
  return fetch(path, { cache: "no-store" }).then(function (r) {
    if (!r.ok) throw new Error(path + ": HTTP " + r.status);
    return r.json();
  });
};

gs.duration = function (s) {
  if (s === null || s === undefined || !isFinite(s)) return "–";
  s = Math.max(0, Math.round(s));
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s % 60;
  if (h > 0) return h + " h " + m + " min";
  if (m > 0) return m + " min " + sec + " s";
  return sec + " s";
};

gs.layout = function () {
  const root = document.getElementById("gs-root");
  root.appendChild(gs.el("h1", "gaitsweep dashboard"));
  const sub = gs.el("p", "", "subtitle");
  sub.id = "subtitle";
  root.appendChild(sub);
  const cards = gs.el("div", undefined, "cards");
  [["progress", "tasks settled"], ["fraction", "done"], ["eta", "ETA"], ["converged", "results converged"],
   ["workers", "workers alive"], ["rate", "results per minute"], ["rollouts", "rollouts walked"]]
    .forEach(function (c) {
      const card = gs.el("div", undefined, "card");
      card.appendChild(gs.el("div", c[1], "label"));
      const v = gs.el("div", "–", "value");
      v.id = c[0];
      card.appendChild(v);
      cards.appendChild(card);
    });
  root.appendChild(cards);
  const bar = gs.el("div", undefined, "bar");
  const fill = gs.el("div");
  fill.id = "progress-bar";
  fill.style.width = "0%";
  bar.appendChild(fill);
  root.appendChild(bar);
  [["charts", "The sweep"], ["workers-box", "Workers"], ["failures-box", "Failed tasks"],
   ["dropped-box", "Dropped messages"], ["report-box", "Report"], ["config-box", "Configuration"]]
    .forEach(function (s) {
      const box = gs.el("section");
      box.id = s[0];
      box.appendChild(gs.el("h2", s[1]));
      const body = gs.el("div", undefined, s[0] === "charts" ? "charts" : "");
      body.id = s[0] + "-body";
      box.appendChild(body);
      root.appendChild(box);
    });
};

// Draws the chart `c` into the charts section once it has data, then updates its data.
gs.chart = function (c) {
  const body = document.getElementById("charts-body");
  let fig = document.getElementById("fig-" + c.id);
  if (!c.data.length) return Promise.resolve();
  if (!fig) {
    fig = gs.el("figure", undefined, "chart-box");
    fig.id = "fig-" + c.id;
    const holder = gs.el("div", undefined, "chart");
    holder.dataset.chart = c.id;
    fig.appendChild(holder);
    fig.appendChild(gs.el("figcaption", c.title));
    body.appendChild(fig);
    return gs.draw(holder, c, { width: 360, height: 230 }).then(function (view) { gs.dash.views[c.id] = view; });
  }
  const view = gs.dash.views[c.id];
  return view ? gs.update(view, c) : Promise.resolve();
};

gs.replaceTable = function (id, t, empty) {
  const body = document.getElementById(id);
  body.replaceChildren();
  if (!t.rows.length) {
    body.appendChild(gs.el("p", empty, "note"));
    return;
  }
  body.appendChild(gs.table(t));
};

gs.refresh = function () {
  return Promise.all([gs.get("/api/progress"), gs.get("/api/points"), gs.get("/api/solve_times"),
                      gs.get("/api/workers"), gs.get("/api/failures"), gs.get("/api/report")])
    .then(function (r) {
      const [progress, points, times, workers, failures, report] = r;
      document.getElementById("subtitle").className = "subtitle";
      document.getElementById("subtitle").textContent =
        progress.database + " · " + progress.cost + " cost · " +
        (progress.finished ? "finished" : "running") +
        (progress.adaptive && progress.adaptive.rounds > 0
          ? " · adaptive round " + progress.adaptive.rounds + (progress.adaptive.ended ? " (ended)" : "") : "") +
        " · updated " + new Date(progress.updated_at * 1000).toLocaleTimeString();
      document.getElementById("progress").textContent = progress.settled + " / " + progress.total;
      document.getElementById("fraction").textContent = (100 * progress.fraction).toFixed(1) + " %";
      document.getElementById("progress-bar").style.width = (100 * progress.fraction).toFixed(2) + "%";
      document.getElementById("eta").textContent = progress.finished ? "done" : gs.duration(progress.eta_s);
      document.getElementById("converged").textContent = progress.results.converged + " / " + progress.results.total;
      document.getElementById("workers").textContent = workers.alive + " / " + workers.workers.length;
      document.getElementById("rate").textContent = (60 * progress.rate_per_s).toFixed(1);
      document.getElementById("rollouts").textContent = progress.rollouts.walked + " / " + progress.rollouts.done;

      const charts = [
        { id: "convergence", title: "Converged starts per point (share)", kind: "heatmap", x: "k_s (m)", y: "k_t (s)",
          value: "converged / starts", domain: [0, 1],
          data: points.points.map(function (p) {
            return { x: p.ks, y: p.kt, v: p.starts > 0 ? Math.min(1, p.converged / p.starts) : null };
          }) },
        { id: "best_cost", title: "Best cost per point", kind: "heatmap", x: "k_s (m)", y: "k_t (s)", value: "cost",
          data: points.points.some(function (p) { return p.best_cost !== null; })
            ? points.points.map(function (p) { return { x: p.ks, y: p.kt, v: p.best_cost }; }) : [] },
        { id: "solve_time", title: "Time per solve", kind: "histogram", x: "seconds", y: "results", legend: "task",
          data: times.results.map(function (t) { return { v: t.seconds, series: t.kind + (t.converged ? "" : " (not converged)") }; }) },
        { id: "worker_throughput", title: "Results per worker in the last minute", kind: "scatter",
          x: "worker (order seen)", y: "results in the last minute", legend: "state", yzero: true,
          data: workers.workers.map(function (w, i) {
            return { x: i + 1, y: w.results_last_minute, c: w.alive ? "alive" : "silent" };
          }) },
      ];
      const drawn = charts.map(gs.chart);

      gs.replaceTable("workers-box-body", {
        columns: ["worker", "host", "pid", "alive", "last seen (s ago)", "tasks done", "results last minute"],
        rows: workers.workers.map(function (w) {
          return [w.id, w.host, w.pid, w.alive ? "yes" : "no", Math.round(w.seen_s_ago), w.tasks_done, w.results_last_minute];
        }) }, "No worker has connected yet.");
      gs.replaceTable("failures-box-body", {
        columns: ["task", "kind", "k_s", "k_t", "attempts", "reason"],
        rows: failures.failed.map(function (f) { return [f.task_id, f.kind, f.ks, f.kt, f.attempts, f.reason]; }) },
        "No task has failed.");
      gs.replaceTable("dropped-box-body", {
        columns: ["reason", "count", "last peer"],
        rows: failures.dropped.map(function (d) { return [d.reason, d.count, d.last_peer]; }) },
        "No message was dropped.");
      gs.showReport(report);
      return Promise.all(drawn);
    })
    .then(function () {
      document.body.dataset.refreshed = String(Number(document.body.dataset.refreshed || 0) + 1);
    })
    .catch(function (e) {
      document.getElementById("subtitle").textContent = "cannot reach the dashboard server: " + e.message;
      document.getElementById("subtitle").className = "subtitle stale";
    });
};

gs.showReport = function (report) {
  const body = document.getElementById("report-box-body");
  const key = report.exists ? String(report.generated_at) : "none";
  if (body.dataset.key === key) return;
  body.dataset.key = key;
  body.replaceChildren();
  if (!report.exists) {
    body.appendChild(gs.el("p", "No report yet: it is written when the sweep's stages finish " +
                                "(or by gaitsweep report).", "note"));
    return;
  }
  const link = gs.el("a", "Open the report");
  link.href = report.index;
  body.appendChild(link);
  const list = gs.el("ul");
  report.sections.forEach(function (s) {
    list.appendChild(gs.el("li", s.title + (s.present ? "" : " (no data)")));
  });
  body.appendChild(list);
  const thumbs = gs.el("div", undefined, "charts");
  report.figures.slice(0, 8).forEach(function (f) {
    const img = gs.el("img");
    img.src = f;
    img.width = 320;
    img.alt = f;
    thumbs.appendChild(img);
  });
  body.appendChild(thumbs);
};

window.addEventListener("DOMContentLoaded", function () {
  gs.layout();
  gs.get("/api/config").then(function (cfg) {
    gs.dash.poll = cfg.poll_seconds;
    const pre = gs.el("pre", cfg.config_text);
    document.getElementById("config-box-body").appendChild(pre);
  }).finally(function () {
    const loop = function () {
      gs.refresh().finally(function () { setTimeout(loop, gs.dash.poll * 1000); });
    };
    loop();
  });
});
