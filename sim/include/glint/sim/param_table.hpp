// glint/sim/param_table.hpp — strict reading of TOML parameter tables.
//
// Every physics parameter has exactly one documented home: sim/physics.toml
// (embedded into the library at build time). Scenarios may override any of
// them under [physics] (all robots) or per robot. A ParamTable wraps one TOML
// table and is read field by field by the module that owns the fields
// (read_params(ParamTable&, MotorParams&) etc.):
//   * Require mode (the defaults file): every field must be present.
//   * Override mode (a scenario): a field is changed only if present.
// Wrong types and out-of-range values throw ConfigError naming the file, line,
// column and the full dotted key; finish() throws for any key nobody read
// (an unknown key, e.g. a typo, is an error, not silently ignored).
#pragma once

#include <cstdint>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace toml {
inline namespace v3 {
class table;
class node;
}  // namespace v3
}  // namespace toml

namespace glint {
namespace sim {

/// A configuration error; what() is one line: "FILE:LINE:COL: key 'a.b': message".
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ParamTable {
 public:
  enum class Mode { Require, Override };
  /// `file` names the source in messages; `prefix` is the dotted path of `t`.
  ParamTable(const toml::table& t, std::string file, std::string prefix, Mode mode);
  ~ParamTable();
  ParamTable(ParamTable&&) noexcept;
  ParamTable(const ParamTable&) = delete;
  ParamTable& operator=(const ParamTable&) = delete;

  /// Read a number into `v` (integers are accepted as numbers). In Require
  /// mode an absent key is an error; in Override mode `v` is left as is.
  /// Values outside [lo, hi] are errors. Returns true if the key was present.
  bool get(const char* key, double& v, double lo = -1e300, double hi = 1e300);
  bool get(const char* key, int& v, int lo = -2147483647, int hi = 2147483647);
  bool get(const char* key, uint64_t& v);
  bool get(const char* key, bool& v);
  bool get(const char* key, std::string& v);
  /// An array of numbers (any length; `min_len` .. `max_len` elements).
  bool get(const char* key, std::vector<double>& v, size_t min_len = 0, size_t max_len = size_t(-1));

  bool has(const char* key) const;
  /// A sub-table. In Require mode it must exist; in Override mode an absent
  /// sub-table reads as empty.
  ParamTable sub(const char* key);
  /// An array of tables (e.g. [[robot]]); absent = empty.
  std::vector<ParamTable> array(const char* key);

  /// Throws ConfigError for the first key of this table that was never read.
  /// Sub-tables taken with sub()/array() are checked by calling their own
  /// finish() (read_params() functions do so for the tables they read).
  void finish();

  /// A ConfigError located at `key` of this table (or at the table if key is null).
  [[noreturn]] void fail(const char* key, const std::string& message) const;
  const std::string& prefix() const { return prefix_; }
  Mode mode() const { return mode_; }

 private:
  const toml::node* find(const char* key, bool mark);
  std::string where(const toml::node* n) const;
  std::string full(const char* key) const;

  const toml::table* t_;
  std::string file_;
  std::string prefix_;
  Mode mode_;
  std::set<std::string> used_;
};

/// Parse TOML text (file name for messages). Throws ConfigError with the
/// parser's line and column on a syntax error.
std::shared_ptr<toml::table> parse_toml(const std::string& text, const std::string& file);
/// Read a whole file; throws ConfigError "FILE: cannot read" if missing.
std::string read_text_file(const std::string& path);

}  // namespace sim
}  // namespace glint
