// Case files: human-edited TOML with explicit units, read with checks.
//
// A CaseFile owns a parsed TOML document. CaseNode is a cheap handle to one
// table inside it; every getter converts to SI, checks the dimension, and
// records the key as used so that CheckAllKeysUsed() can report unknown keys.
// All errors are InputError with the message
//   "<file>:<line>: <dotted.key> = <value>: <what was expected>"
// (line omitted where the parser gives none).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace sprung {

class CaseFile;

class CaseNode {
 public:
  /// Dotted path of this table in the document ("" for the root, "spring[2]").
  const std::string& path() const { return path_; }
  /// File the document was read from (for messages and relative paths).
  const std::filesystem::path& file() const;

  bool Has(std::string_view key) const;
  /// True if `key` holds a list: a TOML array, or a string written as a list
  /// or matrix quantity ("[x, y, z] mm", "(a, b) N"). Scalar() refuses such a
  /// value; Vector3() and the like take it. Does not mark the key as used.
  bool IsList(std::string_view key) const;
  std::vector<std::string> Keys() const;

  /// Quantity with the dimension of `unit` (a unit expression such as "N/m"),
  /// returned in SI. The value is a string "5 N/mm" (see ParseQuantity). A bare
  /// TOML number (integer or float) is accepted only if `unit` is a plain
  /// ratio ("" or "1"): not for angles ("deg", "rad"), "%" or dimensional
  /// units, where the message asks for the unit ("write k = \"5000 N/m\"").
  double Scalar(std::string_view key, std::string_view unit) const;
  double Scalar(std::string_view key, std::string_view unit, double default_si) const;
  /// Same, and checks min_si <= value <= max_si (inclusive), naming the range.
  double ScalarInRange(std::string_view key, std::string_view unit, double min_si,
                       double max_si) const;
  double ScalarInRange(std::string_view key, std::string_view unit, double min_si,
                       double max_si, double default_si) const;
  /// 3-vector quantity "[x, y, z] mm", or a TOML array of quantity strings
  /// ["60 mm", "55 mm", "-85 mm"], or (plain ratio `unit` only) of numbers
  /// [0, 0, 1]; returned in SI.
  Eigen::Vector3d Vector3(std::string_view key, std::string_view unit) const;
  Eigen::Vector3d Vector3(std::string_view key, std::string_view unit,
                          const Eigen::Vector3d& default_si) const;
  /// 3x3 matrix quantity "[[..],[..],[..]] kg m^2" (row-major), or a TOML
  /// array of 3 rows each written as for Vector3; returned in SI.
  Eigen::Matrix3d Matrix3(std::string_view key, std::string_view unit) const;
  /// Vector of any length (forms as for Vector3), in SI.
  std::vector<double> Vector(std::string_view key, std::string_view unit) const;

  /// Integer in [min, max]; a TOML integer (3.0 or "3" are refused).
  long Integer(std::string_view key, long min, long max) const;
  long Integer(std::string_view key, long min, long max, long default_value) const;
  bool Bool(std::string_view key) const;
  bool Bool(std::string_view key, bool default_value) const;
  std::string String(std::string_view key) const;
  std::string String(std::string_view key, const std::string& default_value) const;
  /// One of `choices`; the error lists them.
  std::string Choice(std::string_view key, const std::vector<std::string>& choices) const;
  std::string Choice(std::string_view key, const std::vector<std::string>& choices,
                     const std::string& default_value) const;
  /// A file path, resolved relative to the case file's folder; must exist.
  std::filesystem::path Path(std::string_view key) const;

  /// Sub-table (required / optional).
  CaseNode Table(std::string_view key) const;
  std::optional<CaseNode> OptionalTable(std::string_view key) const;
  /// Array of tables ([[key]]); a single table counts as one element; absent -> empty.
  std::vector<CaseNode> Tables(std::string_view key) const;

  /// Throws the standard message for `key` of this table with `what` expected.
  [[noreturn]] void Fail(std::string_view key, std::string_view what) const;
  /// Throws if this table holds a key no getter asked for ("unknown key
  /// 'stifness' in [spring_law.axial]; did you mean 'stiffness'?").
  /// Recurses into sub-tables that were visited.
  void CheckAllKeysUsed() const;

 private:
  friend class CaseFile;
  friend struct CaseNodeTape;  // the read tape (CaseReadTape), case_file.cpp
  CaseNode(const CaseFile* file, const void* table, std::string path)
      : file_(file), table_(table), path_(std::move(path)) {}
  const CaseFile* file_ = nullptr;
  const void* table_ = nullptr;  // toml::table*, opaque here
  std::string path_;
};

class CaseFile {
 public:
  /// Reads and parses a TOML case file. Throws InputError with file and line.
  static CaseFile Load(const std::filesystem::path& path);
  /// Parses text; `virtual_path` names it in messages and anchors relative paths.
  static CaseFile Parse(std::string_view text, const std::filesystem::path& virtual_path);

  /// Deep copy (for a DoE run): copies the parsed document with the source
  /// positions of its values (no re-parse), so messages name the same lines
  /// and values set by an override stay marked as such; key-usage tracking
  /// starts afresh in the copy.
  /// CaseNode handles refer to one CaseFile object: do not move a CaseFile
  /// while handles into it are in use.
  CaseFile(const CaseFile&);
  CaseFile& operator=(const CaseFile&);
  CaseFile(CaseFile&&) noexcept;
  CaseFile& operator=(CaseFile&&) noexcept;
  ~CaseFile();

  CaseNode Root() const;
  const std::filesystem::path& path() const;

