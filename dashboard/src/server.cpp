#include <httplib.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "gaitsweep/dashboard/server.hpp"
#include "gaitsweep/report/assets.hpp"
#include "gaitsweep/report/page.hpp"
#include "gaitsweep/report/report.hpp"

namespace gaitsweep::dashboard {
namespace fs = std::filesystem;

Endpoint parseBind(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("--bind '" + text + "': " + why + " (expected HOST:PORT, e.g. 127.0.0.1:8080)");
  };
  std::string host, port;
  if (!text.empty() && text[0] == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':') throw bad("bad IPv6 address");
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string::npos) throw bad("no port");
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  if (host.empty()) throw bad("no host");
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    throw bad("the port must be a number in [0, 65535]");
  const int p = std::stoi(port);
  if (p > 65535) throw bad("the port must be a number in [0, 65535]");
  return {host, p};
}

struct Server::Impl {
  Options options;
  std::string report_dir;
  store::Store db;
  std::mutex db_mutex;  // one connection, used by one request at a time
  httplib::Server http;
  int port = 0;
  std::thread thread;
  std::atomic<bool> running{false};

  explicit Impl(const Options& o)
      : options(o),
        report_dir(o.report_dir.empty() ? report::defaultReportDir(o.db_path) : o.report_dir),
        db(o.db_path, store::Access::kRead) {}

  template <typename F>
  void json(httplib::Response& res, F&& body) {
    nlohmann::json j;
    {
      const std::lock_guard<std::mutex> lock(db_mutex);
      j = body();
    }
    res.set_header("Cache-Control", "no-store");
    res.set_content(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/json");
  }
};

namespace {

/// The page may run only our own scripts (Vega needs eval for its expressions) and talk only
/// to this server.
constexpr const char* kPolicy =
    "default-src 'none'; script-src 'self' 'unsafe-eval'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

void asset(httplib::Response& res, report::Asset a, const char* type) {
  const std::string_view body = report::asset(a);
  res.set_header("Cache-Control", "max-age=3600");
  res.set_content(body.data(), body.size(), type);
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool figureName(const std::string& name) {
  if (name.empty() || name.size() > 90) return false;
  const std::size_t dot = name.rfind('.');
  if (dot == std::string::npos) return false;
  const std::string ext = name.substr(dot);
  if (ext != ".png" && ext != ".svg") return false;
  for (std::size_t i = 0; i < dot; ++i) {
    const char c = name[i];
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

}  // namespace

Server::Server(const Options& options) : impl_(std::make_unique<Impl>(options)) {
  Impl& s = *impl_;
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, which would let a second server
  // share a port in use instead of failing.
  s.http.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  s.http.set_default_headers({{"Content-Security-Policy", kPolicy},
                              {"X-Content-Type-Options", "nosniff"},
                              {"Referrer-Policy", "no-referrer"}});
  s.http.Get("/", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(report::dashboardPage("gaitsweep dashboard · " + impl_->options.db_path), "text/html; charset=utf-8");
  });
  s.http.Get("/assets/vega.min.js", [](const httplib::Request&, httplib::Response& res) {
    asset(res, report::Asset::kVega, "text/javascript");
  });
  s.http.Get("/assets/charts.js", [](const httplib::Request&, httplib::Response& res) {
    asset(res, report::Asset::kCharts, "text/javascript");
  });
  s.http.Get("/assets/dashboard.js", [](const httplib::Request&, httplib::Response& res) {
    asset(res, report::Asset::kDashboard, "text/javascript");
  });
  s.http.Get("/assets/page.css", [](const httplib::Request&, httplib::Response& res) {
    asset(res, report::Asset::kCss, "text/css");
  });
  s.http.Get("/api/config", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] {
      const std::optional<store::SweepInfo> info = impl_->db.sweep();
      return nlohmann::json{{"database", impl_->options.db_path},
                            {"poll_seconds", impl_->options.poll_seconds},
                            {"config_text", info ? info->config_text : ""}};
    });
  });
  s.http.Get("/api/progress", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] { return progressJson(impl_->db, store::now()); });
  });
  s.http.Get("/api/points", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] { return pointsJson(impl_->db); });
  });
  s.http.Get("/api/solve_times", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] { return solveTimesJson(impl_->db); });
  });
  s.http.Get("/api/workers", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] { return workersJson(impl_->db, store::now(), impl_->options.alive_seconds); });
  });
  s.http.Get("/api/failures", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] { return failuresJson(impl_->db); });
  });
  s.http.Get("/api/report", [this](const httplib::Request&, httplib::Response& res) {
    impl_->json(res, [this] { return reportJson(impl_->report_dir); });
  });
  s.http.Get("/report/", [this](const httplib::Request&, httplib::Response& res) {
    const fs::path index = fs::path(impl_->report_dir) / "index.html";
    std::error_code ec;
    if (!fs::is_regular_file(index, ec)) {
      res.status = 404;
      res.set_content("no report yet: gaitsweep report --db " + impl_->options.db_path + "\n", "text/plain");
      return;
    }
    // The report page inlines its scripts: its own policy allows them, and nothing else.
    res.set_header("Content-Security-Policy",
                   "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
                   "img-src 'self' data:");
    res.set_content(readFile(index), "text/html; charset=utf-8");
  });
  s.http.Get(R"(/report/figures/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1];
    const fs::path file = fs::path(impl_->report_dir) / "figures" / name;
    std::error_code ec;
    if (!figureName(name) || !fs::is_regular_file(file, ec)) {
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    res.set_content(readFile(file), fs::path(name).extension() == ".png" ? "image/png" : "image/svg+xml");
  });
  s.http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.status == 404) res.set_content("not found\n", "text/plain");
  });

  const Endpoint& b = options.bind;
  errno = 0;
  if (b.port == 0) {
    s.port = s.http.bind_to_any_port(b.host);
    if (s.port < 0) s.port = 0;
  } else if (s.http.bind_to_port(b.host, b.port)) {
    s.port = b.port;
  }
  if (s.port <= 0) {
    const int e = errno;
    throw std::invalid_argument("--bind '" + b.host + ":" + std::to_string(b.port) + "': cannot listen" +
                                (e ? std::string(": ") + std::strerror(e) : std::string(" (address in use or not local)")));
  }
}

Server::~Server() { stop(); }

int Server::port() const { return impl_->port; }

void Server::start() {
  impl_->running = true;
  impl_->thread = std::thread([this] {
    impl_->http.listen_after_bind();
    impl_->running = false;
  });
}

void Server::stop() {
  if (!impl_) return;
  impl_->http.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->running = false;
}

bool Server::running() const { return impl_->running.load(); }

}  // namespace gaitsweep::dashboard
