#pragma once
/// \file
/// Static figures from the report page: headless Chromium opens index.html#export, where
/// report.js renders every chart with Vega's own SVG and PNG export; the dumped page carries
/// them back. So a figure file is exactly the chart the page shows.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gaitsweep::report {

/// Chromium failed, timed out or the page reported an error (the message names the page,
/// Chromium and its log). Not bad input, and not a bug of ours: the environment's fault.
struct RenderError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The Chromium to run: $GAITSWEEP_CHROMIUM when set (empty: none), else the first of
/// chromium, chromium-browser, google-chrome on PATH.
std::optional<std::string> findChromium();

struct RenderedFigure {
  std::string id;
  std::string svg;  //!< the SVG document
  std::string png;  //!< the PNG bytes (2× scale)
};

/// Renders the charts of the report page `html_path`. `scratch_dir` receives Chromium's
/// profile and log (removed afterwards unless it fails). Throws RenderError naming the page
/// when Chromium fails, times out or the page reports an error.
std::vector<RenderedFigure> renderFigures(const std::string& chromium, const std::string& html_path,
                                          const std::string& scratch_dir, double timeout_s);

/// Standard base64 (the PNG data URLs).
std::string decodeBase64(const std::string& text);

}  // namespace gaitsweep::report
