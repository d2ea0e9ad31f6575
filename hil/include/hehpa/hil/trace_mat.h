// SPDX-License-Identifier: Apache-2.0
#pragma once
// trace.mat: the trace as a MATLAB MAT file (version 5, zlib-compressed; Debian's libmatio), which
// MATLAB's `load` and SciPy's `scipy.io.loadmat` read. One variable per column, named as the CSV
// column (`x_P`, an N-by-1 double), a struct `units` with a field per column holding its unit, and
// char variables `columns` (the CSV order, JSON), `metadata` (JSON: tool, parameters, the run) and
// `summary` (summary.json's text).
//
// Version 5 rather than 7.3 (HDF5 inside): SciPy reads only version 5, and MATLAB reads both. A
// version 5 variable cannot grow, so the rows go to one raw file per column while the run goes
// (`trace.mat.columns/`) and the MAT file is made from them at Close, a column at a time in memory.
// A killed run leaves no MAT file: for long runs, and to keep what a kill leaves, use hdf5.
// Variables are limited to 2^31 bytes: 268 million rows (7 h at 10 kHz).

namespace hehpa::hil {

/// Makes `--trace-format mat` available (hil/trace_file.h).
void RegisterMatTraceFormat();

}  // namespace hehpa::hil