  /// Sets a value by dotted path, creating nothing that does not exist unless
  /// `create` is true (then missing tables on the way are created too). Paths: "spring_law.axial.k", "spring[1].point" (0-based
  /// index into an array of tables), "spring[*].axial.k" (every element).
  /// `toml_value` is a TOML literal: "\"5 N/mm\"", "true", "3", "\"kloss\"".
  /// A single table (not an array) counts as a one-element array for [0]/[*].
  /// Throws InputError naming the path (and the nearest existing key) if it
  /// does not exist; a failed Set changes nothing. Invalidates CaseNode
  /// handles into the replaced values. Messages about a value set here say
  /// "(value set by an override)" instead of a line number.
  void Set(std::string_view dotted_path, std::string_view toml_value, bool create = false);
  /// Convenience: sets a quantity string "<value> <unit>".
  void SetQuantity(std::string_view dotted_path, double value, std::string_view unit,
                   bool create = false);
  /// Convenience: sets a string value (quoted and escaped here), e.g. a
  /// quantity written by a user "7.5 N/mm" or a choice "kloss".
  void SetString(std::string_view dotted_path, std::string_view text, bool create = false);
  /// True if the dotted path exists (with [*]: the array is not empty and
  /// every element has it). A malformed path is false.
  bool Exists(std::string_view dotted_path) const;
  /// Current value at the path rendered as text: a string's content without
  /// quotes ("6 N/mm"), otherwise the TOML literal ("3", "true", "[0, 0, 1]").
  /// With [*] all matches must be equal, else InputError.
  std::string Get(std::string_view dotted_path) const;

  /// What a dotted path holds (for key addressing, sprung/case_key.h).
  enum class ValueKind { kTable, kTableArray, kString, kNumber, kBool, kArray, kOther };
  /// The kind of the value at the path (with [*]: of the first match).
  /// Throws InputError as Get does for a path that does not exist.
  ValueKind KindAt(std::string_view dotted_path) const;
  /// Dotted paths of every value that is not a table, tables in key order;
  /// arrays of tables indexed ("spring[2].point"), other arrays as one value.
  std::vector<std::string> ValuePaths() const;

  /// Identities of the values at a dotted path (with [*]: of every match),
  /// opaque and valid while this document is not changed there: what
  /// RecordReads logs. Throws InputError as Get does.
  std::vector<const void*> ValueIds(std::string_view dotted_path) const;
  /// Dependency tracking of a model build (ModelTemplate, case_loader.h):
  /// while `log` is set, the identity of every value a CaseNode getter looks
  /// up in this document (Has, IsList and every getter) is appended to it;
  /// nullptr stops. Not thread-safe: only for a document no other thread reads.
  void RecordReads(std::vector<const void*>* log) const;

  /// The document as TOML text (for writing a calibrated case): keys in
  /// document order, floats in shortest round-trip form; comments are lost.
  /// Parse(ToToml()) gives the same values.
  std::string ToToml() const;

  // Used by CaseNode.
  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  CaseFile();
  std::unique_ptr<Impl> impl_;
};

/// The CaseNode reads of one piece of code (an element factory: ModelTemplate,
/// case_loader.h), recorded with what each getter returned, so that the code
/// can run again on the same values without looking anything up in a
/// document, except the reads of values that changed, which are asked of the
/// changed document. The code stays the one reader of its keys: a replay
/// answers exactly the getter calls it made, in the same order, with the
/// same arguments, and gives up on the first call that differs.
class CaseReadTape {
 public:
  CaseReadTape();
  ~CaseReadTape();
  CaseReadTape(CaseReadTape&&) noexcept;
  CaseReadTape& operator=(CaseReadTape&&) noexcept;

  /// Runs `code`, recording every CaseNode getter it calls on this thread
  /// (the outermost call of each: a getter calling another counts once),
  /// its arguments, its result and the identities of the values it looked
  /// up (as CaseFile::RecordReads logs them). Replaces an earlier record.
  void Record(const std::function<void()>& code);
  /// Number of recorded getter calls.
  std::size_t size() const;
  /// Positions (ascending) of the recorded calls that looked up one of
  /// `sorted_ids` (CaseFile::ValueIds of the recorded document, sorted).
  std::vector<std::size_t> EntriesReading(const std::vector<const void*>& sorted_ids) const;
  /// Runs `code` again on this thread, every CaseNode getter it calls
  /// answered from the record (no document read), except the calls at the
  /// positions `live` (ascending), which are made again on the table of the
  /// same path in `doc` (a document with the recorded one's tables: a copy
  /// with values changed). Returns false, after `code` was stopped by an
  /// exception it must not catch, when `code` calls anything else than the
  /// record holds (a changed value took another branch), or fewer calls:
  /// discard what it built. Throws what the live calls throw (InputError).
  /// Thread-safe for concurrent replays of one tape.
  /// `memo` (optional, one per state of `doc`, e.g. one model build) keeps
  /// the answers of the live calls: a live call equal to one made before
  /// with the same memo (same table path, getter, key and arguments; the
  /// tapes of one recorded document) takes its answer without reading
  /// `doc` again (the four springs reading the one [spring_law] value).
  class Memo;
  bool Replay(const std::vector<std::size_t>& live, const CaseFile& doc,
              const std::function<void()>& code, Memo* memo = nullptr) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Answers of live calls shared by several replays (CaseReadTape::Replay).
class CaseReadTape::Memo {
 public:
  Memo();
  ~Memo();
  Memo(const Memo&) = delete;
  Memo& operator=(const Memo&) = delete;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sprung
