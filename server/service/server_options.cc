#include "server/service/server_options.h"

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "server/service/status_util.h"

namespace disktune {
namespace {

// The file's first line; false when it cannot be read.
bool ReadFirstLine(const char* path, std::string* line) {
  std::ifstream in(path);
  return in.good() && std::getline(in, *line);
}

}  // namespace

int64_t ParseCgroupMemoryLimit(absl::string_view text) {
  text = absl::StripAsciiWhitespace(text);
  if (text == "max") return 0;
  uint64_t value = 0;
  if (!absl::SimpleAtoi(text, &value)) return -1;
  // cgroup v1 writes "unlimited" as LLONG_MAX rounded down to a page.
  if (value >= (uint64_t{1} << 62)) return 0;
  return static_cast<int64_t>(value);
}

int64_t MachineMemoryLimitBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  int64_t limit = pages > 0 && page_size > 0 ? int64_t{pages} * page_size : 0;
  for (const char* path :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::string line;
    if (!ReadFirstLine(path, &line)) continue;
    const int64_t cgroup = ParseCgroupMemoryLimit(line);
    if (cgroup > 0) limit = limit > 0 ? std::min(limit, cgroup) : cgroup;
    break;  // the first file present is this machine's cgroup version
  }
  // Nothing known (no sysconf, no cgroup): a conservative 4 GiB.
  return limit > 0 ? limit : int64_t{4} << 30;
}

int64_t DefaultMaxMemoryBytes() {
  return std::max(kMinMaxMemoryBytes,
                  static_cast<int64_t>(kDefaultMemoryFraction *
                                       static_cast<double>(MachineMemoryLimitBytes())));
}

std::string DefaultDataDir() {
  const auto env = [](const char* name) -> std::string {
    const char* value = std::getenv(name);
    return value != nullptr ? value : "";
  };
  if (const std::string dir = env("DISKTUNE_DATA_DIR"); !dir.empty()) return dir;
  if (const std::string state = env("XDG_STATE_HOME"); !state.empty()) return state + "/disktune";
  if (const std::string home = env("HOME"); !home.empty()) return home + "/.local/state/disktune";
  return "disktune-data";
}

bool IsLoopbackAddress(absl::string_view address) {
  if (absl::StartsWith(address, "unix:")) return true;
  absl::string_view host = address.substr(0, address.rfind(':'));
  if (absl::ConsumePrefix(&host, "[")) absl::ConsumeSuffix(&host, "]");
  if (host == "localhost" || host == "::1") return true;
  // 127.0.0.0/8: "127." then three numbers.
  const std::vector<absl::string_view> parts = absl::StrSplit(host, '.');
  if (parts.size() != 4 || parts[0] != "127") return false;
  for (const absl::string_view part : parts) {
    int value = 0;
    if (!absl::SimpleAtoi(part, &value) || value < 0 || value > 255) return false;
  }
  return true;
}

namespace {

bool IsHostPort(absl::string_view address) {
  const size_t colon = address.rfind(':');
  return !address.empty() && colon != absl::string_view::npos && colon != 0 &&
         colon + 1 != address.size();
}

}  // namespace

absl::Status ServerOptions::Validate() const {
  if (!IsHostPort(address)) {
    return absl::InvalidArgumentError(
        absl::StrCat("address must be HOST:PORT (e.g. 127.0.0.1:50051), got \"",
                     EscapeForMessage(address), "\""));
  }
  if (!metrics_address.empty() &&
      (!IsHostPort(metrics_address) || absl::StartsWith(metrics_address, "unix:"))) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics address must be HOST:PORT (e.g. 127.0.0.1:9464), got \"",
                     EscapeForMessage(metrics_address), "\""));
  }
  if (auth_tokens_file.empty() && !allow_unauthenticated && !IsLoopbackAddress(address)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "address \"", EscapeForMessage(address),
        "\" is reachable from other machines and no token file is given: anyone could read, tune "
        "and delete every session; give --auth-tokens FILE (see disktuned --help), or "
        "--allow-unauthenticated to serve without authentication anyway, or a loopback address "
        "(127.0.0.1:PORT)"));
  }
  if (!auth_tokens_file.empty() && allow_unauthenticated) {
    return absl::InvalidArgumentError(
        "--auth-tokens and --allow-unauthenticated contradict each other; give one");
  }
  if (absl::Status s = tenant_quota.Validate("the default tenant quota (--tenant-*)"); !s.ok()) {
    return s;
  }
  if (tls_cert_file.empty() != tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls-cert and --tls-key go together (the certificate chain and its private key)");
  }
  if (!tls_client_ca_file.empty() && tls_cert_file.empty()) {
    return absl::InvalidArgumentError(
        "--tls-client-ca needs --tls-cert and --tls-key (mutual TLS is TLS first)");
  }
  if (max_disks_per_session <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_disks_per_session must be > 0, got ", max_disks_per_session));
  }
  if (max_boundary_work_per_session <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_boundary_work_per_session must be > 0, got ", max_boundary_work_per_session));
  }
  if (max_sessions <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("max_sessions must be > 0, got ", max_sessions));
  }
  if (max_memory_bytes < kMinMaxMemoryBytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_memory_bytes must be >= ", kMinMaxMemoryBytes, " (16 MiB), got ", max_memory_bytes));
  }
  if (!(drain_seconds >= 0 && drain_seconds <= 3600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("drain_seconds must be in [0, 3600], got ", drain_seconds));
  }
  // A points chunk is up to 786,432 bytes of payload; leave room for it.
  constexpr int kMinMessageBytes = 4 << 20;
  if (max_message_bytes < kMinMessageBytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_message_bytes must be >= ", kMinMessageBytes, ", got ", max_message_bytes));
  }
  if (!store.empty() && store.rfind("postgresql://", 0) != 0 &&
      store.rfind("postgres://", 0) != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("store must be a postgresql:// URL (postgresql://USER@HOST:PORT/DATABASE), "
                     "got \"",
                     EscapeForMessage(store), "\""));
  }
  if (!(lease_seconds >= 0.5 && lease_seconds <= 3600)) {
    return absl::InvalidArgumentError(
        absl::StrCat("lease_seconds must be in [0.5, 3600], got ", lease_seconds));
  }
  if (tune_threads < 0 || tune_threads > 1024) {
    return absl::InvalidArgumentError(
        absl::StrCat("tune_threads must be in [0, 1024], got ", tune_threads));
  }
  if (fsync != "normal" && fsync != "always") {
    return absl::InvalidArgumentError(absl::StrCat("fsync must be \"normal\" or \"always\", got \"",
                                                   EscapeForMessage(fsync), "\""));
  }
  return absl::OkStatus();
}

}  // namespace disktune
