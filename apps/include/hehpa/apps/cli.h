// SPDX-License-Identifier: Apache-2.0
#pragma once
// The command lines of hehpa-emu and hehpa-ctrl (README "Command-line reference"); exit codes in
// exit_codes.h.

namespace hehpa::apps {

int RunHehpaEmu(int argc, char** argv);
int RunHehpaCtrl(int argc, char** argv);

}  // namespace hehpa::apps
