#pragma once
/// \file
/// The report of a sweep database: the paper's tables and figures, from the database alone.
///
/// collect() reads the database (never writes it) and describes every section as JSON: its
/// title, whether its data are present (and if not, why), its tables and its charts (a kind,
/// axis titles and the data points; assets/charts.js turns them into Vega specs). The same
/// description feeds the report page (page.hpp) and the dashboard.
///
/// writeReport() writes DIR/index.html (self-contained: Vega, the scripts and the data are
/// inlined; nothing is fetched when it is viewed) and DIR/figures/<chart>.svg and .png, which
/// headless Chromium renders from the very same Vega charts (render.hpp).

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gaitsweep/store/store.hpp"

namespace gaitsweep::report {

struct CollectOptions {
  /// Fig. 3 retrains each learner's selected setting (from the evaluation table) on the
  /// training set; false leaves the section out (the dashboard's quick view).
  bool models = true;
  int fig3_parameters = 3;  //!< how many spline parameters Fig. 3 shows (the most varying ones)
};

/// Every section of the report as JSON: {"title", "subtitle", "sections": [{"name", "title",
/// "present", "note", "text", "pre", "tables", "charts"}]}. Sections whose data are absent
/// say so (present false, note why). Throws std::invalid_argument for a database with no sweep.
nlohmann::json collect(const store::Store& db, const CollectOptions& options = {});

/// The section names, in report order.
const std::vector<std::string>& sectionNames();

struct ReportOptions {
  std::string out_dir;         //!< "" : <db>.report beside the database
  bool figures = true;         //!< render SVG and PNG files with headless Chromium
  CollectOptions collect;
  double render_timeout_s = 180.0;
};

struct SectionStatus {
  std::string name, title;
  bool present = false;
};

struct ReportOutcome {
  std::string out;                   //!< the report directory
  std::string index;                 //!< its index.html
  std::vector<std::string> figures;  //!< every figure file written (SVG and PNG)
  std::vector<SectionStatus> sections;
  std::vector<std::string> warnings;  //!< e.g. no Chromium: the page only, no figure files
  double generated_at = 0.0;
};

/// The outcome as JSON: out, index, figures, sections ({name, title, present}), warnings,
/// generated_at. writeReport() also leaves it in DIR/report.json (the dashboard reads it).
nlohmann::json summaryJson(const ReportOutcome& outcome);

/// The report directory of a database: <db>.report.
std::string defaultReportDir(const std::string& db_path);

/// Writes the report (see the file comment). The directory is created when missing; files
/// of an earlier report are replaced. Throws std::invalid_argument naming the directory when
/// it cannot be written, and RenderError (render.hpp) when Chromium fails to render.
ReportOutcome writeReport(const store::Store& db, const ReportOptions& options);

}  // namespace gaitsweep::report
