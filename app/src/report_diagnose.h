// The files of `sprung diagnose`: diagnose.csv (every column of every
// step), diagnose.json and report.html (verdict, the error falling over the
// steps, measured against modelled before and after, the lines to add, the
// forward-selection and ranked tables, the noise table, a Delta BIC chart).
#pragma once

#include <filesystem>
#include <string>

#include "commands.h"
#include "sprung/study/diagnose_run.h"
#include "sprung/validate/fit.h"

namespace sprung::app {

/// `add_case`: the -with- case written ("" if none); `secs`: wall time, s.
void WriteDiagnoseReport(const DiagnoseArgs& args, const validate::FitSetup& setup,
                         const study::DiagnoseRun& d, const std::string& add_case, double secs,
                         const std::filesystem::path& out);

}  // namespace sprung::app
