// The session id a call carries in x-disktune-session (connection.h), for every request kind,
// and the ids the CLI makes for a create without --id.
#include <regex>
#include <set>
#include <string>

#include "client/connection.h"
#include "gtest/gtest.h"

namespace disktune::cli {
namespace {

namespace v1 = disktune::v1;

TEST(SessionRoutingTest, EveryRequestNamingASessionCarriesItsId) {
  v1::CreateSessionRequest create;
  create.set_session_id("demo");
  EXPECT_EQ(SessionIdOf(create), "demo");
  v1::GetStatsRequest stats;
  stats.set_name("sessions/demo");
  EXPECT_EQ(SessionIdOf(stats), "demo");
  v1::TuneRequest tune;
  tune.set_name("sessions/s-0123456789abcdef");
  EXPECT_EQ(SessionIdOf(tune), "s-0123456789abcdef");
  v1::StreamPointsRequest points;
  points.set_name("demo");  // not a name: passed as it is, for the server to refuse
  EXPECT_EQ(SessionIdOf(points), "demo");
  EXPECT_EQ(SessionIdOf(v1::ListSessionsRequest()), "");
  EXPECT_EQ(SessionIdOf(v1::CreateSessionRequest()), "");
}

TEST(SessionRoutingTest, ClientMadeIdsAreValidAndDistinct) {
  const std::regex valid("[a-z][a-z0-9-]{0,62}");
  std::set<std::string> seen;
  for (int i = 0; i < 100; ++i) {
    const std::string id = NewClientSessionId();
    EXPECT_TRUE(std::regex_match(id, std::regex("s-[0-9a-f]{16}"))) << id;
    EXPECT_TRUE(std::regex_match(id, valid)) << id;
    seen.insert(id);
  }
  EXPECT_EQ(seen.size(), 100u);
}

}  // namespace
}  // namespace disktune::cli
