// SPDX-License-Identifier: Apache-2.0
// hehpa-ctrl: the reference controller as a separate process on the bus (see README.md).
#include "hehpa/apps/cli.h"
#include "hehpa/io_bridge/dds_links.h"

int main(int argc, char** argv) {
  hehpa::io_bridge::RegisterDdsTransport();
  return hehpa::apps::RunHehpaCtrl(argc, argv);
}
