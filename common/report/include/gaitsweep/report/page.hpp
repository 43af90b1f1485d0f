#pragma once
/// \file
/// HTML of the report page and of the dashboard. Data reach a page only as JSON inside
/// <script type="application/json"> (with <, > and & escaped, so no data can close the
/// element) and are put into the document as text by the scripts, never as markup.

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace gaitsweep::report {

/// `value` as JSON that is safe inside a <script> element (invalid UTF-8 replaced).
std::string scriptJson(const nlohmann::json& value);
/// `text` with &, <, >, " and ' escaped for HTML text and attributes.
std::string htmlEscape(std::string_view text);

/// The self-contained report page: the style sheet, Vega, the chart builders and the report
/// script inlined, the report JSON (collect()) embedded. `figure_links` adds SVG and PNG links
/// under each chart (to figures/<id>.svg and .png).
std::string reportPage(const nlohmann::json& report, bool figure_links);

/// The dashboard page: its scripts and style sheet come from /assets/ (the server's own
/// routes, so a strict Content-Security-Policy can forbid inline code).
std::string dashboardPage(const std::string& title);

}  // namespace gaitsweep::report
