// MPI sweep runner: rank 0 is a dedicated master (hands out run ids, streams
// the table), ranks 1.. evaluate. Compiled as a stub without SPRUNG_HAVE_MPI.
#include "sprung/errors.h"
#include "sweep_internal.h"

#ifdef SPRUNG_HAVE_MPI
#include <mpi.h>

#include <cstdint>
#include <iostream>
#include <sstream>
#endif

namespace sprung::doe {

using namespace internal;

#ifndef SPRUNG_HAVE_MPI

bool MpiAvailable() { return false; }
void MpiFinalize() {}
RunSummary RunMpi(const ValueDesign&, const EvaluateFn&, const RunnerOptions&) {
  throw InputError(
      "RunMpi: sprung was built without MPI (SPRUNG_WITH_MPI=OFF or MPI not "
      "found); use RunSweep with threads or --shard i/N");
}

#else

namespace {

bool g_initialised_here = false;
constexpr int kTagResult = 11;
constexpr int kTagWork = 12;
constexpr int kTagStop = 13;

void SendString(const std::string& s, int dest, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

std::string RecvString(int source, int tag, MPI_Status* status) {
  MPI_Status probe;
  MPI_Probe(source, tag, MPI_COMM_WORLD, &probe);
  int count = 0;
  MPI_Get_count(&probe, MPI_CHAR, &count);
  std::string s(static_cast<std::size_t>(count), '\0');
  MPI_Recv(s.data(), count, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD, status);
  return s;
}

// Broadcasts a string from rank 0.
std::string BroadcastString(std::string s) {
  int n = static_cast<int>(s.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
  s.resize(static_cast<std::size_t>(n));
  if (n > 0) MPI_Bcast(s.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD);
  return s;
}

// Result records: "<run id> <failed 0/1> <length>\n<line>" repeated.
void AppendRecord(std::string* payload, std::size_t id, bool failed, const std::string& line) {
  *payload += std::to_string(id) + " " + (failed ? "1" : "0") + " " + std::to_string(line.size()) +
              "\n" + line;
}

}  // namespace

bool MpiAvailable() { return true; }

void MpiFinalize() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (g_initialised_here && !finalised) MPI_Finalize();
}

RunSummary RunMpi(const ValueDesign& design, const EvaluateFn& evaluate,
                  const RunnerOptions& options) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    MPI_Init(nullptr, nullptr);
    g_initialised_here = true;
  }
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size == 1) return RunSweep(design, evaluate, options);

  // Same checks on every rank: same input, same exception, no communication.
  options.Validate();
  CheckDesign(design);
  if (!evaluate) throw InputError("runner: no evaluation callback");
  const std::vector<std::size_t> selected = SelectRuns(design, options);

  RunSummary summary;
  summary.table_path = options.table_path;
  summary.stream_path = StreamPath(options);
  summary.total = selected.size();

  if (rank != 0) {
    summary.is_master = false;
    const std::string error = BroadcastString("");
    if (!error.empty()) throw InputError(error);
    SendString("", 0, kTagResult);  // first request
    while (true) {
      MPI_Status st;
      MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
      if (st.MPI_TAG == kTagStop) {
        char dummy;
        MPI_Recv(&dummy, 0, MPI_CHAR, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        break;
      }
      int count = 0;
      MPI_Get_count(&st, MPI_UINT64_T, &count);
      std::vector<std::uint64_t> chunk(static_cast<std::size_t>(count));
      MPI_Recv(chunk.data(), count, MPI_UINT64_T, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      std::string payload;
      for (std::uint64_t p64 : chunk) {
        const std::size_t p = static_cast<std::size_t>(p64);
        const std::size_t id = design.run_ids[p];
        const RunResult r = SafeEvaluate(evaluate, id, design.rows[p]);
        bool failed = false;
        std::string line;
        failed = FormatRow(&line, id, design.rows[p], r, options.response_names);
        AppendRecord(&payload, id, failed, line);
        ++summary.evaluated;
      }
      SendString(payload, 0, kTagResult);
    }
    return summary;
  }

  // Master.
  std::unique_ptr<StreamTable> table;
  std::string error;
  try {
    table = std::make_unique<StreamTable>(summary.stream_path, design, selected, options);
  } catch (const std::exception& e) {
    error = e.what();
    if (error.empty()) error = "runner: cannot open the results table";
  }
  BroadcastString(error);
  if (!error.empty()) throw InputError(error);

  try {
    summary.resumed = table->resumed();
    ProgressReporter progress(options, selected.size(), table->resumed(), table->failed());
    const std::vector<std::size_t>& todo = table->todo();
    std::size_t next = 0;
    int active = size - 1;
    while (active > 0) {
      MPI_Status st;
      const std::string payload = RecvString(MPI_ANY_SOURCE, kTagResult, &st);
      std::size_t pos = 0;
      while (pos < payload.size()) {
        const std::size_t nl = payload.find('\n', pos);
        std::istringstream head(payload.substr(pos, nl - pos));
        std::size_t id = 0, len = 0;
        int failed = 0;
        head >> id >> failed >> len;
        const std::string line = payload.substr(nl + 1, len);
        pos = nl + 1 + len;
        table->Append(id, line, failed != 0, &progress);
        ++summary.evaluated;
      }
      if (next < todo.size()) {
        std::vector<std::uint64_t> chunk;
        for (std::size_t k = 0; k < options.mpi_chunk && next < todo.size(); ++k, ++next) {
          chunk.push_back(todo[next]);
        }
        MPI_Send(chunk.data(), static_cast<int>(chunk.size()), MPI_UINT64_T, st.MPI_SOURCE,
                 kTagWork, MPI_COMM_WORLD);
      } else {
        MPI_Send(nullptr, 0, MPI_CHAR, st.MPI_SOURCE, kTagStop, MPI_COMM_WORLD);
        --active;
      }
    }
    table->WriteFinal(options.table_path, &summary.ok, &summary.failed);
    progress.Finish();
    summary.elapsed_s = progress.Elapsed();
  } catch (const std::exception& e) {
    // Workers wait for the master: they cannot be released cleanly.
    std::cerr << "sprung doe (MPI master): " << e.what() << "; aborting the job\n";
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  return summary;
}

#endif

}  // namespace sprung::doe
