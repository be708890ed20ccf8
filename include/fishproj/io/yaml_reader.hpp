// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Strict field access on a yaml-cpp document for the Kalibr and OpenCV readers: every
/// accessor either returns a value of the asked type or throws io::FileError naming the file,
/// the field's path and what is wrong with it (missing, duplicated, wrong type, wrong count).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>
#include <vector>

#include "fishproj/io/calibration.hpp"

namespace fishproj::io::detail {

/// A YAML node with the file it came from and its path there, for error messages.
class YamlField {
 public:
  YamlField(std::string file, std::string path, YAML::Node node)
      : file_(std::move(file)), path_(std::move(path)), node_(std::move(node)) {}

  /// Parses a whole document. \throws FileError at the syntax error's line and column.
  static YamlField parse(const std::string& text, const std::string& file) {
    try {
      return YamlField(file, "", YAML::Load(text));
    } catch (const YAML::ParserException& e) {
      throw FileError(file,
                      "line " + std::to_string(e.mark.line + 1) + ", column " +
                          std::to_string(e.mark.column + 1),
                      e.msg + " (truncated or not YAML)");
    }
  }

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  [[noreturn]] void fail(const std::string& problem) const {
    throw FileError(file_, path_, problem);
  }

  bool is_map() const { return node_.IsMap(); }
  /// True when this is a map holding `key`.
  bool has(const std::string& key) const { return node_.IsMap() && bool(node_[key]); }

  /// The value at `key` of this map. \throws FileError when this is not a map, or the key is
  /// missing or given twice.
  YamlField at(const std::string& key) const {
    if (!node_.IsMap()) fail("expected a map with '" + key + "', got " + kind());
    int count = 0;
    for (const auto& kv : node_) count += kv.first.IsScalar() && kv.first.Scalar() == key;
    if (count == 0) throw FileError(file_, child(key), "missing");
    if (count > 1) throw FileError(file_, child(key), "given " + std::to_string(count) + " times");
    return YamlField(file_, child(key), node_[key]);
  }

  /// The elements of a sequence, checking the count when `expected` >= 0.
  std::vector<YamlField> elements(int expected = -1) const {
    if (!node_.IsSequence()) fail("expected a list, got " + kind());
    if (expected >= 0 && int(node_.size()) != expected) {
      fail("expected " + std::to_string(expected) + (expected == 1 ? " element" : " elements") +
           ", got " + std::to_string(node_.size()));
    }
    std::vector<YamlField> out;
    for (std::size_t i = 0; i < node_.size(); ++i) {
      out.emplace_back(file_, path_ + "[" + std::to_string(i) + "]", node_[i]);
    }
    return out;
  }

  /// A plain scalar (a quoted one is a string, not a number).
  std::string text() const {
    if (!node_.IsScalar()) fail("expected a value, got " + kind());
    return node_.Scalar();
  }

  double number() const {
    const std::string s = plain_scalar("a number");
    double x = 0;
    if (!YAML::convert<double>::decode(node_, x)) fail("expected a number, got '" + s + "'");
    if (!std::isfinite(x)) fail("'" + s + "' is not finite");
    return x;
  }

  long long integer() const {
    const std::string s = plain_scalar("an integer");
    long long x = 0;
    if (!YAML::convert<long long>::decode(node_, x)) fail("expected an integer, got '" + s + "'");
    return x;
  }

  /// A list of exactly `count` numbers (any count when -1).
  std::vector<double> numbers(int count = -1) const {
    if (node_.IsSequence() && count >= 0 && int(node_.size()) != count) {
      fail("expected " + std::to_string(count) + " numbers, got " + std::to_string(node_.size()));
    }
    std::vector<double> out;
    for (const YamlField& e : elements(count)) out.push_back(e.number());
    return out;
  }

 private:
  std::string child(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  std::string kind() const {
    if (node_.IsMap()) return "a map";
    if (node_.IsSequence()) return "a list";
    if (node_.IsScalar()) return "'" + node_.Scalar() + "'";
    return "nothing";
  }
  std::string plain_scalar(const std::string& what) const {
    if (!node_.IsScalar()) fail("expected " + what + ", got " + kind());
    if (node_.Tag() == "!")
      fail("expected " + what + ", got the quoted string '" + node_.Scalar() + "'");
    return node_.Scalar();
  }

  std::string file_, path_;
  YAML::Node node_;
};

}  // namespace fishproj::io::detail
