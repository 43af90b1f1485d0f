#pragma once
/// \file
/// The hashes that identify a sweep and a model: of a URDF text, of the part of a config text
/// that defines the solves, of a model file's body. Stable across platforms and releases.

#include <cstdint>
#include <string>

namespace gaitsweep::identity {

/// 64-bit FNV-1a hash of a byte string.
std::uint64_t fnv1a64(const std::string& bytes);
/// fnv1a64() as 16 lower-case hex digits: the hashes of a URDF and of a config that identify
/// a sweep and a model.
std::string hashHex(const std::string& bytes);
/// The part of a config text that defines its solves: the text without its `[rollout]`,
/// `[rollout.*]`, `[validation]`, `[sweep.adaptive]` and `[sweep.seeding]` tables, so that
/// simulation settings, adaptive rounds (which only add task points) and seeding rounds (which
/// only add refine tasks) never change a sweep's identity. A text without such tables comes
/// back unchanged (so its hash is the one older databases hold).
std::string solveDefinitionText(const std::string& config_text);
/// hashHex(solveDefinitionText(config_text)): the problem hash of a sweep and of a model.
std::string problemHash(const std::string& config_text);

}  // namespace gaitsweep::identity
