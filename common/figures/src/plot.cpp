#include "gaitsweep/figures/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include <cairo.h>

namespace gaitsweep::figures {
namespace {

constexpr double kLeft = 78, kRight = 190, kTop = 34, kBottom = 46;  // margins of a panel, px

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void settle() {
    if (!(lo <= hi)) lo = 0, hi = 1;
    if (hi - lo < 1e-12) {
      const double pad = std::max(1e-3, std::abs(lo) * 0.1);
      lo -= pad;
      hi += pad;
    }
  }
};

std::string tickLabel(double v, double step) {
  char buf[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 6), std::abs(v) < 0.5 * step * 1e-6 ? 0.0 : v);
  return buf;
}

void setColor(cairo_t* cr, const Rgb& c, double alpha = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

void text(cairo_t* cr, double x, double y, const std::string& s, double size, double align_x = 0.0,
          double align_y = 0.0, bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - align_x * e.width - e.x_bearing, y + align_y * e.height);
  cairo_show_text(cr, s.c_str());
}

void drawPanel(cairo_t* cr, const Panel& p, double x0, double y0, double w, double h) {
  Range xr, yr;
  for (const Series& s : p.series) {
    if (s.x.size() != s.y.size()) throw std::invalid_argument("plot: series '" + s.label + "' has x and y of different lengths");
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        xr.add(s.x[i]);
        yr.add(s.y[i]);
      }
  }
  for (const Reference& r : p.horizontal) yr.add(r.value);
  xr.settle();
  yr.settle();
  const double ypad = 0.05 * (yr.hi - yr.lo);
  yr.lo -= ypad;
  yr.hi += ypad;
  const double px = x0 + kLeft, py = y0 + kTop, pw = w - kLeft - kRight, ph = h - kTop - kBottom;
  const auto X = [&](double v) { return px + (v - xr.lo) / (xr.hi - xr.lo) * pw; };
  const auto Y = [&](double v) { return py + ph - (v - yr.lo) / (yr.hi - yr.lo) * ph; };

  // Frame, grid and ticks.
  cairo_set_line_width(cr, 1.0);
  const std::vector<double> xt = niceTicks(xr.lo, xr.hi), yt = niceTicks(yr.lo, yr.hi);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  setColor(cr, {0.9, 0.9, 0.9});
  for (double v : xt) {
    cairo_move_to(cr, X(v), py);
    cairo_line_to(cr, X(v), py + ph);
  }
  for (double v : yt) {
    cairo_move_to(cr, px, Y(v));
    cairo_line_to(cr, px + pw, Y(v));
  }
  cairo_stroke(cr);
  setColor(cr, {0.75, 0.75, 0.8});
  for (double v : p.vertical) {
    if (v < xr.lo || v > xr.hi) continue;
    cairo_move_to(cr, X(v), py);
    cairo_line_to(cr, X(v), py + ph);
  }
  cairo_stroke(cr);
  setColor(cr, {0.2, 0.2, 0.2});
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_stroke(cr);
  for (double v : xt) text(cr, X(v), py + ph + 16, tickLabel(v, xstep), 11, 0.5);
  for (double v : yt) text(cr, px - 6, Y(v), tickLabel(v, ystep), 11, 1.0, 0.5);
  text(cr, px + pw / 2, py + ph + 36, p.x_label, 12, 0.5);
  cairo_save(cr);
  cairo_translate(cr, x0 + 16, py + ph / 2);
  cairo_rotate(cr, -M_PI / 2);
  text(cr, 0, 0, p.y_label, 12, 0.5, 0.5);
  cairo_restore(cr);
  text(cr, px, y0 + 22, p.title, 13, 0.0, 0.0, true);

  // Data, clipped to the plot area.
  cairo_save(cr);
  cairo_rectangle(cr, px, py, pw, ph);
  cairo_clip(cr);
  for (const Reference& r : p.horizontal) {
    setColor(cr, r.color);
    cairo_set_line_width(cr, 1.2);
    const double dash[] = {6.0, 4.0};
    cairo_set_dash(cr, dash, r.dashed ? 2 : 0, 0);
    cairo_move_to(cr, px, Y(r.value));
    cairo_line_to(cr, px + pw, Y(r.value));
    cairo_stroke(cr);
  }
  for (const Series& s : p.series) {
    setColor(cr, s.color);
    cairo_set_line_width(cr, s.width);
    const double dash[] = {5.0, 3.0};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    bool pen = false;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen = false;
        continue;
      }
      if (s.markers) {
        cairo_new_sub_path(cr);
        cairo_arc(cr, X(s.x[i]), Y(s.y[i]), s.width + 1.0, 0, 2 * M_PI);
        continue;
      }
      if (pen) cairo_line_to(cr, X(s.x[i]), Y(s.y[i]));
      else cairo_move_to(cr, X(s.x[i]), Y(s.y[i]));
      pen = true;
    }
    if (s.markers) cairo_fill(cr);
    else cairo_stroke(cr);
  }
  cairo_restore(cr);
  cairo_set_dash(cr, nullptr, 0, 0);

  // Legend, right of the plot area.
  double ly = py + 8;
  const auto legendRow = [&](const std::string& label, const Rgb& c, bool dashed, double width) {
    if (label.empty()) return;
    setColor(cr, c);
    cairo_set_line_width(cr, width);
    const double dash[] = {5.0, 3.0};
    cairo_set_dash(cr, dash, dashed ? 2 : 0, 0);
    cairo_move_to(cr, px + pw + 12, ly);
    cairo_line_to(cr, px + pw + 40, ly);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    setColor(cr, {0.1, 0.1, 0.1});
    text(cr, px + pw + 46, ly, label, 11, 0.0, 0.4);
    ly += 17;
  };
  for (const Series& s : p.series) legendRow(s.label, s.color, s.dashed, s.width);
  for (const Reference& r : p.horizontal) legendRow(r.label, r.color, r.dashed, 1.2);
}

}  // namespace

