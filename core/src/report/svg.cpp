#include "coop/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace coop::report {
namespace {

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};
constexpr int kPaletteSize = 8;

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string tick_label(double v, double step) {
  std::ostringstream s;
  if (std::abs(v) < step * 1e-6) v = 0.0;
  const double a = std::abs(step);
  if (a >= 1e4 || a < 1e-3) {
    s.precision(2);
    s << std::scientific << v;
  } else {
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(a))));
    s.precision(decimals);
    s << std::fixed << v;
  }
  return s.str();
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void finish() {
    if (!std::isfinite(lo)) lo = 0.0, hi = 1.0;
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
      const double pad = std::max(1e-9, std::abs(hi) * 0.1 + 1e-9);
      lo -= pad;
      hi += pad;
    }
  }
};

std::string header(int w, int h) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) + "\" height=\"" + std::to_string(h) +
         "\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) +
         "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

// The <svg> element opened, with a white background and a bold title; and optionally the plot frame.
std::string open_figure(int w, int h, const std::string& title);
std::string frame(int left, int top, int pw, int ph) {
  return "<rect x=\"" + std::to_string(left) + "\" y=\"" + std::to_string(top) + "\" width=\"" + std::to_string(pw) +
         "\" height=\"" + std::to_string(ph) + "\" fill=\"none\" stroke=\"#444\"/>\n";
}

}  // namespace

std::string xml_escape(const std::string& text) {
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

namespace {
std::string open_figure(int w, int h, const std::string& title) {
  return header(w, h) + "<text x=\"" + std::to_string(w / 2) +
         "\" y=\"17\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">" + xml_escape(title) + "</text>\n";
}
}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double t = std::ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push_back(t);
  return ticks;
}

LinePlot::LinePlot(std::string title, std::string x_label, std::string y_label)
    : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)) {}

