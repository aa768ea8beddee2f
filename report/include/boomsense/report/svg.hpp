// A small SVG writer for the report's figures: axes with ticks, polylines and
// markers, box plots, histograms and a heat-map table. Returns the SVG
// document as text; no I/O.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace boomsense::report::svg {

struct Series {
  std::string name;
  std::string colour = "#1f77b4";
  std::vector<double> x, y;
  bool markers = false;  // circles instead of a polyline
};

struct Axes {
  std::string title, x_label, y_label;
  int width_px = 760, height_px = 300;
  // When lo < hi, the range to show; otherwise taken from the data.
  double x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
  bool diagonal = false;  // draw y = x (estimate vs reference)
};

struct Box {
  std::string name;
  double min = 0, p25 = 0, p50 = 0, p75 = 0, max = 0;
  size_t count = 0;
};

// "Nice" tick positions (1, 2 or 5 times a power of ten) covering [lo, hi]
// with about `target` ticks.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

// Keeps, per horizontal pixel column, the first, smallest and largest point so
// a long series stays small without losing its spikes. x must be ascending.
void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y, int columns,
                      std::vector<double>& x_out, std::vector<double>& y_out);

// XML text escaping of & < > ".
std::string escape(std::string_view text);

std::string line_plot(const Axes& axes, const std::vector<Series>& series);
// Box: median line, 25-75 % box, whiskers to the extremes (Figure 12).
std::string box_plot(const Axes& axes, const std::vector<Box>& boxes);
// Bars of counts of values in [lo + k w, lo + (k+1) w).
std::string histogram(const Axes& axes, const std::vector<double>& values, double lo, double bin_width, int bins);
// Rows x columns of counts, cells shaded by count, numbers written in them.
std::string heat_map(const Axes& axes, const std::vector<std::string>& row_names,
                     const std::vector<std::string>& column_names, const std::vector<std::vector<int>>& counts);

}  // namespace boomsense::report::svg
