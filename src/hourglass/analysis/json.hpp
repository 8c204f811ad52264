#pragma once
// A small JSON value: enough to read run_info.json and to write analysis.json. Numbers are
// doubles written with 17 significant digits (round-trip exact); non-finite numbers become null.
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace hourglass::analysis {

class Json {
 public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;  // keeps insertion order

  Json() = default;  // null
  Json(std::nullptr_t) {}
  Json(bool b) : value_(b) {}
  Json(double d) : value_(d) {}
  Json(int i) : value_(static_cast<double>(i)) {}
  Json(long i) : value_(static_cast<double>(i)) {}
  Json(long long i) : value_(static_cast<double>(i)) {}
  Json(unsigned long i) : value_(static_cast<double>(i)) {}
  Json(unsigned long long i) : value_(static_cast<double>(i)) {}
  Json(const char* s) : value_(std::string(s)) {}
  Json(std::string s) : value_(std::move(s)) {}
  Json(const std::vector<double>& v);
  Json(Array a) : value_(std::make_shared<Array>(std::move(a))) {}
  static Json object() { Json j; j.value_ = std::make_shared<Object>(); return j; }
  static Json array() { return Json(Array{}); }

  bool is_null() const { return value_.index() == 0; }
  bool is_bool() const { return value_.index() == 1; }
  bool is_number() const { return value_.index() == 2; }
  bool is_string() const { return value_.index() == 3; }
  bool is_array() const { return value_.index() == 4; }
  bool is_object() const { return value_.index() == 5; }

  // Accessors throw hourglass::Error naming the expected type.
  double number() const;
  bool boolean() const;
  const std::string& string() const;
  const Array& items() const;
  const Object& members() const;
  std::vector<double> numbers() const;  // an array of numbers (null -> NaN)

  bool contains(const std::string& key) const;
  const Json& at(const std::string& key) const;  // throws Error naming the missing key
  double number_or(const std::string& key, double fallback) const;
  std::string string_or(const std::string& key, const std::string& fallback) const;
  // Inserts or replaces a member (this must be an object).
  Json& set(const std::string& key, Json value);
  void push_back(Json value);  // this must be an array

  // `indent` < 0: compact; numbers nested deeper than `flat_depth` arrays are written on one line.
  std::string dump(int indent = 1) const;
  // Throws hourglass::IoError with `name` and the line on malformed input.
  static Json parse(const std::string& text, const std::string& name = "json");

 private:
  void write(std::string& out, int indent, int level) const;
  std::variant<std::monostate, bool, double, std::string, std::shared_ptr<Array>, std::shared_ptr<Object>> value_;
};

Json read_json_file(const std::string& path);  // IoError naming the path
// Writes `path` atomically (temporary file in the same directory, then rename).
void write_json_file(const std::string& path, const Json& value, int indent = 1);

}  // namespace hourglass::analysis
