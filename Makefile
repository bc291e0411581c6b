# Thin wrapper over the CMake presets (CMakePresets.json). Every target first installs the
# Debian packages it needs and lacks (as root, or through sudo).

SHELL := /bin/bash
PACKAGES := cmake ninja-build g++ pkg-config \
	libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev \
	libcli11-dev nlohmann-json3-dev gnuplot-nox libmbedtls-dev \
	gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi \
	libstdc++-arm-none-eabi-newlib
# The Linux board (hal/socketcan, hal/gpiod, psocald) and its real-kernel rig (tests/rig):
# libgpiod, CAN tools, and User-Mode Linux with busybox's insmod for the CAN modules.
PACKAGES += libgpiod-dev gpiod can-utils iproute2 user-mode-linux busybox-static jq

.PHONY: all deps build sim test bench size clean

all: build

deps:
	@missing=$$(for p in $(PACKAGES); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; \
	  done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  if [ "$$(id -u)" -eq 0 ]; then sudo=; else sudo=sudo; fi; \
	  $$sudo apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	@# Node.js runs the independent DBC decoder (candied, pinned in package-lock.json).
	@if ! command -v node >/dev/null || ! command -v npm >/dev/null; then \
	  if [ "$$(id -u)" -eq 0 ]; then sudo=; else sudo=sudo; fi; \
	  $$sudo apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends nodejs npm; \
	fi
	@if [ ! -d tests/protocol/dbc-check/node_modules/candied ]; then \
	  npm ci --prefix tests/protocol/dbc-check --no-audit --no-fund --loglevel=error; \
	fi

build: deps
	cmake --preset host
	cmake --build --preset host

sim: build
	./build/host/bin/psocal-sim table2

test: deps
	cmake --workflow --preset host
	cmake --workflow --preset sanitize
	cmake --workflow --preset cortex-m4f
	cmake --build --preset cortex-m4f --target size

bench: build
	./build/host/bin/psocal-bench

size: deps
	cmake --workflow --preset cortex-m4f
	cmake --build --preset cortex-m4f --target size

clean:
	rm -rf build
