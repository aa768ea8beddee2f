#include "boomsense/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace boomsense::report::svg {
namespace {

constexpr double kLeft = 64, kRight = 16, kTop = 30, kBottom = 46;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// Tick label: as few decimals as the step needs.
std::string tick_label(double v, double step) {
  int decimals = 0;
  while (decimals < 6 && std::abs(step * std::pow(10.0, decimals) - std::round(step * std::pow(10.0, decimals))) > 1e-6)
    ++decimals;
  if (std::abs(v) < step * 1e-9) v = 0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

struct Frame {
  double x_lo, x_hi, y_lo, y_hi;
  double w, h;  // whole picture, px
  double px(double x) const { return kLeft + (x - x_lo) / (x_hi - x_lo) * (w - kLeft - kRight); }
  double py(double y) const { return h - kBottom - (y - y_lo) / (y_hi - y_lo) * (h - kTop - kBottom); }
};

void widen(double& lo, double& hi) {
  if (!(lo < hi)) {
    const double c = std::isfinite(lo) ? lo : 0.0;
    lo = c - 1;
    hi = c + 1;
  }
}

std::string open_svg(const Axes& a) {
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(a.width_px) + "\" height=\"" +
                  std::to_string(a.height_px) + "\" viewBox=\"0 0 " + std::to_string(a.width_px) + " " +
                  std::to_string(a.height_px) +
                  "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" "
                  "fill=\"white\"/>\n";
  s += "<text x=\"" + num(a.width_px / 2.0) + "\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">" + escape(a.title) +
       "</text>\n";
  return s;
}

// Axes box, grid, ticks and labels. x ticks are skipped when `x_names` is set
// (box plots and heat maps name their columns instead).
std::string draw_axes(const Axes& a, const Frame& f, bool x_ticks = true) {
  std::string s;
  const double x0 = kLeft, x1 = f.w - kRight, y0 = kTop, y1 = f.h - kBottom;
  s += "<rect x=\"" + num(x0) + "\" y=\"" + num(y0) + "\" width=\"" + num(x1 - x0) + "\" height=\"" + num(y1 - y0) +
       "\" fill=\"none\" stroke=\"#444\"/>\n";
  const auto yt = nice_ticks(f.y_lo, f.y_hi);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : yt) {
    const double y = f.py(t);
    s += "<line x1=\"" + num(x0) + "\" y1=\"" + num(y) + "\" x2=\"" + num(x1) + "\" y2=\"" + num(y) +
         "\" stroke=\"#ddd\"/>\n<text x=\"" + num(x0 - 4) + "\" y=\"" + num(y + 4) + "\" text-anchor=\"end\">" +
         tick_label(t, ystep) + "</text>\n";
  }
  if (x_ticks) {
    const auto xt = nice_ticks(f.x_lo, f.x_hi, 8);
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
    for (double t : xt) {
      const double x = f.px(t);
      s += "<line x1=\"" + num(x) + "\" y1=\"" + num(y0) + "\" x2=\"" + num(x) + "\" y2=\"" + num(y1) +
           "\" stroke=\"#eee\"/>\n<text x=\"" + num(x) + "\" y=\"" + num(y1 + 14) + "\" text-anchor=\"middle\">" +
           tick_label(t, xstep) + "</text>\n";
    }
  }
  s += "<text x=\"" + num((x0 + x1) / 2) + "\" y=\"" + num(f.h - 8) + "\" text-anchor=\"middle\">" + escape(a.x_label) +
       "</text>\n";
  s += "<text transform=\"translate(14," + num((y0 + y1) / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       escape(a.y_label) + "</text>\n";
  return s;
}

}  // namespace

std::string escape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  // The step among 1, 2, 5, 10 times the power of ten whose tick count is
  // nearest to the target.
  double step = mag;
  for (double m : {2.0, 5.0, 10.0})
    if (std::abs((hi - lo) / (m * mag) - target) < std::abs((hi - lo) / step - target)) step = m * mag;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double t = first; t <= hi + step * 1e-9; t += step) ticks.push_back(t);
  return ticks;
}

void decimate_min_max(const std::vector<double>& x, const std::vector<double>& y, int columns,
                      std::vector<double>& x_out, std::vector<double>& y_out) {
  x_out.clear();
  y_out.clear();
  const size_t n = std::min(x.size(), y.size());
  if (columns < 1 || n <= 3 * static_cast<size_t>(columns)) {
    x_out.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    y_out.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    return;
  }
  const double lo = x.front(), hi = x.back();
  const double width = (hi - lo) / columns;
  auto column_of = [&](size_t k) {
    return std::min(static_cast<double>(columns - 1), std::floor((x[k] - lo) / width));
  };
  size_t i = 0;
  while (i < n) {
    const double col = column_of(i);
    const size_t first = i;
    size_t imin = i, imax = i;
    while (i < n && column_of(i) == col) {
      if (y[i] < y[imin]) imin = i;
      if (y[i] > y[imax]) imax = i;
      ++i;
    }
    if (i == first) ++i;  // x not ascending or not finite: still advance
    // First, then the extremes in time order, so the line stays monotone in x.
    std::vector<size_t> keep{first, std::min(imin, imax), std::max(imin, imax)};
    keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
    for (size_t k : keep) {
      x_out.push_back(x[k]);
      y_out.push_back(y[k]);
    }
  }
}