Rgb palette(int i) {
  static const Rgb colors[] = {{0.122, 0.467, 0.706}, {1.000, 0.498, 0.055}, {0.173, 0.627, 0.173},
                               {0.839, 0.153, 0.157}, {0.580, 0.404, 0.741}, {0.549, 0.337, 0.294},
                               {0.890, 0.467, 0.761}, {0.498, 0.498, 0.498}, {0.737, 0.741, 0.133},
                               {0.090, 0.745, 0.812}};
  return colors[((i % 10) + 10) % 10];
}

std::vector<double> niceTicks(double lo, double hi, int target) {
  std::vector<double> out;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return out;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (const double f : {1.0, 2.0, 5.0, 10.0})
    if (f * mag >= raw) {
      step = f * mag;
      break;
    }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) out.push_back(v);
  return out;
}

void writePng(const std::string& path, const Figure& f) {
  const int panels = std::max<int>(1, static_cast<int>(f.panels.size()));
  const double title_h = f.title.empty() ? 0.0 : 30.0;
  const int height = static_cast<int>(title_h) + panels * f.panel_height;
  std::unique_ptr<cairo_surface_t, void (*)(cairo_surface_t*)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, f.width, height), cairo_surface_destroy);
  std::unique_ptr<cairo_t, void (*)(cairo_t*)> cr(cairo_create(surface.get()), cairo_destroy);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  if (!f.title.empty()) {
    cairo_set_source_rgb(cr.get(), 0.1, 0.1, 0.1);
    text(cr.get(), f.width / 2.0, 22, f.title, 15, 0.5, 0.0, true);
  }
  for (std::size_t i = 0; i < f.panels.size(); ++i)
    drawPanel(cr.get(), f.panels[i], 0, title_h + static_cast<double>(i) * f.panel_height, f.width, f.panel_height);
  cairo_surface_flush(surface.get());
  if (cairo_surface_write_to_png(surface.get(), path.c_str()) != CAIRO_STATUS_SUCCESS)
    throw std::invalid_argument("plot '" + path + "': cannot write the PNG");
}

}  // namespace gaitsweep::figures
