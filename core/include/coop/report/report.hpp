#pragma once
// Reports of recorded runs: the thesis' figure families as SVG files and one self-contained report.html
// (figures inline, no network), and side-by-side comparisons of several runs.
// A run folder holds summary.json, trajectory.csv and scenario.yaml as `coop run` writes them.
#include <map>
#include <string>
#include <vector>

namespace coop::report {

/// trajectory.csv: named numeric columns (text cells, e.g. solver status, read as NaN).
class Series2D {
 public:
  static Series2D read_csv(const std::string& path);  ///< throws coop::Error naming the file and line
  bool has(const std::string& column) const { return index_.count(column) > 0; }
  const std::vector<double>& column(const std::string& name) const;  ///< throws when missing
  const std::vector<std::string>& names() const { return names_; }
  std::size_t rows() const { return rows_; }

 private:
  std::vector<std::string> names_;
  std::map<std::string, std::size_t> index_;
  std::vector<std::vector<double>> columns_;
  std::size_t rows_ = 0;
};

struct ReportResult {
  std::string html_path;
  std::vector<std::string> figure_paths;  ///< every SVG written
};

/// Writes DIR/figures/*.svg and DIR/report.html for the run in DIR. Throws coop::Error on a missing or bad file.
ReportResult write_report(const std::string& run_dir);

/// Writes OUT/compare.html (a table of the runs' summary figures and overlaid plots) and its SVGs.
ReportResult write_comparison(const std::vector<std::string>& run_dirs, const std::string& out_dir);

}  // namespace coop::report
