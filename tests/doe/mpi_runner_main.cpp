// doe_mpi_check: runs a sweep of an analytic function with RunMpi (rank 0
// master, other ranks workers), then rank 0 reruns it serially with RunSweep
// and compares the two final tables byte for byte. A second RunMpi call on
// the same files must resume everything (evaluate nothing).
// Usage: mpirun -np 2 doe_mpi_check <output folder>
#include <mpi.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "sprung/doe/factors.h"
#include "sprung/doe/runner.h"
#include "sprung/doe/samplers.h"

namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

sprung::doe::RunResult Evaluate(std::size_t id, const std::vector<sprung::doe::FactorValue>& v) {
  if (id % 11 == 5) throw std::runtime_error("no convergence");
  sprung::doe::RunResult r;
  r.responses = {{"y1", std::sin(v[0].value) * v[1].value}, {"y2_mm", v[0].value + v[1].value}};
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const std::filesystem::path dir = argc > 1 ? argv[1] : "doe_mpi_check_out";
  int rc = 0;
  try {
    if (rank == 0) {
      std::filesystem::remove_all(dir);
      std::filesystem::create_directories(dir);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    using namespace sprung::doe;
    Factor a;
    a.name = "a";
    a.key = "x.a";
    a.low = -1;
    a.high = 2;
    a.unit = "mm";
    Factor b = a;
    b.name = "b";
    b.key = "x.b";
    b.distribution = Distribution::kLogUniform;
    b.low = 0.5;
    SobolOptions so;
    so.runs = 64;
    so.dims = 2;
    const ValueDesign d = MapDesign({a, b}, Sobol(so));
    RunnerOptions o;
    o.table_path = dir / "mpi.csv";
    o.response_names = {"y1", "y2_mm"};
    o.mpi_chunk = 3;
    o.progress_to_stderr = false;
    const RunSummary s = RunMpi(d, Evaluate, o);
    const RunSummary again = RunMpi(d, Evaluate, o);
    if (rank == 0) {
      RunnerOptions serial = o;
      serial.table_path = dir / "serial.csv";
      serial.threads = 1;
      RunSweep(d, Evaluate, serial);
      const bool same = Slurp(o.table_path) == Slurp(serial.table_path);
      std::cout << "doe_mpi_check: " << size << " ranks, " << s.evaluated << " runs evaluated, "
                << s.failed << " failed; tables " << (same ? "identical" : "DIFFER")
                << "; rerun resumed " << again.resumed << ", evaluated " << again.evaluated << "\n";
      if (!same || s.evaluated != 64 || s.failed != 6 || again.evaluated != 0 ||
          again.resumed != 64) {
        rc = 1;
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "doe_mpi_check rank " << rank << ": " << e.what() << "\n";
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}
