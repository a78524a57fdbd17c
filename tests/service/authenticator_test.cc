#include "server/service/authenticator.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr char kAlice[] = "alice-token-0123456789";
constexpr char kBob[] = "bob-token-0123456789ab";

Authenticator::Metadata Bearer(const std::string& value) {
  static std::map<std::string, std::string> held;  // string_ref needs storage that outlives it
  const std::string& stored = held.emplace(value, value).first->second;
  return {{grpc::string_ref("authorization"), grpc::string_ref(stored)}};
}

TEST(ParseTokenFileTest, TokensTenantsAndQuotas) {
  const TenantQuota defaults{.max_sessions = 8, .max_disks = 0, .memory_share = 0.5};
  const absl::StatusOr<TokenTable> table = ParseTokenFile(
      "# comment\n\n" + std::string(kAlice) + " alice max_disks=1000\n" + kBob +
          "\tbob  max_sessions=2 memory_share=0.25  \n" + "alice-second-token-0123 alice\n",
      defaults);
  ASSERT_TRUE(table.ok()) << table.status();
  ASSERT_EQ(table->size(), 3u);
  const Tenant& alice = *table->at(kAlice);
  EXPECT_EQ(alice.name, "alice");
  EXPECT_EQ(alice.quota, (TenantQuota{8, 1000, 0.5}));
  // Both of alice's tokens are one tenant with one quota.
  EXPECT_EQ(table->at("alice-second-token-0123").get(), &alice);
  EXPECT_EQ(table->at(kBob)->quota, (TenantQuota{2, 0, 0.25}));
}

TEST(ParseTokenFileTest, BadLinesNameTheLineAndNeverEchoTheToken) {
  const std::string secret = "secret-token-0123456789";
  for (const auto& [text, fragment] : std::map<std::string, std::string>{
           {secret + "\n", "line 1: expected TOKEN TENANT"},
           {"short alice\n", "16 to 256 printable"},
           {"\n" + secret + " Alice\n", "line 2: tenant name must match"},
           {secret + " alice quota=3\n", "unknown field \"quota\""},
           {secret + " alice max_disks=-1\n", "max_disks must be a number >= 0"},
           {secret + " alice memory_share=0\n", "memory_share must be in (0, 1]"},
           {secret + " alice memory_share=2\n", "memory_share must be in (0, 1]"},
           {secret + " alice\n" + secret + " bob\n", "line 2: same token as line 1"},
           {secret + " alice max_sessions=1\nother-token-0123456789 alice max_sessions=2\n",
            "different quota"},
       }) {
    const absl::StatusOr<TokenTable> table = ParseTokenFile(text, TenantQuota{});
    ASSERT_FALSE(table.ok()) << text;
    EXPECT_EQ(table.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(table.status().message(), HasSubstr(fragment)) << text;
    EXPECT_THAT(table.status().message(), Not(HasSubstr("secret-token"))) << text;
  }
}

class AuthenticatorFileTest : public ::testing::Test {
 protected:
  void Write(const std::string& text) {
    std::ofstream out(path_);
    out << text;
  }
  void TearDown() override { std::remove(path_.c_str()); }
  // One file a test and process: ctest runs the tests of this fixture at once, in parallel
  // processes, and a shared file was rewritten or removed under the other (a flaky failure).
  const std::string path_ = absl::StrCat(
      ::testing::TempDir(), "/authenticator_test.",
      ::testing::UnitTest::GetInstance()->current_test_info()->name(), ".", getpid(), ".tokens");
};

TEST_F(AuthenticatorFileTest, OpenUntilLoadedThenBearerTokensOnly) {
  Authenticator auth(TenantQuota{.max_sessions = 3});
  EXPECT_FALSE(auth.requires_tokens());
  // Open: any caller (with or without a header) is the anonymous tenant with the defaults.
  const auto anonymous = auth.Authenticate({});
  ASSERT_TRUE(anonymous.ok());
  EXPECT_EQ((*anonymous)->name, "");
  EXPECT_EQ((*anonymous)->quota.max_sessions, 3);

  Write(std::string(kAlice) + " alice\n");
  ASSERT_TRUE(auth.LoadFile(path_).ok());
  EXPECT_TRUE(auth.requires_tokens());
  EXPECT_EQ(auth.Authenticate(Bearer(std::string("Bearer ") + kAlice)).value()->name, "alice");
  EXPECT_EQ(auth.Authenticate(Bearer(std::string("Bearer ") + kAlice)).value()->quota.max_sessions,
            3);
  for (const std::string& bad :
       {std::string(kAlice), std::string("Basic ") + kAlice, std::string("Bearer ") + kBob,
        std::string("Bearer "), std::string("bearer ") + kAlice}) {
    const absl::Status s = auth.Authenticate(Bearer(bad)).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kUnauthenticated) << bad;
    EXPECT_THAT(s.message(), Not(HasSubstr("token-0123"))) << bad;
  }
  const absl::Status missing = auth.Authenticate({}).status();
  EXPECT_EQ(missing.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_THAT(missing.message(), HasSubstr("authorization: Bearer TOKEN"));
}

TEST_F(AuthenticatorFileTest, ReloadSwapsTokensAndKeepsThemWhenTheFileIsBad) {
  Authenticator auth(TenantQuota{});
  EXPECT_EQ(auth.Reload().code(), absl::StatusCode::kFailedPrecondition);
  Write(std::string(kAlice) + " alice\n");
  ASSERT_TRUE(auth.LoadFile(path_).ok());
  Write(std::string(kBob) + " bob\n");
  ASSERT_TRUE(auth.Reload().ok());
  EXPECT_EQ(auth.Authenticate(Bearer(std::string("Bearer ") + kAlice)).status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(auth.Authenticate(Bearer(std::string("Bearer ") + kBob)).value()->name, "bob");
  for (const std::string& broken : {std::string("x y\n"), std::string("# nothing\n")}) {
    Write(broken);
    const absl::Status s = auth.Reload();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << broken;
    EXPECT_EQ(auth.Authenticate(Bearer(std::string("Bearer ") + kBob)).value()->name, "bob");
  }
  std::remove(path_.c_str());
  EXPECT_THAT(auth.Reload().message(), HasSubstr("cannot read the token file"));
}

}  // namespace
}  // namespace disktune
