#include "server/engine/domain/wkt_reader.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace disktune {
namespace {

// Bounds the memory a request can make us allocate before the geometry is even checked.
constexpr size_t kMaxWktVertices = 1'000'000;

// A recursive-descent reader over the grammar
//   geometry := ws (POLYGON body | MULTIPOLYGON mbody) ws END
//   body     := EMPTY | '(' ring (',' ring)* ')'
//   mbody    := EMPTY | '(' body' (',' body')* ')'      (body' without EMPTY)
//   ring     := '(' number number (',' number number)* ')'
class WktParser {
 public:
  explicit WktParser(std::string_view text) : text_(text) {}

  absl::StatusOr<MultiPolygon> Parse() {
    SkipSpace();
    const size_t keyword_pos = pos_;
    const std::string keyword = absl::AsciiStrToUpper(ReadWord());
    if (keyword != "POLYGON" && keyword != "MULTIPOLYGON") {
      if (keyword.empty()) return Error(keyword_pos, "expected POLYGON or MULTIPOLYGON");
      return Error(keyword_pos, absl::StrCat("unsupported geometry type '", keyword,
                                             "': expected POLYGON or MULTIPOLYGON"));
    }
    SkipSpace();
    const size_t after_keyword = pos_;
    const std::string modifier = absl::AsciiStrToUpper(ReadWord());
    if (modifier == "EMPTY") {
      return Error(after_keyword, "empty geometry: the domain needs at least one polygon");
    }
    if (!modifier.empty()) {
      if (modifier == "Z" || modifier == "M" || modifier == "ZM") {
        return Error(after_keyword, absl::StrCat("'", modifier,
                                                 "' coordinates are not supported: only 2D "
                                                 "x y coordinates"));
      }
      return Error(after_keyword, absl::StrCat("unexpected word '", modifier, "': expected '('"));
    }
    MultiPolygon result;
    if (keyword == "POLYGON") {
      Polygon polygon;
      if (absl::Status s = ParsePolygon(&polygon); !s.ok()) return s;
      result.push_back(std::move(polygon));
    } else {
      if (absl::Status s = Expect('('); !s.ok()) return s;
      while (true) {
        Polygon polygon;
        if (absl::Status s = ParsePolygon(&polygon); !s.ok()) return s;
        result.push_back(std::move(polygon));
        SkipSpace();
        if (Peek() == ',') {
          ++pos_;
          continue;
        }
        if (absl::Status s = Expect(')', "',' or ')' after a polygon"); !s.ok()) return s;
        break;
      }
    }
    SkipSpace();
    if (pos_ != text_.size()) return Error(pos_, "trailing text after the geometry");
    return result;
  }

 private:
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }

