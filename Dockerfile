# SPDX-License-Identifier: Apache-2.0
# HEHPA-HIL's tools on Debian bookworm: hehpa-emu, hehpa-emu-dds, hehpa-ctrl and hehpa-vcan-run in
# /usr/local/bin, with what a campaign against a firmware needs at run time (User Mode Linux for vcan
# on kernels without CAN, can-utils, python3-can for Python firmware, matplotlib for the plots).
#   docker build -t hehpa-hil .
#   docker run --rm -v "$PWD:/work" -w /work hehpa-hil hehpa-vcan-run -n 2 -- hehpa-emu campaign ...
FROM debian:bookworm
RUN apt-get update && apt-get install -y --no-install-recommends \
      cmake ninja-build g++ pkg-config \
      libeigen3-dev libsundials-dev nlohmann-json3-dev libcli11-dev libyaml-cpp-dev libspdlog-dev libfmt-dev \
      cyclonedds-dev cyclonedds-tools libhdf5-dev libmatio-dev libwebsocketpp-dev libasio-dev nodejs npm \
      iproute2 kmod can-utils user-mode-linux \
      python3 python3-matplotlib python3-can python3-canmatrix \
    && rm -rf /var/lib/apt/lists/*
COPY . /src/hehpa-hil
# The live panel's uPlot, carried inside the programs (--live).
RUN cd /src/hehpa-hil/hil/web && npm ci --no-audit --no-fund
RUN cmake -S /src/hehpa-hil -B /tmp/build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DHEHPA_BUILD_TESTS=OFF -DHEHPA_BUILD_BENCHMARKS=OFF \
    && cmake --build /tmp/build \
    && cmake --install /tmp/build --prefix /usr/local \
    && rm -rf /tmp/build
