// ServerOptions::Validate: the defaults are valid, and each bad field is INVALID_ARGUMENT
// naming it, so that disktuned refuses to start with a clear message.
#include "server/service/server_options.h"

#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

TEST(ServerOptionsTest, DefaultsAreValidAndLoopback) {
  const ServerOptions options;
  EXPECT_TRUE(options.Validate().ok()) << options.Validate();
  EXPECT_EQ(options.address.rfind("127.0.0.1:", 0), 0u) << options.address;
  EXPECT_GE(options.max_memory_bytes, kMinMaxMemoryBytes);
  EXPECT_GT(MachineMemoryLimitBytes(), 0);
  EXPECT_GE(DefaultMaxMemoryBytes(), kMinMaxMemoryBytes);
}

TEST(ServerOptionsTest, EachBadFieldIsNamed) {
  struct Case {
    void (*set)(ServerOptions&);
    std::string field;
  };
  const Case cases[] = {
      {[](ServerOptions& o) { o.address = ""; }, "address must be HOST:PORT"},
      {[](ServerOptions& o) { o.address = "localhost"; }, "address must be HOST:PORT"},
      {[](ServerOptions& o) { o.address = ":50051"; }, "address must be HOST:PORT"},
      {[](ServerOptions& o) { o.address = "127.0.0.1:"; }, "address must be HOST:PORT"},
      {[](ServerOptions& o) { o.max_disks_per_session = 0; }, "max_disks_per_session"},
      {[](ServerOptions& o) { o.max_boundary_work_per_session = -1; },
       "max_boundary_work_per_session"},
      {[](ServerOptions& o) { o.max_sessions = 0; }, "max_sessions"},
      {[](ServerOptions& o) { o.max_memory_bytes = kMinMaxMemoryBytes - 1; }, "max_memory_bytes"},
      {[](ServerOptions& o) { o.max_message_bytes = 1 << 20; }, "max_message_bytes"},
      {[](ServerOptions& o) { o.store = "mysql://db/x"; }, "store must be a postgresql:// URL"},
      {[](ServerOptions& o) { o.lease_seconds = 0.1; }, "lease_seconds"},
      {[](ServerOptions& o) { o.tune_threads = -1; }, "tune_threads"},
  };
  for (const Case& c : cases) {
    ServerOptions options;
    c.set(options);
    const absl::Status status = options.Validate();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_THAT(status.message(), HasSubstr(c.field));
  }
}

TEST(ServerOptionsTest, AnAddressIsEchoedEscaped) {
  ServerOptions options;
  options.address = std::string("bad\nhost\0", 9);
  const absl::Status status = options.Validate();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("bad\\nhost\\x00"));
}

TEST(ServerOptionsTest, IPv6AddressesWithPortsAreAccepted) {
  ServerOptions options;
  options.address = "[::1]:0";
  EXPECT_TRUE(options.Validate().ok());
}

}  // namespace
}  // namespace disktune
