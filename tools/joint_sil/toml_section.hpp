// Binds the keys of a TOML table to fields with type and range checks, reporting every problem
// with file and line, and every key nobody asked for as unknown (listing the known ones). Used by
// the SIL configuration and the hil_bench scenario files.
#pragma once

#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sil_config.hpp"

namespace tjc::sil {

// Binds the keys of one TOML table to fields, checks types and ranges, and reports unknown keys.
class Section {
 public:
  Section(const toml::table* table, std::string path, const std::string& file,
          std::vector<ConfigIssue>* issues, std::map<std::string, int>* lines)
      : table_(table), path_(std::move(path)), file_(file), issues_(issues), lines_(lines) {}

  ~Section() {
    if (!table_) return;
    for (auto&& [key, node] : *table_) {
      const std::string k(key.str());
      if (!used_.count(k)) {
        report(node.source().begin.line, "unknown key '" + qualified(k) + "'" + (known_hint()));
      }
    }
  }

  void number(const char* key, double& field, double lo, double hi) {
    const toml::node* n = find(key);
    if (!n) return;
    const auto v = n->value<double>();
    if (!v || !(n->is_floating_point() || n->is_integer())) {
      report(n->source().begin.line, qualified(key) + ": expected a number");
      return;
    }
    if (!std::isfinite(*v) || *v < lo || *v > hi) {
      std::ostringstream m;
      m << qualified(key) << ": " << *v << " is out of range (allowed " << lo << " .. " << hi
        << ")";
      report(n->source().begin.line, m.str());
      return;
    }
    field = *v;
  }
  template <typename Int>
  void integer(const char* key, Int& field, int64_t lo, int64_t hi) {
    const toml::node* n = find(key);
    if (!n) return;
    const auto v = n->value_exact<int64_t>();
    if (!v) {
      report(n->source().begin.line, qualified(key) + ": expected an integer");
      return;
    }
    if (*v < lo || *v > hi) {
      std::ostringstream m;
      m << qualified(key) << ": " << *v << " is out of range (allowed " << lo << " .. " << hi
        << ")";
      report(n->source().begin.line, m.str());
      return;
    }
    field = static_cast<Int>(*v);
  }
  void boolean(const char* key, bool& field) {
    const toml::node* n = find(key);
    if (!n) return;
    const auto v = n->value_exact<bool>();
    if (!v) {
      report(n->source().begin.line, qualified(key) + ": expected true or false");
      return;
    }
    field = *v;
  }
  // An enum written as one of its names (index i of `names` is the enum value i).
  template <typename Enum>
  void choice(const char* key, Enum& field, std::initializer_list<const char*> names) {
    const toml::node* n = find(key);
    if (!n) return;
    const auto v = n->value_exact<std::string>();
    std::string allowed;
    int index = 0;
    for (const char* name : names) {
      if (v && *v == name) {
        field = static_cast<Enum>(index);
        return;
      }
      allowed += (index++ ? ", " : "") + std::string(name);
    }
    report(n->source().begin.line, qualified(key) + ": expected one of " + allowed);
  }
  template <class Body>
  void section(const char* key, Body&& body) {
    Section s = sub(key);
    body(s);
  }
  Section sub(const char* key) {
    const toml::node* n = find(key);
    const toml::table* t = nullptr;
    if (n) {
      t = n->as_table();
      if (!t) report(n->source().begin.line, qualified(key) + ": expected a table");
    }
    return Section(t, qualified(key), file_, issues_, lines_);
  }

  // A string field; false if absent (or not a string: reported).
  bool text(const char* key, std::string& field) {
    const toml::node* n = find(key);
    if (!n) return false;
    const auto v = n->value_exact<std::string>();
    if (!v) {
      report(n->source().begin.line, qualified(key) + ": expected a string");
      return false;
    }
    field = *v;
    return true;
  }
  bool has(const char* key) const { return table_ && table_->get(key) != nullptr; }
  // The line of the table itself (0 when absent) and a report tied to it.
  int line() const { return table_ ? static_cast<int>(table_->source().begin.line) : 0; }
  void report(uint32_t line, std::string message) {
    issues_->push_back({file_, static_cast<int>(line), std::move(message)});
  }
  const toml::node* find(const char* key) {
    used_.insert(key);
    known_.push_back(key);
    if (!table_) return nullptr;
    const toml::node* n = table_->get(key);
    if (n && lines_) (*lines_)[qualified(key)] = static_cast<int>(n->source().begin.line);
    return n;
  }

 private:
  std::string qualified(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  std::string known_hint() const {
    // Called from the destructor, after every bind: all known keys are listed.
    std::string s = " (known here: ";
    for (size_t i = 0; i < known_.size(); ++i) s += (i ? ", " : "") + known_[i];
    return s + ")";
  }

  const toml::table* table_;
  std::string path_;
  const std::string& file_;
  std::vector<ConfigIssue>* issues_;
  std::map<std::string, int>* lines_;
  std::set<std::string> used_;
  std::vector<std::string> known_;
};

}  // namespace tjc::sil
