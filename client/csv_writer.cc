#include "client/csv_writer.h"

#include <algorithm>
#include <charconv>

namespace disktune {

CsvWriter::CsvWriter(std::string_view header) : text_(header) { text_ += '\n'; }

void CsvWriter::AppendNumber(double value) {
  // Sign, 17 digits, point and a three-digit exponent fit. to_chars in general format with
  // precision 17 prints what %.17g prints, several times faster.
  char number[32];
  char* const end =
      std::to_chars(number, number + sizeof number, value, std::chars_format::general, 17).ptr;
  text_.append(number, end - number);
}

void CsvWriter::AppendRows(std::span<const double> values, int columns) {
  if (columns < 1) return;
  const size_t rows = values.size() / columns;
  for (size_t row = 0; row < rows; ++row) {
    for (int k = 0; k < columns; ++k) {
      AppendNumber(values[row * columns + k]);
      text_ += k + 1 == columns ? '\n' : ',';
    }
  }
}

void CsvWriter::AppendColumns(std::initializer_list<std::span<const double>> columns) {
  if (columns.size() == 0) return;
  size_t rows = columns.begin()->size();
  for (const std::span<const double>& column : columns) rows = std::min(rows, column.size());
  for (size_t row = 0; row < rows; ++row) {
    size_t k = 0;
    for (const std::span<const double>& column : columns) {
      AppendNumber(column[row]);
      text_ += ++k == columns.size() ? '\n' : ',';
    }
  }
}

bool CsvWriter::FlushTo(std::FILE* out) {
  const bool written = std::fwrite(text_.data(), 1, text_.size(), out) == text_.size();
  text_.clear();
  return written;
}

}  // namespace disktune
