#include "gaitsweep/keys/keys.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace gaitsweep::keys {
namespace {

/// Creates `path` exclusively with `mode` (never follows a symlink, never overwrites) and
/// writes `text`.
void createExclusive(const std::string& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0) {
    if (errno == EEXIST)
      throw std::invalid_argument("CURVE key '" + path + "' exists (or is a symlink); not overwriting it");
    throw std::invalid_argument("CURVE key '" + path + "': cannot create: " + std::strerror(errno));
  }
  // The mode given to open() is masked by the umask; set it exactly (a secret stays 0600).
  const bool ok = fchmod(fd, mode) == 0 &&
                  ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) && fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) {
    std::remove(path.c_str());
    throw std::invalid_argument("CURVE key '" + path + "': cannot write: " + std::strerror(err));
  }
}

}  // namespace

std::string readKey(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("CURVE key '" + path + "': cannot read");
  std::string key;
  std::getline(in, key);
  while (!key.empty() && (key.back() == '\r' || key.back() == ' ')) key.pop_back();
  if (key.size() != 40)
    throw std::invalid_argument("CURVE key '" + path + "': " + std::to_string(key.size()) +
                                " characters; a Z85 key has 40");
  return key;
}

std::string readSecretKey(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0)
    throw std::invalid_argument("CURVE secret key '" + path + "': " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw std::invalid_argument("CURVE secret key '" + path + "' is not a regular file");
  if (st.st_mode & 077) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw std::invalid_argument("CURVE secret key '" + path + "' has mode " + mode +
                                "; a secret must be readable by its owner only (chmod 600 '" + path + "')");
  }
  return readKey(path);
}

void writeKeyPair(const std::string& dir, const std::string& name, const std::string& public_z85,
                  const std::string& secret_z85) {
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
    throw std::invalid_argument("key name '" + name + "': must be a plain file name");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::invalid_argument("CURVE folder '" + dir + "': cannot create: " + ec.message());
  const std::string pub = dir + "/" + name + ".pub", sec = dir + "/" + name + ".key";
  for (const std::string& p : {pub, sec})
    if (std::filesystem::symlink_status(p).type() != std::filesystem::file_type::not_found)
      throw std::invalid_argument("CURVE key '" + p + "' exists (or is a symlink); not overwriting it");
  createExclusive(sec, secret_z85 + "\n", 0600);
  createExclusive(pub, public_z85 + "\n", 0644);
}

std::vector<std::string> publicKeys(const std::string& dir, const std::string& except) {
  std::vector<std::string> out;
  if (!std::filesystem::is_directory(dir))
    throw std::invalid_argument("CURVE folder '" + dir + "' does not exist");
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".pub" || entry.path().stem() == except) continue;
    out.push_back(readKey(entry.path().string()));
  }
  return out;
}

}  // namespace gaitsweep::keys
