// `report` (the paper's tables and figures from a database) and `dashboard` (a live web page
// of a sweep).

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "commands.hpp"
#include "gaitsweep/dashboard/server.hpp"
#include "gaitsweep/report/render.hpp"
#include "gaitsweep/report/report.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep::cli {
namespace {

void addReport(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db", out;
    bool json = false, no_figures = false, no_models = false;
    double timeout = 180.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Write the sweep's report: DIR/index.html and every figure as SVG and PNG (opens the database read-only)");
  cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Report directory (default: <db>.report beside the database)");
  cmd->add_flag("--json", a->json, "Print out, index, figures, sections and warnings as one JSON object");
  cmd->add_flag("--no-figures", a->no_figures, "Write the page only (no SVG and PNG files, no Chromium)");
  cmd->add_flag("--no-models", a->no_models, "Leave out Fig. 3 (it retrains each learner's selected setting)");
  cmd->add_option("--render-timeout", a->timeout, "Seconds Chromium may take to render the figures")
      ->capture_default_str()
      ->check(CLI::Range(5.0, 3600.0));
  cmd->callback([a] {
    const store::Store db(a->db, store::Access::kRead);
    report::ReportOptions o;
    o.out_dir = a->out;
    o.figures = !a->no_figures;
    o.collect.models = !a->no_models;
    o.render_timeout_s = a->timeout;
    report::ReportOutcome r;
    try {
      r = report::writeReport(db, o);
    } catch (const report::RenderError& e) {  // the environment's fault: named, exit 1
      std::cerr << "gaitsweep: error: " << e.what() << "\n(--no-figures writes the page without Chromium)\n";
      throw ExitCode{1};
    }
    for (const std::string& w : r.warnings) std::cerr << "gaitsweep: warning: " << w << "\n";
    if (a->json) {
      std::cout << report::summaryJson(r).dump() << std::endl;
      return;
    }
    int present = 0;
    for (const report::SectionStatus& s : r.sections) present += s.present;
    std::printf("report: %s (%d of %zu sections with data, %zu figure files)\n", r.index.c_str(), present,
                r.sections.size(), r.figures.size());
    for (const report::SectionStatus& s : r.sections)
      std::printf("  %-13s %s%s\n", s.name.c_str(), s.title.c_str(), s.present ? "" : "  (no data)");
  });
}

void addDashboard(CLI::App& app) {
  struct Args {
    std::string db = "gaitsweep.db", bind = "127.0.0.1:8080";
    double poll = 2.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "dashboard", "Serve a live web page of a running or finished sweep (opens the database read-only)");
  cmd->add_option("--db", a->db, "Sweep database")->capture_default_str()->check(CLI::ExistingFile);
  cmd->add_option("--bind", a->bind, "HOST:PORT to listen on (port 0: any free port; another host than loopback must be given here)")
      ->capture_default_str();
  cmd->add_option("--poll", a->poll, "Seconds between the page's refreshes")->capture_default_str()->check(CLI::Range(0.2, 600.0));
  cmd->callback([a] {
    dashboard::Options o;
    o.db_path = a->db;
    o.bind = dashboard::parseBind(a->bind);
    o.poll_seconds = a->poll;
    dashboard::Server server(o);  // opens the database (read-only) and binds, or throws naming them
    std::printf("dashboard: http://%s:%d/ (database %s, read-only; Ctrl-C stops)\n", o.bind.host.c_str(),
                server.port(), a->db.c_str());
    std::fflush(stdout);
    const std::atomic<bool>& stop = stopFlag();
    server.start();
    while (!stop.load() && server.running()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    server.stop();
    if (stop.load()) throw ExitCode{130};
  });
}

}  // namespace

void addReportCommands(CLI::App& app) {
  addReport(app);
  addDashboard(app);
}

}  // namespace gaitsweep::cli
