// The client's CSV: 17 significant digits exactly as %.17g prints them (so every double reads
// back exactly), rows from interleaved values or from parallel columns, and the flush.
#include "client/csv_writer.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace disktune {
namespace {

std::string PrintfG17(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

TEST(CsvWriterTest, RowsOfThreeWithSeventeenDigits) {
  CsvWriter csv("x,y,radius");
  const std::vector<double> xyr = {0.1, 1e-7, -2.5, 1.0 / 3, 2, 3};
  csv.AppendRows(xyr, 3);
  EXPECT_EQ(csv.text(),
            "x,y,radius\n"
            "0.10000000000000001,9.9999999999999995e-08,-2.5\n"
            "0.33333333333333331,2,3\n");
}

TEST(CsvWriterTest, NumbersAreWhatPrintfPrintsAndReadBackExactly) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<double> values = {0.0,
                                -0.0,
                                1e308,
                                std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::nan("")};
  for (int k = 0; k < 1000; ++k) values.push_back(std::ldexp(unit(random), -40 + k % 80));
  CsvWriter csv("v");
  csv.AppendRows(values, 1);
  std::string expected = "v\n";
  for (const double v : values) expected += PrintfG17(v) + "\n";
  EXPECT_EQ(csv.text(), expected);
  // Round trip of the finite ones.
  size_t line = csv.text().find('\n') + 1;
  for (const double v : values) {
    const size_t end = csv.text().find('\n', line);
    const double read = std::strtod(csv.text().substr(line, end - line).c_str(), nullptr);
    if (std::isfinite(v)) {
      EXPECT_EQ(read, v);
    }
    line = end + 1;
  }
}

TEST(CsvWriterTest, PartialLastRowIsLeftOut) {
  CsvWriter csv("a,b");
  csv.AppendRows(std::vector<double>{1, 2, 3}, 2);
  EXPECT_EQ(csv.text(), "a,b\n1,2\n");
  csv.AppendRows(std::vector<double>{4, 5}, 0);
  EXPECT_EQ(csv.text(), "a,b\n1,2\n");
}

TEST(CsvWriterTest, ColumnsMakeOneRowAnIndex) {
  CsvWriter csv("frequency,power,anisotropy_db");
  const std::vector<double> f = {0.5, 1}, p = {0.25, 2}, a = {-100, 0.125};
  csv.AppendColumns({f, p, a});
  EXPECT_EQ(csv.text(), "frequency,power,anisotropy_db\n0.5,0.25,-100\n1,2,0.125\n");
  CsvWriter empty("distance,g");
  empty.AppendColumns({std::vector<double>{}, std::vector<double>{}});
  EXPECT_EQ(empty.text(), "distance,g\n");
}

TEST(CsvWriterTest, FlushWritesTheBufferAndEmptiesIt) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  CsvWriter csv("x,y,radius");
  ASSERT_TRUE(csv.FlushTo(file));
  EXPECT_EQ(csv.text(), "");
  csv.AppendRows(std::vector<double>{1, 2, 0.5}, 3);
  ASSERT_TRUE(csv.FlushTo(file));
  csv.AppendRows(std::vector<double>{3, 4, 0.25}, 3);
  ASSERT_TRUE(csv.FlushTo(file));
  std::rewind(file);
  char text[128] = {};
  const size_t read = std::fread(text, 1, sizeof text - 1, file);
  std::fclose(file);
  EXPECT_EQ(std::string(text, read), "x,y,radius\n1,2,0.5\n3,4,0.25\n");
}

}  // namespace
}  // namespace disktune
