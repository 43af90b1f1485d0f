// The report's content and page, and the dashboard's endpoints, on a database made here (in
// the build tree): sections present or absent as their data are, data escaped on the page,
// counts and rates as stored.

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gaitsweep/dashboard/server.hpp"
#include "gaitsweep/report/page.hpp"
#include "gaitsweep/report/render.hpp"
#include "gaitsweep/report/report.hpp"
#include "gaitsweep/store/store.hpp"

namespace gaitsweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kHostile = "</script><img src=x onerror=\"window.gsPwned=1\"> & <b>";

/// A small sweep: 3 × 2 points, 2 starts each; 9 results, one rejected (its task failed for
/// good), one not converged; the last points untouched.
struct ReportDb : ::testing::Test {
  std::string dir, path;
  std::uint64_t lease = 100;

  void SetUp() override {
    dir = (fs::current_path() / ("report-" + std::to_string(std::random_device{}()))).string();
    fs::create_directories(dir);
    path = dir + "/sweep.db";
    store::Store s(path);
    const std::int64_t sweep = s.openSweep({std::string("# ") + kHostile + "\n[sweep]\n", "h1", "<robot/>", "u1",
                                            "velocity", "ipopt"},
                                           1000.0);
    std::vector<store::PlannedPoint> points;
    for (double kt : {0.5, 0.8})
      for (double ks : {0.0, 0.4, 0.8}) points.push_back({ks, kt, {1, 2}});
    s.planTasks(sweep, points);
    double t = 1000.0;
    for (int i = 0; i < 9; ++i) {  // 9 of the 12 optimize tasks (and any refine queued meanwhile)
      const std::optional<store::Lease> l = s.leaseNext(i % 2 ? "w1" : "w2", t, t + 60, ++lease);
      ASSERT_TRUE(l);
      store::ResultRecord r;
      r.task_id = l->task_id;
      r.lease_id = l->lease_id;
      r.worker_id = i % 2 ? "w1" : "w2";
      r.solver_status = i == 3 ? "max_iterations" : "success";
      r.cost = 1.0 + l->ks;
      r.seconds = 0.5 + 0.1 * i;
      r.p = {1.0, 2.0};
      r.w = {0.5};
      t += 1.0;
      // Result 3 is rejected and its task fails for good (max_attempts 1).
      s.recordResult(r, t, i == 2 ? "a reason with " + std::string(kHostile) : "", i == 2 ? 1 : 3);
    }
  }
  void TearDown() override { fs::remove_all(dir); }

  static const json& section(const json& report, const std::string& name) {
    for (const json& s : report.at("sections"))
      if (s.at("name") == name) return s;
    throw std::runtime_error("no section " + name);
  }
};

TEST(ReportPage, ScriptJsonCannotCloseTheScriptElement) {
  const json value = {{"text", kHostile}, {"bad", std::string("\xff\xfe ok")}, {"n", 1.5}};
  const std::string text = report::scriptJson(value);
  EXPECT_THAT(text, Not(HasSubstr("<")));
  EXPECT_THAT(text, Not(HasSubstr(">")));
  EXPECT_THAT(text, Not(HasSubstr("&")));
  const json back = json::parse(text);
  EXPECT_EQ(back.at("text"), kHostile);  // the same value once parsed
  EXPECT_EQ(back.at("n"), 1.5);
  EXPECT_THAT(back.at("bad").get<std::string>(), HasSubstr(" ok"));  // invalid UTF-8 replaced, not thrown
  EXPECT_EQ(report::htmlEscape("<a href=\"x\">'&'</a>"), "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
}

TEST(ReportPage, Base64DecodesStandardText) {
  EXPECT_EQ(report::decodeBase64("TWFu"), "Man");
  EXPECT_EQ(report::decodeBase64("aGVsbG8="), "hello");
  EXPECT_EQ(report::decodeBase64("iVBORw0KGgo="), "\x89PNG\r\n\x1a\n");
  EXPECT_THROW(report::decodeBase64("a*b"), std::runtime_error);
}

TEST(Dashboard, BindAddressesAreParsedOrRefusedByName) {
  const dashboard::Endpoint a = dashboard::parseBind("127.0.0.1:8080");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8080);
  EXPECT_EQ(dashboard::parseBind("[::1]:0").host, "::1");
  EXPECT_EQ(dashboard::parseBind("0.0.0.0:65535").port, 65535);
  for (const char* bad : {"localhost", ":8080", "127.0.0.1:", "127.0.0.1:http", "127.0.0.1:65536", "[::1]8080"}) {
    try {
      dashboard::parseBind(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("--bind '") + bad + "'"));
    }
  }
}

