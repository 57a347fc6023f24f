// Runs every fuzz entry point over the kept regression inputs
// (tests/fuzz/regressions/<target>/*) and over a smoke corpus of the shipped
// case files, tables and meshes. Exit 0 when nothing crashed or threw
// anything but InputError.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "fuzz_common.h"

int FuzzUnits(const uint8_t*, size_t);
int FuzzCsv(const uint8_t*, size_t);
int FuzzCase(const uint8_t*, size_t);
int FuzzMeasurement(const uint8_t*, size_t);
int FuzzFactorSheet(const uint8_t*, size_t);
int FuzzMesh(const uint8_t*, size_t);

int main() {
  namespace fs = std::filesystem;
  const fs::path src = SPRUNG_SOURCE_DIR;
  const std::map<std::string, std::function<int(const uint8_t*, size_t)>> targets = {
      {"fuzz_units", FuzzUnits}, {"fuzz_csv", FuzzCsv}, {"fuzz_case", FuzzCase},
      {"fuzz_measurement", FuzzMeasurement}, {"fuzz_factor_sheet", FuzzFactorSheet},
      {"fuzz_mesh", FuzzMesh}};
  // Inputs per target: kept regressions plus shipped files of the right kind.
  std::map<std::string, std::vector<fs::path>> inputs;
  for (const auto& [name, fn] : targets) {
    const fs::path dir = src / "tests" / "fuzz" / "regressions" / name;
    if (fs::exists(dir))
      for (const auto& e : fs::directory_iterator(dir)) inputs[name].push_back(e.path());
  }
  for (const auto& e : fs::recursive_directory_iterator(src / "cases")) {
    const auto ext = e.path().extension();
    if (ext == ".toml") inputs["fuzz_case"].push_back(e.path());
    if (ext == ".csv") inputs["fuzz_csv"].push_back(e.path()), inputs["fuzz_factor_sheet"].push_back(e.path());
  }
  for (const auto& e : fs::recursive_directory_iterator(src / "tests" / "data" / "bad_inputs")) {
    if (!e.is_regular_file()) continue;
    const auto ext = e.path().extension();
    if (ext == ".toml") inputs["fuzz_case"].push_back(e.path());
    if (ext == ".csv") inputs["fuzz_measurement"].push_back(e.path()), inputs["fuzz_csv"].push_back(e.path());
    if (ext == ".off" || ext == ".stl") inputs["fuzz_mesh"].push_back(e.path());
  }
  int runs = 0;
  for (const auto& [name, files] : inputs) {
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      targets.at(name)(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
      ++runs;
    }
  }
  std::printf("fuzz_regressions: %d inputs through %zu entry points, no crash\n", runs, targets.size());
  return 0;
}
