// hehpa-ctrl: the reference controller as a separate process on the bus (see README.md).
#include "hehpa/apps/cli.h"

int main(int argc, char** argv) { return hehpa::RunHehpaCtrl(argc, argv); }
