// SPDX-License-Identifier: Apache-2.0
#pragma once
// trace.h5: the trace as HDF5 (Debian's libhdf5), for long runs. One dataset per column at the file's
// root, named as the CSV column (`x_P`), 1-D float64, chunked (4096 rows), shuffled and deflated,
// with the attribute `unit`; the file's attributes `columns` (the CSV order), `metadata` (a JSON
// string: tool, parameters, the run) and, once the run has ended, `summary` (summary.json's text).
// One dataset per column rather than one compound table: MATLAB's h5read, h5py and pandas take a
// column by name without reading the others, and each column compresses on its own.
//
// Written as the run goes, in HDF5's single-writer/multiple-reader mode: every flush (a chunk's
// rows, or once a second) leaves a file that opens, so a kill -9 keeps every flushed row, in
// trace.h5.partial (a kill during a flush leaves the columns after it a flush shorter; the rows are
// those every column holds); Close renames it to trace.h5. Linked only into the dynamic programs
// (hehpa-emu-dds): HDF5 has no static build without its curl and crypto dependencies.

namespace hehpa::hil {

/// Makes `--trace-format hdf5` available (hil/trace_file.h).
void RegisterHdf5TraceFormat();

}  // namespace hehpa::hil
