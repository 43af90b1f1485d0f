// gaitsweep charts: Vega specs built from the chart descriptions of a report section or a
// dashboard endpoint. A description is {id, title, kind, x, y, value, data, ...}; kind is
//   heatmap    data [{x, y, v}]: one cell per grid point, v by colour (null: grey); points
//              off a grid (adaptive rounds) as coloured squares
//   histogram  data [{v, series}]: counts in `bins` bins, stacked by series
//   lines      data [{x, y, series}]: a line with points per series (xlog, ylog: log axes)
//   scatter    data [{x, y, c}]: points coloured by category c
// Nothing here evaluates data: values only ever reach Vega as data, and text as text.
"use strict";
var gs = gs || {};

gs.fmt = function (v) {
  if (v === null || v === undefined || (typeof v === "number" && !isFinite(v))) return "–";
  if (typeof v !== "number") return String(v);
  if (Number.isInteger(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(3);
  return v.toPrecision(4).replace(/\.?0+$/, "");
};

gs.axisTitle = function (t) { return t === undefined ? "" : String(t); };

// Whether the points fill a grid (each distinct x with each distinct y) rather than lie
// scattered (a sweep with adaptive rounds): scattered points are drawn as coloured squares.
gs.isGrid = function (data) {
  const xs = new Set(data.map(function (d) { return d.x; }));
  const ys = new Set(data.map(function (d) { return d.y; }));
  return xs.size * ys.size <= 1.2 * data.length;
};

gs.scatteredHeatmap = function (c, size) {
  return {
    width: size.width, height: size.height, padding: 5, autosize: "pad",
    data: [{ name: "cells", values: c.data }],
    scales: [
      { name: "x", type: "linear", range: "width", zero: false, nice: true, domain: { data: "cells", field: "x" } },
      { name: "y", type: "linear", range: "height", zero: false, nice: true, domain: { data: "cells", field: "y" } },
      { name: "color", type: c.log ? "log" : "linear", range: { scheme: c.scheme || "viridis" },
        domain: c.domain || { data: "cells", field: "v" }, zero: false, nice: false, reverse: !!c.reverse },
    ],
    axes: [
      { orient: "bottom", scale: "x", title: gs.axisTitle(c.x) },
      { orient: "left", scale: "y", title: gs.axisTitle(c.y) },
    ],
    legends: [{ fill: "color", title: gs.axisTitle(c.value), type: "gradient", format: ".3g" }],
    marks: [{
      type: "symbol", from: { data: "cells" },
      encode: { enter: {
        x: { scale: "x", field: "x" }, y: { scale: "y", field: "y" }, shape: { value: "square" },
        size: { value: c.pointSize || 110 }, stroke: { value: "#333" }, strokeWidth: { value: 0.3 },
        fill: [{ test: "datum.v === null || !isFinite(datum.v)", value: "#d0d0d0" },
               { scale: "color", field: "v" }],
        tooltip: { signal: "{'x': format(datum.x, '.3f'), 'y': format(datum.y, '.3f'), 'value': datum.v}" },
      } },
    }],
  };
};

gs.heatmap = function (c, size) {
  if (!gs.isGrid(c.data)) return gs.scatteredHeatmap(c, size);
  return {
    width: size.width, height: size.height, padding: 5, autosize: "pad",
    data: [{ name: "cells", values: c.data }],
    scales: [
      { name: "x", type: "band", range: "width", padding: 0.04,
        domain: { data: "cells", field: "x", sort: true } },
      { name: "y", type: "band", range: "height", padding: 0.04, reverse: true,
        domain: { data: "cells", field: "y", sort: true } },
      { name: "color", type: c.log ? "log" : "linear", range: { scheme: c.scheme || "viridis" },
        domain: c.domain || { data: "cells", field: "v" }, zero: false, nice: false, reverse: !!c.reverse },
    ],
    axes: [
      { orient: "bottom", scale: "x", title: gs.axisTitle(c.x), labelAngle: -45, labelAlign: "right",
        format: ".2f", formatType: "number", labelOverlap: "parity" },
      { orient: "left", scale: "y", title: gs.axisTitle(c.y), format: ".2f", formatType: "number",
        labelOverlap: "parity" },
    ],
    legends: [{ fill: "color", title: gs.axisTitle(c.value), type: "gradient", format: ".3g" }],
    marks: [{
      type: "rect", from: { data: "cells" },
      encode: { enter: {
        x: { scale: "x", field: "x" }, width: { scale: "x", band: 1 },
        y: { scale: "y", field: "y" }, height: { scale: "y", band: 1 },
        fill: [{ test: "datum.v === null || !isFinite(datum.v)", value: "#d0d0d0" },
               { scale: "color", field: "v" }],
        tooltip: { signal: "{'x': format(datum.x, '.3f'), 'y': format(datum.y, '.3f'), 'value': datum.v}" },
      } },
    }],
  };
};

gs.histogram = function (c, size) {
  const bins = c.bins || 30;
  // All values equal: a unit-wide range around them, so that the bin is drawn.
  const extent = "raw_extent[1] - raw_extent[0] > 1e-12 * max(1, abs(raw_extent[0])) ? raw_extent : " +
                 "[raw_extent[0] - 0.5 * max(abs(raw_extent[0]), 0.001), raw_extent[1] + 0.5 * max(abs(raw_extent[1]), 0.001)]";
  return {
    width: size.width, height: size.height, padding: 5, autosize: "pad",
    signals: [{ name: "maxbins", value: bins }],
    data: [
      { name: "raw", values: c.data },
      { name: "binned", source: "raw",
        transform: [
          { type: "extent", field: "v", signal: "raw_extent" },
          { type: "bin", field: "v", extent: { signal: extent }, maxbins: { signal: "maxbins" } },
          { type: "aggregate", groupby: ["bin0", "bin1", "series"], ops: ["count"], as: ["count"] },
          { type: "stack", groupby: ["bin0"], field: "count", sort: { field: "series" } },
        ] },
    ],
    scales: [
      { name: "x", type: "linear", range: "width", domain: { signal: extent }, nice: true, zero: false },
      { name: "y", type: "linear", range: "height", domain: { data: "binned", field: "y1" }, nice: true },
      { name: "color", type: "ordinal", range: "category", domain: { data: "raw", field: "series", sort: true } },
    ],
    axes: [
      { orient: "bottom", scale: "x", title: gs.axisTitle(c.x), format: "~g", labelOverlap: true, labelFlush: true },
      { orient: "left", scale: "y", title: gs.axisTitle(c.y || "count") },
    ],
    legends: [{ fill: "color", title: gs.axisTitle(c.legend || "") }],
    marks: [{
      type: "rect", from: { data: "binned" },
      encode: { enter: {
        x: { scale: "x", field: "bin0" }, x2: { scale: "x", field: "bin1", offset: -0.5 },
        y: { scale: "y", field: "y1" }, y2: { scale: "y", field: "y0" },
        fill: { scale: "color", field: "series" },
        tooltip: { signal: "{'from': datum.bin0, 'to': datum.bin1, 'count': datum.count, 'series': datum.series}" },
      } },
    }],
  };
};

gs.lines = function (c, size) {
  const data = c.data.filter(function (d) {
    return d.y !== null && isFinite(d.y) && (!c.ylog || d.y > 0) && (!c.xlog || d.x > 0);
  });
  // markers: series drawn as dots only (e.g. the optima); points false: the others as lines only.
  const markers = c.markers || [];
  const dots = c.points === false ? "indexof(markers, datum.series) >= 0" : "true";
  return {
    width: size.width, height: size.height, padding: 5, autosize: "pad",
    signals: [{ name: "dashed", value: c.dashed || [] }, { name: "markers", value: markers }],
    data: [
      { name: "points", values: data },
      { name: "line_data", source: "points", transform: [{ type: "filter", expr: "indexof(markers, datum.series) < 0" }] },
      { name: "dot_data", source: "points", transform: [{ type: "filter", expr: dots }] },
    ],
    scales: [
      { name: "x", type: c.xlog ? "log" : "linear", range: "width", zero: false, nice: !c.xlog,
        domain: { data: "points", field: "x" } },
      { name: "y", type: c.ylog ? "log" : "linear", range: "height", zero: false, nice: true,
        domain: { data: "points", field: "y" } },
      c.colors ? { name: "color", type: "ordinal", domain: Object.keys(c.colors), range: Object.values(c.colors) }
               : { name: "color", type: "ordinal", range: "category", domain: { data: "points", field: "series", sort: true } },
    ],
    axes: [
      { orient: "bottom", scale: "x", title: gs.axisTitle(c.x), format: c.xlog ? "~g" : undefined },
      { orient: "left", scale: "y", title: gs.axisTitle(c.y), format: c.ylog ? "~e" : undefined },
    ],
    legends: [{ stroke: "color", fill: "color", title: gs.axisTitle(c.legend || ""), symbolType: "circle" }],
    marks: [
      { type: "group",
        from: { facet: { name: "series_data", data: "line_data", groupby: "series" } },
        marks: [{
          type: "line", from: { data: "series_data" },
          encode: { enter: {
            x: { scale: "x", field: "x" }, y: { scale: "y", field: "y" },
            stroke: { scale: "color", field: "series" }, strokeWidth: { value: 1.6 },
            strokeDash: { signal: "indexof(dashed, datum.series) >= 0 ? [6, 3] : [1, 0]" },
          } },
        }] },
      { type: "symbol", from: { data: "dot_data" },
        encode: { enter: {
          x: { scale: "x", field: "x" }, y: { scale: "y", field: "y" },
          size: { signal: "indexof(markers, datum.series) >= 0 ? " + (c.markerSize || 36) + " : " + (c.pointSize || 22) },
          fill: { scale: "color", field: "series" },
          stroke: { signal: "indexof(markers, datum.series) >= 0 ? '#222' : null" },
          tooltip: { signal: "{'x': datum.x, 'y': datum.y, 'series': datum.series}" },
        } } },
    ],
  };
};

gs.scatter = function (c, size) {
  return {
    width: size.width, height: size.height, padding: 5, autosize: "pad",
    data: [{ name: "points", values: c.data }],
    scales: [
      { name: "x", type: "linear", range: "width", zero: false, nice: true, domain: { data: "points", field: "x" } },
      { name: "y", type: "linear", range: "height", zero: !!c.yzero, nice: true, domain: { data: "points", field: "y" } },
      { name: "color", type: "ordinal", range: c.scheme ? { scheme: c.scheme } : "category",
        domain: { data: "points", field: "c", sort: true } },
    ],
    axes: [
      { orient: "bottom", scale: "x", title: gs.axisTitle(c.x) },
      { orient: "left", scale: "y", title: gs.axisTitle(c.y) },
    ],
    legends: [{ fill: "color", title: gs.axisTitle(c.legend || ""), symbolType: "circle" }],
    marks: [{ type: "symbol", from: { data: "points" },
      encode: { enter: {
        x: { scale: "x", field: "x" }, y: { scale: "y", field: "y" }, size: { value: c.pointSize || 60 },
        fill: { scale: "color", field: "c" }, stroke: { value: "#333" }, strokeWidth: { value: 0.4 },
        tooltip: { signal: "{'x': datum.x, 'y': datum.y, 'class': datum.c}" },
      } } }],
  };
};

gs.builders = { heatmap: gs.heatmap, histogram: gs.histogram, lines: gs.lines, scatter: gs.scatter };

gs.spec = function (c, size) {
  const build = gs.builders[c.kind];
  if (!build) throw new Error("unknown chart kind " + String(c.kind));
  const spec = build(c, size || { width: c.width || 420, height: c.height || 260 });
  spec.$schema = "https://vega.github.io/schema/vega/v5.json";
  spec.background = "white";
  spec.config = { axis: { labelFont: "sans-serif", titleFont: "sans-serif", grid: c.kind !== "heatmap",
                          gridColor: "#ececec" },
                  legend: { labelFont: "sans-serif", titleFont: "sans-serif" },
                  title: { font: "sans-serif" } };
  return spec;
};

// Draws a chart into `el` (SVG renderer); resolves to its Vega view.
gs.draw = function (el, c, size) {
  const view = new vega.View(vega.parse(gs.spec(c, size)), { renderer: "svg", container: el, hover: true });
  return view.runAsync();
};

// Replaces a chart's data (the dashboard's polling) and resolves when it is drawn again.
gs.update = function (view, c) {
  const name = { histogram: "raw", heatmap: "cells", lines: "points", scatter: "points" }[c.kind];
  const values = c.kind === "lines" ? c.data.filter(function (d) { return d.y !== null && isFinite(d.y); }) : c.data;
  return view.data(name, values).runAsync();
};

// A table from {title, columns, rows}: every cell as text (never as markup).
gs.table = function (t) {
  const table = document.createElement("table");
  if (t.title) {
    const cap = document.createElement("caption");
    cap.textContent = t.title;
    table.appendChild(cap);
  }
  const head = table.createTHead().insertRow();
  t.columns.forEach(function (name) {
    const th = document.createElement("th");
    th.textContent = name;
    head.appendChild(th);
  });
  const body = table.createTBody();
  t.rows.forEach(function (row) {
    const tr = body.insertRow();
    row.forEach(function (v) {
      const td = tr.insertCell();
      td.textContent = gs.fmt(v);
      if (typeof v === "number") td.className = "num";
    });
  });
  return table;
};