std::string line_plot(const Axes& a, const std::vector<Series>& series) {
  Frame f{a.x_lo, a.x_hi, a.y_lo, a.y_hi, static_cast<double>(a.width_px), static_cast<double>(a.height_px)};
  if (!(a.x_lo < a.x_hi) || !(a.y_lo < a.y_hi)) {
    double xl = std::numeric_limits<double>::infinity(), xh = -xl, yl = xl, yh = -xl;
    for (const auto& s : series)
      for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        xl = std::min(xl, s.x[i]);
        xh = std::max(xh, s.x[i]);
        yl = std::min(yl, s.y[i]);
        yh = std::max(yh, s.y[i]);
      }
    if (!(a.x_lo < a.x_hi)) {
      f.x_lo = xl;
      f.x_hi = xh;
    }
    if (!(a.y_lo < a.y_hi)) {
      const double pad = 0.05 * (yh - yl);
      f.y_lo = yl - pad;
      f.y_hi = yh + pad;
    }
  }
  widen(f.x_lo, f.x_hi);
  widen(f.y_lo, f.y_hi);
  std::string s = open_svg(a) + draw_axes(a, f);
  const int columns = a.width_px - static_cast<int>(kLeft + kRight);
  if (a.diagonal) {
    const double lo = std::max(f.x_lo, f.y_lo), hi = std::min(f.x_hi, f.y_hi);
    if (lo < hi)
      s += "<line x1=\"" + num(f.px(lo)) + "\" y1=\"" + num(f.py(lo)) + "\" x2=\"" + num(f.px(hi)) + "\" y2=\"" +
           num(f.py(hi)) + "\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\n";
  }
  double legend_y = kTop + 14;
  for (const auto& ser : series) {
    if (ser.markers) {
      s += "<g fill=\"" + escape(ser.colour) + "\" fill-opacity=\"0.7\">";
      for (size_t i = 0; i < std::min(ser.x.size(), ser.y.size()); ++i)
        if (std::isfinite(ser.x[i]) && std::isfinite(ser.y[i]))
          s += "<circle cx=\"" + num(f.px(ser.x[i])) + "\" cy=\"" + num(f.py(ser.y[i])) + "\" r=\"3\"/>";
      s += "</g>\n";
    } else {
      std::vector<double> xs, ys;
      decimate_min_max(ser.x, ser.y, columns, xs, ys);
      s += "<polyline fill=\"none\" stroke=\"" + escape(ser.colour) + "\" stroke-width=\"1.2\" points=\"";
      for (size_t i = 0; i < xs.size(); ++i) {
        if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) continue;
        s += num(f.px(xs[i])) + "," + num(f.py(ys[i])) + " ";
      }
      s += "\"/>\n";
    }
    if (!ser.name.empty()) {
      const double lx = f.w - kRight - 150;
      s += "<rect x=\"" + num(lx) + "\" y=\"" + num(legend_y - 8) + "\" width=\"10\" height=\"10\" fill=\"" +
           escape(ser.colour) + "\"/><text x=\"" + num(lx + 14) + "\" y=\"" + num(legend_y + 1) + "\">" +
           escape(ser.name) + "</text>\n";
      legend_y += 14;
    }
  }
  return s + "</svg>\n";
}

std::string box_plot(const Axes& a, const std::vector<Box>& boxes) {
  double lo = a.y_lo, hi = a.y_hi;
  if (!(lo < hi)) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (const auto& b : boxes)
      if (b.count > 0) {
        lo = std::min(lo, b.min);
        hi = std::max(hi, b.max);
      }
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
  widen(lo, hi);
  const double nb = static_cast<double>(std::max<size_t>(1, boxes.size()));
  Frame f{0, nb, lo, hi, static_cast<double>(a.width_px), static_cast<double>(a.height_px)};
  std::string s = open_svg(a) + draw_axes(a, f, false);
  const double slot = (f.w - kLeft - kRight) / nb;
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    const double cx = f.px(static_cast<double>(i) + 0.5), half = std::min(30.0, slot * 0.3);
    s += "<text x=\"" + num(cx) + "\" y=\"" + num(f.h - kBottom + 14) + "\" text-anchor=\"middle\">" + escape(b.name) +
         "</text>\n";
    if (b.count == 0) continue;
    s += "<line x1=\"" + num(cx) + "\" y1=\"" + num(f.py(b.min)) + "\" x2=\"" + num(cx) + "\" y2=\"" +
         num(f.py(b.max)) + "\" stroke=\"#333\"/>\n";
    for (double w : {b.min, b.max})
      s += "<line x1=\"" + num(cx - half / 2) + "\" y1=\"" + num(f.py(w)) + "\" x2=\"" + num(cx + half / 2) +
           "\" y2=\"" + num(f.py(w)) + "\" stroke=\"#333\"/>\n";
    s += "<rect x=\"" + num(cx - half) + "\" y=\"" + num(f.py(b.p75)) + "\" width=\"" + num(2 * half) + "\" height=\"" +
         num(std::max(0.5, f.py(b.p25) - f.py(b.p75))) + "\" fill=\"#cfe0f3\" stroke=\"#1f4fa0\"/>\n";
    s += "<line x1=\"" + num(cx - half) + "\" y1=\"" + num(f.py(b.p50)) + "\" x2=\"" + num(cx + half) + "\" y2=\"" +
         num(f.py(b.p50)) + "\" stroke=\"#d62728\" stroke-width=\"2\"/>\n";
  }
  return s + "</svg>\n";
}

