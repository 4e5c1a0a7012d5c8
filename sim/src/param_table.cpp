// Strict TOML parameter reading (see param_table.hpp).
#include "glint/sim/param_table.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace glint {
namespace sim {

ParamTable::ParamTable(const toml::table& t, std::string file, std::string prefix, Mode mode)
    : t_(&t), file_(std::move(file)), prefix_(std::move(prefix)), mode_(mode) {}
ParamTable::~ParamTable() = default;
ParamTable::ParamTable(ParamTable&&) noexcept = default;

std::string ParamTable::full(const char* key) const {
  if (!key) return prefix_;
  return prefix_.empty() ? std::string(key) : prefix_ + "." + key;
}

std::string ParamTable::where(const toml::node* n) const {
  std::ostringstream s;
  s << file_;
  const toml::source_region& r = n ? n->source() : t_->source();
  if (r.begin.line) s << ':' << r.begin.line << ':' << r.begin.column;
  return s.str();
}

void ParamTable::fail(const char* key, const std::string& message) const {
  const toml::node* n = key ? t_->get(key) : nullptr;
  throw ConfigError(where(n) + ": key '" + full(key) + "': " + message);
}

const toml::node* ParamTable::find(const char* key, bool mark) {
  const toml::node* n = t_->get(key);
  if (n && mark) used_.insert(key);
  if (!n && mode_ == Mode::Require) {
    throw ConfigError(where(nullptr) + ": key '" + full(key) + "': missing (required)");
  }
  return n;
}

bool ParamTable::has(const char* key) const { return t_->get(key) != nullptr; }

bool ParamTable::get(const char* key, double& v, double lo, double hi) {
  const toml::node* n = find(key, true);
  if (!n) return false;
  double x;
  if (auto f = n->as_floating_point()) x = f->get();
  else if (auto i = n->as_integer()) x = double(i->get());
  else fail(key, "expected a number");
  if (!std::isfinite(x)) fail(key, "expected a finite number");
  if (x < lo || x > hi) {
    std::ostringstream s;
    s << "value " << x << " outside [" << lo << ", " << hi << "]";
    fail(key, s.str());
  }
  v = x;
  return true;
}

bool ParamTable::get(const char* key, int& v, int lo, int hi) {
  const toml::node* n = find(key, true);
  if (!n) return false;
  auto i = n->as_integer();
  if (!i) fail(key, "expected an integer");
  const int64_t x = i->get();
  if (x < lo || x > hi) {
    std::ostringstream s;
    s << "value " << x << " outside [" << lo << ", " << hi << "]";
    fail(key, s.str());
  }
  v = int(x);
  return true;
}

bool ParamTable::get(const char* key, uint64_t& v) {
  const toml::node* n = find(key, true);
  if (!n) return false;
  auto i = n->as_integer();
  if (!i) fail(key, "expected an integer");
  if (i->get() < 0) fail(key, "expected a non-negative integer");
  v = uint64_t(i->get());
  return true;
}

bool ParamTable::get(const char* key, bool& v) {
  const toml::node* n = find(key, true);
  if (!n) return false;
  auto b = n->as_boolean();
  if (!b) fail(key, "expected true or false");
  v = b->get();
  return true;
}

bool ParamTable::get(const char* key, std::string& v) {
  const toml::node* n = find(key, true);
  if (!n) return false;
  auto s = n->as_string();
  if (!s) fail(key, "expected a string");
  v = s->get();
  return true;
}

bool ParamTable::get(const char* key, std::vector<double>& v, size_t min_len, size_t max_len) {
  const toml::node* n = find(key, true);
  if (!n) return false;
  auto a = n->as_array();
  if (!a) fail(key, "expected an array of numbers");
  std::vector<double> out;
  for (const toml::node& e : *a) {
    if (auto f = e.as_floating_point()) out.push_back(f->get());
    else if (auto i = e.as_integer()) out.push_back(double(i->get()));
    else throw ConfigError(where(&e) + ": key '" + full(key) + "': expected an array of numbers");
  }
  if (out.size() < min_len || out.size() > max_len) {
    std::ostringstream s;
    s << "expected " << min_len << ".." << max_len << " numbers, got " << out.size();
    fail(key, s.str());
  }
  v = std::move(out);
  return true;
}

ParamTable ParamTable::sub(const char* key) {
  static const toml::table kEmpty;
  const toml::node* n = find(key, true);
  if (!n) return ParamTable(kEmpty, file_, full(key), mode_);
  auto t = n->as_table();
  if (!t) fail(key, "expected a table");
  return ParamTable(*t, file_, full(key), mode_);
}

std::vector<ParamTable> ParamTable::array(const char* key) {
  std::vector<ParamTable> out;
  const toml::node* n = t_->get(key);
  if (!n) return out;
  used_.insert(key);
  auto a = n->as_array();
  if (!a || !a->is_array_of_tables()) fail(key, "expected an array of tables ([[" + full(key) + "]])");
  size_t i = 0;
  for (const toml::node& e : *a) {
    out.emplace_back(*e.as_table(), file_, full(key) + "[" + std::to_string(i++) + "]", mode_);
  }
  return out;
}

void ParamTable::finish() {
  for (const auto& kv : *t_) {
    const std::string k(kv.first.str());
    if (!used_.count(k)) {
      std::ostringstream s;
      s << where(&kv.second) << ": key '" << full(k.c_str()) << "': unknown key";
      throw ConfigError(s.str());
    }
  }
}

std::shared_ptr<toml::table> parse_toml(const std::string& text, const std::string& file) {
  try {
    return std::make_shared<toml::table>(toml::parse(text, file));
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << file << ':' << e.source().begin.line << ':' << e.source().begin.column << ": "
      << e.description();
    throw ConfigError(s.str());
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(path + ": cannot read (missing or not readable)");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace sim
}  // namespace glint
