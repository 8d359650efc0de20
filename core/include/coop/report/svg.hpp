#pragma once
// Plain SVG figures written by hand (no plotting dependency): line plots with axes, ticks, legends and
// reference lines; histograms; a 3-D path view in an isometric projection with spheres. Every figure is a
// self-contained <svg> element that a browser shows inline or from a file.
#include <array>
#include <string>
#include <vector>

namespace coop::report {

struct Series {
  std::string label;
  std::vector<double> x, y;
  bool dashed = false;
};

struct ReferenceLine {
  std::string label;
  double y = 0.0;
};

class LinePlot {
 public:
  LinePlot(std::string title, std::string x_label, std::string y_label);
  void add(Series s) { series_.push_back(std::move(s)); }
  void add_reference(ReferenceLine line) { references_.push_back(std::move(line)); }
  /// One metre is as long on both axes (for paths and shapes).
  void set_equal_aspect(bool equal) { equal_aspect_ = equal; }
  std::string svg(int width = 640, int height = 320) const;

 private:
  std::string title_, x_label_, y_label_;
  std::vector<Series> series_;
  std::vector<ReferenceLine> references_;
  bool equal_aspect_ = false;
};

/// A histogram of `values` in `bins` equal bins.
std::string histogram_svg(const std::string& title, const std::string& x_label, const std::vector<double>& values,
                          int bins = 30, int width = 640, int height = 260);

struct Path3 {
  std::string label;
  std::vector<double> x, y, z;
};
struct Sphere3 {
  double x, y, z, radius;
};

/// Paths in 3-D (m) seen from an isometric direction, with spheres (obstacles, inflated by the object's
/// bound) drawn as their outlines, and markers at each path's start and end.
std::string path3d_svg(const std::string& title, const std::vector<Path3>& paths, const std::vector<Sphere3>& spheres,
                       int width = 640, int height = 480);

/// A top view (x right, y up, metres, one metre as long on both axes) that plays by itself: SMIL
/// animation, no script, loops. Shapes move frame by frame (frame k at times[k]); circles and the trail
/// stand still.
struct MovingPolygon {
  std::string label;                                       ///< in the legend ("" for none)
  std::vector<std::vector<std::array<double, 2>>> frames;  ///< the corners per frame (2 corners: a line)
  std::string stroke = "#1f77b4", fill = "none";
  double stroke_width_px = 2.0;
};
struct StillCircle {
  double x, y, radius;
  std::string stroke = "#555", fill = "#999";
  bool dashed = false;
};
struct TopView {
  std::string title;
  std::vector<double> times;  ///< s, one per frame, increasing
  std::vector<MovingPolygon> shapes;
  std::vector<StillCircle> circles;
  std::vector<std::array<double, 2>> trail;  ///< drawn faint under the shapes (e.g. the object's path)
  std::vector<std::string> notes;            ///< lines of text under the legend
};
/// The animation lasts `duration_s` of wall time per loop, whatever the run's length.
std::string top_view_svg(const TopView& view, double duration_s, int width = 760, int height = 520);

/// "Nice" tick positions covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// Escapes &, <, >, " for XML text and attributes.
std::string xml_escape(const std::string& text);

}  // namespace coop::report
