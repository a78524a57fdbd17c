// Request text echoed in error messages is escaped (EscapeForMessage): a NUL byte, a newline or
// an escape sequence sent in a phase, a session_id, a name or an address comes back as \x00,
// \n, \x1b, never raw, and long text is cut.
#include <string>
#include <vector>

#include "server/service/server_options.h"
#include "server/service/status_util.h"
#include "tests/service/test_server.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// Printable ASCII only: what a log line or a terminal shows as it is.
bool Printable(const std::string& text) {
  for (const char c : text) {
    if (c < 0x20 || c > 0x7e) return false;
  }
  return true;
}

TEST(EscapeForMessageTest, ControlCharactersAreEscapedAndLongTextCut) {
  EXPECT_EQ(EscapeForMessage(std::string("a\0z", 3)), "a\\x00z");
  // A hex digit after a hex escape is escaped too, so the escape cannot swallow it.
  EXPECT_EQ(EscapeForMessage(std::string("a\0b", 3)), "a\\x00\\x62");
  EXPECT_EQ(EscapeForMessage("line\nnext\t\x1b[31m"), "line\\nnext\\t\\x1b[31m");
  EXPECT_EQ(EscapeForMessage("say \"hi\"\\"), "say \\\"hi\\\"\\\\");
  EXPECT_EQ(EscapeForMessage(std::string(200, 'x'), 10), "xxxxxxxxxx...");
  EXPECT_EQ(EscapeForMessage("inject_void_diameter"), "inject_void_diameter");
}

TEST(EscapeForMessageTest, TheServiceNeverEchoesRawControlCharacters) {
  TestServer server;
  v1::Session session;
  ASSERT_TRUE(server.Create(TorusRequest(1, 0.05, "keep"), &session).ok());
  const grpc::Status id = server.Create(TorusRequest(1, 0.05, std::string("a\0\r\n", 4)), &session);
  EXPECT_STATUS(id, grpc::StatusCode::INVALID_ARGUMENT, "got \"a\\x00\\r\\n\"");
  EXPECT_TRUE(Printable(id.error_message()));

  v1::PackingStats stats;
  const grpc::Status name = server.Stats(std::string("sessions/\x1b[2J\0", 14), &stats);
  EXPECT_STATUS(name, grpc::StatusCode::INVALID_ARGUMENT, "got \"sessions/\\x1b[2J\\x00\"");
  EXPECT_TRUE(Printable(name.error_message()));
}

TEST(EscapeForMessageTest, AnAddressFlagIsEscapedToo) {
  ServerOptions options;
  options.address = std::string("host\0", 5);
  const absl::Status status = options.Validate();
  EXPECT_THAT(status.message(), HasSubstr("got \"host\\x00\""));
  EXPECT_THAT(std::string(status.message()), Not(HasSubstr(std::string(1, '\0'))));
}

}  // namespace
}  // namespace disktune
