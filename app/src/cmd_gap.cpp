// `sprung gap CASE`: simulate the start/stop event, then the movement envelope
// of the pump unit and its minimum gap to the shell (study::ComputeCaseGap),
// with VTK files for ParaView, a gap map and the critical regions
// (report_gap.h).
#include <iostream>

#include "commands.h"
#include "report_gap.h"
#include "sprung/case_file.h"
#include "sprung/case_loader.h"
#include "sprung/study/case_gap.h"

namespace sprung::app {

int RunGap(const GapArgs& args, const GlobalOptions& global) {
  const CaseFile file = CaseFile::Load(ResolveCasePath(args.case_path));
  study::CaseGapOptions o;
  o.brute_force = args.brute_force;
  o.envelope = args.envelope;
  o.threads = args.threads;
  if (!global.quiet) o.progress = [](std::string_view s) { std::cerr << "gap: " << s << "\n"; };
  const study::CaseGapResult r = study::ComputeCaseGap(file, o);
  if (!r.ok) {
    std::cerr << "sprung: simulation failed: " << r.message << "\n";
    return kExitRunFailed;
  }
  const auto out = args.out_dir.empty() ? DefaultOutDir(r.case_name) / "gap" : args.out_dir;
  WriteGapReport(r, o, out, global.quiet);
  return kExitOk;
}

}  // namespace sprung::app
