// gaitsweep report page: draws the sections embedded in <script id="gs-report"> (JSON, never
// evaluated as code). With the fragment #export, it also renders every chart as SVG and PNG
// and leaves them, base64-encoded JSON, in <pre id="gs-export"> for `gaitsweep report` to
// save (headless Chromium dumps the page).
"use strict";
var gs = gs || {};

gs.base64 = function (text) {
  const bytes = new TextEncoder().encode(text);
  let binary = "";
  for (let i = 0; i < bytes.length; i += 0x8000)
    binary += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(binary);
};

gs.element = function (tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = text;
  if (cls) e.className = cls;
  return e;
};

// Appends a section to `parent`; returns the promises of its charts as [chart, view].
gs.section = function (parent, s, options) {
  const box = gs.element("section");
  box.id = "section-" + s.name;
  box.appendChild(gs.element("h2", s.title));
  parent.appendChild(box);
  if (!s.present) {
    box.appendChild(gs.element("p", s.note || "No data for this section yet.", "absent"));
    return [];
  }
  if (s.note) box.appendChild(gs.element("p", s.note, "note"));
  (s.text || []).forEach(function (t) { box.appendChild(gs.element("p", t)); });
  if (s.pre) {
    const details = gs.element("details");
    details.appendChild(gs.element("summary", s.pre_title || "text"));
    details.appendChild(gs.element("pre", s.pre));
    box.appendChild(details);
  }
  (s.tables || []).forEach(function (t) { box.appendChild(gs.table(t)); });
  const grid = gs.element("div", undefined, "charts");
  box.appendChild(grid);
  return (s.charts || []).map(function (c) {
    const fig = gs.element("figure", undefined, "chart-box");
    const holder = gs.element("div", undefined, "chart");
    holder.dataset.chart = c.id;
    fig.appendChild(holder);
    const cap = gs.element("figcaption", c.title);
    if (options.figureLinks) {
      ["svg", "png"].forEach(function (ext) {
        const a = gs.element("a", ext.toUpperCase());
        a.href = "figures/" + encodeURIComponent(c.id) + "." + ext;
        cap.appendChild(document.createTextNode(" "));
        cap.appendChild(a);
      });
    }
    fig.appendChild(cap);
    grid.appendChild(fig);
    return gs.draw(holder, c).then(function (view) { return [c, view]; });
  });
};

gs.renderReport = function () {
  const report = JSON.parse(document.getElementById("gs-report").textContent);
  const root = document.getElementById("gs-root");
  root.appendChild(gs.element("h1", report.title));
  root.appendChild(gs.element("p", report.subtitle, "subtitle"));
  const nav = gs.element("nav");
  report.sections.forEach(function (s) {
    const a = gs.element("a", s.title, s.present ? "" : "absent");
    a.href = "#section-" + s.name;
    nav.appendChild(a);
  });
  root.appendChild(nav);
  let charts = [];
  report.sections.forEach(function (s) {
    charts = charts.concat(gs.section(root, s, { figureLinks: report.figure_links }));
  });
  return Promise.all(charts);
};

gs.exportFigures = async function (drawn) {
  const out = {};
  for (const [c, view] of drawn) {
    out[c.id] = { svg: await view.toSVG(), png: await view.toImageURL("png", 2) };
  }
  return out;
};

window.addEventListener("DOMContentLoaded", function () {
  gs.renderReport().then(async function (drawn) {
    if (location.hash === "#export") {
      const figures = await gs.exportFigures(drawn);
      document.getElementById("gs-export").textContent = gs.base64(JSON.stringify(figures));
    }
    document.body.dataset.rendered = String(drawn.length);
  }).catch(function (e) {
    document.body.dataset.error = String(e);
    console.error("report: " + e);
  });
});
