// The dashboard's JSON endpoints, from the database alone.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "gaitsweep/dashboard/server.hpp"
#include "gaitsweep/pipeline/status.hpp"

namespace gaitsweep::dashboard {
namespace {

using nlohmann::json;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json progressJson(const store::Store& db, double now) {
  // Throughput, ETA and finished as `gaitsweep status` computes them.
  const pipeline::SweepStatus st = pipeline::sweepStatus(db, now);
  const store::Progress& p = st.progress;
  const std::optional<store::SweepInfo> info = db.sweep();
  const int total = p.tasks_total + p.rollouts_total;
  const int settled = p.tasks_done + p.tasks_failed + p.rollouts_done + p.rollouts_failed;
  const bool finished = st.finished && p.rollouts_pending + p.rollouts_leased == 0;
  json j;
  j["database"] = db.path();
  j["cost"] = info ? info->cost : "";
  j["solver"] = info ? info->solver : "";
  j["finished"] = finished;
  j["points"] = p.points_total;
  j["tasks"] = {{"total", p.tasks_total}, {"pending", p.tasks_pending}, {"leased", p.tasks_leased},
                {"done", p.tasks_done}, {"failed", p.tasks_failed}};
  j["rollouts"] = {{"total", p.rollouts_total}, {"pending", p.rollouts_pending}, {"leased", p.rollouts_leased},
                   {"done", p.rollouts_done}, {"failed", p.rollouts_failed}, {"walked", p.rollouts_walked}};
  j["results"] = {{"total", p.results_total}, {"converged", p.results_converged}};
  j["workers_seen"] = p.workers_total;
  j["workers_alive"] = st.workers_alive;
  j["settled"] = settled;
  j["total"] = total;
  j["fraction"] = total > 0 ? static_cast<double>(settled) / total : 0.0;
  j["rate_per_s"] = st.throughput_per_second;
  j["eta_s"] = finished ? json(0.0) : (st.eta_seconds >= 0.0 ? json(st.eta_seconds) : json(nullptr));
  int rounds = 0;
  for (const store::AdaptiveRoundRow& r : st.adaptive_rounds) rounds += r.points > 0;
  j["adaptive"] = {{"rounds", rounds}, {"ended", st.adaptive_ended}, {"points_grid", st.points_grid},
                   {"points_adaptive", st.points_adaptive},
                   {"held_out_max_violation", st.adaptive_rounds.empty() || !st.adaptive_rounds.back().held_out_max_violation
                                                  ? json(nullptr)
                                                  : num(*st.adaptive_rounds.back().held_out_max_violation)}};
  j["updated_at"] = now;
  return j;
}

json pointsJson(const store::Store& db) {
  json points = json::array();
  for (const store::PointSummary& p : db.pointSummaries())
    points.push_back({{"point_id", p.point_id}, {"ks", p.ks}, {"kt", p.kt}, {"starts", p.starts}, {"done", p.done},
                      {"failed", p.failed}, {"open", p.open}, {"converged", p.converged},
                      {"best_cost", p.best_cost ? num(*p.best_cost) : json(nullptr)}, {"origin", p.origin},
                      {"round", p.round}});
  return {{"points", points}};
}

json solveTimesJson(const store::Store& db) {
  json out = json::array();
  for (const store::ResultTime& r : db.resultTimes())
    out.push_back({{"kind", r.kind}, {"seconds", r.seconds}, {"converged", r.converged}});
  return {{"results", out}};
}

json workersJson(const store::Store& db, double now, double alive_seconds) {
  std::map<std::string, int> last_minute;
  for (const auto& [worker, n] : db.resultsByWorkerSince(now - 60.0)) last_minute[worker] = n;
  json workers = json::array();
  int alive = 0;
  for (const store::WorkerRow& w : db.workers()) {
    const bool is_alive = now - w.last_seen <= alive_seconds;
    alive += is_alive;
    const auto it = last_minute.find(w.id);
    workers.push_back({{"id", w.id}, {"host", w.host}, {"pid", w.pid}, {"version", w.version},
                       {"first_seen", w.first_seen}, {"last_seen", w.last_seen}, {"seen_s_ago", now - w.last_seen},
                       {"alive", is_alive}, {"tasks_done", w.tasks_done},
                       {"results_last_minute", it == last_minute.end() ? 0 : it->second}});
  }
  return {{"workers", workers}, {"alive", alive}, {"alive_seconds", alive_seconds}};
}

json failuresJson(const store::Store& db) {
  json failed = json::array();
  for (const store::FailedTask& f : db.failedTasks())
    failed.push_back({{"task_id", f.task_id}, {"kind", f.kind}, {"ks", f.ks}, {"kt", f.kt}, {"attempts", f.attempts},
                      {"reason", f.reason}});
  json dropped = json::array();
  for (const store::DroppedCount& d : db.dropped())
    dropped.push_back({{"reason", d.reason}, {"count", d.count}, {"last_at", d.last_at}, {"last_peer", d.last_peer}});
  return {{"failed", failed}, {"dropped", dropped}};
}

json reportJson(const std::string& report_dir) {
  namespace fs = std::filesystem;
  const fs::path summary = fs::path(report_dir) / "report.json";
  std::error_code ec;
  if (!fs::is_regular_file(summary, ec)) return {{"exists", false}, {"dir", report_dir}};
  std::ifstream in(summary);
  json s = json::parse(in, nullptr, false);
  if (s.is_discarded() || !s.is_object()) return {{"exists", false}, {"dir", report_dir}, {"error", "unreadable report.json"}};
  json figures = json::array();
  for (const json& f : s.value("figures", json::array()))
    if (f.is_string()) {
      const fs::path p(f.get<std::string>());
      if (p.extension() == ".png") figures.push_back("/report/figures/" + p.filename().string());
    }
  return {{"exists", true}, {"dir", report_dir}, {"index", "/report/"}, {"generated_at", s.value("generated_at", 0.0)},
          {"sections", s.value("sections", json::array())}, {"figures", figures}};
}

}  // namespace gaitsweep::dashboard
