// SPDX-License-Identifier: Apache-2.0
// hehpa-emu: the HEHPA plant emulator's command line (see README.md, "Command-line reference").
// Built twice: hehpa-emu (static, no DDS) and hehpa-emu-dds (with the DDS transport).
#include "hehpa/apps/cli.h"
#ifdef HEHPA_WITH_DDS
#include "hehpa/io_bridge/dds_links.h"
#endif

int main(int argc, char** argv) {
#ifdef HEHPA_WITH_DDS
  hehpa::io_bridge::RegisterDdsTransport();
#endif
  return hehpa::apps::RunHehpaEmu(argc, argv);
}
