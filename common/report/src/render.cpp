#include "gaitsweep/report/render.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

namespace gaitsweep::report {
namespace fs = std::filesystem;

std::optional<std::string> findChromium() {
  if (const char* env = std::getenv("GAITSWEEP_CHROMIUM")) {
    if (*env == '\0') return std::nullopt;
    return std::string(env);
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');)
    for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
      const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
      if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
  return std::nullopt;
}

std::string decodeBase64(const std::string& text) {
  static const auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  out.reserve(text.size() * 3 / 4);
  int bits = 0, acc = 0;
  for (const char c : text) {
    if (c == '=' || c == '\n' || c == '\r' || c == ' ') continue;
    const int v = value(c);
    if (v < 0) throw std::runtime_error("not base64: character " + std::to_string(static_cast<int>(c)));
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  return out;
}

namespace {

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string tail(const std::string& text, std::size_t n) {
  return text.size() <= n ? text : "…" + text.substr(text.size() - n);
}

/// Runs Chromium with stdout to `dom` and stderr to `log`; false when it ran out of time.
bool runChromium(const std::string& chromium, const std::vector<std::string>& args, const fs::path& dom,
                 const fs::path& log, double timeout_s, int& status) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(chromium.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw RenderError(std::string("cannot start Chromium: ") + std::strerror(errno));
  if (pid == 0) {
    ::setpgid(0, 0);  // its helpers share the group, so a timeout kills them all
    const int out = ::open(dom.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (out < 0 || err < 0 || in < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::execv(chromium.c_str(), argv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) {
      ::kill(-pid, SIGKILL);  // helpers left behind
      return true;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace

std::vector<RenderedFigure> renderFigures(const std::string& chromium, const std::string& html_path,
                                          const std::string& scratch_dir, double timeout_s) {
  const fs::path scratch(scratch_dir);
  fs::create_directories(scratch);
  const fs::path dom = scratch / "dom.html", log = scratch / "chromium.log";
  const std::string url = "file://" + fs::absolute(html_path).string() + "#export";
  const int budget_ms = static_cast<int>(std::max(10.0, timeout_s - 10.0) * 1000.0);
  const std::vector<std::string> args{"--headless",
                                      "--no-sandbox",  // containers and root have no usable sandbox; the page is our own
                                      "--disable-gpu",
                                      "--no-first-run",
                                      "--disable-extensions",
                                      "--disable-background-networking",
                                      "--user-data-dir=" + (scratch / "profile").string(),
                                      "--virtual-time-budget=" + std::to_string(budget_ms),
                                      "--dump-dom",
                                      url};
  int status = 0;
  const std::string& page = html_path;
  if (!runChromium(chromium, args, dom, log, timeout_s, status))
    throw RenderError("Chromium (" + chromium + ") did not render '" + page + "' within " +
                             std::to_string(static_cast<int>(timeout_s)) + " s; its log: " + log.string());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw RenderError("Chromium (" + chromium + ") failed on '" + page + "' (" +
                      (WIFEXITED(status) ? "exit code " + std::to_string(WEXITSTATUS(status))
                                         : "signal " + std::to_string(WTERMSIG(status))) +
                      "): " + tail(readFile(log), 600));
  const std::string text = readFile(dom);
  const std::string open = "<pre id=\"gs-export\">";
  const std::size_t a = text.rfind(open);  // the element, after the scripts that name it
  const std::size_t b = a == std::string::npos ? a : text.find("</pre>", a);
  const std::string payload = b == std::string::npos ? "" : text.substr(a + open.size(), b - a - open.size());
  if (payload.empty()) {
    std::string why = "the page exported nothing";
    const std::size_t e = text.find("data-error=\"");
    if (e != std::string::npos) why = "the page reported: " + text.substr(e + 12, text.find('"', e + 12) - e - 12);
    throw RenderError("Chromium rendered no figure from '" + page + "': " + why + "; its log: " + log.string());
  }
  nlohmann::json figures;
  try {
    figures = nlohmann::json::parse(decodeBase64(payload));
  } catch (const std::exception& e) {
    throw RenderError("Chromium's export of '" + page + "' is unreadable: " + e.what());
  }
  std::vector<RenderedFigure> out;
  for (const auto& [id, f] : figures.items()) {
    RenderedFigure r;
    r.id = id;
    r.svg = f.at("svg").get<std::string>();
    const std::string url_png = f.at("png").get<std::string>();
    const std::string prefix = "data:image/png;base64,";
    if (url_png.compare(0, prefix.size(), prefix) != 0)
      throw RenderError("figure '" + id + "' of '" + page + "' has no PNG data");
    r.png = decodeBase64(url_png.substr(prefix.size()));
    out.push_back(std::move(r));
  }
  std::error_code ignored;
  fs::remove_all(scratch, ignored);
  return out;
}

}  // namespace gaitsweep::report
