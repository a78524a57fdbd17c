#include "server/engine/domain/wkt_reader.h"

#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace disktune {
namespace {

using ::testing::HasSubstr;

void ExpectInvalid(const std::string& wkt, const std::string& substring) {
  const absl::StatusOr<MultiPolygon> result = ReadWkt(wkt);
  ASSERT_FALSE(result.ok()) << wkt;
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument) << wkt;
  EXPECT_THAT(std::string(result.status().message()), HasSubstr(substring)) << wkt;
}

TEST(WktReaderTest, ReadsPolygonWithHole) {
  const absl::StatusOr<MultiPolygon> mp =
      ReadWkt("POLYGON ((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 1 2, 2 2, 2 1, 1 1))");
  ASSERT_TRUE(mp.ok()) << mp.status();
  ASSERT_EQ(mp->size(), 1u);
  ASSERT_EQ((*mp)[0].rings.size(), 2u);
  EXPECT_EQ((*mp)[0].rings[0].size(), 5u);  // the reader keeps the closing vertex
  EXPECT_EQ((*mp)[0].rings[0][1], (Point2{4, 0}));
  EXPECT_EQ((*mp)[0].rings[1][2], (Point2{2, 2}));
}

TEST(WktReaderTest, CaseInsensitiveAndFreeWhitespace) {
  const absl::StatusOr<MultiPolygon> mp =
      ReadWkt("  multiPolygon\n(\t((0 0,1 0 , 1 1,0 0)) ,((5 5, 6 5, 6 6, 5 5) )) \n");
  ASSERT_TRUE(mp.ok()) << mp.status();
  ASSERT_EQ(mp->size(), 2u);
  EXPECT_EQ((*mp)[1].rings[0][1], (Point2{6, 5}));
}

TEST(WktReaderTest, ReadsNumberForms) {
  const absl::StatusOr<MultiPolygon> mp =
      ReadWkt("POLYGON((-1.5e-3 +2, .5 0.25E+1, 3. -0, -1.5e-3 +2))");
  ASSERT_TRUE(mp.ok()) << mp.status();
  const Ring& r = (*mp)[0].rings[0];
  EXPECT_EQ(r[0], (Point2{-1.5e-3, 2}));
  EXPECT_EQ(r[1], (Point2{0.5, 2.5}));
  EXPECT_EQ(r[2], (Point2{3, 0}));
}

TEST(WktReaderTest, RoundTripsSeventeenDigits) {
  const double x = 0.1 + 0.2;  // not representable in few digits
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), "POLYGON ((%.17g 0, 1 0, 1 1, %.17g 0))", x, x);
  const absl::StatusOr<MultiPolygon> mp = ReadWkt(buffer);
  ASSERT_TRUE(mp.ok()) << mp.status();
  EXPECT_EQ((*mp)[0].rings[0][0].x, x);
}

TEST(WktReaderTest, RejectsOtherGeometries) {
  ExpectInvalid("POINT (1 2)", "unsupported geometry type 'POINT'");
  ExpectInvalid("LINESTRING (0 0, 1 1)", "expected POLYGON or MULTIPOLYGON");
  ExpectInvalid("", "expected POLYGON or MULTIPOLYGON");
  ExpectInvalid("(0 0, 1 0, 1 1)", "position 0");
}

TEST(WktReaderTest, RejectsEmpty) {
  ExpectInvalid("POLYGON EMPTY", "empty geometry");
  ExpectInvalid("multipolygon empty", "empty geometry");
  ExpectInvalid("MULTIPOLYGON (EMPTY)", "empty geometry");
  ExpectInvalid("POLYGON (EMPTY)", "empty geometry");
}

TEST(WktReaderTest, RejectsZM) {
  ExpectInvalid("POLYGON Z ((0 0 0, 1 0 0, 1 1 0, 0 0 0))", "'Z' coordinates are not supported");
  ExpectInvalid("POLYGON ZM ((0 0 0 0, 1 0 0 0, 1 1 0 0, 0 0 0 0))", "'ZM' coordinates");
  ExpectInvalid("POLYGON ((0 0 0, 1 0 0, 1 1 0, 0 0 0))", "Z/M coordinates are not supported");
  ExpectInvalid("POLYGON ((0 0 0, 1 0 0, 1 1 0, 0 0 0))", "position 14");
}

TEST(WktReaderTest, RejectsSyntaxErrors) {
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 1, 0 0)) x", "trailing text");
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 1, 0 0)))", "position 30 (')'): trailing text");
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 1, 0 0)", "position 29 (end of text)");
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 1, 0 0", "expected ',' or ')' after a point");
  ExpectInvalid("POLYGON (0 0, 1 0, 1 1, 0 0)", "expected '(' to open a ring");
  ExpectInvalid("POLYGON ((0 0, 1, 1 1, 0 0))", "expected a number as y coordinate");
  ExpectInvalid("POLYGON ((0 0, 1 0; 1 1, 0 0))", "(';')");
  ExpectInvalid("POLYGON ((0 0, 1e 0, 1 1, 0 0))", "exponent");
  ExpectInvalid("POLYGON ((0 0, 1 0, 1 1, 0 0) (2 2, 3 2, 3 3, 2 2))",
                "expected ',' or ')' after a ring");
  ExpectInvalid("POLYGON ((0x1 0, 1 0, 1 1, 0 0))", "unexpected character after the x coordinate");
}

TEST(WktReaderTest, RejectsNonFinite) {
  ExpectInvalid("POLYGON ((nan 0, 1 0, 1 1, 0 0))", "NaN and infinity are not allowed");
  ExpectInvalid("POLYGON ((0 0, 1 -inf, 1 1, 0 0))", "NaN and infinity are not allowed");
  ExpectInvalid("POLYGON ((0 0, 1 1e400, 1 1, 0 0))", "'1e400' is not a finite double");
}

TEST(WktReaderTest, CapsVertexCount) {
  std::string wkt = "POLYGON ((";
  wkt.reserve(6'000'100);
  for (int k = 0; k <= 1'000'000; ++k) wkt += k == 0 ? "0 0" : ",1 1";
  wkt += "))";
  ExpectInvalid(wkt, "more than 1000000 vertices");
}

}  // namespace
}  // namespace disktune
