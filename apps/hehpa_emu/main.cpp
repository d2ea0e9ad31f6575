// hehpa-emu: the HEHPA plant emulator's command line (see README.md, "Command-line reference").
#include "hehpa/apps/cli.h"

int main(int argc, char** argv) { return hehpa::RunHehpaEmu(argc, argv); }