std::string LinePlot::svg(int width, int height) const {
  const int left = 70, right = 150, top = 28, bottom = 42;
  const int pw = width - left - right, ph = height - top - bottom;
  Range xr, yr;
  for (const auto& s : series_) {
    for (double v : s.x) xr.add(v);
    for (double v : s.y) yr.add(v);
  }
  for (const auto& r : references_) yr.add(r.y);
  xr.finish();
  yr.finish();
  const double ypad = 0.05 * (yr.hi - yr.lo);
  yr.lo -= ypad;
  yr.hi += ypad;
  if (equal_aspect_) {  // grow the range that is short for its side
    const double per_px = std::max((xr.hi - xr.lo) / pw, (yr.hi - yr.lo) / ph);
    const double xc = 0.5 * (xr.lo + xr.hi), yc = 0.5 * (yr.lo + yr.hi);
    xr.lo = xc - 0.5 * per_px * pw;
    xr.hi = xc + 0.5 * per_px * pw;
    yr.lo = yc - 0.5 * per_px * ph;
    yr.hi = yc + 0.5 * per_px * ph;
  }
  auto sx = [&](double v) { return left + (v - xr.lo) / (xr.hi - xr.lo) * pw; };
  auto sy = [&](double v) { return top + (yr.hi - v) / (yr.hi - yr.lo) * ph; };
  std::ostringstream o;
  o << open_figure(width, height, title_) << frame(left, top, pw, ph);
  const auto xt = nice_ticks(xr.lo, xr.hi), yt = nice_ticks(yr.lo, yr.hi);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : xt) {
    o << "<line x1=\"" << num(sx(t)) << "\" y1=\"" << top << "\" x2=\"" << num(sx(t)) << "\" y2=\"" << top + ph
      << "\" stroke=\"#eee\"/>\n<text x=\"" << num(sx(t)) << "\" y=\"" << top + ph + 14 << "\" text-anchor=\"middle\">"
      << tick_label(t, xstep) << "</text>\n";
  }
  for (double t : yt) {
    o << "<line x1=\"" << left << "\" y1=\"" << num(sy(t)) << "\" x2=\"" << left + pw << "\" y2=\"" << num(sy(t))
      << "\" stroke=\"#eee\"/>\n<text x=\"" << left - 5 << "\" y=\"" << num(sy(t) + 4) << "\" text-anchor=\"end\">"
      << tick_label(t, ystep) << "</text>\n";
  }
  o << "<text x=\"" << left + pw / 2 << "\" y=\"" << height - 8 << "\" text-anchor=\"middle\">" << xml_escape(x_label_)
    << "</text>\n";
  o << "<text x=\"14\" y=\"" << top + ph / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 14 " << top + ph / 2
    << ")\">" << xml_escape(y_label_) << "</text>\n";
  int legend = 0;
  for (const auto& r : references_) {
    o << "<line x1=\"" << left << "\" y1=\"" << num(sy(r.y)) << "\" x2=\"" << left + pw << "\" y2=\"" << num(sy(r.y))
      << "\" stroke=\"#555\" stroke-dasharray=\"6 4\"/>\n";
    o << "<line x1=\"" << left + pw + 10 << "\" y1=\"" << top + 8 + 16 * legend << "\" x2=\"" << left + pw + 30 << "\" y2=\""
      << top + 8 + 16 * legend << "\" stroke=\"#555\" stroke-dasharray=\"6 4\"/>\n<text x=\"" << left + pw + 35 << "\" y=\""
      << top + 12 + 16 * legend << "\">" << xml_escape(r.label) << "</text>\n";
    ++legend;
  }
  for (std::size_t i = 0; i < series_.size(); ++i) {
    const auto& s = series_[i];
    const char* color = kPalette[i % kPaletteSize];
    o << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.5\""
      << (s.dashed ? " stroke-dasharray=\"4 3\"" : "") << " points=\"";
    for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k)
      if (std::isfinite(s.x[k]) && std::isfinite(s.y[k])) o << num(sx(s.x[k])) << "," << num(sy(s.y[k])) << " ";
    o << "\"/>\n";
    o << "<line x1=\"" << left + pw + 10 << "\" y1=\"" << top + 8 + 16 * legend << "\" x2=\"" << left + pw + 30 << "\" y2=\""
      << top + 8 + 16 * legend << "\" stroke=\"" << color << "\" stroke-width=\"2\""
      << (s.dashed ? " stroke-dasharray=\"4 3\"" : "") << "/>\n<text x=\"" << left + pw + 35 << "\" y=\""
      << top + 12 + 16 * legend << "\">" << xml_escape(s.label) << "</text>\n";
    ++legend;
  }
  o << "</svg>\n";
  return o.str();
}

std::string histogram_svg(const std::string& title, const std::string& x_label, const std::vector<double>& values,
                          int bins, int width, int height) {
  const int left = 60, right = 20, top = 28, bottom = 42;
  const int pw = width - left - right, ph = height - top - bottom;
  Range r;
  for (double v : values) r.add(v);
  r.finish();
  std::vector<int> counts(std::max(1, bins), 0);
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    const int b = std::min(bins - 1, static_cast<int>((v - r.lo) / (r.hi - r.lo) * bins));
    ++counts[std::max(0, b)];
  }
  const int top_count = std::max(1, *std::max_element(counts.begin(), counts.end()));
  std::ostringstream o;
  o << open_figure(width, height, title) << frame(left, top, pw, ph);
  const double bw = static_cast<double>(pw) / bins;
  for (int b = 0; b < bins; ++b) {
    const double h = static_cast<double>(counts[b]) / top_count * ph;
    o << "<rect x=\"" << num(left + b * bw + 0.5) << "\" y=\"" << num(top + ph - h) << "\" width=\"" << num(bw - 1)
      << "\" height=\"" << num(h) << "\" fill=\"#1f77b4\"/>\n";
  }
  const auto xt = nice_ticks(r.lo, r.hi);
  const double step = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  for (double t : xt) {
    const double x = left + (t - r.lo) / (r.hi - r.lo) * pw;
    o << "<text x=\"" << num(x) << "\" y=\"" << top + ph + 14 << "\" text-anchor=\"middle\">" << tick_label(t, step)
      << "</text>\n";
  }
  for (double t : nice_ticks(0, top_count, 4)) {
    const double y = top + ph - t / top_count * ph;
    o << "<text x=\"" << left - 5 << "\" y=\"" << num(y + 4) << "\" text-anchor=\"end\">" << tick_label(t, 1.0) << "</text>\n";
  }
  o << "<text x=\"" << left + pw / 2 << "\" y=\"" << height - 8 << "\" text-anchor=\"middle\">" << xml_escape(x_label)
    << " (" << values.size() << " samples)</text>\n";
  o << "</svg>\n";
  return o.str();
}