std::string histogram(const Axes& a, const std::vector<double>& values, double lo, double bin_width, int bins) {
  std::vector<int> counts(static_cast<size_t>(std::max(bins, 1)), 0);
  for (double v : values) {
    if (!std::isfinite(v) || bin_width <= 0) continue;
    const double k = std::floor((v - lo) / bin_width);
    if (k >= 0 && k < bins) ++counts[static_cast<size_t>(k)];
  }
  const int top = std::max(1, *std::max_element(counts.begin(), counts.end()));
  Frame f{lo, lo + bin_width * bins, 0, top * 1.1, static_cast<double>(a.width_px), static_cast<double>(a.height_px)};
  std::string s = open_svg(a) + draw_axes(a, f);
  for (size_t k = 0; k < counts.size(); ++k) {
    if (counts[k] == 0) continue;
    const double x0 = f.px(lo + bin_width * static_cast<double>(k)),
                 x1 = f.px(lo + bin_width * static_cast<double>(k + 1));
    const double y = f.py(counts[k]);
    s += "<rect x=\"" + num(x0) + "\" y=\"" + num(y) + "\" width=\"" + num(std::max(0.5, x1 - x0 - 1)) +
         "\" height=\"" + num(f.py(0) - y) + "\" fill=\"#1f77b4\"/>\n";
  }
  return s + "</svg>\n";
}

std::string heat_map(const Axes& a, const std::vector<std::string>& row_names,
                     const std::vector<std::string>& column_names, const std::vector<std::vector<int>>& counts) {
  std::string s = open_svg(a);
  const double nr = static_cast<double>(std::max<size_t>(1, row_names.size()));
  const double nc = static_cast<double>(std::max<size_t>(1, column_names.size()));
  const double x0 = kLeft, y0 = kTop + 14;
  const double cw = (a.width_px - kLeft - kRight) / nc, ch = (a.height_px - y0 - 14) / nr;
  int top = 1;
  for (const auto& r : counts)
    for (int c : r) top = std::max(top, c);
  s += "<text x=\"" + num(x0 + cw * nc / 2) + "\" y=\"" + num(y0 - 4) + "\" text-anchor=\"middle\">" +
       escape(a.x_label) + "</text>\n";
  s += "<text transform=\"translate(14," + num(y0 + ch * nr / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       escape(a.y_label) + "</text>\n";
  for (size_t c = 0; c < column_names.size(); ++c)
    s += "<text x=\"" + num(x0 + cw * (static_cast<double>(c) + 0.5)) + "\" y=\"" + num(a.height_px - 2.0) +
         "\" text-anchor=\"middle\">" + escape(column_names[c]) + "</text>\n";
  for (size_t r = 0; r < row_names.size(); ++r) {
    const double y = y0 + ch * static_cast<double>(r);
    s += "<text x=\"" + num(x0 - 4) + "\" y=\"" + num(y + ch / 2 + 4) + "\" text-anchor=\"end\">" +
         escape(row_names[r]) + "</text>\n";
    for (size_t c = 0; c < column_names.size(); ++c) {
      const int v = r < counts.size() && c < counts[r].size() ? counts[r][c] : 0;
      // White (0) to dark blue (the largest count).
      const double w = static_cast<double>(v) / top;
      const int red = static_cast<int>(std::lround(255 - w * (255 - 31)));
      const int green = static_cast<int>(std::lround(255 - w * (255 - 79)));
      const int blue = static_cast<int>(std::lround(255 - w * (255 - 160)));
      char fill[16];
      std::snprintf(fill, sizeof fill, "#%02x%02x%02x", red, green, blue);
      const double x = x0 + cw * static_cast<double>(c);
      s += "<rect x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(cw) + "\" height=\"" + num(ch) +
           "\" fill=\"" + fill + "\" stroke=\"#888\"/><text x=\"" + num(x + cw / 2) + "\" y=\"" + num(y + ch / 2 + 4) +
           "\" text-anchor=\"middle\" fill=\"" + (w > 0.5 ? "white" : "black") + "\">" + std::to_string(v) +
           "</text>\n";
    }
  }
  return s + "</svg>\n";
}

}  // namespace boomsense::report::svg