  std::string ReadWord() {
    const size_t start = pos_;
    while (pos_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return std::string(text_.substr(start, pos_ - start));
  }

  std::string Found(size_t pos) const {
    if (pos >= text_.size()) return "end of text";
    const unsigned char c = static_cast<unsigned char>(text_[pos]);
    if (std::isprint(c)) return absl::StrCat("'", std::string(1, text_[pos]), "'");
    return absl::StrCat("byte 0x", absl::Hex(c));
  }

  absl::Status Error(size_t pos, const std::string& what) const {
    return absl::InvalidArgumentError(
        absl::StrCat("WKT: at position ", pos, " (", Found(pos), "): ", what));
  }

  absl::Status Expect(char c, const std::string& expected = "") {
    SkipSpace();
    if (Peek() != c) {
      return Error(pos_, expected.empty() ? absl::StrCat("expected '", std::string(1, c), "'")
                                          : absl::StrCat("expected ", expected));
    }
    ++pos_;
    return absl::OkStatus();
  }

  absl::Status ParsePolygon(Polygon* polygon) {
    SkipSpace();
    if (std::isalpha(static_cast<unsigned char>(Peek()))) {
      const size_t word_pos = pos_;
      const std::string word = absl::AsciiStrToUpper(ReadWord());
      if (word == "EMPTY") return Error(word_pos, "empty geometry: polygons may not be EMPTY");
      return Error(word_pos, absl::StrCat("unexpected word '", word, "': expected '('"));
    }
    if (absl::Status s = Expect('(', "'(' to open a polygon"); !s.ok()) return s;
    while (true) {
      Ring ring;
      if (absl::Status s = ParseRing(&ring); !s.ok()) return s;
      polygon->rings.push_back(std::move(ring));
      SkipSpace();
      if (Peek() == ',') {
        ++pos_;
        continue;
      }
      return Expect(')', "',' or ')' after a ring");
    }
  }

  absl::Status ParseRing(Ring* ring) {
    SkipSpace();
    if (std::isalpha(static_cast<unsigned char>(Peek()))) {
      const size_t word_pos = pos_;
      const std::string word = absl::AsciiStrToUpper(ReadWord());
      if (word == "EMPTY") return Error(word_pos, "empty geometry: rings may not be EMPTY");
      return Error(word_pos, absl::StrCat("unexpected word '", word, "': expected '('"));
    }
    if (absl::Status s = Expect('(', "'(' to open a ring"); !s.ok()) return s;
    while (true) {
      Point2 p;
      if (absl::Status s = ParseNumber(&p.x, "x coordinate"); !s.ok()) return s;
      if (absl::Status s = ParseNumber(&p.y, "y coordinate"); !s.ok()) return s;
      if (++vertex_count_ > kMaxWktVertices) {
        return Error(pos_, absl::StrCat("more than ", kMaxWktVertices,
                                        " vertices in total; simplify the polygon"));
      }
      ring->push_back(p);
      SkipSpace();
      if (Peek() == ',') {
        ++pos_;
        continue;
      }
      if (Peek() == ')') {
        ++pos_;
        return absl::OkStatus();
      }
      if (Peek() == '-' || Peek() == '+' || Peek() == '.' ||
          std::isdigit(static_cast<unsigned char>(Peek()))) {
        return Error(pos_,
                     "expected ',' or ')' after the x y of a point: Z/M coordinates are not "
                     "supported");
      }
      return Error(pos_, "expected ',' or ')' after a point");
    }
  }

  absl::Status ParseNumber(double* out, const std::string& what) {
    SkipSpace();
    const size_t start = pos_;
    size_t end = pos_;
    auto digit = [&](size_t i) {
      return i < text_.size() && std::isdigit(static_cast<unsigned char>(text_[i]));
    };
    if (end < text_.size() && (text_[end] == '+' || text_[end] == '-')) ++end;
    const size_t mantissa = end;
    while (digit(end)) ++end;
    if (end < text_.size() && text_[end] == '.') {
      ++end;
      while (digit(end)) ++end;
    }
    const bool has_digits = end > mantissa && !(end == mantissa + 1 && text_[mantissa] == '.');
    if (!has_digits) {
      if (mantissa < text_.size() && std::isalpha(static_cast<unsigned char>(text_[mantissa]))) {
        return Error(mantissa, absl::StrCat("expected a finite number as ", what,
                                            " (NaN and infinity are not allowed)"));
      }
      return Error(start, absl::StrCat("expected a number as ", what));
    }
    if (end < text_.size() && (text_[end] == 'e' || text_[end] == 'E')) {
      size_t e = end + 1;
      if (e < text_.size() && (text_[e] == '+' || text_[e] == '-')) ++e;
      if (!digit(e)) return Error(e, "expected digits in the exponent");
      while (digit(e)) ++e;
      end = e;
    }
    // from_chars rejects a leading '+'.
    const size_t parse_from = text_[start] == '+' ? start + 1 : start;
    double value = 0;
    const auto [ptr, ec] = std::from_chars(text_.data() + parse_from, text_.data() + end, value);
    if (ec != std::errc() || ptr != text_.data() + end || !std::isfinite(value)) {
      return Error(start,
                   absl::StrCat("the ", what, " '", std::string(text_.substr(start, end - start)),
                                "' is not a finite double"));
    }
    if (end < text_.size() && (std::isalpha(static_cast<unsigned char>(text_[end])) ||
                               text_[end] == '.' || text_[end] == '_')) {
      return Error(end, absl::StrCat("unexpected character after the ", what));
    }
    *out = value;
    pos_ = end;
    return absl::OkStatus();
  }

  std::string_view text_;
  size_t pos_ = 0;
  size_t vertex_count_ = 0;
};

}  // namespace

absl::StatusOr<MultiPolygon> ReadWkt(std::string_view wkt) { return WktParser(wkt).Parse(); }

}  // namespace disktune
