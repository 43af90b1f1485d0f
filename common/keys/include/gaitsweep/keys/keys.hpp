#pragma once
/// \file
/// CURVE key files of the sweep service. A key pair NAME is two text files in one folder:
/// NAME.pub (the Z85 public key, 40 characters) and NAME.key (the Z85 secret key, mode
/// 0600). The coordinator uses coordinator.key and admits the workers whose public keys are
/// the other *.pub files of its folder; a worker uses its NAME.key, NAME.pub and
/// coordinator.pub. (Generation needs libzmq and lives in the coordinator library.)

#include <string>
#include <vector>

namespace gaitsweep::keys {

/// Reads a Z85 key (40 characters) from a file; throws std::invalid_argument naming the
/// file and the defect.
std::string readKey(const std::string& path);

/// readKey() for a secret key: also refuses a file that its group or others may read.
std::string readSecretKey(const std::string& path);

/// Writes a key pair as DIR/NAME.pub (0644) and DIR/NAME.key (0600, whatever the umask),
/// each created exclusively: refuses to overwrite a file or to follow a symlink.
void writeKeyPair(const std::string& dir, const std::string& name, const std::string& public_z85,
                  const std::string& secret_z85);

/// The public keys of DIR/*.pub except `except`.pub.
std::vector<std::string> publicKeys(const std::string& dir, const std::string& except);

}  // namespace gaitsweep::keys