std::string path3d_svg(const std::string& title, const std::vector<Path3>& paths, const std::vector<Sphere3>& spheres,
                       int width, int height) {
  // isometric view: u along (x - y) cos 30deg, v up from z and (x + y) sin 30deg
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  auto pu = [&](double x, double y) { return (x - y) * c; };
  auto pv = [&](double x, double y, double z) { return z + (x + y) * s; };
  Range ur, vr;
  for (const auto& p : paths)
    for (std::size_t k = 0; k < p.x.size(); ++k) {
      ur.add(pu(p.x[k], p.y[k]));
      vr.add(pv(p.x[k], p.y[k], p.z[k]));
    }
  for (const auto& sp : spheres) {
    ur.add(pu(sp.x, sp.y) - sp.radius);
    ur.add(pu(sp.x, sp.y) + sp.radius);
    vr.add(pv(sp.x, sp.y, sp.z) - sp.radius);
    vr.add(pv(sp.x, sp.y, sp.z) + sp.radius);
  }
  ur.finish();
  vr.finish();
  const int margin = 40, legend_w = 150;
  const double scale = std::min((width - 2 * margin - legend_w) / (ur.hi - ur.lo), (height - 2 * margin) / (vr.hi - vr.lo));
  auto X = [&](double x, double y) { return margin + (pu(x, y) - ur.lo) * scale; };
  auto Y = [&](double x, double y, double z) { return height - margin - (pv(x, y, z) - vr.lo) * scale; };
  std::ostringstream o;
  o << open_figure(width, height, title);
  // axes from the lowest corner of the paths' box, 10 cm long
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, z0 = x0;
  for (const auto& p : paths)
    for (std::size_t k = 0; k < p.x.size(); ++k) {
      x0 = std::min(x0, p.x[k]);
      y0 = std::min(y0, p.y[k]);
      z0 = std::min(z0, p.z[k]);
    }
  if (std::isfinite(x0)) {
    const double l = 0.1;
    const struct {
      double dx, dy, dz;
      const char* name;
    } axes[] = {{l, 0, 0, "x"}, {0, l, 0, "y"}, {0, 0, l, "z"}};
    for (const auto& a : axes) {
      o << "<line x1=\"" << num(X(x0, y0)) << "\" y1=\"" << num(Y(x0, y0, z0)) << "\" x2=\"" << num(X(x0 + a.dx, y0 + a.dy))
        << "\" y2=\"" << num(Y(x0 + a.dx, y0 + a.dy, z0 + a.dz)) << "\" stroke=\"#888\"/>\n<text x=\""
        << num(X(x0 + a.dx, y0 + a.dy)) << "\" y=\"" << num(Y(x0 + a.dx, y0 + a.dy, z0 + a.dz) - 3) << "\" fill=\"#666\">"
        << a.name << " (10 cm)</text>\n";
    }
  }
  for (const auto& sp : spheres)
    o << "<circle cx=\"" << num(X(sp.x, sp.y)) << "\" cy=\"" << num(Y(sp.x, sp.y, sp.z)) << "\" r=\""
      << num(sp.radius * scale) << "\" fill=\"#999\" fill-opacity=\"0.35\" stroke=\"#555\"/>\n";
  int legend = 0;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const auto& p = paths[i];
    const char* color = kPalette[i % kPaletteSize];
    o << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.5\" points=\"";
    for (std::size_t k = 0; k < p.x.size(); ++k) o << num(X(p.x[k], p.y[k])) << "," << num(Y(p.x[k], p.y[k], p.z[k])) << " ";
    o << "\"/>\n";
    if (!p.x.empty()) {
      o << "<circle cx=\"" << num(X(p.x.front(), p.y.front())) << "\" cy=\"" << num(Y(p.x.front(), p.y.front(), p.z.front()))
        << "\" r=\"3\" fill=\"" << color << "\"/>\n";
      o << "<rect x=\"" << num(X(p.x.back(), p.y.back()) - 3) << "\" y=\"" << num(Y(p.x.back(), p.y.back(), p.z.back()) - 3)
        << "\" width=\"6\" height=\"6\" fill=\"" << color << "\"/>\n";
    }
    o << "<line x1=\"" << width - legend_w + 5 << "\" y1=\"" << 40 + 16 * legend << "\" x2=\"" << width - legend_w + 25
      << "\" y2=\"" << 40 + 16 * legend << "\" stroke=\"" << color << "\" stroke-width=\"2\"/>\n<text x=\""
      << width - legend_w + 30 << "\" y=\"" << 44 + 16 * legend << "\">" << xml_escape(p.label) << "</text>\n";
    ++legend;
  }
  o << "<text x=\"" << width - legend_w + 5 << "\" y=\"" << 44 + 16 * legend << "\" fill=\"#555\">grey: obstacle + bound</text>\n";
  o << "<text x=\"" << width - legend_w + 5 << "\" y=\"" << 60 + 16 * legend << "\" fill=\"#555\">dot: start, square: end</text>\n";
  o << "</svg>\n";
  return o.str();
}