TEST_F(ReportDb, SectionsArePresentOnlyWithTheirData) {
  const store::Store db(path, store::Access::kRead);
  const json r = report::collect(db);
  ASSERT_EQ(r.at("sections").size(), report::sectionNames().size());
  for (const char* present : {"sweep", "convergence", "solve_time", "cost_surface"})
    EXPECT_TRUE(section(r, present).at("present")) << present;
  for (const char* absent :
       {"adaptive", "table1", "table2", "density", "parameters", "branches", "rollouts", "zmp_tracking"}) {
    EXPECT_FALSE(section(r, absent).at("present")) << absent;
    EXPECT_FALSE(section(r, absent).at("note").get<std::string>().empty()) << absent;
  }
  // Convergence: one cell per point; the share of the starts that converged.
  const json& cells = section(r, "convergence").at("charts").at(0).at("data");
  ASSERT_EQ(cells.size(), 6u);
  int full = 0, none = 0;
  for (const json& c : cells) {
    full += c.at("v") == 1.0;
    none += c.at("v") == 0.0;
  }
  EXPECT_GE(full, 2);
  EXPECT_GE(none, 1);  // the points no result reached
  // Solve times: every counted result, by kind and convergence.
  const json& times = section(r, "solve_time").at("charts").at(0).at("data");
  EXPECT_EQ(times.size(), static_cast<std::size_t>(db.progress().results_total));
  // The failure reason is in the sweep section's table, as data.
  EXPECT_THAT(section(r, "sweep").dump(), HasSubstr("a reason with"));
}

TEST_F(ReportDb, ThePageEmbedsTheDataEscapedAndTheSummaryIsWritten) {
  const store::Store db(path, store::Access::kRead);
  report::ReportOptions o;
  o.out_dir = dir + "/out";
  o.figures = false;
  const report::ReportOutcome out = report::writeReport(db, o);
  std::ifstream in(out.index);
  std::stringstream page;
  page << in.rdbuf();
  EXPECT_THAT(page.str(), HasSubstr("<script id=\"gs-report\" type=\"application/json\">"));
  EXPECT_THAT(page.str(), Not(HasSubstr(kHostile)));                 // never as markup
  EXPECT_THAT(page.str(), HasSubstr("\\u003c/script\\u003e\\u003cimg"));  // but as data
  EXPECT_THAT(page.str(), HasSubstr("Content-Security-Policy"));
  EXPECT_TRUE(out.figures.empty());
  std::ifstream summary(o.out_dir + "/report.json");
  const json s = json::parse(summary);
  EXPECT_EQ(s.at("sections").size(), report::sectionNames().size());
  EXPECT_EQ(s.at("index"), out.index);
}

TEST_F(ReportDb, TheDashboardEndpointsCountWhatIsStored) {
  const store::Store db(path, store::Access::kRead);
  const store::Progress p = db.progress();
  const json progress = dashboard::progressJson(db, 1011.0);
  EXPECT_EQ(progress.at("tasks").at("done"), p.tasks_done);
  EXPECT_EQ(progress.at("tasks").at("failed"), p.tasks_failed);
  EXPECT_EQ(progress.at("settled"), p.tasks_done + p.tasks_failed);
  EXPECT_FALSE(progress.at("finished"));
  EXPECT_EQ(p.tasks_failed, 1);
  EXPECT_EQ(p.results_total, 8);
  // 8 counted results between t = 1001 and 1009, seen at 1011: 8 in status's minute.
  EXPECT_NEAR(progress.at("rate_per_s").get<double>(), 8.0 / 60.0, 1e-9);
  const int open = p.tasks_pending + p.tasks_leased;
  EXPECT_NEAR(progress.at("eta_s").get<double>(), open / (8.0 / 60.0), 1e-6);
  // An hour later nothing is recent: the rate is 0 and the ETA unknown.
  const json later = dashboard::progressJson(db, 4611.0);
  EXPECT_EQ(later.at("rate_per_s"), 0.0);
  EXPECT_TRUE(later.at("eta_s").is_null());

  // Counted results per worker, as the workers' "last minute" column counts them.
  const auto by_worker = db.resultsByWorkerSince(1000.0);
  ASSERT_EQ(by_worker.size(), 2u);
  EXPECT_EQ(by_worker[0].second + by_worker[1].second, 8);
  int recent = 0;
  for (const auto& [worker, n] : db.resultsByWorkerSince(1006.0)) recent += n;
  EXPECT_EQ(recent, db.resultsSince(1006.0));
  EXPECT_LT(recent, 8);
  const json workers = dashboard::workersJson(db, 1015.0, 30.0);
  EXPECT_EQ(workers.at("workers").size(), 0u);  // no hello: the worker table is empty
  const json points = dashboard::pointsJson(db);
  ASSERT_EQ(points.at("points").size(), 6u);
  int converged = 0;
  for (const json& pt : points.at("points")) converged += pt.at("converged").get<int>();
  EXPECT_EQ(converged, p.results_converged);
  const json failures = dashboard::failuresJson(db);
  EXPECT_EQ(failures.at("failed").size(), static_cast<std::size_t>(p.tasks_failed));
  EXPECT_FALSE(dashboard::reportJson(dir + "/none").at("exists"));
}

TEST(Dashboard, RefusesAMissingDatabaseByName) {
  dashboard::Options o;
  o.db_path = (fs::current_path() / "no-such.db").string();
  o.bind.port = 0;
  try {
    dashboard::Server s(o);
    ADD_FAILURE() << "opened a missing database";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("no-such.db"));
  }
  EXPECT_FALSE(fs::exists(o.db_path));  // and did not create it
}

}  // namespace
}  // namespace gaitsweep
