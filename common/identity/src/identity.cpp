#include "gaitsweep/identity/identity.hpp"

#include <cstdio>

namespace gaitsweep::identity {

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hashHex(const std::string& bytes) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(bytes)));
  return buf;
}

std::string solveDefinitionText(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool skipping = false, removed = false;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    end = end == std::string::npos ? text.size() : end + 1;
    const std::string line = text.substr(begin, end - begin);
    const std::size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] == '[') {
      // A table header [name] or [[name]]: is it one the identity leaves out?
      std::size_t a = line.find_first_not_of("[ \t", first);
      const std::size_t b = line.find(']', first);
      std::string name = a != std::string::npos && b != std::string::npos && b > a ? line.substr(a, b - a) : "";
      while (!name.empty() && (name.back() == ' ' || name.back() == '\t')) name.pop_back();
      // [sweep.adaptive] only adds task points and [sweep.seeding] only adds refine tasks:
      // rounds of either may be added to (or changed in) a sweep.
      skipping = name == "rollout" || name.rfind("rollout.", 0) == 0 || name == "validation" ||
                 name.rfind("validation.", 0) == 0 || name == "sweep.adaptive" || name == "sweep.seeding";
    }
    if (!skipping) out += line;
    else removed = true;
    begin = end;
  }
  if (removed) {  // the blank lines that separated the removed tables go too
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ' || out.back() == '\t' || out.back() == '\r'))
      out.pop_back();
    if (!out.empty()) out += '\n';
  }
  return out;
}

std::string problemHash(const std::string& config_text) { return hashHex(solveDefinitionText(config_text)); }

}  // namespace gaitsweep::identity
