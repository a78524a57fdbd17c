// CSV of numbers for the client's files (the disks' x,y,radius, the radial power, g(r)): every
// number with 17 significant digits, as %.17g prints it, enough to read each double back exactly.
// Plain C++: the rows go into a buffer that the caller writes out, a chunk at a time for a
// stream.
#ifndef DISKTUNE_CLIENT_CSV_WRITER_H_
#define DISKTUNE_CLIENT_CSV_WRITER_H_

#include <cstdio>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>

namespace disktune {

class CsvWriter {
 public:
  // `header`: the column names, comma-separated, without the newline.
  explicit CsvWriter(std::string_view header);

  // Rows of `columns` numbers from `values`, row after row (values.size() a multiple of columns;
  // a partial last row is left out).
  void AppendRows(std::span<const double> values, int columns);

  // One row for each index of `columns`, all of the same length (the shortest one decides).
  void AppendColumns(std::initializer_list<std::span<const double>> columns);

  // What is buffered since the last flush (the header first).
  const std::string& text() const { return text_; }

  // Writes text() to `out` and empties the buffer; false when the write failed.
  bool FlushTo(std::FILE* out);

 private:
  void AppendNumber(double value);

  std::string text_;
};

}  // namespace disktune

#endif  // DISKTUNE_CLIENT_CSV_WRITER_H_
