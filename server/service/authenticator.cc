#include "server/service/authenticator.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "server/service/status_util.h"

namespace disktune {
namespace {

constexpr size_t kMinTokenLength = 16;
constexpr size_t kMaxTokenLength = 256;
constexpr size_t kMaxTenantLength = 63;
constexpr absl::string_view kBearer = "Bearer ";

bool IsTokenChar(char c) { return c > ' ' && c < 127; }

bool IsWellFormedTenant(absl::string_view name) {
  if (name.empty() || name.size() > kMaxTenantLength) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (!alnum && (i == 0 || (c != '.' && c != '_' && c != '-'))) return false;
  }
  return true;
}

// One `key=value` quota of a token line into `quota`; `given` records which were set.
absl::Status ParseQuota(absl::string_view field, TenantQuota* quota, TenantQuota* given) {
  const std::pair<absl::string_view, absl::string_view> kv = absl::StrSplit(field, '=');
  bool ok = false;
  if (kv.first == "max_sessions") {
    ok = absl::SimpleAtoi(kv.second, &quota->max_sessions) && quota->max_sessions >= 0;
    given->max_sessions = 1;
  } else if (kv.first == "max_disks") {
    ok = absl::SimpleAtoi(kv.second, &quota->max_disks) && quota->max_disks >= 0;
    given->max_disks = 1;
  } else if (kv.first == "memory_share") {
    ok = absl::SimpleAtod(kv.second, &quota->memory_share);
    given->memory_share = 1;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("unknown field \"", EscapeForMessage(kv.first, 40),
                     "\" (known: max_sessions=N, max_disks=N, memory_share=F)"));
  }
  if (!ok) {
    return absl::InvalidArgumentError(absl::StrCat(kv.first, " must be a number >= 0, got \"",
                                                   EscapeForMessage(kv.second, 40), "\""));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TokenTable> ParseTokenFile(absl::string_view text, const TenantQuota& defaults) {
  struct Line {
    int number;
    std::string token;
    std::string tenant;
  };
  std::vector<Line> lines;
  // Per tenant: its quota and the line that set each field first.
  std::map<std::string, std::pair<TenantQuota, TenantQuota>> quotas;
  int number = 0;
  for (const absl::string_view raw : absl::StrSplit(text, '\n')) {
    ++number;
    const absl::string_view line = absl::StripAsciiWhitespace(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    const auto error = [number](absl::string_view what) {
      return absl::InvalidArgumentError(absl::StrCat("line ", number, ": ", what));
    };
    if (fields.size() < 2) return error("expected TOKEN TENANT [key=value ...]");
    const absl::string_view token = fields[0];
    bool token_ok = token.size() >= kMinTokenLength && token.size() <= kMaxTokenLength;
    for (const char c : token) token_ok = token_ok && IsTokenChar(c);
    if (!token_ok) {
      return error(absl::StrCat("a token must be ", kMinTokenLength, " to ", kMaxTokenLength,
                                " printable ASCII characters without spaces (e.g. `openssl rand "
                                "-hex 32`)"));
    }
    if (!IsWellFormedTenant(fields[1])) {
      return error(absl::StrCat("tenant name must match [a-z0-9][a-z0-9._-]{0,62}, got \"",
                                EscapeForMessage(fields[1], 80), "\""));
    }
    for (const Line& seen : lines) {
      if (seen.token == token) return error(absl::StrCat("same token as line ", seen.number));
    }
    const std::string tenant(fields[1]);
    auto [it, inserted] = quotas.try_emplace(tenant, defaults, TenantQuota{0, 0, 0});
    TenantQuota line_quota = defaults;
    TenantQuota line_given{0, 0, 0};
    for (size_t i = 2; i < fields.size(); ++i) {
      if (absl::Status s = ParseQuota(fields[i], &line_quota, &line_given); !s.ok()) {
        return error(s.message());
      }
    }
    if (absl::Status s = line_quota.Validate("quota"); !s.ok()) return error(s.message());
    // Fields given on several lines of one tenant must agree.
    TenantQuota& quota = it->second.first;
    TenantQuota& given = it->second.second;
    const auto merge = [&](auto TenantQuota::*field) -> bool {
      if (line_given.*field == 0) return true;
      if (given.*field != 0 && quota.*field != line_quota.*field) return false;
      quota.*field = line_quota.*field;
      given.*field = 1;
      return true;
    };
    if (!merge(&TenantQuota::max_sessions) || !merge(&TenantQuota::max_disks) ||
        !merge(&TenantQuota::memory_share)) {
      return error(absl::StrCat("tenant ", tenant,
                                " was given a different quota on an earlier "
                                "line; give each quota once, or the same on every line"));
    }
    lines.push_back({number, std::string(token), tenant});
  }
  std::map<std::string, std::shared_ptr<const Tenant>> tenants;
  for (const auto& [name, quota] : quotas) {
    tenants.emplace(name, std::make_shared<const Tenant>(Tenant{name, quota.first}));
  }
  TokenTable table;
  for (const Line& line : lines) table.emplace(line.token, tenants.at(line.tenant));
  return table;
}

Authenticator::Authenticator(const TenantQuota& defaults)
    : defaults_(defaults), anonymous_(std::make_shared<const Tenant>(Tenant{"", defaults})) {}

absl::Status Authenticator::LoadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read the token file ", EscapeForMessage(path, 200)));
  }
  absl::StatusOr<TokenTable> table = ParseTokenFile(text.str(), defaults_);
  if (!table.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("token file ", EscapeForMessage(path, 200), ": ", table.status().message()));
  }
  if (table->empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "token file ", EscapeForMessage(path, 200),
        " holds no token: give one `TOKEN TENANT` line at least (an empty file would lock "
        "every caller out)"));
  }
  auto tokens = std::make_shared<const TokenTable>(*std::move(table));
  const std::lock_guard<std::mutex> lock(mu_);
  path_ = path;
  tokens_ = std::move(tokens);
  return absl::OkStatus();
}

absl::Status Authenticator::Reload() {
  std::string path;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    path = path_;
  }
  if (path.empty()) return absl::FailedPreconditionError("no token file was loaded");
  return LoadFile(path);
}

bool Authenticator::requires_tokens() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return tokens_ != nullptr;
}

int Authenticator::token_count() const {
  const std::lock_guard<std::mutex> lock(mu_);
  return tokens_ == nullptr ? 0 : static_cast<int>(tokens_->size());
}

absl::StatusOr<std::shared_ptr<const Tenant>> Authenticator::Authenticate(
    const Metadata& metadata) const {
  std::shared_ptr<const TokenTable> tokens;
  {
    const std::lock_guard<std::mutex> lock(mu_);
    tokens = tokens_;
  }
  if (tokens == nullptr) return anonymous_;
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    return absl::UnauthenticatedError(
        "this server needs a token: send the metadata \"authorization: Bearer TOKEN\" "
        "(disktune --token-file FILE, or the DISKTUNE_TOKEN environment variable)");
  }
  const absl::string_view value(it->second.data(), it->second.size());
  if (!absl::StartsWith(value, kBearer)) {
    return absl::UnauthenticatedError(
        "the authorization metadata must be \"Bearer TOKEN\" (the scheme Bearer, one space, the "
        "token)");
  }
  // The token itself is never echoed: a message may end up in a log.
  const auto found = tokens->find(value.substr(kBearer.size()));
  if (found == tokens->end()) {
    return absl::UnauthenticatedError(
        "the bearer token is not one this server accepts (unknown, or revoked by a reload of "
        "its token file); ask the server's operator for a token");
  }
  return found->second;
}

}  // namespace disktune
