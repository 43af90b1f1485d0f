#pragma once
/// \file
/// Line charts written as PNG with Cairo: panels stacked vertically, each with its axes, nice
/// ticks, a legend, horizontal reference lines and vertical markers. A NaN in a series breaks
/// its line.

#include <string>
#include <vector>

namespace gaitsweep::figures {

struct Rgb {
  double r = 0.0, g = 0.0, b = 0.0;
};

/// A qualitative palette (Tableau 10) by index.
Rgb palette(int i);

struct Series {
  std::string label;        //!< "" keeps it out of the legend
  std::vector<double> x, y;
  Rgb color;
  bool dashed = false;
  double width = 1.5;       //!< px
  bool markers = false;     //!< a dot at each point instead of a line
};

struct Reference {
  double value = 0.0;
  std::string label;
  Rgb color{0.3, 0.3, 0.3};
  bool dashed = true;
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  std::vector<Reference> horizontal;  //!< lines y = value across the panel
  std::vector<double> vertical;       //!< light vertical markers at these x
};

struct Figure {
  std::string title;
  std::vector<Panel> panels;
  int width = 1100;         //!< px
  int panel_height = 330;   //!< px
};

/// Writes the figure as PNG. Throws std::invalid_argument naming the file when it cannot be
/// written, or when a series' x and y differ in length.
void writePng(const std::string& path, const Figure& figure);

/// Tick positions 1, 2 or 5 × 10ⁿ apart covering [lo, hi], about `target` of them.
std::vector<double> niceTicks(double lo, double hi, int target = 6);

}  // namespace gaitsweep::figures
