#include "gaitsweep/keys/keys.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace gaitsweep::keys {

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

void writeKeyPair(const std::string& dir, const std::string& name, const std::string& public_z85,
                  const std::string& secret_z85) {
  std::filesystem::create_directories(dir);
  const std::string pub = dir + "/" + name + ".pub", sec = dir + "/" + name + ".key";
  for (const std::string& p : {pub, sec})
    if (std::filesystem::exists(p))
      throw std::invalid_argument("CURVE key '" + p + "' exists; not overwriting it");
  std::ofstream(pub) << public_z85 << "\n";
  {
    std::ofstream out(sec);
    out << secret_z85 << "\n";
  }
  chmod(sec.c_str(), 0600);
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