std::string top_view_svg(const TopView& view, double duration_s, int width, int height) {
  Range xr, yr;
  for (const auto& shape : view.shapes)
    for (const auto& f : shape.frames)
      for (const auto& p : f) xr.add(p[0]), yr.add(p[1]);
  for (const auto& c : view.circles) {
    xr.add(c.x - c.radius), xr.add(c.x + c.radius);
    yr.add(c.y - c.radius), yr.add(c.y + c.radius);
  }
  for (const auto& p : view.trail) xr.add(p[0]), yr.add(p[1]);
  xr.finish();
  yr.finish();
  const int margin = 30, top = 30, legend_w = 230, bar_h = 34;
  const double scale = std::min((width - 2 * margin - legend_w) / (xr.hi - xr.lo), (height - top - margin - bar_h) / (yr.hi - yr.lo));
  // centred in the drawing area
  const double x_off = margin + 0.5 * ((width - 2 * margin - legend_w) - (xr.hi - xr.lo) * scale);
  const double y_off = top + 0.5 * ((height - top - margin - bar_h) - (yr.hi - yr.lo) * scale);
  auto X = [&](double x) { return x_off + (x - xr.lo) * scale; };
  auto Y = [&](double y) { return y_off + (yr.hi - y) * scale; };
  auto points = [&](const std::vector<std::array<double, 2>>& f) {
    std::string out;
    for (const auto& p : f) out += num(X(p[0])) + "," + num(Y(p[1])) + " ";
    return out;
  };
  const double t0 = view.times.empty() ? 0.0 : view.times.front();
  const double span = view.times.empty() ? 1.0 : std::max(1e-9, view.times.back() - t0);
  std::string key_times;
  for (std::size_t k = 0; k < view.times.size(); ++k) key_times += (k ? ";" : "") + num(std::clamp((view.times[k] - t0) / span, 0.0, 1.0));
  const std::string timing = "dur=\"" + num(duration_s) + "s\" repeatCount=\"indefinite\" calcMode=\"linear\" keyTimes=\"" + key_times + "\"";

  std::ostringstream o;
  o << open_figure(width, height, view.title);
  // a 1 m scale bar and the axes' directions
  const double bar_m = std::pow(10.0, std::floor(std::log10(std::max(1e-6, (xr.hi - xr.lo) / 3))));
  o << "<line x1=\"" << margin << "\" y1=\"" << height - margin << "\" x2=\"" << num(margin + bar_m * scale) << "\" y2=\""
    << height - margin << "\" stroke=\"#333\" stroke-width=\"2\"/>\n<text x=\"" << margin << "\" y=\"" << height - margin + 13
    << "\">" << num(bar_m) << " m (x right, y up)</text>\n";
  for (const auto& c : view.circles)
    o << "<circle cx=\"" << num(X(c.x)) << "\" cy=\"" << num(Y(c.y)) << "\" r=\"" << num(c.radius * scale) << "\" fill=\"" << c.fill
      << "\" fill-opacity=\"0.3\" stroke=\"" << c.stroke << "\"" << (c.dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>\n";
  if (view.trail.size() > 1) o << "<polyline fill=\"none\" stroke=\"#bbb\" stroke-width=\"1\" points=\"" << points(view.trail) << "\"/>\n";
  int legend = 0;
  for (const auto& shape : view.shapes) {
    if (shape.frames.empty()) continue;
    const bool line = shape.frames.front().size() == 2;
    o << "<" << (line ? "polyline" : "polygon") << " fill=\"" << shape.fill << "\" fill-opacity=\"0.5\" stroke=\"" << shape.stroke
      << "\" stroke-width=\"" << num(shape.stroke_width_px) << "\" stroke-linecap=\"round\" stroke-linejoin=\"round\" points=\""
      << points(shape.frames.front()) << "\">\n";
    if (shape.frames.size() == view.times.size() && view.times.size() > 1) {
      o << "<animate attributeName=\"points\" " << timing << " values=\"";
      for (std::size_t k = 0; k < shape.frames.size(); ++k) o << (k ? ";" : "") << points(shape.frames[k]);
      o << "\"/>\n";
    }
    o << "</" << (line ? "polyline" : "polygon") << ">\n";
    if (!shape.label.empty()) {
      o << "<line x1=\"" << width - legend_w + 5 << "\" y1=\"" << 40 + 16 * legend << "\" x2=\"" << width - legend_w + 25 << "\" y2=\""
        << 40 + 16 * legend << "\" stroke=\"" << shape.stroke << "\" stroke-width=\"3\"/>\n<text x=\"" << width - legend_w + 30
        << "\" y=\"" << 44 + 16 * legend << "\">" << xml_escape(shape.label) << "</text>\n";
      ++legend;
    }
  }
  for (const auto& note : view.notes)
    o << "<text x=\"" << width - legend_w + 5 << "\" y=\"" << 44 + 16 * legend++ << "\" fill=\"#555\">" << xml_escape(note) << "</text>\n";
  // the clock: a bar that fills over the run, its ends labelled with the run's times
  const int bar_x = width / 2 - 100, bar_y = height - margin - 4;
  o << "<rect x=\"" << bar_x << "\" y=\"" << bar_y << "\" width=\"200\" height=\"8\" fill=\"none\" stroke=\"#444\"/>\n<rect x=\""
    << bar_x << "\" y=\"" << bar_y << "\" width=\"0\" height=\"8\" fill=\"#444\">\n";
  if (view.times.size() > 1) {
    o << "<animate attributeName=\"width\" " << timing << " values=\"";
    for (std::size_t k = 0; k < view.times.size(); ++k) o << (k ? ";" : "") << num(200.0 * (view.times[k] - t0) / span);
    o << "\"/>\n";
  }
  o << "</rect>\n<text x=\"" << bar_x - 5 << "\" y=\"" << bar_y + 8 << "\" text-anchor=\"end\">t = " << num(t0)
    << " s</text>\n<text x=\"" << bar_x + 205 << "\" y=\"" << bar_y + 8 << "\">" << num(t0 + span) << " s (loop of " << num(duration_s)
    << " s)</text>\n";
  o << "</svg>\n";
  return o.str();
}

}  // namespace coop::report
