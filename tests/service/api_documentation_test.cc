// The caps a client can hit are documented in the API (proto/disktune/v1/*.proto), with the
// defaults the server actually has.
#include <fstream>
#include <sstream>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/service/convert.h"
#include "server/service/server_options.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

std::string ReadProto(const std::string& name) {
  std::ifstream in(std::string(DISKTUNE_PROTO_DIR) + "/" + name);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(ApiDocumentationTest, ProtoCommentsDocumentEveryCapWithItsDefault) {
  const std::string service = ReadProto("packing_service.proto");
  const std::string packing = ReadProto("packing.proto");
  ASSERT_FALSE(service.empty());
  ASSERT_FALSE(packing.empty());
  const ServerOptions defaults;
  ASSERT_EQ(defaults.max_disks_per_session, 5'000'000);
  ASSERT_EQ(defaults.max_sessions, 64);
  ASSERT_EQ(defaults.max_message_bytes, 64 << 20);
  ASSERT_EQ(kMaxWktBytes, size_t{16} << 20);
  ASSERT_EQ(kDefaultMemoryFraction, 0.75);
  EXPECT_THAT(service, HasSubstr("--max-disks-per-session (5,000,000 by default)"));
  EXPECT_THAT(service, HasSubstr("--max-sessions (64 by default), counting the sessions held and "
                                 "the creates in"));
  EXPECT_THAT(service, HasSubstr("--max-message-bytes (64 MiB by default)"));
  EXPECT_THAT(service, HasSubstr("--max-memory-bytes (by default 75% of"));
  EXPECT_THAT(service, HasSubstr("16 MiB of text and 1,000,000 vertices"));
  ASSERT_EQ(kMaxSurfaceVertices, 2'000'000);
  ASSERT_EQ(kMaxSurfaceTriangles, 4'000'000);
  EXPECT_THAT(service, HasSubstr("a surface mesh: 2,000,000 vertices and 4,000,000 triangles"));
  EXPECT_THAT(packing, HasSubstr("V <= 2,000,000"));
  EXPECT_THAT(packing, HasSubstr("1 <= T <= 4,000,000"));
  EXPECT_THAT(packing, HasSubstr("At most 16 MiB of text and"));
  EXPECT_THAT(packing, HasSubstr("at most 1,000,000 vertices over all rings"));
  // Every long call says it may be refused for memory.
  for (const char* rpc :
       {"rpc CreateSession", "rpc Tune", "rpc GetMesh", "rpc Analyze", "rpc StreamPoints"}) {
    const size_t at = service.find(rpc);
    ASSERT_NE(at, std::string::npos) << rpc;
    const size_t previous = service.rfind("rpc ", at - 1);
    const std::string comment =
        service.substr(previous == std::string::npos ? 0 : previous, at - previous);
    EXPECT_THAT(comment, HasSubstr("memory budget")) << rpc;
  }
  EXPECT_THAT(service, HasSubstr("grpc.health.v1 answers SERVING for \"\" and for "
                                 "\"disktune.v1.PackingService\""));
}

}  // namespace
}  // namespace disktune
