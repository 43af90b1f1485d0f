#pragma once
/// \file
/// The web assets compiled into the binary: Vega (the charting library, pinned), the chart
/// builders shared by the report and the dashboard, their scripts and their style sheet.

#include <string_view>

namespace gaitsweep::report {

enum class Asset {
  kVega,       //!< vega.min.js
  kCharts,     //!< charts.js: Vega specs from the sections' chart descriptions (gs.spec, gs.draw)
  kReport,     //!< report.js: renders the sections of a report page (and exports its figures)
  kCss,        //!< page.css: the report's and the dashboard's style
  kDashboard,  //!< dashboard.js: polls the dashboard's JSON endpoints and redraws
};

std::string_view asset(Asset a);
const char* vegaVersion();

}  // namespace gaitsweep::report
