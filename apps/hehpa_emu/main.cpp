// SPDX-License-Identifier: Apache-2.0
// hehpa-emu: the HEHPA plant emulator's command line (see README.md, "Command-line reference").
// Built twice: hehpa-emu (static, no DDS) and hehpa-emu-dds (dynamic, with the DDS transport and the
// HDF5 trace writer).
#include "hehpa/apps/cli.h"
#ifdef HEHPA_WITH_DDS
#include "hehpa/io_bridge/dds_links.h"
#endif
#ifdef HEHPA_WITH_LIVE
#include "hehpa/hil/live_server.h"
#endif
#ifdef HEHPA_WITH_HDF5
#include "hehpa/hil/trace_hdf5.h"
#include "hehpa/hil/trace_mat.h"
#endif

int main(int argc, char** argv) {
#ifdef HEHPA_WITH_DDS
  hehpa::io_bridge::RegisterDdsTransport();
#endif
#ifdef HEHPA_WITH_LIVE
  hehpa::hil::RegisterLiveServer();
#endif
#ifdef HEHPA_WITH_HDF5
  hehpa::hil::RegisterHdf5TraceFormat();
  hehpa::hil::RegisterMatTraceFormat();
#endif
  return hehpa::apps::RunHehpaEmu(argc, argv);
}
