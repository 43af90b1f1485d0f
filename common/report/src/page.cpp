#include "gaitsweep/report/page.hpp"

#include "gaitsweep/report/assets.hpp"

namespace gaitsweep::report {

std::string scriptJson(const nlohmann::json& value) {
  const std::string text = value.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size() + text.size() / 16);
  for (const char c : text) {  // outside strings JSON has none of these, so this keeps the value
    switch (c) {
      case '<': out += "\\u003c"; break;
      case '>': out += "\\u003e"; break;
      case '&': out += "\\u0026"; break;
      default: out += c;
    }
  }
  return out;
}

std::string htmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

/// A script's text inside <script>: "</script" cannot occur in our assets, but a minified
/// library is checked all the same.
std::string inlineScript(std::string_view code) {
  std::string s(code);
  for (std::size_t at = s.find("</script"); at != std::string::npos; at = s.find("</script", at + 2))
    s.replace(at, 2, "<\\/");
  return "<script>" + s + "</script>\n";
}

}  // namespace

std::string reportPage(const nlohmann::json& report, bool figure_links) {
  nlohmann::json data = report;
  data["figure_links"] = figure_links;
  const std::string title = htmlEscape(report.value("title", std::string("gaitsweep report")));
  std::string page;
  page += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // Nothing is fetched: no connection, no remote script, no remote image.
  page += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline' "
          "'unsafe-eval'; style-src 'unsafe-inline'; img-src data:\">\n";
  page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  page += "<link rel=\"icon\" href=\"data:,\">\n";  // no favicon request
  page += "<meta name=\"generator\" content=\"gaitsweep report (Vega " + std::string(vegaVersion()) + ")\">\n";
  page += "<title>" + title + "</title>\n<style>\n" + std::string(asset(Asset::kCss)) + "</style>\n";
  page += inlineScript(asset(Asset::kVega));
  page += inlineScript(asset(Asset::kCharts));
  page += inlineScript(asset(Asset::kReport));
  page += "</head>\n<body>\n<div id=\"gs-root\"></div>\n<pre id=\"gs-export\"></pre>\n";
  page += "<script id=\"gs-report\" type=\"application/json\">" + scriptJson(data) + "</script>\n";
  page += "</body>\n</html>\n";
  return page;
}

std::string dashboardPage(const std::string& title) {
  std::string page;
  page += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  page += "<title>" + htmlEscape(title) + "</title>\n";
  page += "<link rel=\"icon\" href=\"data:,\">\n";
  page += "<link rel=\"stylesheet\" href=\"/assets/page.css\">\n";
  page += "<script src=\"/assets/vega.min.js\"></script>\n<script src=\"/assets/charts.js\"></script>\n";
  page += "<script src=\"/assets/dashboard.js\"></script>\n</head>\n<body>\n<div id=\"gs-root\"></div>\n</body>\n</html>\n";
  return page;
}

}  // namespace gaitsweep::report
