#include "hourglass/analysis/json.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hourglass/core/error.hpp"

namespace hourglass::analysis {
namespace {

void write_string(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

void write_number(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";
    return;
  }
  if (d == std::floor(d) && std::abs(d) < 1e15) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", d);
    out += buf;
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", d);
  out += buf;
}

class Parser {
 public:
  Parser(const std::string& text, const std::string& name) : s_(text), name_(name) {}
  Json document() {
    Json v = value();
    skip();
    if (pos_ != s_.size()) fail("trailing characters after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    std::size_t line = 1;
    for (std::size_t k = 0; k < pos_ && k < s_.size(); ++k)
      if (s_[k] == '\n') ++line;
    throw IoError(name_ + ": line " + std::to_string(line) + ": " + what);
  }
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\t' || s_[pos_] == '\r')) ++pos_;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(pos_, w.size(), w) == 0) {
      pos_ += w.size();
      return true;
    }
    return false;
  }
  Json value() {
    skip();
    if (pos_ >= s_.size()) fail("unexpected end of input");
    const char c = s_[pos_];
    if (c == '{') return object();
    if (c == '[') return array();
    if (c == '"') return Json(string());
    if (literal("true")) return Json(true);
    if (literal("false")) return Json(false);
    if (literal("null")) return Json();
    if (literal("NaN")) return Json(std::nan(""));
    return Json(number());
  }
  double number() {
    const char* begin = s_.c_str() + pos_;
    char* end = nullptr;
    const double d = std::strtod(begin, &end);
    if (end == begin) fail(std::string("unexpected character '") + s_[pos_] + "'");
    pos_ += static_cast<std::size_t>(end - begin);
    return d;
  }
  std::string string() {
    ++pos_;  // opening quote
    std::string out;
    while (true) {
      if (pos_ >= s_.size()) fail("unterminated string");
      const char c = s_[pos_++];
      if (c == '"') break;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= s_.size()) fail("unterminated escape");
      const char e = s_[pos_++];
      switch (e) {
        case 'n': out += '\n'; break;
        case 't': out += '\t'; break;
        case 'r': out += '\r'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'u': {
          if (pos_ + 4 > s_.size()) fail("bad \\u escape");
          const unsigned code = static_cast<unsigned>(std::stoul(s_.substr(pos_, 4), nullptr, 16));
          pos_ += 4;
          // UTF-8 for the basic multilingual plane (no surrogate pairs in our files).
          if (code < 0x80) {
            out += static_cast<char>(code);
          } else if (code < 0x800) {
            out += static_cast<char>(0xC0 | (code >> 6));
            out += static_cast<char>(0x80 | (code & 0x3F));
          } else {
            out += static_cast<char>(0xE0 | (code >> 12));
            out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (code & 0x3F));
          }
          break;
        }
        default: out += e;
      }
    }
    return out;
  }
  Json array() {
    ++pos_;
    Json a = Json::array();
    skip();
    if (pos_ < s_.size() && s_[pos_] == ']') {
      ++pos_;
      return a;
    }
    while (true) {
      a.push_back(value());
      skip();
      if (pos_ >= s_.size()) fail("unterminated array");
      if (s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (s_[pos_] == ']') {
        ++pos_;
        return a;
      }
      fail("expected ',' or ']' in an array");
    }
  }
  Json object() {
    ++pos_;
    Json o = Json::object();
    skip();
    if (pos_ < s_.size() && s_[pos_] == '}') {
      ++pos_;
      return o;
    }
    while (true) {
      skip();
      if (pos_ >= s_.size() || s_[pos_] != '"') fail("expected a quoted key in an object");
      std::string key = string();
      skip();
      if (pos_ >= s_.size() || s_[pos_] != ':') fail("expected ':' after key '" + key + "'");
      ++pos_;
      o.set(key, value());
      skip();
      if (pos_ >= s_.size()) fail("unterminated object");
      if (s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (s_[pos_] == '}') {
        ++pos_;
        return o;
      }
      fail("expected ',' or '}' in an object");
    }
  }

  const std::string& s_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

}  // namespace

Json::Json(const std::vector<double>& v) {
  Array a;
  a.reserve(v.size());
  for (double d : v) a.emplace_back(d);
  value_ = std::make_shared<Array>(std::move(a));
}

double Json::number() const {
  if (is_null()) return std::nan("");
  if (!is_number()) throw Error("json: expected a number");
  return std::get<double>(value_);
}
bool Json::boolean() const {
  if (!is_bool()) throw Error("json: expected true or false");
  return std::get<bool>(value_);
}
const std::string& Json::string() const {
  if (!is_string()) throw Error("json: expected a string");
  return std::get<std::string>(value_);
}
const Json::Array& Json::items() const {
  if (!is_array()) throw Error("json: expected an array");
  return *std::get<std::shared_ptr<Array>>(value_);
}
const Json::Object& Json::members() const {
  if (!is_object()) throw Error("json: expected an object");
  return *std::get<std::shared_ptr<Object>>(value_);
}
std::vector<double> Json::numbers() const {
  std::vector<double> out;
  for (const auto& v : items()) out.push_back(v.number());
  return out;
}
bool Json::contains(const std::string& key) const {
  if (!is_object()) return false;
  for (const auto& [k, v] : members())
    if (k == key) return true;
  return false;
}
const Json& Json::at(const std::string& key) const {
  for (const auto& [k, v] : members())
    if (k == key) return v;
  throw Error("json: missing key '" + key + "'");
}
double Json::number_or(const std::string& key, double fallback) const {
  return contains(key) && at(key).is_number() ? at(key).number() : fallback;
}
std::string Json::string_or(const std::string& key, const std::string& fallback) const {
  return contains(key) && at(key).is_string() ? at(key).string() : fallback;
}
Json& Json::set(const std::string& key, Json value) {
  if (!is_object()) throw Error("json: set on a non-object");
  auto& obj = *std::get<std::shared_ptr<Object>>(value_);
  for (auto& [k, v] : obj)
    if (k == key) {
      v = std::move(value);
      return v;
    }
  obj.emplace_back(key, std::move(value));
  return obj.back().second;
}
void Json::push_back(Json value) {
  if (!is_array()) throw Error("json: push_back on a non-array");
  std::get<std::shared_ptr<Array>>(value_)->push_back(std::move(value));
}

void Json::write(std::string& out, int indent, int level) const {
  auto newline = [&](int lvl) {
    if (indent < 0) return;
    out += '\n';
    out.append(static_cast<std::size_t>(indent * lvl), ' ');
  };
  switch (value_.index()) {
    case 0: out += "null"; break;
    case 1: out += std::get<bool>(value_) ? "true" : "false"; break;
    case 2: write_number(out, std::get<double>(value_)); break;
    case 3: write_string(out, std::get<std::string>(value_)); break;
    case 4: {
      const auto& a = items();
      // Arrays of scalars stay on one line: maps and profiles would otherwise take a line per number.
      bool flat = true;
      for (const auto& v : a)
        if (v.is_array() || v.is_object()) flat = false;
      out += '[';
      for (std::size_t k = 0; k < a.size(); ++k) {
        if (k) out += flat ? "," : ",";
        if (!flat) newline(level + 1);
        a[k].write(out, flat ? -1 : indent, level + 1);
      }
      if (!flat && !a.empty()) newline(level);
      out += ']';
      break;
    }
    default: {
      const auto& o = members();
      out += '{';
      for (std::size_t k = 0; k < o.size(); ++k) {
        if (k) out += ',';
        newline(level + 1);
        write_string(out, o[k].first);
        out += indent < 0 ? ":" : ": ";
        o[k].second.write(out, indent, level + 1);
      }
      if (!o.empty()) newline(level);
      out += '}';
    }
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  write(out, indent, 0);
  return out;
}

Json Json::parse(const std::string& text, const std::string& name) { return Parser(text, name).document(); }

Json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  return Json::parse(text.str(), path);
}

void write_json_file(const std::string& path, const Json& value, int indent) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw IoError(path + ": cannot write (directory missing or not writable)");
    out << value.dump(indent) << '\n';
    out.flush();
    if (!out) throw IoError(path + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IoError(path + ": cannot move the finished file into place: " + ec.message());
}

}  // namespace hourglass::analysis
