// Where the CLI finds its default config and robot: in the working directory (a checkout),
// else where `cmake --install` put them (<prefix>/share/gaitsweep, found from the executable's
// own path, so that an installed tree can be moved).

#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "commands.hpp"

namespace gaitsweep::cli {

std::string dataFile(const std::string& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(relative, ec)) return relative;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "gaitsweep" / relative;
    if (fs::exists(installed, ec)) return installed.string();
  }
  return relative;  // and the command's error names it
}

}  // namespace gaitsweep::cli
