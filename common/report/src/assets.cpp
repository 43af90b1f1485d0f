#include "gaitsweep/report/assets.hpp"

#include <stdexcept>

// The assets are compiled in with .incbin (the build re-assembles this file when one changes).
#define GAITSWEEP_ASSET(sym, path)                                  \
  asm(".section .rodata\n"                                          \
      ".balign 16\n"                                                \
      ".hidden " #sym "\n"                                          \
      ".global " #sym "\n" #sym ":\n"                               \
      ".incbin \"" path "\"\n"                                      \
      ".hidden " #sym "_end\n"                                      \
      ".global " #sym "_end\n" #sym "_end:\n"                       \
      ".byte 0\n"                                                   \
      ".previous\n");                                               \
  extern "C" const char sym[];                                      \
  extern "C" const char sym##_end[];

GAITSWEEP_ASSET(gaitsweep_asset_vega, GAITSWEEP_VEGA_JS_PATH)
GAITSWEEP_ASSET(gaitsweep_asset_charts, GAITSWEEP_ASSET_DIR "/charts.js")
GAITSWEEP_ASSET(gaitsweep_asset_report, GAITSWEEP_ASSET_DIR "/report.js")
GAITSWEEP_ASSET(gaitsweep_asset_css, GAITSWEEP_ASSET_DIR "/page.css")
GAITSWEEP_ASSET(gaitsweep_asset_dashboard, GAITSWEEP_ASSET_DIR "/dashboard.js")

namespace gaitsweep::report {

std::string_view asset(Asset a) {
  const auto view = [](const char* b, const char* e) { return std::string_view(b, static_cast<std::size_t>(e - b)); };
  switch (a) {
    case Asset::kVega: return view(gaitsweep_asset_vega, gaitsweep_asset_vega_end);
    case Asset::kCharts: return view(gaitsweep_asset_charts, gaitsweep_asset_charts_end);
    case Asset::kReport: return view(gaitsweep_asset_report, gaitsweep_asset_report_end);
    case Asset::kCss: return view(gaitsweep_asset_css, gaitsweep_asset_css_end);
    case Asset::kDashboard: return view(gaitsweep_asset_dashboard, gaitsweep_asset_dashboard_end);
  }
  throw std::logic_error("unknown asset");
}

const char* vegaVersion() { return GAITSWEEP_VEGA_VERSION; }

}  // namespace gaitsweep::report
