#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "gaitsweep/report/page.hpp"
#include "gaitsweep/report/render.hpp"
#include "gaitsweep/report/report.hpp"

namespace gaitsweep::report {
namespace fs = std::filesystem;

nlohmann::json summaryJson(const ReportOutcome& r) {
  nlohmann::json sections = nlohmann::json::array();
  for (const SectionStatus& s : r.sections)
    sections.push_back({{"name", s.name}, {"title", s.title}, {"present", s.present}});
  return {{"out", r.out},           {"index", r.index},       {"figures", r.figures},
          {"sections", sections}, {"warnings", r.warnings}, {"generated_at", r.generated_at}};
}

std::string defaultReportDir(const std::string& db_path) { return db_path + ".report"; }

namespace {

void writeFile(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw std::invalid_argument("report: cannot write '" + path.string() + "'");
  }
  fs::rename(tmp, path);  // a viewer never sees half a file
}

bool safeId(const std::string& id) {
  if (id.empty() || id.size() > 80) return false;
  for (const char c : id)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

/// Renders the page's charts into DIR/figures (SVG and PNG).
void renderInto(const fs::path& dir, const std::string& chromium, double timeout_s, ReportOutcome& out) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir / "figures", ec))  // an earlier report's
    if (e.is_regular_file() && (e.path().extension() == ".svg" || e.path().extension() == ".png"))
      fs::remove(e.path(), ec);
  for (const RenderedFigure& f : renderFigures(chromium, out.index, (dir / ".render").string(), timeout_s)) {
    if (!safeId(f.id)) throw RenderError("report: the page exported a figure with the bad name '" + f.id + "'");
    for (const auto& [ext, bytes] : {std::pair<const char*, const std::string*>{".svg", &f.svg}, {".png", &f.png}}) {
      const fs::path p = dir / "figures" / (f.id + ext);
      writeFile(p, *bytes);
      out.figures.push_back(p.string());
    }
  }
}

}  // namespace

ReportOutcome writeReport(const store::Store& db, const ReportOptions& options) {
  ReportOutcome out;
  out.out = options.out_dir.empty() ? defaultReportDir(db.path()) : options.out_dir;
  const fs::path dir(out.out);
  std::error_code ec;
  fs::create_directories(dir / "figures", ec);
  if (ec || !fs::is_directory(dir / "figures"))
    throw std::invalid_argument("report: cannot create the directory '" + out.out + "'" +
                                (ec ? ": " + ec.message() : std::string()));

  out.generated_at = store::now();
  const nlohmann::json report = collect(db, options.collect);
  for (const nlohmann::json& s : report.at("sections"))
    out.sections.push_back({s.at("name").get<std::string>(), s.at("title").get<std::string>(), s.at("present").get<bool>()});

  const std::optional<std::string> chromium = options.figures ? findChromium() : std::nullopt;
  if (options.figures && !chromium)
    out.warnings.push_back("no Chromium found (install the package chromium, or set GAITSWEEP_CHROMIUM): "
                           "the report has its page but no SVG or PNG files");
  out.index = (dir / "index.html").string();
  writeFile(out.index, reportPage(report, chromium.has_value()));
  if (chromium) renderInto(dir, *chromium, options.render_timeout_s, out);
  writeFile(dir / "report.json", summaryJson(out).dump(2) + "\n");
  return out;
}

}  // namespace gaitsweep::report
